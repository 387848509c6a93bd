//! Jamming in a periodic cell: frictional disks compressed to a target pressure, with no
//! gravity and no wall (the protocol of the frictional-jamming literature).
//!
//! # The protocol
//! N disks (radii U[r_lo, r_hi], or the 1 : 1.4 bidisperse mixture) are placed at random in a
//! square periodic cell at packing fraction φ₀ (random sequential addition, no overlap), at rest.
//! The contact law, the presets, the damping and Δt are those of `settle` ([`super::force`],
//! [`super::params`]). The cell is then driven by a barostat on its side L, in three phases —
//! the scheme of the LAMMPS peer (`../shared/peers/lammps/periodic/in.torus`: `fix deform`, then
//! `fix deform/pressure`, then a fixed box):
//! - **A, compression**: L shrinks at the true strain rate `rate` (1/s), positions scaled
//!   affinely with it, until the pressure reaches `fa` × p.
//! - **B, pressure control**: dL/dt = L · gain · (P − p)/p, the rate capped at `max_rate`, until
//!   the mean P over the last `window` steps is within `p_tol` of p and ⟨E*⟩ < `e_tol_b`.
//! - **C, relaxation**: the cell fixed, until ⟨E*⟩ < `e_tol`; when the mean P of a window has
//!   left the tolerance (the packing rearranged), back to B.
//!
//! P is the 2D virial pressure of the contact forces, P = Σ_c F_n ℓ_c / (2 L²) (N/m; ℓ_c the
//! centre distance through the image), what `analyze` computes from the written forces. A
//! background viscous damping (force −γ v, torque −γ_r ω, with a damping time of `damping_steps`
//! steps for a mean disk, as the peer) drains the energy the barostat injects; it vanishes in the
//! static final state, so the written forces are contact forces in balance. E* uses g = 9.81 m/s²
//! as its energy scale only (there is no gravity).
//!
//! Determinism: the pair forces are the DEM engine's pass (the box's, through the cell's
//! minimum image [`crate::scene::Cell::min_image`]; shared over [`super::team`] with any number
//! of threads), summed in canonical pair order, the virial too; the same parameters and seed
//! give the same bits.
//!
//! Cost: O(N) per step (the cell lists of [`crate::contact::cells`] with periodic axes).

use super::engine::{self, disk_mass, half_kick};
use super::force::Law;
use super::params::DemParams;
use super::Inconsistent;
use super::Pair;
use crate::error::{in_range, in_range_open, require, Result};
use crate::rng::Rng;
use crate::scene::{Boundary, Cell, Packing};
use serde::{Deserialize, Serialize};

/// Parameters of a jamming run (one place, serialised into the output's `meta`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JamParams {
    /// Number of disks.
    pub grains: usize,
    /// Target pressure p (N/m: the 2D pressure, a force per length).
    pub pressure: f64,
    /// Sliding friction μ.
    pub mu: f64,
    /// Rolling friction μ_r (0: no rolling resistance, the literature's model).
    pub mu_roll: f64,
    /// Stiffness preset (1–15).
    pub test: u32,
    /// Seed of the initial placement.
    pub seed: u64,
    /// The 1 : 1.4 bidisperse mixture (half small, r = r_lo; half large, r = 1.4 r_lo) instead
    /// of radii U[r_lo, r_hi].
    pub bidisperse: bool,
    /// Radii (m): U[r_lo, r_hi] (the seed's 0.1–0.15 mm).
    pub r_lo: f64,
    /// Largest radius of the uniform distribution (m).
    pub r_hi: f64,
    /// Initial packing fraction φ₀ (random sequential addition; at most 0.5).
    pub phi0: f64,
    /// Phase A: true strain rate of the compression (1/s).
    pub rate: f64,
    /// Phase A ends at this fraction of p.
    pub fa: f64,
    /// Phase B: gain of the barostat (1/s) and the largest strain rate (1/s).
    pub gain: f64,
    /// Phase B: the largest true strain rate of the cell (1/s).
    pub max_rate: f64,
    /// Phase B ends when the mean P over the window is within this fraction of p.
    pub p_tol: f64,
    /// ⟨E*⟩ bound that ends phase B, and the one that ends phase C.
    pub e_tol_b: f64,
    /// ⟨E*⟩ bound that ends phase C (the jammed state).
    pub e_tol: f64,
    /// Averaging window (steps) of ⟨P⟩ and ⟨E*⟩.
    pub window: u64,
    /// Background damping time, in steps, for a disk of the mean mass.
    pub damping_steps: f64,
    /// Step limit of the whole run.
    pub max_steps: u64,
    /// How the energy the barostat injects is drained: background viscous damping, or FIRE
    /// ([`Relax`]). Recorded in every stage file's `meta` (old files: `damped`).
    #[serde(default)]
    pub relax: Relax,
    /// FIRE's largest Δt, in units of the contact law's Δt (old files: the default).
    #[serde(default = "fire_dt_max_default")]
    pub fire_dt_max: f64,
}

fn fire_dt_max_default() -> f64 {
    FIRE_DT_MAX
}

/// The relaxation scheme of a jamming run.
///
/// - **`damped`**: the background viscous damping −γ v, −γ_r ω of the module docs, at the
///   contact law's Δt.
/// - **`fire`**: the final relaxation at the fixed cell (phase C) by the FIRE minimiser of
///   Bitzek, Koskinen, Gähler, Moseler & Gumbsch (PRL 97, 170201, 2006) — the one the jamming
///   literature uses — in place of the background damping (the contact dashpots stay: they are
///   part of the law); phases A and B, which move the cell, keep the damped dynamics (FIRE with
///   the barostat running never settled: measured, 400 disks at p/kⁿ = 10⁻⁴ still at
///   ⟨E*⟩ ≈ 10⁻⁵ after 9·10⁵ steps). Each entry into phase C restarts FIRE at Δt_law and α₀.
///   After each velocity-Verlet step,
///   with the power P = Σ F·v + Σ τ ω: if P > 0 the velocities are mixed towards the force,
///   v ← (1 − α) v + α |v| F̂ (translations and spins each with their own norms), and after
///   N_min = 5 such steps Δt ← min(1.1 Δt, Δt_max) and α ← 0.99 α; if P ≤ 0 every velocity and
///   spin is set to zero, Δt ← Δt/2 (not below Δt_min) and α ← α₀ = 0.1. The paper's constants;
///   Δt_max = `fire_dt_max` Δt_law (default [`FIRE_DT_MAX`] = 3; the paper's 10 Δt_MD is
///   unstable here) and the floor Δt_min = Δt_law/10 (from
///   FIRE 2.0, Guénolé et al., Comput. Mater. Sci. 175, 109584, 2020). The tangential and rolling
///   springs integrate with the step's Δt. O(N) per step, like the damped scheme.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Relax {
    /// Background viscous damping at the contact law's Δt (the default).
    #[default]
    Damped,
    /// FIRE in phase C; phases A and B stay damped.
    Fire,
}

impl Relax {
    /// The names accepted by `--relax`, in order.
    pub const NAMES: &'static [&'static str] = &["damped", "fire"];

    /// The name, as files and the command line spell it.
    pub fn name(self) -> String {
        crate::names::name_of(&self)
    }
}

/// FIRE's largest step, in units of the contact law's Δt. Bitzek et al. use 10 Δt_MD; with
/// the stiff tangential springs here 10 blew up (400 disks at μ = 1, p/kⁿ = 10⁻⁴: P went from
/// 10.5 to 48.7 N/m in phase C), 3 relaxed the same packing (measured 2026-12-24).
pub const FIRE_DT_MAX: f64 = 3.0;
/// FIRE's smallest step, in units of the contact law's Δt.
pub const FIRE_DT_MIN: f64 = 0.1;
/// Bitzek et al.'s constants: N_min, f_inc, f_dec, α₀, f_α.
const FIRE_N_MIN: u64 = 5;
const FIRE_F_INC: f64 = 1.1;
const FIRE_F_DEC: f64 = 0.5;
const FIRE_ALPHA0: f64 = 0.1;
const FIRE_F_ALPHA: f64 = 0.99;

/// FIRE's adaptive state (part of a checkpoint).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FireState {
    /// The current step (s), the mixing α, and the steps since the last P ≤ 0.
    pub dt: f64,
    /// FIRE's velocity-mixing coefficient α.
    pub alpha: f64,
    /// Steps since the last P ≤ 0.
    pub n_pos: u64,
}

impl JamParams {
    /// The defaults: the seed's radii, preset `test`, μ_r = 0, the peer's protocol constants.
    pub fn new(grains: usize, pressure: f64, mu: f64, test: u32, seed: u64) -> JamParams {
        JamParams {
            grains,
            pressure,
            mu,
            mu_roll: 0.0,
            test,
            seed,
            bidisperse: false,
            r_lo: 1e-4,
            r_hi: 1.5e-4,
            phi0: 0.4,
            rate: 1.0,
            fa: 0.5,
            gain: 0.02,
            max_rate: 0.05,
            p_tol: 0.01,
            e_tol_b: 1e-8,
            e_tol: 1e-14,
            window: 10_000,
            damping_steps: 1000.0,
            max_steps: 20_000_000,
            relax: Relax::Damped,
            fire_dt_max: FIRE_DT_MAX,
        }
    }

    /// Check every parameter.
    pub fn validate(&self) -> Result<()> {
        require(
            (2..=super::MAX_GRAINS).contains(&self.grains),
            "grains",
            || {
                format!(
                    "a cell needs 2 to {} disks, got {}",
                    super::MAX_GRAINS,
                    self.grains
                )
            },
        )?;
        in_range_open("pressure", self.pressure, 0.0, 1e30)?;
        in_range("mu", self.mu, 0.0, 1e12)?;
        in_range("mu-roll", self.mu_roll, 0.0, 1e12)?;
        require((1..=15).contains(&self.test), "test", || {
            format!("stiffness presets are 1 to 15, got {}", self.test)
        })?;
        in_range_open("r-lo", self.r_lo, 1e-100, 1e100)?;
        in_range("r-hi", self.r_hi, self.r_lo, 1e100)?;
        in_range_open("phi0", self.phi0, 0.0, 0.5)?;
        in_range_open("rate", self.rate, 0.0, 1e12)?;
        in_range_open("fa", self.fa, 0.0, 1.0)?;
        in_range_open("gain", self.gain, 0.0, 1e12)?;
        in_range_open("max-rate", self.max_rate, 0.0, 1e12)?;
        in_range_open("p-tol", self.p_tol, 0.0, 1.0)?;
        in_range_open("e-tol", self.e_tol, 0.0, 1e6)?;
        in_range_open("e-tol-b", self.e_tol_b, 0.0, 1e6)?;
        in_range_open("damping-steps", self.damping_steps, 0.0, 1e12)?;
        in_range("fire-dt-max", self.fire_dt_max, FIRE_DT_MIN, 100.0)?;
        require(self.window >= 100, "window", || {
            format!(
                "the averaging window must be at least 100 steps, got {}",
                self.window
            )
        })?;
        require(self.max_steps > 0, "max-steps", || {
            "must be positive".into()
        })
    }

    /// The DEM parameters of the contact law (the preset at μ, with μ_r).
    pub fn dem(&self) -> DemParams {
        let mut d = DemParams::preset(self.test, self.mu).expect("a validated preset");
        d.mu_roll = self.mu_roll;
        d
    }
}

/// The phase of the protocol.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Phase {
    /// Phase A: the cell shrinks at the strain rate `rate`.
    Compress,
    /// Phase B: the barostat drives L towards the target pressure.
    Control,
    /// Phase C: the cell fixed, relaxing until ⟨E*⟩ < `e_tol`.
    Relax,
    /// Phase C ended: jammed.
    Done,
}

/// The state of a jamming run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Jam {
    /// The run's parameters.
    pub params: JamParams,
    /// Side of the square cell (m).
    pub l: f64,
    /// Disk radii (m).
    pub r: Vec<f64>,
    /// Disk centres (m).
    pub x: Vec<[f64; 2]>,
    /// Disk velocities (m/s).
    pub v: Vec<[f64; 2]>,
    /// Disk angular velocities (rad/s, counter-clockwise positive).
    pub w: Vec<f64>,
    f: Vec<[f64; 2]>,
    tq: Vec<f64>,
    pairs: Vec<Pair>,
    x_build: Vec<[f64; 2]>,
    l_build: f64,
    /// The current phase.
    pub phase: Phase,
    /// Steps taken so far.
    pub step: u64,
    /// The pressure of the last force evaluation (N/m).
    pub p: f64,
    /// Sums over the current window: P and E* (sampled every step).
    sum_p: f64,
    sum_e: f64,
    in_window: u64,
    /// The last window's means.
    pub mean_p: f64,
    /// Mean ⟨E*⟩ of the last window.
    pub mean_e: f64,
    /// FIRE's state (`None` with damping, and until the first FIRE step).
    #[serde(default)]
    pub fire: Option<FireState>,
    /// Physical time of the current stage (s): the sum of the steps' Δt.
    #[serde(default)]
    pub time: f64,
    /// Threads of the force evaluation (not part of the state: any count gives the same bits).
    #[serde(skip, default = "one")]
    pub threads: usize,
    /// Scratch of the threaded pass (made again after each rebuild).
    #[serde(skip)]
    scratch: engine::Scratch,
}

fn one() -> usize {
    1
}

/// The square periodic cell [0, l)².
fn square_cell(l: f64) -> Cell {
    Cell {
        x0: 0.0,
        y0: 0.0,
        lx: l,
        ly: l,
        periodic: [true, true],
        upper_wall: false,
    }
}

/// What a finished run reports.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JamOutcome {
    /// `done` when phase C ended; `compress`, `control` or `relax` when the step limit came
    /// first (the run did not jam to the target).
    pub phase: Phase,
    /// Steps taken.
    pub steps: u64,
    /// Physical time of the run (s).
    pub physical_time_s: f64,
    /// Final pressure (N/m), its ratio to the target and whether it is within `p_tol`.
    pub pressure: f64,
    /// Ratio of the final pressure to the target.
    pub pressure_ratio: f64,
    /// Whether the final pressure is within `p_tol` of the target.
    pub pressure_reached: bool,
    /// p / kⁿ.
    pub pressure_over_kn: f64,
    /// Final packing fraction φ.
    pub phi: f64,
    /// Final side of the cell (m).
    pub l: f64,
    /// ⟨E*⟩ of the last window.
    pub e_star: f64,
    /// Touching pairs at the end (rattlers included).
    pub contacts: usize,
}

impl Jam {
    /// Disks placed at random in the cell at φ₀ (random sequential addition with a hashed grid,
    /// expected O(N)), at rest.
    pub fn new(p: JamParams) -> Result<Jam> {
        p.validate()?;
        let mut rng = Rng::new(p.seed);
        let n = p.grains;
        let mut r: Vec<f64> = (0..n)
            .map(|k| {
                if p.bidisperse {
                    if k % 2 == 0 {
                        p.r_lo
                    } else {
                        1.4 * p.r_lo
                    }
                } else {
                    rng.range(p.r_lo, p.r_hi)
                }
            })
            .collect();
        // Place the large disks first: sequential addition jams early on small gaps.
        r.sort_by(|a, b| b.total_cmp(a));
        let area: f64 = r.iter().map(|r| std::f64::consts::PI * r * r).sum();
        let l = (area / p.phi0).sqrt();
        let r_max = r.iter().copied().fold(0.0, f64::max);
        let h = 2.0 * r_max;
        let cells = ((l / h).floor() as usize).max(1);
        let cs = l / cells as f64;
        let mut grid: std::collections::HashMap<(usize, usize), Vec<usize>> = Default::default();
        let mut x: Vec<[f64; 2]> = Vec::with_capacity(n);
        let cell = square_cell(l);
        for (k, &rk) in r.iter().enumerate() {
            let mut tries = 0u64;
            loop {
                tries += 1;
                require(tries <= 100_000, "phi0", || {
                    format!(
                        "random sequential addition found no room for disk {k} of {n} at φ₀ = {}: lower --phi0",
                        p.phi0
                    )
                })?;
                let c = [rng.range(0.0, l), rng.range(0.0, l)];
                let (gx, gy) = (
                    ((c[0] / cs) as usize).min(cells - 1),
                    ((c[1] / cs) as usize).min(cells - 1),
                );
                let mut free = true;
                'scan: for dx in [cells - 1, 0, 1] {
                    for dy in [cells - 1, 0, 1] {
                        let key = ((gx + dx) % cells, (gy + dy) % cells);
                        for &o in grid.get(&key).map_or(&[][..], |v| &v[..]) {
                            let [ex, ey] = cell.min_image([x[o][0] - c[0], x[o][1] - c[1]]).0;
                            let s = r[o] + rk;
                            if ex * ex + ey * ey < s * s {
                                free = false;
                                break 'scan;
                            }
                        }
                    }
                }
                if free {
                    grid.entry((gx, gy)).or_default().push(k);
                    x.push(c);
                    break;
                }
            }
        }
        Ok(Jam {
            params: p,
            l,
            v: vec![[0.0; 2]; n],
            w: vec![0.0; n],
            f: vec![[0.0; 2]; n],
            tq: vec![0.0; n],
            pairs: Vec::new(),
            x_build: x.clone(),
            l_build: l,
            x,
            r,
            phase: Phase::Compress,
            step: 0,
            p: 0.0,
            sum_p: 0.0,
            sum_e: 0.0,
            in_window: 0,
            mean_p: 0.0,
            mean_e: f64::INFINITY,
            fire: None,
            time: 0.0,
            threads: 1,
            scratch: engine::Scratch::default(),
        })
    }

    fn mass(&self, i: usize) -> f64 {
        disk_mass(self.params.dem().density, self.r[i])
    }

    /// The periodic cell [0, L)² (the boundary of the pair pass and of the packing).
    pub fn cell(&self) -> Cell {
        square_cell(self.l)
    }

    /// Packing fraction.
    pub fn phi(&self) -> f64 {
        self.r
            .iter()
            .map(|r| std::f64::consts::PI * r * r)
            .sum::<f64>()
            / (self.l * self.l)
    }

    /// E* = KE / (N m̄ g d̄), g = 9.81 m/s² as the scale.
    pub fn e_star(&self) -> f64 {
        let n = self.r.len() as f64;
        let rho = self.params.dem().density;
        let (mut ke, mut m_sum) = (0.0, 0.0);
        for i in 0..self.r.len() {
            let m = rho * std::f64::consts::PI * self.r[i] * self.r[i];
            m_sum += m;
            ke += 0.5 * m * (self.v[i][0].powi(2) + self.v[i][1].powi(2))
                + 0.25 * m * self.r[i].powi(2) * self.w[i].powi(2);
        }
        let dbar = 2.0 * self.r.iter().sum::<f64>() / n;
        ke / (m_sum * 9.81 * dbar)
    }

    /// The pairs closer than r_i + r_j + skin through the minimum image, histories kept.
    fn rebuild(&mut self, skin: f64) {
        let near =
            crate::contact::cells::near_pairs(&self.x, &self.r, skin, [Some(self.l), Some(self.l)]);
        self.pairs = engine::carry_histories(std::mem::take(&mut self.pairs), near);
        self.scratch.valid = false;
        self.x_build.clone_from(&self.x);
        self.l_build = self.l;
    }

    /// Forces, torques (the background damping, then the contacts in canonical pair order) and
    /// the virial pressure: the engine's pair pass through the cell's minimum image
    /// ([`engine::pairs_serial`]; with `threads` > 1 [`engine::pairs_parallel`], the same bits).
    fn forces(&mut self, law: &Law, gamma: f64, gamma_r: f64) {
        if self.threads > 1 {
            return self.forces_threaded(law, gamma, gamma_r);
        }
        let cell = self.cell();
        for i in 0..self.r.len() {
            self.f[i] = [-gamma * self.v[i][0], -gamma * self.v[i][1]];
            self.tq[i] = -gamma_r * self.w[i];
        }
        let m = engine::motion!(self);
        let virial = engine::pairs_serial::<_, true>(law, &cell, &mut self.pairs, m);
        self.p = virial / (2.0 * self.l * self.l);
    }

    /// [`Jam::forces`] on a team of `threads` (at most one a grain).
    fn forces_threaded(&mut self, law: &Law, gamma: f64, gamma_r: f64) {
        let cell = self.cell();
        let t = self.threads.min(self.r.len().max(1));
        let seed = |_: usize, v: [f64; 2], w: f64| ([-gamma * v[0], -gamma * v[1]], -gamma_r * w);
        let m = engine::motion!(self);
        let virial = engine::pairs_parallel::<_, _, _, true>(
            law,
            &cell,
            &mut self.scratch,
            t,
            &mut self.pairs,
            m,
            &seed,
            &|_, _| {},
        );
        self.p = virial / (2.0 * self.l * self.l);
    }

    /// Run until phase C ends or the step limit; `tick` is called every `every` steps.
    pub fn run(&mut self, every: u64, tick: impl FnMut(&Jam)) -> JamOutcome {
        self.run_until(self.params.max_steps, every, tick)
    }

    /// A new stage of a ladder at friction `mu` and pressure `pressure`, from the current state
    /// (positions, velocities, contact history and cell kept): the barostat phase again, then the
    /// relaxation; the step counter and the windows restart.
    pub fn new_stage(&mut self, mu: f64, pressure: f64) {
        self.params.mu = mu;
        self.params.pressure = pressure;
        self.phase = Phase::Control;
        self.step = 0;
        self.reset_window();
        self.mean_e = f64::INFINITY;
        self.mean_p = 0.0;
        self.fire = None;
        self.time = 0.0;
    }

    /// Whether a state (read from a checkpoint) is consistent: one entry per grain in every
    /// vector, finite values, positive radii and cell, positions inside the cell, pairs sorted.
    pub fn validate(&self) -> std::result::Result<(), Inconsistent> {
        self.params
            .validate()
            .map_err(|e| Inconsistent::Params(Box::new(e)))?;
        let n = self.r.len();
        if n != self.params.grains {
            return Err(Inconsistent::Radii {
                radii: n,
                grains: self.params.grains,
            });
        }
        engine::check_held(engine::held!(self), &[])?;
        if !(self.l.is_finite() && self.l > 0.0 && self.l_build.is_finite() && self.l_build > 0.0) {
            return Err(Inconsistent::Cell(self.l));
        }
        if self
            .x
            .iter()
            .flatten()
            .any(|&c| !(0.0..=self.l).contains(&c))
        {
            return Err(Inconsistent::OutsideCell);
        }
        if !(self.p.is_finite() && self.sum_p.is_finite() && self.sum_e.is_finite()) {
            return Err(Inconsistent::Window);
        }
        if let Some(f) = self.fire {
            if !(f.dt.is_finite() && f.dt > 0.0 && (0.0..=1.0).contains(&f.alpha)) {
                return Err(Inconsistent::Fire {
                    dt: f.dt,
                    alpha: f.alpha,
                });
            }
        }
        Ok(())
    }

    /// [`Jam::run`] stopping at step `cap` too (at most the step limit), to leave a checkpoint.
    pub fn run_until(&mut self, cap: u64, every: u64, mut tick: impl FnMut(&Jam)) -> JamOutcome {
        let cap = cap.min(self.params.max_steps);
        let dp = self.params.dem();
        let mut law = Law::of(&dp);
        let dt_law = law.dt;
        let fire = self.params.relax == Relax::Fire;
        if fire && self.fire.is_none() {
            self.fire = Some(FireState {
                dt: dt_law,
                alpha: FIRE_ALPHA0,
                n_pos: 0,
            });
        }
        let n = self.r.len();
        let mbar = (0..n).map(|i| self.mass(i)).sum::<f64>() / n as f64;
        let r2bar = self.r.iter().map(|r| r * r).sum::<f64>() / n as f64;
        let tdamp = self.params.damping_steps * dt_law;
        let (gamma_d, gamma_rd) = (mbar / tdamp, 0.5 * mbar * r2bar / tdamp);
        let pt = self.params.pressure;
        let window = self.params.window;
        if self.pairs.is_empty() && self.step == 0 {
            self.rebuild(dp.skin);
            self.forces(&law, gamma_d, gamma_rd);
        }
        while self.phase != Phase::Done && self.step < cap {
            // FIRE minimises at the fixed cell (phase C) and drains the energy itself there: no
            // background damping then; the barostat phases keep the damped dynamics.
            let fire_now = fire && self.phase == Phase::Relax;
            let (gamma, gamma_r) = if fire_now {
                (0.0, 0.0)
            } else {
                (gamma_d, gamma_rd)
            };
            let dt = if fire_now {
                self.fire.map_or(dt_law, |f| f.dt)
            } else {
                dt_law
            };
            law.dt = dt;
            // First half kick and drift.
            self.kick(dt, dp.density, true);
            // The barostat: an affine change of the cell (positions scaled, as `remap x`).
            let rate = match self.phase {
                Phase::Compress => -self.params.rate,
                Phase::Control => (self.params.gain * (self.p - pt) / pt)
                    .clamp(-self.params.max_rate, self.params.max_rate),
                _ => 0.0,
            };
            if rate != 0.0 {
                let s = 1.0 + rate * dt;
                self.l *= s;
                for xi in &mut self.x {
                    xi[0] *= s;
                    xi[1] *= s;
                }
            }
            let (l, cell) = (self.l, self.cell());
            let mut max_d2 = 0.0f64;
            for (xi, b) in self.x.iter_mut().zip(&self.x_build) {
                xi[0] = xi[0].rem_euclid(l);
                xi[1] = xi[1].rem_euclid(l);
                let [ex, ey] = cell.min_image([xi[0] - b[0], xi[1] - b[1]]).0;
                max_d2 = max_d2.max(ex * ex + ey * ey);
            }
            // Rebuild when a grain moved half the skin, counting the cell's own change.
            let moved = max_d2.sqrt() + (self.l_build - self.l).abs();
            if moved > 0.5 * dp.skin {
                self.rebuild(dp.skin);
            }
            self.forces(&law, gamma, gamma_r);
            self.kick(dt, dp.density, false);
            if fire_now {
                self.fire_update(dt_law);
            }
            self.time += dt;
            self.step += 1;
            self.sum_p += self.p;
            self.sum_e += self.e_star();
            self.in_window += 1;
            if self.phase == Phase::Compress && self.p >= self.params.fa * pt {
                self.phase = Phase::Control;
                self.reset_window();
            }
            if self.in_window >= window {
                self.mean_p = self.sum_p / self.in_window as f64;
                self.mean_e = self.sum_e / self.in_window as f64;
                self.reset_window();
                match self.phase {
                    Phase::Control
                        if (self.mean_p - pt).abs() <= self.params.p_tol * pt
                            && self.mean_e < self.params.e_tol_b =>
                    {
                        self.phase = Phase::Relax;
                        if fire {
                            // Each minimisation starts from FIRE's initial Δt and α.
                            self.fire = Some(FireState {
                                dt: dt_law,
                                alpha: FIRE_ALPHA0,
                                n_pos: 0,
                            });
                        }
                    }
                    // The packing may rearrange at a fixed cell and lose pressure: back to
                    // the barostat then.
                    Phase::Relax if (self.mean_p - pt).abs() > self.params.p_tol * pt => {
                        self.phase = Phase::Control
                    }
                    Phase::Relax if self.mean_e < self.params.e_tol => self.phase = Phase::Done,
                    _ => {}
                }
            }
            if every > 0 && self.step % every == 0 {
                tick(self);
            }
        }
        let contacts = self.pairs.iter().filter(|p| p.touching).count();
        JamOutcome {
            phase: self.phase,
            steps: self.step,
            physical_time_s: if fire {
                self.time
            } else {
                self.step as f64 * dt_law
            },
            pressure: self.p,
            pressure_ratio: self.p / pt,
            pressure_reached: (self.p - pt).abs() <= self.params.p_tol * pt,
            pressure_over_kn: self.p / dp.kn,
            phi: self.phi(),
            l: self.l,
            e_star: self.mean_e,
            contacts,
        }
    }

    /// Half a kick of velocity Verlet for every grain (the engine's kernel), and with `drift`
    /// the drift after it. O(N).
    fn kick(&mut self, dt: f64, density: f64, drift: bool) {
        for i in 0..self.r.len() {
            let ri = self.r[i];
            let (v, w) = (&mut self.v[i], &mut self.w[i]);
            half_kick(dt, disk_mass(density, ri), ri, self.f[i], self.tq[i], v, w);
            if drift {
                engine::drift(dt, *v, &mut self.x[i]);
            }
        }
    }

    /// One FIRE update after a velocity-Verlet step ([`Relax`]): the power, the mixing, the
    /// adaptive Δt and α. O(N).
    fn fire_update(&mut self, dt_law: f64) {
        let Some(mut st) = self.fire else { return };
        let dt_max = self.params.fire_dt_max * dt_law;
        let (mut power, mut vv, mut ff, mut ww, mut tt) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..self.r.len() {
            let (v, f) = (self.v[i], self.f[i]);
            power += f[0] * v[0] + f[1] * v[1] + self.tq[i] * self.w[i];
            vv += v[0] * v[0] + v[1] * v[1];
            ff += f[0] * f[0] + f[1] * f[1];
            ww += self.w[i] * self.w[i];
            tt += self.tq[i] * self.tq[i];
        }
        if power > 0.0 {
            let a = st.alpha;
            let sv = if ff > 0.0 { (vv / ff).sqrt() } else { 0.0 };
            let sw = if tt > 0.0 { (ww / tt).sqrt() } else { 0.0 };
            for i in 0..self.r.len() {
                self.v[i][0] = (1.0 - a) * self.v[i][0] + a * sv * self.f[i][0];
                self.v[i][1] = (1.0 - a) * self.v[i][1] + a * sv * self.f[i][1];
                self.w[i] = (1.0 - a) * self.w[i] + a * sw * self.tq[i];
            }
            if st.n_pos > FIRE_N_MIN {
                st.dt = (st.dt * FIRE_F_INC).min(dt_max);
                st.alpha *= FIRE_F_ALPHA;
            }
            st.n_pos += 1;
        } else {
            st.dt = (st.dt * FIRE_F_DEC).max(FIRE_DT_MIN * dt_law);
            st.alpha = FIRE_ALPHA0;
            st.n_pos = 0;
            self.v.iter_mut().for_each(|v| *v = [0.0, 0.0]);
            self.w.iter_mut().for_each(|w| *w = 0.0);
        }
        self.fire = Some(st);
    }

    fn reset_window(&mut self) {
        self.sum_p = 0.0;
        self.sum_e = 0.0;
        self.in_window = 0;
    }

    /// The packing: the periodic cell [0, L)², the disks (ids 1..N in the order placed, largest
    /// first) and every touching pair with its forces (f_n, f_t, moment; the crate's convention).
    pub fn to_packing(&self, meta: serde_json::Value) -> Packing {
        engine::packing(
            "<jam>",
            Boundary::Periodic(self.cell()),
            [0.0, 0.0],
            &self.params.dem(),
            engine::disks(|i| i as i64 + 1, &self.x, &self.r),
            engine::pair_contacts(&self.pairs),
            meta,
        )
    }

    /// A hash of the state's bits (positions, velocities, spins, the cell).
    pub fn hash(&self) -> u64 {
        engine::hash(&[self.l], &self.x, &self.v, &self.w)
    }
}

/// A contact is fully mobilized when |f_t| ≥ this fraction of μ f_n: a sliding contact of the
/// DEM sits at μ f_n and relaxes below it by about 10⁻⁶ once it stops (measured: the largest
/// The largest overlap (fraction of the smaller radius) the analysis of a jammed packing
/// accepts: a packing compressed to p/kⁿ = 10⁻² overlaps by up to about 5 %, more than the 5 %
/// limit that flags a broken file elsewhere; 20 % still means a wrong pressure or units.
pub const JAM_MAX_OVERLAP: f64 = 0.2;

/// ratio of a 500-disk packing is 0.9999998), so 10⁻³ below the cone counts it.
pub const MOBILIZED: f64 = 0.999;

/// The contact statistics of a jammed packing, as `analyze` finds them (rattlers removed).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JamSummary {
    /// Number of grains after rattler removal (g).
    pub grains: usize,
    /// Number of rattlers removed.
    pub rattlers: usize,
    /// Number of contacts (k) between the non-rattlers.
    pub contacts: usize,
    /// ⟨Z⟩ = 2k/g over the non-rattlers.
    pub z: f64,
    /// Contacts with |f_t| ≥ [`MOBILIZED`] μ f_n, and their fraction n_m of all contacts.
    pub mobilized: usize,
    /// n_m = m/k, the fraction of fully mobilized contacts.
    pub n_m: f64,
}

/// [`JamSummary`] of a packing with listed contact forces at friction `mu`.
pub fn summary(pk: &Packing, mu: f64) -> Result<JamSummary> {
    let cp = crate::contact::ContactParams {
        max_overlap: JAM_MAX_OVERLAP,
        ..Default::default()
    };
    let c = crate::contact::from_listed(pk, &cp)?;
    let net = crate::contact::ContactNetwork::build(pk, &c, &cp);
    let mobilized = net
        .contacts
        .iter()
        .filter_map(|c| c.force)
        .filter(|f| f.f_n > 0.0 && f.f_t.abs() >= MOBILIZED * mu * f.f_n)
        .count();
    Ok(JamSummary {
        grains: net.g,
        rattlers: net.rattlers.len(),
        contacts: net.k(),
        z: 2.0 * net.k() as f64 / net.g.max(1) as f64,
        mobilized,
        n_m: mobilized as f64 / net.k().max(1) as f64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The threaded force evaluation gives the serial bits (forces, torques, pressure, contact
    /// histories) on a compressed state, and a whole threaded run ends with the serial run's
    /// state, bit for bit.
    #[test]
    fn threads_give_the_same_bits_as_the_serial_forces() {
        let mut a = Jam::new(small(0.3)).unwrap();
        a.run_until(20_000, 1000, |_| {});
        let law = Law::of(&a.params.dem());
        let mut b = a.clone();
        a.forces(&law, 0.1, 0.01);
        b.threads = 3;
        b.forces_threaded(&law, 0.1, 0.01);
        assert!(a.pairs.iter().any(|p| p.touching));
        assert_eq!(a.f, b.f);
        assert_eq!(a.tq, b.tq);
        assert_eq!(a.p.to_bits(), b.p.to_bits());
        assert_eq!(a.pairs, b.pairs);
        let mut c = Jam::new(small(0.3)).unwrap();
        let mut d = Jam::new(small(0.3)).unwrap();
        d.threads = 2;
        c.run_until(40_000, 1000, |_| {});
        d.run_until(40_000, 1000, |_| {});
        d.threads = 1;
        assert_eq!(c, d);
    }

    fn small(mu: f64) -> JamParams {
        let mut p = JamParams::new(64, 10.0, mu, 1, 3);
        p.rate = 20.0;
        p.gain = 2.0;
        p.max_rate = 2.0;
        p.window = 2000;
        p.e_tol = 1e-14;
        p.max_steps = 3_000_000;
        p
    }

    /// The placement has no overlap through the images, at the asked packing fraction.
    #[test]
    fn random_sequential_addition_places_disks_without_overlap_at_phi0() {
        let j = Jam::new(small(0.5)).unwrap();
        assert!((j.phi() - 0.4).abs() < 1e-12);
        for a in 0..j.r.len() {
            for b in a + 1..j.r.len() {
                let d = j
                    .cell()
                    .min_image([j.x[b][0] - j.x[a][0], j.x[b][1] - j.x[a][1]])
                    .0;
                assert!(d[0].hypot(d[1]) >= j.r[a] + j.r[b]);
            }
        }
    }

    /// A run jams at the target pressure, and its written forces carry that pressure (the
    /// virial Σ F_n ℓ / 2A that `analyze` computes from the file) and balance every grain.
    #[test]
    fn a_jammed_packing_has_the_target_pressure_and_balanced_forces() {
        let mut j = Jam::new(small(0.5)).unwrap();
        let out = j.run(0, |_| {});
        assert_eq!(out.phase, Phase::Done, "{out:?}");
        assert!(out.pressure_reached, "{out:?}");
        let pk = j.to_packing(serde_json::Value::Null);
        let params = crate::contact::ContactParams::default();
        let c = crate::contact::from_listed(&pk, &params).unwrap();
        let net = crate::contact::ContactNetwork::build(&pk, &c, &params);
        let p_file = crate::stability::pressure_of_forces(&pk, &net).unwrap();
        assert!(
            (p_file - out.pressure).abs() <= 1e-9 * out.pressure,
            "{p_file} vs {out:?}"
        );
        // Force balance of every grain from the written forces.
        assert_forces_balance(&pk, &net);
    }

    /// Every grain's written forces balance, to 10⁻⁶ of the largest normal force.
    fn assert_forces_balance(pk: &Packing, net: &crate::contact::ContactNetwork) {
        let sys = crate::stability::assemble(pk, net);
        let mut res = vec![0.0; sys.a1.nrows];
        for &(row, col, v) in &sys.a1.entries {
            res[row as usize] += v * net.contacts[col as usize].force.unwrap().f_n;
        }
        for &(row, col, v) in &sys.a2.entries {
            res[row as usize] += v * net.contacts[col as usize].force.unwrap().f_t;
        }
        let fmax = net
            .contacts
            .iter()
            .map(|c| c.force.unwrap().f_n)
            .fold(0.0, f64::max);
        let worst = res.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(worst < 1e-6 * fmax, "force imbalance {worst} of {fmax}");
    }

    /// FIRE jams the same packing to the target pressure with balanced forces, its state
    /// adapting (Δt within its bounds), at the damped run's packing fraction.
    #[test]
    fn fire_jams_to_the_target_pressure_with_balanced_forces() {
        let mut p = small(0.5);
        p.relax = Relax::Fire;
        let mut j = Jam::new(p).unwrap();
        let out = j.run(0, |_| {});
        assert_eq!(out.phase, Phase::Done, "{out:?}");
        assert!(out.pressure_reached, "{out:?}");
        let dt_law = Law::of(&p.dem()).dt;
        let st = j.fire.expect("FIRE state");
        assert!(st.dt >= FIRE_DT_MIN * dt_law && st.dt <= FIRE_DT_MAX * dt_law);
        assert!(out.physical_time_s > 0.0);
        let pk = j.to_packing(serde_json::Value::Null);
        let params = crate::contact::ContactParams::default();
        let c = crate::contact::from_listed(&pk, &params).unwrap();
        let net = crate::contact::ContactNetwork::build(&pk, &c, &params);
        assert_forces_balance(&pk, &net);
        // The same network as the damped relaxation finds (phase C only differs).
        let mut d = Jam::new(small(0.5)).unwrap();
        let damped = d.run(0, |_| {});
        assert_eq!(damped.phase, Phase::Done);
        assert!((out.phi - damped.phi).abs() < 1e-3, "{out:?} vs {damped:?}");
    }

    /// A state of `n` disks of radius `r` at positions `x` in a square cell of side `l`, at rest,
    /// with its forces computed (phase C: the cell fixed).
    /// `damping_steps` ∞: no background damping.
    fn placed(r: f64, x: Vec<[f64; 2]>, l: f64, damping_steps: f64) -> (Jam, Law, f64, f64) {
        let p = JamParams::new(x.len(), 1.0, 0.5, 1, 1);
        let mut j = Jam::new(p).unwrap();
        let n = x.len();
        j.r = vec![r; n];
        j.x = x;
        j.l = l;
        j.v = vec![[0.0; 2]; n];
        j.w = vec![0.0; n];
        j.phase = Phase::Relax;
        let law = Law::of(&p.dem());
        let dt = law.dt;
        let tdamp = damping_steps * dt;
        let m = p.dem().density * std::f64::consts::PI * r * r;
        let (gamma, gamma_r) = (m / tdamp, 0.5 * m * r * r / tdamp);
        j.rebuild(p.dem().skin);
        j.forces(&law, gamma, gamma_r);
        (j, law, gamma, gamma_r)
    }

    /// Known pressures. A square lattice of 4 × 4 disks of radius r at spacing d = 2r − δ on the
    /// torus has 2N contacts of force kⁿδ and length d in a cell of area 16 d², so
    /// P = 2N kⁿ δ d / (2 · 16 d²) = kⁿ δ / d. A ring of 4 disks along x (spacing d, cell 4d, the
    /// rows far apart in y) has 4 contacts: P = 4 kⁿ δ d / (2 · 16 d²) = kⁿ δ / (8 d).
    #[test]
    fn lattices_on_the_torus_have_their_known_pressure() {
        let (r, delta) = (1e-4, 1e-7);
        let d = 2.0 * r - delta;
        let kn = DemParams::preset(1, 0.5).unwrap().kn;
        let sq: Vec<[f64; 2]> = (0..16)
            .map(|k| [(k % 4) as f64 * d + 0.5 * d, (k / 4) as f64 * d + 0.5 * d])
            .collect();
        let (j, ..) = placed(r, sq, 4.0 * d, 1000.0);
        assert!(
            (j.p - kn * delta / d).abs() <= 1e-9 * j.p,
            "{} vs {}",
            j.p,
            kn * delta / d
        );
        let ring: Vec<[f64; 2]> = (0..4).map(|k| [k as f64 * d + 0.5 * d, 0.5 * d]).collect();
        let (j, ..) = placed(r, ring, 4.0 * d, 1000.0);
        let want = kn * delta / (8.0 * d);
        assert!((j.p - want).abs() <= 1e-9 * want, "{} vs {want}", j.p);
        assert_eq!(j.pairs.iter().filter(|p| p.touching).count(), 4);
    }

    /// With the background damping off and the cell fixed, every contact force is internal: the
    /// total momentum of a moving, colliding packing stays what it was (no drift), and the
    /// forces of each step sum to zero.
    #[test]
    fn momentum_is_conserved_in_the_cell() {
        let (r, delta) = (1e-4, 2e-6);
        let d = 2.0 * r - delta;
        let x: Vec<[f64; 2]> = (0..16)
            .map(|k| [(k % 4) as f64 * d + 0.5 * d, (k / 4) as f64 * d + 0.5 * d])
            .collect();
        let (mut j, law, gamma, gamma_r) = placed(r, x, 4.0 * d, f64::INFINITY);
        assert_eq!((gamma, gamma_r), (0.0, 0.0));
        let mut rng = Rng::new(9);
        for v in &mut j.v {
            *v = [rng.range(-1e-3, 1e-3), rng.range(-1e-3, 1e-3)];
        }
        let m = j.mass(0);
        let mom = |j: &Jam| {
            j.v.iter()
                .fold([0.0, 0.0], |a, v| [a[0] + m * v[0], a[1] + m * v[1]])
        };
        let p0 = mom(&j);
        let scale = m * 1e-3 * 16.0;
        let dt = law.dt;
        for _ in 0..20_000 {
            for i in 0..j.r.len() {
                j.v[i][0] += 0.5 * dt * j.f[i][0] / m;
                j.v[i][1] += 0.5 * dt * j.f[i][1] / m;
                j.x[i][0] = (j.x[i][0] + dt * j.v[i][0]).rem_euclid(j.l);
                j.x[i][1] = (j.x[i][1] + dt * j.v[i][1]).rem_euclid(j.l);
            }
            j.rebuild(1e-5);
            j.forces(&law, gamma, gamma_r);
            for i in 0..j.r.len() {
                j.v[i][0] += 0.5 * dt * j.f[i][0] / m;
                j.v[i][1] += 0.5 * dt * j.f[i][1] / m;
            }
            let sum =
                j.f.iter()
                    .fold([0.0, 0.0], |a, f| [a[0] + f[0], a[1] + f[1]]);
            let fmax = j.pairs.iter().map(|p| p.last[0]).fold(1e-300, f64::max);
            assert!(sum[0].abs() + sum[1].abs() <= 1e-12 * fmax);
        }
        let p1 = mom(&j);
        assert!(j.pairs.iter().any(|p| p.touching));
        assert!(
            (p1[0] - p0[0]).abs() + (p1[1] - p0[1]).abs() <= 1e-12 * scale,
            "{p0:?} → {p1:?}"
        );
    }

    /// Golden hashes of the jam (the cell side, positions, velocities, spins; and the pressure's
    /// bits): 64 disks of `small`, damped for 20 000 steps; FIRE run to the end; then a new
    /// stage from that state (what `jam-sweep --start previous` does) for 3 000 steps. Each is
    /// run serially, and again with 2 threads for its last stretch (15 000 to 20 000 steps;
    /// from step 38 000 of FIRE, in phase C; the whole new stage): the same bits. (Short
    /// threaded stretches: on a loaded 2-core machine a spinning team is slow.) Re-bless by
    /// printing the values.
    #[test]
    fn golden_hashes_of_damped_fire_and_a_new_stage() {
        let damped = |j: &Jam| (j.hash(), j.p.to_bits(), j.phase);
        let mut d = Jam::new(small(0.3)).unwrap();
        d.run_until(15_000, 0, |_| {});
        let mut dt = d.clone();
        dt.threads = 2;
        for j in [&mut d, &mut dt] {
            j.run_until(20_000, 0, |_| {});
            assert_eq!(
                damped(j),
                GOLDEN_DAMPED,
                "re-bless with ({:#x}, {:#x}, Phase::{:?})",
                j.hash(),
                j.p.to_bits(),
                j.phase
            );
        }
        let mut p = small(0.5);
        p.relax = Relax::Fire;
        let mut f = Jam::new(p).unwrap();
        f.run_until(38_000, 0, |_| {});
        assert_eq!(f.phase, Phase::Relax);
        let mut ft = f.clone();
        ft.threads = 2;
        for j in [&mut f, &mut ft] {
            let out = j.run(0, |_| {});
            assert_eq!(
                (j.hash(), j.p.to_bits(), out.steps),
                GOLDEN_FIRE,
                "re-bless with ({:#x}, {:#x}, {})",
                j.hash(),
                j.p.to_bits(),
                out.steps
            );
            j.new_stage(0.1, 12.0);
            j.run_until(3_000, 0, |_| {});
            assert_eq!(
                damped(j),
                GOLDEN_NEW_STAGE,
                "re-bless with ({:#x}, {:#x}, Phase::{:?})",
                j.hash(),
                j.p.to_bits(),
                j.phase
            );
        }
    }

    const GOLDEN_DAMPED: (u64, u64, Phase) =
        (0x8064_4eff_5f6c_2340, 0x4012_a914_d53b_ce8c, Phase::Control);
    const GOLDEN_FIRE: (u64, u64, u64) = (0x67fd_70de_783f_d255, 0x4024_0000_a905_e5c5, 40_133);
    const GOLDEN_NEW_STAGE: (u64, u64, Phase) =
        (0x6264_7f34_fbfb_c4c9, 0x4025_6e2f_0f15_8bba, Phase::Control);

    /// A jam checkpoint written before the engines were merged reads back, validates, and goes
    /// on to the bits the run had then (`fixtures/dem/jam-2df0573.json`: 40 disks, 8 000 steps).
    #[test]
    fn an_old_jam_checkpoint_reads_and_resumes_to_the_same_bits() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/dem/jam-2df0573.json");
        let text = std::fs::read_to_string(path).unwrap();
        let mut j: Jam = serde_json::from_str(&text).unwrap();
        j.validate().unwrap();
        j.run_until(16_000, 0, |_| {});
        assert_eq!(j.hash(), GOLDEN_OLD_JAM, "re-bless with {:#x}", j.hash());
    }

    const GOLDEN_OLD_JAM: u64 = 0x80d6_d014_3049_523a;

    /// Writes the fixture of [`an_old_jam_checkpoint_reads_and_resumes_to_the_same_bits`] (run
    /// once, by hand, on the code whose format it pins).
    #[test]
    #[ignore]
    fn write_old_jam_checkpoint_fixture() {
        let mut p = small(0.3);
        p.grains = 40;
        let mut j = Jam::new(p).unwrap();
        j.run_until(8_000, 0, |_| {});
        std::fs::write(
            concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/dem/jam-2df0573.json"),
            serde_json::to_string(&j).unwrap(),
        )
        .unwrap();
    }

    /// The same parameters give the same bits.
    #[test]
    fn the_same_seed_gives_the_same_bits() {
        let mut p = small(0.3);
        p.max_steps = 20_000;
        let (mut a, mut b) = (Jam::new(p).unwrap(), Jam::new(p).unwrap());
        a.run(0, |_| {});
        b.run(0, |_| {});
        assert_eq!(a.hash(), b.hash());
        p.seed = 4;
        let mut c = Jam::new(p).unwrap();
        c.run(0, |_| {});
        assert_ne!(a.hash(), c.hash());
    }
}
