//! The frictional force-network ensemble: uniform samples of every force network a contact
//! network admits at friction μ.
//!
//! The admissible set {A₁f_n + A₂f_t = w, (A₃/r) f_t = 0, |f_t| ≤ μ f_n} is a convex polytope
//! of dimension 2k − rank of the equalities ([`polytope`]); it is sampled by the billiard walk
//! in the Dikin metric ([`billiard`], the default: sparse, no null basis), by coordinate
//! hit-and-run with rounding ([`chrr`]: a dense null basis) or by the experimental [`local`]
//! walk (whose individual forces can fail to mix: `rhat_fn_max` says) in several chains from
//! dispersed starts, run in
//! batches until every observable reaches the target effective sample size or the sample cap
//! ([`diagnostics`]: split-R̂, ESS). The observables per kept sample: the mean |α| of odd
//! loops, the mean |α| and |β| of even loops (the face loops, the free surface left out), the
//! mean f_n and the largest mobilization max |f_t|/(μ f_n). Every kept sample is checked: the
//! equalities to [`EQ_TOL`] relative, the cone to [`CONE_TOL`] of the largest normal force.
//!
//! Deterministic: chain c uses its own random stream (from the seed and c), so the samples do
//! not depend on the number of threads that run the chains.
//!
//! Rolling moments (`mu_roll`): 3k unknowns and the rolling cone (see [`polytope`]). Not done:
//! the log-volume of the set.

pub mod billiard;
pub mod chrr;
pub mod combine;
pub mod diagnostics;
pub mod local;
pub mod normal;
pub mod output;
pub mod polytope;
pub mod scan;

use crate::contact::{self, ContactNetwork, ContactParams};
use crate::error::{require, Result};
use crate::loops::faces::Faces;
use crate::scene::Packing;
use crate::stability::moments::alpha_beta;
use diagnostics::Convergence;
use serde::Serialize;

/// The seed of chain `chain`'s random stream: the run's seed mixed with the chain, then with
/// the walk's `salt` (each walk its own streams).
pub(crate) fn chain_seed(seed: u64, chain: u64, salt: u64) -> u64 {
    seed ^ chain
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(chain)
        ^ salt
}

/// Fixtures for the walks' tests: a packing of `fixtures/` prepared, its set built.
#[cfg(test)]
pub(crate) mod testing {
    use super::{polytope, Prepared};

    pub fn fixture(name: &str) -> Prepared {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(name);
        let (packing, _) =
            crate::scene::load(&path, None, &crate::scene::ReadOptions::default()).unwrap();
        super::prepare(packing, &Default::default()).unwrap()
    }

    pub fn fixture_set(
        pr: &Prepared,
        mu: f64,
        total: Option<f64>,
        null: polytope::Null,
    ) -> polytope::Polytope {
        let sys = crate::stability::assemble_at(&pr.packing, &pr.network, None);
        match polytope::build_with(&pr.network, &sys, mu, None, total, null).unwrap() {
            polytope::Built::Ready(p) => *p,
            _ => panic!("not built"),
        }
    }
}

/// Largest relative equality residual of a kept sample.
pub const EQ_TOL: f64 = 1e-10;
/// Largest cone violation of a kept sample, as a fraction of its largest normal force.
pub const CONE_TOL: f64 = 1e-9;

/// The `--ess` stopping rule (checked after every batch).
pub const STOPPING_RULE: &str = "stop when the smaller of the bulk and tail ESS of every observable is at least the target at two consecutive checks (one crossing alone overstates the ESS: the estimate is noisy and a run stopped at its first high value keeps it)";

/// The observables, in order: their names in the report and in the samples' CSV columns.
pub const OBSERVABLES: [&str; 5] = [
    "mean_abs_alpha_odd",
    "mean_abs_alpha_even",
    "mean_abs_beta_even",
    "mean_fn",
    "max_mobilization",
];

/// The walk that samples the set.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Walk {
    /// Coordinate hit-and-run with rounding ([`chrr`]): dense, O(n d) a sweep.
    Chrr,
    /// Hit-and-run along local patch self-stresses, the Dikin axes and radial moves
    /// ([`local`]): sparse, no rounding. Experimental: on the LAMMPS torus its individual
    /// forces do not mix (`rhat_fn_max` 5.1 after 1000 sweeps) although its observables do.
    Local,
    /// The billiard walk in the Dikin metric ([`billiard`]): sparse (no null basis), a
    /// reflection one pass over the facets with their Gram matrix cached. The default.
    #[default]
    Billiard,
}

impl Walk {
    /// The walk's name as in `--walk` and the report (`chrr`, `local`, `billiard`).
    pub fn name(self) -> &'static str {
        match self {
            Walk::Chrr => "chrr",
            Walk::Local => "local",
            Walk::Billiard => "billiard",
        }
    }
}

fn walk_chrr() -> Walk {
    Walk::Chrr
}

fn radius_two() -> usize {
    2
}

/// What a torus' ensemble fixes of the stress.
///
/// - **`pressure`**: the pressure p = tr σ / 2 only (the row of [`crate::stability::assemble_at`]):
///   a larger ensemble than the stress-controlled one — the networks' deviatoric stress
///   (σ_xx − σ_yy, σ_xy) varies from sample to sample.
/// - **`full`**: the whole σ fixed to the file's (σ_xx, σ_yy, σ_xy) — the pressure row and
///   two deviatoric rows ([`crate::stability::add_stress_rows`]): the stress-controlled
///   force-network ensemble of Tighe, van Eerd & Vlugt (PRL 100, 238001, 2008).
///   Its dimension is the pressure-only one less two (when the rows are independent). Needs a
///   periodic cell and the file's forces (else refused).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stress {
    /// Fix the pressure p = tr σ / 2 only (the default).
    #[default]
    Pressure,
    /// Fix the whole stress tensor (σ_xx, σ_yy, σ_xy) to the file's.
    Full,
}

impl Stress {
    /// The names accepted by `--stress`, in order.
    pub const NAMES: &'static [&'static str] = &["pressure", "full"];
}

/// Parameters of the ensemble.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EnsembleParams {
    /// Friction coefficient (> 0).
    pub mu: f64,
    /// Rolling friction μ_r (> 0): model the contact moments, |M| ≤ μ_r R_eff f_n (3k unknowns).
    pub mu_roll: Option<f64>,
    /// Fix the total normal force Σ f_n (N): bounds a set that is unbounded (a box).
    pub total_fn: Option<f64>,
    /// On a torus: fix the pressure only (the default) or the whole stress tensor ([`Stress`]).
    pub stress: Stress,
    /// Number of chains (2 to 64 for a whole run; R̂ needs two).
    pub chains: usize,
    /// Kept samples per chain, at most.
    pub samples: usize,
    /// Sweeps between kept samples, and sweeps discarded at the start of each chain.
    pub thin: usize,
    /// Sweeps discarded at the start of each chain (burn-in).
    pub burn: usize,
    /// Stop when every observable's ESS reaches this (checked after each batch).
    pub ess: Option<f64>,
    /// Kept samples per chain between checks.
    pub batch: usize,
    /// Seed of the random streams (chain c's stream is mixed from it and c).
    pub seed: u64,
    /// A part of a run split over machines: `Some(c)` runs chains c to c + chains − 1 of the
    /// whole run (their own random streams; 1 chain allowed), so one task per chain
    /// (`chains` 1, `first_chain` `Some(c)`) gives chain c of the one-machine run, bit for bit.
    /// `None`: a whole run, chains 0 to chains − 1.
    pub first_chain: Option<u64>,
    /// Chains run side by side (the samples do not depend on it).
    pub threads: usize,
    /// Newton steps towards the analytic centre before rounding (the `chrr` walk).
    pub max_newton: usize,
    /// The walk, and the patch radius of the `local` walk (contacts within that many steps of
    /// a contact, a step through a shared grain).
    pub walk: Walk,
    /// Patch radius of the `local` walk, in steps (1 to 4).
    pub patch_radius: usize,
    /// The `billiard` walk's trajectory length and reflection cap.
    pub billiard: billiard::BilliardParams,
    /// How contacts are detected and rattlers removed.
    pub contacts: ContactParams,
}

impl EnsembleParams {
    /// The batch the command line and Python use for a run of `samples` per chain: 100
    /// (fewer when the run is shorter), or a twentieth of the run when that is more — so an
    /// `--ess` target is checked every 100 samples up to 2000, and a long run is checked
    /// (and its files appended) at most 20 times.
    pub fn batch_for(samples: usize) -> usize {
        (samples / 20).max(100).min(samples.max(1))
    }

    /// The defaults at friction `mu`: 4 chains of 1000 samples, thin 1, burn 20, the `billiard` walk.
    pub fn new(mu: f64) -> EnsembleParams {
        EnsembleParams {
            mu,
            mu_roll: None,
            total_fn: None,
            stress: Stress::Pressure,
            chains: 4,
            samples: 1000,
            thin: 1,
            burn: 20,
            ess: None,
            batch: 100,
            seed: 1,
            first_chain: None,
            threads: 1,
            max_newton: 60,
            walk: Walk::default(),
            patch_radius: 2,
            billiard: billiard::BilliardParams::default(),
            contacts: ContactParams::default(),
        }
    }

    /// Check the ranges.
    pub fn validate(&self) -> Result<()> {
        crate::error::in_range_open("mu", self.mu, 0.0, 1e12)?;
        if let Some(mr) = self.mu_roll {
            crate::error::in_range_open("mu-roll", mr, 0.0, 1e12)?;
        }
        match self.first_chain {
            None => require((2..=64).contains(&self.chains), "chains", || {
                format!("2 to 64 chains (R̂ needs two), got {}", self.chains)
            })?,
            Some(c) => require(
                self.chains >= 1 && c + self.chains as u64 <= 64,
                "first-chain",
                || {
                    format!(
                        "chains {c} to {} of a split run: at most chain 63",
                        (c + self.chains as u64).saturating_sub(1)
                    )
                },
            )?,
        }
        require((4..=10_000_000).contains(&self.samples), "samples", || {
            format!("4 to 10⁷ samples per chain, got {}", self.samples)
        })?;
        require((1..=1_000_000).contains(&self.thin), "thin", || {
            format!("1 to 10⁶ sweeps between samples, got {}", self.thin)
        })?;
        require(self.burn <= 10_000_000, "burn", || {
            "at most 10⁷ sweeps".into()
        })?;
        require((1..=10_000_000).contains(&self.batch), "batch", || {
            "1 to 10⁷ samples".into()
        })?;
        require((1..=256).contains(&self.threads), "threads", || {
            format!("1 to 256 threads, got {}", self.threads)
        })?;
        if let Some(e) = self.ess {
            crate::error::in_range_open("ess", e, 0.0, 1e12)?;
        }
        require((1..=4).contains(&self.patch_radius), "patch-radius", || {
            format!("1 to 4 steps, got {}", self.patch_radius)
        })?;
        crate::error::in_range_open("billiard-length", self.billiard.length, 0.0, 1e6)?;
        crate::error::in_range_open("max-reflections", self.billiard.max_reflections, 0.0, 1e6)?;
        let mb = self.billiard.cache_mb;
        require(
            mb.is_finite() && (0.0..=1e7).contains(&mb),
            "billiard-cache-mb",
            || format!("0 to 10⁷ MB, got {mb}"),
        )?;
        self.contacts.validate()
    }
}

/// Per-observable convergence.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObservableStats {
    /// The observable's name (one of [`OBSERVABLES`]).
    pub name: &'static str,
    /// Its mean over every kept sample of every chain.
    pub mean: f64,
    /// Its standard deviation over those samples.
    pub sd: f64,
    /// Its R̂ and ESS diagnostics (flattened into this object in the JSON).
    #[serde(flatten)]
    pub convergence: Convergence,
}

/// Where the packing's own forces fall in the ensemble.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OwnComparison {
    /// Per face loop (in face order): the fraction of ensemble samples whose |α| is below the
    /// packing's own.
    pub loop_percentiles: Vec<f64>,
    /// Mean of those percentiles (0.5 when the own network is a typical member).
    pub mean_percentile: f64,
    /// Kolmogorov–Smirnov distance between the own |α| of the odd loops and one ensemble
    /// sample's, averaged over kept samples; its null distribution: the same distance between
    /// two independent ensemble samples; the fraction of the null at or above it (a p-value).
    pub ks_distance: f64,
    /// Mean of the null distances.
    pub ks_null_mean: f64,
    /// Fraction of the null distances at or above `ks_distance` (a p-value).
    pub ks_p_value: f64,
    /// The own network's observables (same order as [`OBSERVABLES`]).
    pub own: Vec<f64>,
}

/// R² of a Gibbs fit and its reference.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GibbsSummary {
    /// R² of the exponential fit of the pooled values.
    pub r2: f64,
    /// Mean R² of the same fit of true Gibbs samples of the same size.
    pub r2_gibbs_mean: f64,
    /// Standard deviation of those reference R².
    pub r2_gibbs_sd: f64,
    /// The same fit of the file's own network, when it has forces.
    pub own_r2: Option<f64>,
    /// Number of values fitted (at most 20 000).
    pub values: usize,
}

/// The `local` walk's pool ([`local::Directions`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LocalSummary {
    /// Patch radius, in steps through a shared grain.
    pub patch_radius: usize,
    /// Patches built (at most one around each contact).
    pub patches: usize,
    /// Directions in the pool, their mean number of unknowns, those left out by the residual
    /// check, and the largest relative residual of a kept one.
    pub directions: usize,
    /// Mean number of unknowns of a direction.
    pub mean_support: f64,
    /// Directions left out by the residual check.
    pub rejected: usize,
    /// Largest relative residual of a kept direction.
    pub max_residual: f64,
}

/// The `billiard` walk's frame and trajectories ([`billiard`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct BilliardSummary {
    /// Mean trajectory length τ (Dikin units) and the reflection cap of one trajectory.
    pub tau: f64,
    /// Reflections allowed in one trajectory.
    pub max_reflections: usize,
    /// Nonzeros of the LDLᵀ factor of B Bᵀ, and equality rows removed as dependent.
    pub factor_nnz: usize,
    /// Equality rows removed as dependent.
    pub dropped_rows: usize,
    /// Whether the facets' Gram matrix (nf² values, nf the facets) was cached (within
    /// `params.billiard.cache_mb`).
    pub cached: bool,
    /// Trajectories run, rejected (over the cap, or ending outside the cone), and
    /// reflections per trajectory on average.
    pub trajectories: u64,
    /// Trajectories rejected (over the reflection cap, or ending outside the cone).
    pub rejected: u64,
    /// Reflections per trajectory, on average.
    pub reflections_mean: f64,
    /// Reflections in all trajectories (so that chains run apart add up: [`combine`]).
    pub reflections: u64,
    /// Rejected trajectories whose end point, computed afresh, was outside the cone (a
    /// trajectory's rounding; part of `rejected`).
    pub outside: u64,
}

/// The outcome of an ensemble run (JSON key `status`, written as [`Status`]'s `Display`).
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// Every chain has its samples.
    Sampled,
    /// Between batches (the files written while the run goes on).
    Running,
    /// The admissible set is unbounded (no total normal force fixed).
    Unbounded,
    /// No network in the cone: the deepest point is below zero.
    Infeasible,
    /// A flat set: some contact must sit on the cone's edge or carry nothing.
    NoInterior,
    /// Building the set failed at `stage`.
    SolverFailed {
        /// The step that failed: the interior point, the boundedness LP or the sparse factor.
        stage: &'static str,
        /// What failed: a Clarabel solve (with its status) or the sparse factor.
        status: polytope::Failure,
    },
    /// The billiard walk's frame could not be set up.
    BilliardFrame(billiard::FrameError),
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Status::Sampled => f.write_str("sampled"),
            Status::Running => f.write_str("running"),
            Status::Unbounded => f.write_str("unbounded"),
            Status::Infeasible => f.write_str("infeasible"),
            Status::NoInterior => f.write_str("no-interior"),
            Status::SolverFailed { stage, status } => {
                write!(f, "solver-failed ({stage}: {status})")
            }
            Status::BilliardFrame(e) => write!(f, "solver-failed (billiard frame: {e:?})"),
        }
    }
}

impl Serialize for Status {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// What the ensemble run gave.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// `sampled`, `unbounded` (no `--total-fn`), `infeasible` (no network in the cone),
    /// `no-interior` (a flat set) or `solver-failed (…)`; `running` in the files written
    /// between batches.
    pub status: Status,
    /// Dimension d of the admissible set (2k − rank of the equalities; 3k − rank with moments).
    pub dimension: usize,
    /// 2k − 3g, with moments 3k − 3g (the box's count, for comparison with `dimension`).
    pub dimension_expected: i64,
    /// Whether the set is bounded (a box needs `--total-fn`).
    pub bounded: bool,
    /// Number of grains after rattler removal (g).
    pub grains: usize,
    /// Number of contacts (k).
    pub contacts: usize,
    /// Friction coefficient μ.
    pub mu: f64,
    /// What of the stress is fixed (`pressure` or `full`) and, for `full`, the fixed
    /// (σ_xx, σ_yy, σ_xy) (N/m).
    pub stress: Stress,
    /// The fixed (σ_xx, σ_yy, σ_xy) (N/m), for `full`; null otherwise.
    pub stress_fixed: Option<[f64; 3]>,
    /// The force scale F₀ (N) and the interior point's depth (smallest cone slack, in F₀).
    pub scale: f64,
    /// Smallest cone slack of the interior point, in units of F₀.
    pub depth: f64,
    /// Numerical rank of the equalities.
    pub rank: usize,
    /// |R_rr| / |R_00| of the last counted pivot and of the first left out ([`polytope`]).
    pub rank_gap: (f64, f64),
    /// Newton steps to the centre, the elongation of the rounding ellipsoid (`chrr`; 0 and
    /// null with the `local` walk, which does not round).
    pub newton_steps: usize,
    /// Longest and shortest axis of the rounding ellipsoid (`chrr`).
    pub ellipsoid_axes: (f64, f64),
    /// The walk (`chrr` or `local`) and, for `local`, its pool of patch self-stresses.
    pub walk: &'static str,
    /// The `local` walk's pool of patch self-stresses (null for the other walks).
    pub local: Option<LocalSummary>,
    /// For `billiard`: its frame and trajectories (a sweep is one trajectory).
    pub billiard: Option<BilliardSummary>,
    /// Number of chains.
    pub chains: usize,
    /// Kept samples per chain.
    pub samples: usize,
    /// Sweeps per chain, burn-in included.
    pub sweeps: usize,
    /// Hit-and-run accepts every move: its acceptance is 1 (steps with an empty chord are
    /// counted in `empty_chords`).
    pub acceptance: f64,
    /// Hit-and-run steps whose chord was empty.
    pub empty_chords: usize,
    /// Per observable: mean, sd and convergence (same order as [`OBSERVABLES`]).
    pub ess: Vec<ObservableStats>,
    /// Smallest ESS (whole-chain form) over the observables.
    pub ess_min: f64,
    /// Largest split-R̂ over the observables.
    pub rhat_max: f64,
    /// The largest split-R̂ of a single contact's f_n over the chains, and that contact (its
    /// index in the report's contact order): the observables are averages, so their R̂ can
    /// be near 1 while the individual forces have not mixed; this says whether they have.
    pub rhat_fn_max: f64,
    /// Index of that contact in the report's contact order.
    pub rhat_fn_contact: Option<usize>,
    /// That contact's name (`A-B`, as in forces.csv's columns).
    pub rhat_fn_contact_name: Option<String>,
    /// Target ESS and whether every observable reached it (by the stopping rule below).
    pub ess_target: Option<f64>,
    /// Whether every observable reached the target (null without `--ess`).
    pub ess_reached: Option<bool>,
    /// The rank-normalised diagnostics (Vehtari et al. 2021; see [`diagnostics`]): the
    /// largest `rhat_rank` and the smallest `ess_bulk` and `ess_tail` over the observables.
    pub rhat_rank_max: f64,
    /// Smallest bulk ESS over the observables.
    pub ess_bulk_min: f64,
    /// Smallest tail ESS over the observables.
    pub ess_tail_min: f64,
    /// Per contact f_n, over the final samples: the largest rank-normalised R̂ and the
    /// smallest bulk and tail ESS, with the contacts' names (every contact's values in
    /// `convergence.csv`).
    pub rhat_rank_fn_max: f64,
    /// Name (`A-B`) of the contact with that R̂.
    pub rhat_rank_fn_contact_name: Option<String>,
    /// Smallest bulk ESS of a contact's f_n.
    pub ess_bulk_fn_min: f64,
    /// Name of that contact.
    pub ess_bulk_fn_contact_name: Option<String>,
    /// Smallest tail ESS of a contact's f_n.
    pub ess_tail_fn_min: f64,
    /// Whether every observable and every contact's f_n has `rhat_rank` below 1.01.
    pub converged: Option<bool>,
    /// Every contact's diagnostics (written to `convergence.csv`, not to `summary.json`).
    #[serde(skip)]
    pub contact_convergence: Vec<ContactConvergence>,
    /// How `--ess` decides to stop, in words.
    pub stopping_rule: &'static str,
    /// Checks over every kept sample.
    pub max_eq_residual: f64,
    /// Largest cone violation of a kept sample, as a fraction of its largest f_n (limit [`CONE_TOL`]).
    pub max_cone_violation: f64,
    /// Whether every kept sample passed both checks.
    pub samples_checked: bool,
    /// Where the file's own forces fall in the ensemble (when the file has forces).
    pub own: Option<OwnComparison>,
    /// The Gibbs (exponential) fit of the odd-loop |α| pooled over the kept samples (at most
    /// 20 000 values, every n-th), with the R² a true Gibbs sample of that size gives.
    pub gibbs_odd: Option<GibbsSummary>,
    /// Wall time of the whole run (s).
    pub time_s: f64,
    /// Wall time of the setup: the set, its interior point and the walk's frame (s).
    pub time_setup_s: f64,
    /// The parameters of the run.
    pub params: EnsembleParams,
}

/// The state of a run after a batch, to resume it (`checkpoint.json` of the output folder).
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct Checkpoint {
    /// What it is of: the network and the walk's parameters (a resume must match them).
    pub grains: usize,
    /// Number of contacts (k).
    pub contacts: usize,
    /// Dimension of the admissible set.
    pub dimension: usize,
    /// Friction coefficient μ.
    pub mu: f64,
    /// μ_r of a run with moments (absent in checkpoints of runs without).
    #[serde(default)]
    pub mu_roll: Option<f64>,
    /// The fixed total normal force Σ f_n (N), if any.
    pub total_fn: Option<f64>,
    /// What of the stress is fixed (absent in checkpoints written before the option: the
    /// pressure).
    #[serde(default)]
    pub stress: Stress,
    /// Seed of the run.
    pub seed: u64,
    /// Number of chains.
    pub chains: usize,
    /// Sweeps between kept samples.
    pub thin: usize,
    /// Sweeps discarded at the start of each chain.
    pub burn: usize,
    /// Kept samples per chain, sweeps, empty chords per chain, the checks so far.
    pub kept: usize,
    /// Sweeps per chain so far.
    pub sweeps: usize,
    /// Empty chords per chain.
    pub empty: Vec<usize>,
    /// Largest relative equality residual of a kept sample so far.
    pub max_eq: f64,
    /// Largest cone violation of a kept sample so far.
    pub max_cone: f64,
    /// The chains of the `chrr` walk (empty for `local`).
    pub states: Vec<chrr::Chain>,
    /// The walk (absent in checkpoints written before the `local` walk: `chrr`), its patch
    /// radius, and the chains of the `local` walk.
    #[serde(default = "walk_chrr")]
    pub walk: Walk,
    /// Patch radius of the `local` walk.
    #[serde(default = "radius_two")]
    pub patch_radius: usize,
    /// The chains of the `local` walk (empty for the others).
    #[serde(default)]
    pub local_states: Vec<local::Chain>,
    /// The chains of the `billiard` walk (absent in checkpoints written before it).
    #[serde(default)]
    pub billiard_states: Vec<billiard::Chain>,
}

impl Checkpoint {
    /// The first field in which this checkpoint differs from a run of `params` on a network of
    /// g grains, k contacts and a set of dimension d.
    pub fn mismatch(
        &self,
        params: &EnsembleParams,
        g: usize,
        k: usize,
        d: usize,
    ) -> Option<String> {
        let (a, b, c) = (
            self.states.len(),
            self.local_states.len(),
            self.billiard_states.len(),
        );
        let n_states = match self.walk {
            Walk::Chrr => a + 10 * (b + c),
            Walk::Local => b + 10 * (a + c),
            Walk::Billiard => c + 10 * (a + b),
        };
        let checks: [(&str, bool); 13] = [
            ("stress", self.stress == params.stress),
            ("grains", self.grains == g),
            ("contacts", self.contacts == k),
            ("dimension", self.dimension == d),
            ("mu", self.mu == params.mu),
            ("mu_roll", self.mu_roll == params.mu_roll),
            ("total_fn", self.total_fn == params.total_fn),
            ("seed", self.seed == params.seed),
            (
                "chains",
                self.chains == params.chains && n_states == params.chains,
            ),
            ("walk", self.walk == params.walk),
            (
                "patch_radius",
                params.walk != Walk::Local || self.patch_radius == params.patch_radius,
            ),
            ("thin", self.thin == params.thin),
            ("burn", self.burn == params.burn),
        ];
        checks
            .iter()
            .find(|(_, ok)| !ok)
            .map(|(f, _)| f.to_string())
            .or_else(|| (self.empty.len() != self.chains).then(|| "empty".into()))
            .or_else(|| (self.kept > params.samples).then(|| "kept".into()))
    }
}

/// Kept samples, as the run produced them (in physical units).
pub struct Samples {
    /// Per chain, per kept sample: f_n then f_t (2k, N).
    pub forces: Vec<Vec<Vec<f64>>>,
    /// Per chain, per kept sample: the observables.
    pub observables: Vec<Vec<Vec<f64>>>,
    /// Per chain, per kept sample: α of every observed loop, then β of every even one.
    pub loop_alpha: Vec<Vec<Vec<f64>>>,
}

/// The network, its faces and the loops used (face loops without the free surface), ready.
pub struct Prepared {
    /// The packing as read.
    pub packing: Packing,
    /// Its contact network after rattler removal.
    pub network: ContactNetwork,
    /// The faces of the network: the elementary loops (λ of them).
    pub faces: Faces,
}

/// Contacts, rattlers and faces of a packing (the file's contact list when it has one).
pub fn prepare(packing: Packing, params: &ContactParams) -> Result<Prepared> {
    let contacts = if packing.contacts.is_some() {
        contact::from_listed(&packing, params)?
    } else {
        contact::detect(&packing, params)?
    };
    let network = ContactNetwork::build(&packing, &contacts, params);
    if network.g == 0 {
        return Err(crate::error::Error::NothingLeft {
            file: packing.source.clone(),
            rattler_min: params.rattler_min,
        });
    }
    let faces = crate::loops::faces::faces(&packing, &network);
    Ok(Prepared {
        packing,
        network,
        faces,
    })
}

/// Observables of a network (forces in N).
fn observe(
    pr: &Prepared,
    mu: f64,
    f: &[f64],
    loops: &[&crate::loops::Loop],
) -> (Vec<f64>, Vec<f64>) {
    let k = pr.network.k();
    let (f_n, f_t) = (&f[..k], &f[k..2 * k]);
    let (mut odd, mut ea, mut eb) = (Vec::new(), Vec::new(), Vec::new());
    // α of every loop, then β of every even loop.
    let mut per = Vec::with_capacity(2 * loops.len());
    let mut betas = Vec::new();
    for l in loops {
        let (a, b) = alpha_beta(l, f_t);
        per.push(a);
        match b {
            None => odd.push(a.abs()),
            Some(b) => {
                ea.push(a.abs());
                eb.push(b.abs());
                betas.push(b);
            }
        }
    }
    per.extend(betas);
    let mean = |v: &[f64]| {
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    let mob = (0..k)
        .filter(|&c| f_n[c] > 0.0)
        .map(|c| f_t[c].abs() / (mu * f_n[c]))
        .fold(0.0f64, f64::max);
    (vec![mean(&odd), mean(&ea), mean(&eb), mean(f_n), mob], per)
}

/// Indices of the odd loops among `loops`.
pub fn odd_loops(loops: &[&crate::loops::Loop]) -> Vec<usize> {
    (0..loops.len())
        .filter(|&l| loops[l].len() % 2 == 1)
        .collect()
}

/// |α| of every odd loop of every kept sample, pooled (chain by chain, sample by sample).
pub fn pooled_odd_abs_alpha(loops: &[&crate::loops::Loop], samples: &Samples) -> Vec<f64> {
    let odd = odd_loops(loops);
    samples
        .loop_alpha
        .iter()
        .flatten()
        .flat_map(|v| odd.iter().map(|&l| v[l].abs()).collect::<Vec<_>>())
        .collect()
}

/// The face loops the observables use (every face's loops, the free surface left out).
pub fn observed_loops(pr: &Prepared) -> Vec<&crate::loops::Loop> {
    pr.faces
        .loops()
        .into_iter()
        .filter(|(f, _)| Some(*f) != pr.faces.outer)
        .map(|(_, l)| l)
        .collect()
}

fn ks(a: &[f64], b: &[f64]) -> f64 {
    let mut a: Vec<f64> = a.iter().copied().filter(|v| v.is_finite()).collect();
    let mut b: Vec<f64> = b.iter().copied().filter(|v| v.is_finite()).collect();
    if a.is_empty() || b.is_empty() {
        return f64::NAN;
    }
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0, 0, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

/// Sample the ensemble of a prepared network. `progress` gets a line per batch. The outcome
/// is a value: an unbounded set without `total_fn`, a set without interior, a solver failure
/// are statuses of the summary (with no samples).
///
/// `on_batch` gets the summary so far and the samples after every batch (the command line
/// writes its files there, so a killed run leaves the last whole batch).
pub fn sample(
    pr: &Prepared,
    params: &EnsembleParams,
    progress: &(dyn Fn(&str) + Sync),
    on_batch: &mut dyn FnMut(&Summary, &Samples, &Checkpoint) -> Result<()>,
    resume: Option<(Checkpoint, Samples)>,
) -> Result<(Summary, Option<Samples>)> {
    params.validate()?;
    let t0 = std::time::Instant::now();
    let net = &pr.network;
    let (g, k) = (net.g, net.k());
    let (sys, sigma) = stressed_system(pr, params)?;
    // The billiard walk needs no dense null basis: its set is built with the sparse factor.
    let null = if params.walk == Walk::Billiard {
        polytope::Null::Sparse
    } else {
        polytope::Null::Dense
    };
    let built = polytope::build_with(net, &sys, params.mu, params.mu_roll, params.total_fn, null)?;
    let unknowns = if params.mu_roll.is_some() { 3 } else { 2 };
    let mut summary = initial_summary(params, g, k, unknowns, sigma);
    let Some(poly) = admissible_set(built, &mut summary) else {
        summary.time_s = t0.elapsed().as_secs_f64();
        return Ok((summary, None));
    };
    let Some(walker) = prepare_walker(&poly, params, &mut summary) else {
        summary.time_s = t0.elapsed().as_secs_f64();
        return Ok((summary, None));
    };
    summary.time_setup_s = t0.elapsed().as_secs_f64();
    progress(&setup_line(&poly, params, &walker, &summary));
    let loops = observed_loops(pr);
    let RunState {
        mut chains,
        mut samples,
        mut empty,
        mut sweeps,
        resumed,
        mut max_eq,
        mut max_cone,
    } = match resume {
        None => fresh_state(&walker, &poly, params),
        Some((cp, s)) => resumed_state(&walker, &poly, params, g, k, cp, s, progress)?,
    };
    // Burn-in.
    if !resumed {
        run_sweeps(
            &walker,
            &poly,
            params.threads,
            &mut chains,
            &mut empty,
            params.burn,
        );
        sweeps += params.burn;
    }
    // Whether the last check met the `--ess` target (after a resume: the check at the
    // checkpoint, recomputed from its samples, so a resumed run stops where one run would).
    let mut crossed_before = resumed
        && params.ess.is_some_and(|e| {
            let m = rank_ess_min(&observable_stats(&samples.observables));
            m.is_finite() && m >= e
        });
    loop {
        let want = params.batch.min(params.samples - samples.forces[0].len());
        for _ in 0..want {
            run_sweeps(
                &walker,
                &poly,
                params.threads,
                &mut chains,
                &mut empty,
                params.thin,
            );
            sweeps += params.thin;
            for (c, ch) in chains.iter().enumerate() {
                let x = ch.x(&walker);
                max_eq = max_eq.max(poly.residual(&x));
                max_cone = max_cone.max(cone_violation(&poly, &x, k));
                let f = physical_forces(&x, k, &sys.r_eff, poly.scale);
                let (obs, per) = observe(pr, params.mu, &f, &loops);
                samples.forces[c].push(f);
                samples.observables[c].push(obs);
                samples.loop_alpha[c].push(per);
            }
        }
        let n = samples.forces[0].len();
        let (stats, ess_min, rank_min) = batch_convergence(&mut summary, pr, &samples, k);
        progress(&format!(
            "  {n} samples per chain ({sweeps} sweeps): min bulk/tail ESS {rank_min:.0}, max rank R̂ {:.3}, max R̂ of a contact's f_n {:.3}",
            summary.rhat_rank_max, summary.rhat_fn_max
        ));
        let crossed = params
            .ess
            .is_some_and(|e| rank_min.is_finite() && rank_min >= e);
        let done = n >= params.samples || (crossed && crossed_before);
        crossed_before = crossed;
        summary.ess = stats;
        summary.ess_min = ess_min;
        summary.samples = n;
        summary.sweeps = sweeps;
        summary.status = if done {
            Status::Sampled
        } else {
            Status::Running
        };
        summary.time_s = t0.elapsed().as_secs_f64();
        let cp = checkpoint(
            params,
            (g, k, poly.dim()),
            n,
            sweeps,
            &empty,
            (max_eq, max_cone),
            &chains,
        );
        summary.set_billiard_counts(combine::BilliardCounts::of_chains(&chains));
        on_batch(&summary, &samples, &cp)?;
        if done {
            break;
        }
    }
    summary.sweeps = sweeps;
    let counts = combine::ChainCounts {
        empty_chords: empty.iter().sum(),
        max_eq_residual: max_eq,
        max_cone_violation: max_cone,
        billiard: combine::BilliardCounts::of_chains(&chains),
        time_s: 0.0,
    };
    combine::across_chains(&mut summary, pr, params, &counts, &samples);
    summary.time_s = t0.elapsed().as_secs_f64();
    Ok((summary, Some(samples)))
}

/// The stability system of the packing, with the stress rows of `--stress full` and the
/// stress they fix.
fn stressed_system(
    pr: &Prepared,
    params: &EnsembleParams,
) -> Result<(crate::stability::StabilitySystem, Option<[f64; 3]>)> {
    let net = &pr.network;
    let mut sys = crate::stability::assemble_at(&pr.packing, net, None);
    let sigma = match params.stress {
        Stress::Pressure => None,
        Stress::Full => {
            let sigma = crate::stability::stress_of_forces(&pr.packing, net)
                .filter(|_| sys.pressure.is_some())
                .ok_or_else(|| crate::error::Error::BadParam {
                    name: "stress",
                    reason: "`full` fixes the stress tensor of the file's forces: it needs a periodic cell (no bodies) with contact forces".into(),
                })?;
            crate::stability::add_stress_rows(&mut sys, &pr.packing, net, sigma);
            Some(sigma)
        }
    };
    Ok((sys, sigma))
}

/// The summary before the admissible set is built: the run's parameters, nothing measured.
fn initial_summary(
    params: &EnsembleParams,
    g: usize,
    k: usize,
    unknowns: i64,
    sigma: Option<[f64; 3]>,
) -> Summary {
    Summary {
        status: Status::Running,
        dimension: 0,
        dimension_expected: unknowns * k as i64 - 3 * g as i64,
        bounded: false,
        grains: g,
        contacts: k,
        mu: params.mu,
        stress: params.stress,
        stress_fixed: sigma,
        scale: 0.0,
        depth: 0.0,
        rank: 0,
        rank_gap: (0.0, 0.0),
        newton_steps: 0,
        ellipsoid_axes: (0.0, 0.0),
        walk: params.walk.name(),
        local: None,
        billiard: None,
        chains: params.chains,
        samples: 0,
        sweeps: 0,
        acceptance: 1.0,
        empty_chords: 0,
        ess: Vec::new(),
        ess_min: 0.0,
        rhat_max: f64::NAN,
        rhat_fn_max: f64::NAN,
        rhat_fn_contact: None,
        rhat_fn_contact_name: None,
        ess_target: params.ess,
        ess_reached: None,
        rhat_rank_max: f64::NAN,
        ess_bulk_min: f64::NAN,
        ess_tail_min: f64::NAN,
        rhat_rank_fn_max: f64::NAN,
        rhat_rank_fn_contact_name: None,
        ess_bulk_fn_min: f64::NAN,
        ess_bulk_fn_contact_name: None,
        ess_tail_fn_min: f64::NAN,
        converged: None,
        stopping_rule: STOPPING_RULE,
        contact_convergence: Vec::new(),
        max_eq_residual: 0.0,
        max_cone_violation: 0.0,
        samples_checked: false,
        own: None,
        gibbs_odd: None,
        time_s: 0.0,
        time_setup_s: 0.0,
        params: params.clone(),
    }
}

/// The admissible set when it is ready and bounded, its figures written into `summary`; `None`
/// (the status set) when it has no interior, its solver failed or it is unbounded.
fn admissible_set(
    built: polytope::Built,
    summary: &mut Summary,
) -> Option<Box<polytope::Polytope>> {
    let poly = match built {
        polytope::Built::Ready(p) => p,
        polytope::Built::NoInterior { depth } => {
            // Below zero: no network in the cone at all; at zero: the set is flat (some contact
            // must sit on the cone's edge or carry nothing).
            summary.status = if depth < -1e-6 {
                Status::Infeasible
            } else {
                Status::NoInterior
            };
            summary.depth = depth;
            return None;
        }
        polytope::Built::SolverFailed { stage, status } => {
            summary.status = Status::SolverFailed { stage, status };
            return None;
        }
    };
    summary.dimension = poly.dim();
    summary.bounded = poly.bounded;
    summary.scale = poly.scale;
    summary.depth = poly.depth;
    summary.rank = poly.rank;
    summary.rank_gap = poly.rank_gap;
    if !poly.bounded {
        summary.status = Status::Unbounded;
        return None;
    }
    Some(poly)
}

/// The walk's preparation (rounding, patch directions or billiard frame), its figures written
/// into `summary`; `None` (the status set) when the billiard frame cannot be built.
fn prepare_walker(
    poly: &polytope::Polytope,
    params: &EnsembleParams,
    summary: &mut Summary,
) -> Option<Walker> {
    Some(match params.walk {
        Walk::Chrr => {
            let r = chrr::round(poly, params.max_newton);
            summary.newton_steps = r.newton_steps;
            summary.ellipsoid_axes = (r.axes.0 * poly.scale, r.axes.1 * poly.scale);
            Walker::Chrr(r)
        }
        Walk::Local => {
            let dirs = local::directions(poly, params.patch_radius);
            summary.ellipsoid_axes = (f64::NAN, f64::NAN);
            summary.local = Some(LocalSummary {
                patch_radius: dirs.radius,
                patches: dirs.patches,
                directions: dirs.len(),
                mean_support: dirs.mean_support(),
                rejected: dirs.rejected,
                max_residual: dirs.max_residual,
            });
            Walker::Local(dirs)
        }
        Walk::Billiard => {
            match billiard::Billiard::new(poly, params.billiard, params.max_newton, params.threads)
            {
                Ok(b) => {
                    summary.newton_steps = b.newton_steps;
                    summary.ellipsoid_axes = (f64::NAN, f64::NAN);
                    summary.billiard = Some(BilliardSummary {
                        tau: b.tau,
                        max_reflections: b.max_reflections,
                        factor_nnz: b.frame.normal.factor_nnz,
                        dropped_rows: b.frame.normal.dropped,
                        cached: b.cached(),
                        trajectories: 0,
                        rejected: 0,
                        reflections_mean: 0.0,
                        reflections: 0,
                        outside: 0,
                    });
                    Walker::Billiard(Box::new(b))
                }
                Err(e) => {
                    summary.status = Status::BilliardFrame(e);
                    return None;
                }
            }
        }
    })
}

/// The progress line once the admissible set and the walk are ready.
fn setup_line(
    poly: &polytope::Polytope,
    params: &EnsembleParams,
    walker: &Walker,
    summary: &Summary,
) -> String {
    format!(
        "admissible set: dimension {} ({} = {}), rank gap {:.1e}/{:.1e}, {}, {:.1} s",
        poly.dim(),
        if params.mu_roll.is_some() {
            "with moments 3k − 3g"
        } else {
            "2k − 3g"
        },
        summary.dimension_expected,
        poly.rank_gap.0,
        poly.rank_gap.1,
        match (walker, &summary.local) {
            (Walker::Local(_), Some(l)) => format!(
                "local walk: {} patch self-stresses of {:.0} unknowns on average (radius {})",
                l.directions, l.mean_support, l.patch_radius
            ),
            (Walker::Billiard(b), _) => format!(
                "billiard walk: {} Newton steps, factor {} nonzeros, {} dependent rows, τ {:.1}",
                b.newton_steps, b.frame.normal.factor_nnz, b.frame.normal.dropped, b.tau
            ),
            _ => format!("coordinate walk: {} Newton steps", summary.newton_steps),
        },
        summary.time_setup_s
    )
}

/// Where the chains stand: their states, the samples kept, the counters of a run.
struct RunState {
    chains: Vec<AnyChain>,
    samples: Samples,
    empty: Vec<usize>,
    sweeps: usize,
    resumed: bool,
    max_eq: f64,
    max_cone: f64,
}

/// The chains of a new run, at their starting points, with no samples.
fn fresh_state(walker: &Walker, poly: &polytope::Polytope, params: &EnsembleParams) -> RunState {
    let first = params.first_chain.unwrap_or(0);
    RunState {
        chains: (first..first + params.chains as u64)
            .map(|c| match walker {
                Walker::Chrr(r) => AnyChain::Chrr(chrr::Chain::start(r, params.seed, c)),
                Walker::Local(_) => AnyChain::Local(local::Chain::start(poly, params.seed, c)),
                Walker::Billiard(b) => {
                    AnyChain::Billiard(billiard::Chain::start(b, params.seed, c))
                }
            })
            .collect(),
        samples: Samples {
            forces: vec![Vec::new(); params.chains],
            observables: vec![Vec::new(); params.chains],
            loop_alpha: vec![Vec::new(); params.chains],
        },
        empty: vec![0usize; params.chains],
        sweeps: 0,
        resumed: false,
        max_eq: 0.0,
        max_cone: 0.0,
    }
}

/// The chains of a checkpoint, checked against this run (a mismatch is an error naming the
/// field), with the samples written so far.
#[allow(clippy::too_many_arguments)]
fn resumed_state(
    walker: &Walker,
    poly: &polytope::Polytope,
    params: &EnsembleParams,
    g: usize,
    k: usize,
    cp: Checkpoint,
    s: Samples,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<RunState> {
    let bad = |field: String| crate::error::Error::BadCheckpoint {
        file: "checkpoint.json".into(),
        reason: crate::error::CheckpointMismatch::Field(field),
    };
    if let Some(f) = cp.mismatch(params, g, k, poly.dim()) {
        return Err(bad(f));
    }
    if s.forces.len() != params.chains
        || s.forces.iter().any(|c| c.len() != cp.kept)
        || s.observables.iter().any(|c| c.len() != cp.kept)
        || s.loop_alpha.iter().any(|c| c.len() != cp.kept)
    {
        return Err(bad("kept (the sample files hold fewer rows)".into()));
    }
    let mut states = Vec::with_capacity(params.chains);
    match walker {
        Walker::Chrr(r) => {
            for c in cp.states {
                let c = c.restored(r).ok_or_else(|| bad("states".into()))?;
                states.push(AnyChain::Chrr(c));
            }
        }
        Walker::Local(_) => {
            for c in cp.local_states {
                let c = c.restored(poly).ok_or_else(|| bad("local_states".into()))?;
                states.push(AnyChain::Local(c));
            }
        }
        Walker::Billiard(b) => {
            for c in cp.billiard_states {
                let c = c.restored(b).ok_or_else(|| bad("billiard_states".into()))?;
                states.push(AnyChain::Billiard(c));
            }
        }
    }
    progress(&format!(
        "resuming at {} samples per chain ({} sweeps)",
        cp.kept, cp.sweeps
    ));
    Ok(RunState {
        chains: states,
        samples: s,
        empty: cp.empty,
        sweeps: cp.sweeps,
        resumed: true,
        max_eq: cp.max_eq,
        max_cone: cp.max_cone,
    })
}

/// `n` sweeps of every chain, the chains shared out over `threads` threads; `empty` counts
/// each chain's empty chords.
fn run_sweeps(
    walker: &Walker,
    poly: &polytope::Polytope,
    threads: usize,
    chains: &mut [AnyChain],
    empty: &mut [usize],
    n: usize,
) {
    let per = chains.len().div_ceil(threads);
    std::thread::scope(|s| {
        for (cs, es) in chains.chunks_mut(per).zip(empty.chunks_mut(per)) {
            s.spawn(move || {
                for (c, e) in cs.iter_mut().zip(es.iter_mut()) {
                    for _ in 0..n {
                        *e += c.sweep(walker, poly);
                    }
                }
            });
        }
    });
}

/// How far a point leaves the cones, relative to its largest normal force.
fn cone_violation(poly: &polytope::Polytope, x: &[f64], k: usize) -> f64 {
    let fmax = x[..k].iter().fold(0.0f64, |m, v| m.max(*v));
    let viol = poly
        .slacks(x)
        .iter()
        .fold(0.0f64, |m, s| m.max(-s))
        .max(0.0);
    viol / fmax.max(f64::MIN_POSITIVE)
}

/// A point of the set in physical units: N for f_n and f_t, N m for M = m F₀ R_eff.
fn physical_forces(x: &[f64], k: usize, r_eff: &[f64], scale: f64) -> Vec<f64> {
    x.iter()
        .enumerate()
        .map(|(j, v)| {
            let lever = if j >= 2 * k { r_eff[j - 2 * k] } else { 1.0 };
            v * scale * lever
        })
        .collect()
}

/// The convergence figures after a batch, written into `summary` (contact R̂, bulk and tail
/// ESS, rank R̂); returns the observables' statistics, their least ESS (0 when none is
/// finite) and their least bulk/tail ESS.
fn batch_convergence(
    summary: &mut Summary,
    pr: &Prepared,
    samples: &Samples,
    k: usize,
) -> (Vec<ObservableStats>, f64, f64) {
    let stats = observable_stats(&samples.observables);
    let (rf, rc) = contact_rhat(&samples.forces, k);
    summary.rhat_fn_max = rf;
    summary.rhat_fn_contact = rc;
    summary.rhat_fn_contact_name = rc.map(|c| pr.network.contact_names(&pr.packing)[c].clone());
    let ess_min = stats
        .iter()
        .map(|s| s.convergence.ess)
        .filter(|e| e.is_finite())
        .fold(f64::INFINITY, f64::min);
    let ess_min = if ess_min.is_finite() { ess_min } else { 0.0 };
    let fin_min = |f: &dyn Fn(&Convergence) -> f64| {
        stats
            .iter()
            .map(|s| f(&s.convergence))
            .filter(|e| e.is_finite())
            .fold(f64::INFINITY, f64::min)
    };
    summary.ess_bulk_min = fin_min(&|c| c.ess_bulk);
    summary.ess_tail_min = fin_min(&|c| c.ess_tail);
    summary.rhat_rank_max = stats
        .iter()
        .map(|s| s.convergence.rhat_rank)
        .filter(|r| r.is_finite())
        .fold(f64::NAN, f64::max);
    let rank_min = rank_ess_min(&stats);
    (stats, ess_min, rank_min)
}

/// The checkpoint after a batch: what the run is of (`gkd`: grains, contacts, dimension),
/// its counters (`eq_cone`: the largest equilibrium residual and cone violation) and the
/// chains' states.
fn checkpoint(
    params: &EnsembleParams,
    gkd: (usize, usize, usize),
    kept: usize,
    sweeps: usize,
    empty: &[usize],
    eq_cone: (f64, f64),
    chains: &[AnyChain],
) -> Checkpoint {
    Checkpoint {
        grains: gkd.0,
        contacts: gkd.1,
        dimension: gkd.2,
        mu: params.mu,
        mu_roll: params.mu_roll,
        total_fn: params.total_fn,
        stress: params.stress,
        seed: params.seed,
        chains: params.chains,
        thin: params.thin,
        burn: params.burn,
        kept,
        sweeps,
        empty: empty.to_vec(),
        max_eq: eq_cone.0,
        max_cone: eq_cone.1,
        states: chains
            .iter()
            .filter_map(|c| match c {
                AnyChain::Chrr(c) => Some(c.clone()),
                _ => None,
            })
            .collect(),
        walk: params.walk,
        patch_radius: params.patch_radius,
        local_states: chains
            .iter()
            .filter_map(|c| match c {
                AnyChain::Local(c) => Some(c.clone()),
                _ => None,
            })
            .collect(),
        billiard_states: chains
            .iter()
            .filter_map(|c| match c {
                AnyChain::Billiard(c) => Some(c.clone()),
                _ => None,
            })
            .collect(),
    }
}

/// The convergence verdict of the finished run, written into `summary`: R̂, the `--ess`
/// target, the contacts' convergence and their worst R̂ and ESS.
fn final_convergence(
    summary: &mut Summary,
    pr: &Prepared,
    samples: &Samples,
    params: &EnsembleParams,
) {
    let k = pr.network.k();
    summary.rhat_max = summary
        .ess
        .iter()
        .map(|s| s.convergence.rhat)
        .filter(|r| r.is_finite())
        .fold(0.0f64, f64::max);
    summary.ess_reached = params.ess.map(|e| rank_ess_min(&summary.ess) >= e);
    summary.contact_convergence = contact_convergence(&samples.forces, k, params.threads);
    let names = pr.network.contact_names(&pr.packing);
    let worst =
        |cc: &[ContactConvergence], key: &dyn Fn(&ContactConvergence) -> f64, largest: bool| {
            cc.iter()
                .enumerate()
                .filter(|(_, c)| key(c).is_finite())
                .fold(None, |best: Option<(usize, f64)>, (i, c)| match best {
                    Some((_, b)) if (largest && key(c) <= b) || (!largest && key(c) >= b) => best,
                    _ => Some((i, key(c))),
                })
        };
    if let Some((i, v)) = worst(&summary.contact_convergence, &|c| c.rhat_rank, true) {
        summary.rhat_rank_fn_max = v;
        summary.rhat_rank_fn_contact_name = names.get(i).cloned();
    }
    if let Some((i, v)) = worst(&summary.contact_convergence, &|c| c.ess_bulk, false) {
        summary.ess_bulk_fn_min = v;
        summary.ess_bulk_fn_contact_name = names.get(i).cloned();
    }
    if let Some((_, v)) = worst(&summary.contact_convergence, &|c| c.ess_tail, false) {
        summary.ess_tail_fn_min = v;
    }
    summary.converged = (summary.rhat_rank_max.is_finite() && summary.rhat_rank_fn_max.is_finite())
        .then_some(
            summary.rhat_rank_max < diagnostics::RHAT_RANK_MAX
                && summary.rhat_rank_fn_max < diagnostics::RHAT_RANK_MAX,
        );
}

/// The packing's own forces (every contact has one) against the samples: each loop's
/// percentile and the Kolmogorov–Smirnov distance of the odd loops' |α|, with its null.
fn own_comparison(
    pr: &Prepared,
    params: &EnsembleParams,
    unknowns: usize,
    loops: &[&crate::loops::Loop],
    samples: &Samples,
) -> OwnComparison {
    let net = &pr.network;
    let k = net.k();
    let mut own = vec![0.0; unknowns * k];
    for (c, con) in net.contacts.iter().enumerate() {
        let f = con.force.expect("checked");
        own[c] = f.f_n;
        own[k + c] = f.f_t;
        if params.mu_roll.is_some() {
            own[2 * k + c] = f.moment;
        }
    }
    let (obs, per) = observe(pr, params.mu, &own, loops);
    let all: Vec<&Vec<f64>> = samples.loop_alpha.iter().flatten().collect();
    let loop_percentiles: Vec<f64> = (0..loops.len())
        .map(|l| all.iter().filter(|s| s[l].abs() < per[l].abs()).count() as f64 / all.len() as f64)
        .collect();
    let odd_idx = odd_loops(loops);
    let pick = |s: &Vec<f64>| -> Vec<f64> { odd_idx.iter().map(|&l| s[l].abs()).collect() };
    let own_odd = pick(&per);
    let d: Vec<f64> = all.iter().map(|s| ks(&own_odd, &pick(s))).collect();
    let half = all.len() / 2;
    let null: Vec<f64> = (0..half)
        .map(|i| ks(&pick(all[i]), &pick(all[half + i])))
        .collect();
    let dm = d.iter().sum::<f64>() / d.len().max(1) as f64;
    OwnComparison {
        mean_percentile: loop_percentiles.iter().sum::<f64>()
            / loop_percentiles.len().max(1) as f64,
        loop_percentiles,
        ks_distance: dm,
        ks_null_mean: null.iter().sum::<f64>() / null.len().max(1) as f64,
        ks_p_value: null.iter().filter(|v| **v >= dm).count() as f64 / null.len().max(1) as f64,
        own: obs,
    }
}

/// The Gibbs fit of the odd loops' pooled |α| (at most about 20 000 values), and of the
/// packing's own when `with_own`.
fn gibbs_odd(
    net: &ContactNetwork,
    loops: &[&crate::loops::Loop],
    samples: &Samples,
    with_own: bool,
) -> Option<GibbsSummary> {
    let odd_idx = odd_loops(loops);
    let a_all = pooled_odd_abs_alpha(loops, samples);
    let stride = a_all.len().div_ceil(20_000).max(1);
    let sub: Vec<f64> = a_all.iter().step_by(stride).copied().collect();
    crate::stats::gibbs_fit(&sub, 20, 100, 5).map(|f| GibbsSummary {
        r2: f.r2,
        r2_gibbs_mean: f.r2_gibbs_mean,
        r2_gibbs_sd: f.r2_gibbs_sd,
        own_r2: if !with_own {
            None
        } else {
            let ft: Vec<f64> = net
                .contacts
                .iter()
                .map(|c| c.force.map_or(0.0, |f| f.f_t))
                .collect();
            let own: Vec<f64> = odd_idx
                .iter()
                .map(|&l| alpha_beta(loops[l], &ft).0.abs())
                .collect();
            crate::stats::gibbs_fit(&own, 20, 100, 5).map(|g| g.r2)
        },
        values: sub.len(),
    })
}

/// The prepared walk: the rounding of [`chrr`] or the pool of [`local`].
enum Walker {
    Chrr(chrr::Rounded),
    Local(local::Directions),
    Billiard(Box<billiard::Billiard>),
}

/// A chain of either walk.
#[derive(Clone)]
enum AnyChain {
    Chrr(chrr::Chain),
    Local(local::Chain),
    Billiard(billiard::Chain),
}

impl AnyChain {
    fn sweep(&mut self, w: &Walker, p: &polytope::Polytope) -> usize {
        match (self, w) {
            (AnyChain::Chrr(c), Walker::Chrr(r)) => c.sweep(r),
            (AnyChain::Local(c), Walker::Local(d)) => c.sweep(p, d),
            (AnyChain::Billiard(c), Walker::Billiard(b)) => c.sweep(b),
            _ => unreachable!("a chain runs on the walk it was made for"),
        }
    }

    fn x(&self, w: &Walker) -> Vec<f64> {
        match (self, w) {
            (AnyChain::Chrr(c), Walker::Chrr(r)) => c.x(r),
            (AnyChain::Local(c), _) => c.x.clone(),
            (AnyChain::Billiard(c), Walker::Billiard(b)) => c.x(b),
            _ => unreachable!("a chain runs on the walk it was made for"),
        }
    }
}

/// The largest split-R̂ over contacts of f_n (the first k entries of every kept sample), and
/// the contact; NaN and `None` with fewer than 4 samples per chain. O(k × samples).
fn contact_rhat(forces: &[Vec<Vec<f64>>], k: usize) -> (f64, Option<usize>) {
    if forces.iter().any(|c| c.len() < 4) {
        return (f64::NAN, None);
    }
    let mut best = (f64::NAN, None);
    for c in 0..k {
        let chains: Vec<Vec<f64>> = forces
            .iter()
            .map(|ch| ch.iter().map(|x| x[c]).collect())
            .collect();
        let r = diagnostics::split_rhat(&chains);
        if r.is_finite() && (best.0.is_nan() || r > best.0) {
            best = (r, Some(c));
        }
    }
    best
}

/// The convergence of one contact's f_n over the chains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactConvergence {
    /// Mean f_n over the kept samples (N).
    pub mean: f64,
    /// Monte-Carlo standard error of that mean (N).
    pub mcse_mean: f64,
    /// Rank-normalised, folded split-R̂.
    pub rhat_rank: f64,
    /// Bulk ESS (rank-normalised).
    pub ess_bulk: f64,
    /// Tail ESS: the smaller ESS of the indicators f_n ≤ q₀.₀₅ and f_n ≤ q₀.₉₅.
    pub ess_tail: f64,
}

/// Every contact's diagnostics (the first k entries of every kept sample: f_n), on `threads`
/// threads (the values do not depend on the count). O(k C n log n).
fn contact_convergence(
    forces: &[Vec<Vec<f64>>],
    k: usize,
    threads: usize,
) -> Vec<ContactConvergence> {
    if forces.iter().any(|c| c.len() < 4) {
        return Vec::new();
    }
    let one = |c: usize| {
        let chains: Vec<Vec<f64>> = forces
            .iter()
            .map(|ch| ch.iter().map(|x| x[c]).collect())
            .collect();
        let all = chains.iter().flatten();
        let mean = all.clone().sum::<f64>() / all.count() as f64;
        ContactConvergence {
            mean,
            mcse_mean: diagnostics::mcse_mean(&chains),
            rhat_rank: diagnostics::rhat_rank(&chains),
            ess_bulk: diagnostics::ess_bulk(&chains),
            ess_tail: diagnostics::ess_tail(&chains),
        }
    };
    let per = k.div_ceil(threads.max(1)).max(1);
    let mut out = vec![None; k];
    std::thread::scope(|s| {
        for (b, slot) in out.chunks_mut(per).enumerate() {
            let one = &one;
            s.spawn(move || {
                for (i, o) in slot.iter_mut().enumerate() {
                    *o = Some(one(b * per + i));
                }
            });
        }
    });
    out.into_iter().flatten().collect()
}

/// The smaller of the bulk and tail ESS over the observables (∞ when none is finite).
fn rank_ess_min(stats: &[ObservableStats]) -> f64 {
    stats
        .iter()
        .flat_map(|s| [s.convergence.ess_bulk, s.convergence.ess_tail])
        .filter(|e| e.is_finite())
        .fold(f64::INFINITY, f64::min)
}

fn observable_stats(obs: &[Vec<Vec<f64>>]) -> Vec<ObservableStats> {
    OBSERVABLES
        .iter()
        .enumerate()
        .map(|(o, name)| {
            let chains: Vec<Vec<f64>> = obs
                .iter()
                .map(|c| c.iter().map(|s| s[o]).collect())
                .collect();
            let all: Vec<f64> = chains.iter().flatten().copied().collect();
            let n = all.len().max(1) as f64;
            let mean = all.iter().sum::<f64>() / n;
            let sd =
                (all.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
            ObservableStats {
                name,
                mean,
                sd,
                convergence: if chains.iter().all(|c| c.iter().all(|v| v.is_finite())) {
                    diagnostics::convergence(&chains)
                } else {
                    Convergence::NAN
                },
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The per-contact R̂ finds the contact whose chains disagree: two chains of 40 samples,
    /// contact 0 the same alternating series in both, contact 1 near 0 in one chain and near 10
    /// in the other (R̂ far above 1.1), contact 2 mixed: the largest is contact 1's.
    #[test]
    fn contact_rhat_names_the_contact_whose_chains_disagree() {
        let chain = |offset: f64| -> Vec<Vec<f64>> {
            (0..40)
                .map(|i| {
                    let w = if i % 2 == 0 { 1.0 } else { -1.0 };
                    vec![w, offset + 0.1 * w, 0.5 * w]
                })
                .collect()
        };
        let (r, c) = contact_rhat(&[chain(0.0), chain(10.0)], 3);
        assert_eq!(c, Some(1));
        assert!(r > 10.0, "{r}");
        let (r, _) = contact_rhat(&[chain(0.0), chain(0.0)], 3);
        assert!(r < 1.1, "{r}");
        assert!(
            contact_rhat(&[chain(0.0)[..3].to_vec(), chain(0.0)[..3].to_vec()], 3)
                .0
                .is_nan()
        );
    }

    /// With moments, every sample balances the torques with its moments, checked with the
    /// stability layer's own matrices (independent of the ensemble's equalities): A₃ f_t + C M = 0
    /// per grain (A₃ = r × the unsigned incidence, C the signed moment incidence), to 1e-10 of
    /// the largest torque term. The moments are not all zero.
    #[test]
    fn samples_with_moments_balance_the_torques() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("fixtures/periodic/torus-500.json");
        let (packing, _) =
            crate::scene::load(&path, None, &crate::scene::ReadOptions::default()).unwrap();
        let pr = prepare(packing, &ContactParams::default()).unwrap();
        let mut params = EnsembleParams::new(0.1);
        params.mu_roll = Some(0.05);
        params.samples = 5;
        params.chains = 2;
        params.burn = 2;
        let (s, samples) = sample(&pr, &params, &|_| {}, &mut |_, _, _| Ok(()), None).unwrap();
        assert_eq!(s.status, Status::Sampled);
        let samples = samples.unwrap();
        let net = &pr.network;
        let (g, k) = (net.g, net.k());
        let sys = crate::stability::assemble_at(&pr.packing, net, None);
        let c = crate::stability::moment_incidence(net);
        let mut any = 0.0f64;
        for f in samples.forces.iter().flatten() {
            assert_eq!(f.len(), 3 * k);
            let mut torque = vec![0.0; g];
            let mut size = 0.0f64;
            for &(i, j, v) in &sys.a3.entries {
                let t = v * f[k + j as usize];
                torque[i as usize] += t;
                size = size.max(t.abs());
            }
            for (i, row) in c.rows.iter().enumerate() {
                for &(j, v) in row {
                    let t = v as f64 * f[2 * k + j as usize];
                    torque[i] += t;
                    size = size.max(t.abs());
                    any = any.max(f[2 * k + j as usize].abs());
                }
            }
            for (i, t) in torque.iter().enumerate() {
                assert!(t.abs() <= 1e-10 * size, "grain {i}: {t} of {size}");
            }
        }
        assert!(any > 0.0);
    }

    fn dense_200() -> Prepared {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/dense-200.json");
        let (packing, _) =
            crate::scene::load(&path, None, &crate::scene::ReadOptions::default()).unwrap();
        prepare(packing, &ContactParams::default()).unwrap()
    }

    fn run(pr: &Prepared, walk: Walk, seed: u64, samples: usize, ess: Option<f64>) -> Summary {
        let mut p = EnsembleParams::new(1.0);
        p.walk = walk;
        p.seed = seed;
        p.samples = samples;
        p.batch = EnsembleParams::batch_for(samples);
        p.ess = ess;
        let (s, _) = sample(pr, &p, &|_| {}, &mut |_, _, _| Ok(()), None).unwrap();
        assert_eq!(s.status, Status::Sampled);
        s
    }

    /// The Monte-Carlo standard errors are what independent reruns show: ten runs of
    /// dense-200 at μ = 1 (billiard walk, stopped by `--ess 200`, seeds 1–10) give means whose
    /// spread over the runs matches the runs' own `mcse_mean`: var(means) / mean(mcse²),
    /// averaged over the five observables, within [0.5, 2] (a χ² of 9 degrees of freedom per
    /// observable; an ESS overstated twofold would put it near 2, fourfold near 4).
    #[test]
    fn reported_mcse_matches_the_spread_of_independent_reruns() {
        let pr = dense_200();
        let runs: Vec<Summary> = (1..=10)
            .map(|seed| run(&pr, Walk::Billiard, seed, 2000, Some(200.0)))
            .collect();
        let mut ratios = Vec::new();
        for o in 0..OBSERVABLES.len() {
            let means: Vec<f64> = runs.iter().map(|r| r.ess[o].mean).collect();
            let mcse2 = runs
                .iter()
                .map(|r| r.ess[o].convergence.mcse_mean.powi(2))
                .sum::<f64>()
                / runs.len() as f64;
            let m = means.iter().sum::<f64>() / means.len() as f64;
            let var = means.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (means.len() - 1) as f64;
            ratios.push(var / mcse2);
        }
        let mean_ratio = ratios.iter().sum::<f64>() / ratios.len() as f64;
        assert!(
            (0.5..=2.0).contains(&mean_ratio),
            "spread / reported MCSE² per observable {ratios:?}, mean {mean_ratio}"
        );
    }

    /// The billiard walk and coordinate hit-and-run sample the same ensemble of a real packing:
    /// on dense-200 at μ = 1 every observable's mean agrees within 4 combined Monte-Carlo
    /// standard errors.
    #[test]
    fn billiard_and_coordinate_walks_agree_within_their_errors() {
        let pr = dense_200();
        let b = run(&pr, Walk::Billiard, 3, 800, None);
        let c = run(&pr, Walk::Chrr, 4, 800, None);
        for (x, y) in b.ess.iter().zip(&c.ess) {
            let se = x.convergence.mcse_mean.hypot(y.convergence.mcse_mean);
            assert!(
                (x.mean - y.mean).abs() <= 4.0 * se,
                "{}: billiard {} ± {}, chrr {} ± {}",
                x.name,
                x.mean,
                x.convergence.mcse_mean,
                y.mean,
                y.convergence.mcse_mean
            );
        }
    }

    /// `--ess` stops at the first check whose bulk and tail ESS reach the target and whose
    /// previous check did too, never at a first crossing: dense-200 at μ = 1 with a target
    /// of 150, checked every 50 samples.
    #[test]
    fn ess_stop_needs_two_consecutive_checks_over_the_target() {
        let pr = dense_200();
        let mut p = EnsembleParams::new(1.0);
        p.samples = 2000;
        p.batch = 50;
        p.ess = Some(150.0);
        let mut seen: Vec<(usize, f64)> = Vec::new();
        let (s, _) = sample(
            &pr,
            &p,
            &|_| {},
            &mut |sm, _, _| {
                seen.push((sm.samples, rank_ess_min(&sm.ess)));
                Ok(())
            },
            None,
        )
        .unwrap();
        assert_eq!(s.ess_reached, Some(true));
        let over: Vec<bool> = seen.iter().map(|(_, e)| *e >= 150.0).collect();
        let stop = seen.len() - 1;
        assert!(stop >= 1 && over[stop] && over[stop - 1], "{seen:?}");
        assert!(
            !(1..stop).any(|i| over[i] && over[i - 1]),
            "a pair of crossings before the stop: {seen:?}"
        );
        assert_eq!(s.samples, seen[stop].0);
    }

    /// The stress-controlled ensemble (`full`) keeps the file's whole σ in every sample; the
    /// pressure-only one keeps tr σ / 2 = p but lets the deviator vary; its dimension is two
    /// more. A box is refused for `full`.
    #[test]
    fn full_stress_control_fixes_the_deviator_and_pressure_control_does_not() {
        let mut jp = crate::dem::jam::JamParams::new(40, 10.0, 0.5, 1, 2);
        jp.rate = 20.0;
        jp.gain = 2.0;
        jp.max_rate = 2.0;
        jp.window = 2000;
        jp.max_steps = 3_000_000;
        let mut j = crate::dem::jam::Jam::new(jp).unwrap();
        j.run(0, |_| {});
        let pk = j.to_packing(serde_json::Value::Null);
        let cp = ContactParams {
            max_overlap: crate::dem::jam::JAM_MAX_OVERLAP,
            ..Default::default()
        };
        let pr = prepare(pk, &cp).unwrap();
        let k = pr.network.k();
        let s0 = crate::stability::stress_of_forces(&pr.packing, &pr.network).unwrap();
        let p0 = 0.5 * (s0[0] + s0[1]);
        let dev0 = [s0[0] - s0[1], s0[2]];
        let spread = |stress: Stress| {
            let mut ep = EnsembleParams::new(0.5);
            ep.contacts = cp;
            ep.samples = 40;
            ep.batch = 40;
            ep.chains = 2;
            ep.stress = stress;
            let (sum, smp) = sample(&pr, &ep, &|_| {}, &mut |_, _, _| Ok(()), None).unwrap();
            assert_eq!(sum.status, Status::Sampled, "{stress:?}");
            let (mut dp, mut dd) = (0.0f64, 0.0f64);
            for f in smp.unwrap().forces.iter().flatten() {
                let s =
                    crate::stability::stress_of(&pr.packing, &pr.network, &f[..k], &f[k..2 * k])
                        .unwrap();
                dp = dp.max((0.5 * (s[0] + s[1]) - p0).abs());
                dd = dd.max((s[0] - s[1] - dev0[0]).abs().max((s[2] - dev0[1]).abs()));
            }
            (sum.dimension, dp / p0, dd / p0)
        };
        let (d_p, dp_p, dd_p) = spread(Stress::Pressure);
        let (d_f, dp_f, dd_f) = spread(Stress::Full);
        assert!(dp_p < 1e-9 && dp_f < 1e-9, "{dp_p} {dp_f}");
        assert!(
            dd_f < 1e-9,
            "the deviator moved by {dd_f} p under full control"
        );
        assert!(
            dd_p > 1e-3,
            "the deviator stayed within {dd_p} p under pressure control"
        );
        assert_eq!(d_p, d_f + 2);
        let boxed = testing::fixture("fixtures/dense-200.json");
        let mut ep = EnsembleParams::new(0.5);
        ep.stress = Stress::Full;
        assert!(sample(&boxed, &ep, &|_| {}, &mut |_, _, _| Ok(()), None).is_err());
    }
}
