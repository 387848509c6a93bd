//! Friction-cone feasibility with Clarabel (interior point).
//!
//! Is there a force network on the packing's geometry with A₁ f_n + A₂ f_t = w, A₃ f_t = 0,
//! f_n ≥ 0 and |f_t| ≤ μ f_n at every contact? In 2D the cone is two linear inequalities per
//! contact: minimise ½ ‖(f_n, f_t)‖² (the smallest force network, unique, and inside the cone
//! wherever it can be) subject to the equalities (a zero cone) and 2k inequalities (a
//! nonnegative cone; f_n ≥ 0 follows from them). Forces are scaled by the mean weight so that the unknowns are O(1), and
//! the torque rows are divided by the radii. Clarabel's status is returned as a value; a time
//! limit keeps a nearly degenerate cone (μ → 0) from hanging the tool.
//! Reference: P. J. Goulart and Y. Chen, "Clarabel: An interior-point solver for conic programs
//! with quadratic objectives", arXiv:2405.12762 (2024).

use crate::contact::ContactNetwork;
use crate::stability::StabilitySystem;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
    SupportedConeT, ZeroConeT,
};
use serde::{Deserialize, Serialize};

/// A feasibility verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Feasibility {
    /// Clarabel found a force network in the cone.
    Feasible,
    /// Clarabel proved there is none (a certificate of primal infeasibility).
    Infeasible,
    /// Solved or infeasible to reduced accuracy only.
    Almost,
    /// Iteration or time limit, numerical error, insufficient progress.
    NumericalTrouble,
}

/// Parameters of the cone check.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConeParams {
    /// Clarabel's feasibility and gap tolerances (default 1e-8).
    pub tol: f64,
    /// Time limit per solve (s, default 20).
    pub time_limit: f64,
    /// Relative tolerance of the μ_min bisection, on hi/lo − 1 (default 0.01).
    pub mu_rel_tol: f64,
    /// Largest μ tried when looking for a feasible bracket (default 1e6).
    pub mu_max: f64,
    /// Smallest μ tried (default 1e-9).
    pub mu_min_floor: f64,
}

impl Default for ConeParams {
    fn default() -> Self {
        ConeParams {
            tol: 1e-8,
            time_limit: 20.0,
            mu_rel_tol: 0.01,
            mu_max: 1e6,
            mu_min_floor: 1e-9,
        }
    }
}

impl ConeParams {
    /// Check the ranges.
    pub fn validate(&self) -> crate::error::Result<()> {
        use crate::error::{in_range, in_range_open};
        in_range_open("cone-tol", self.tol, 0.0, 1e-2)?;
        in_range_open("cone-time-limit", self.time_limit, 0.0, 1e6)?;
        in_range_open("mu-rel-tol", self.mu_rel_tol, 0.0, 1.0)?;
        in_range_open("mu-min-floor", self.mu_min_floor, 0.0, 1.0)?;
        in_range("mu-max", self.mu_max, 1.0, 1e12)
    }
}

/// The outcome of one cone check.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConeResult {
    /// `rigid` or `rigid+moments`: the model this verdict used.
    pub model: &'static str,
    pub mu: f64,
    /// μ_r of the rolling cone (model `rigid+moments`).
    pub mu_roll: Option<f64>,
    /// max |M| / (μ_r R_eff f_n) of the network found.
    pub max_rolling_mobilization: Option<f64>,
    pub feasible: Feasibility,
    /// Clarabel's own status.
    pub status: String,
    /// max |f_t| / (μ f_n) over contacts with f_n > 0, of the solution found.
    pub max_mobilization: Option<f64>,
    /// Contacts with mobilization above 1 − 1e-6 (at the cone's edge).
    pub at_cone_edge: Option<usize>,
    pub iterations: u32,
    pub time_s: f64,
    /// The forces found (N).
    #[serde(skip)]
    pub f_n: Option<Vec<f64>>,
    #[serde(skip)]
    pub f_t: Option<Vec<f64>>,
}

fn verdict(s: SolverStatus) -> Feasibility {
    match s {
        SolverStatus::Solved => Feasibility::Feasible,
        SolverStatus::PrimalInfeasible => Feasibility::Infeasible,
        SolverStatus::AlmostSolved | SolverStatus::AlmostPrimalInfeasible => Feasibility::Almost,
        _ => Feasibility::NumericalTrouble,
    }
}

fn csc(m: usize, n: usize, e: &[(usize, usize, f64)]) -> CscMatrix<f64> {
    let (mut i, mut j, mut v) = (
        Vec::with_capacity(e.len()),
        Vec::with_capacity(e.len()),
        Vec::with_capacity(e.len()),
    );
    for &(r, c, x) in e {
        i.push(r);
        j.push(c);
        v.push(x);
    }
    CscMatrix::new_from_triplets(m, n, i, j, v)
}

/// Check the cone at `mu`. With `fixed_ft`, the tangential forces are given (the loop solve's)
/// and only f_n is free.
pub fn check(
    net: &ContactNetwork,
    sys: &StabilitySystem,
    mu: f64,
    fixed_ft: Option<&[f64]>,
    p: &ConeParams,
) -> ConeResult {
    check_model(net, sys, mu, None, fixed_ft, p)
}

/// The cone check with rolling resistance: `mu_roll = Some(μ_r)` adds a moment M per contact to
/// the torque balance (A₃ f_t + C M = 0) and the cone |M| ≤ μ_r R_eff f_n (model
/// `rigid+moments`); `None` (or μ_r = 0, which forces M = 0) is the rigid model.
pub fn check_model(
    net: &ContactNetwork,
    sys: &StabilitySystem,
    mu: f64,
    mu_roll: Option<f64>,
    fixed_ft: Option<&[f64]>,
    p: &ConeParams,
) -> ConeResult {
    let t0 = std::time::Instant::now();
    let (g, k) = (net.g, net.k());
    // Scale: forces in units of the mean weight, moments in mean weight × mean radius.
    let scale = (sys.w.iter().map(|v| v.abs()).sum::<f64>() / g as f64).max(f64::MIN_POSITIVE);
    let rbar = sys.radius.iter().sum::<f64>() / g.max(1) as f64;
    let moments = mu_roll.filter(|&m| m > 0.0 && fixed_ft.is_none());
    let nvar = if fixed_ft.is_some() {
        k
    } else if moments.is_some() {
        3 * k
    } else {
        2 * k
    };
    let mut a: Vec<(usize, usize, f64)> = Vec::new();
    let mut b: Vec<f64> = Vec::new();
    // Force balance rows (zero cone).
    let mut rhs: Vec<f64> = sys.w.iter().map(|v| v / scale).collect();
    for &(r, c, v) in &sys.a1.entries {
        a.push((r as usize, c as usize, v));
    }
    match fixed_ft {
        Some(ft) => {
            for &(r, c, v) in &sys.a2.entries {
                rhs[r as usize] -= v * ft[c as usize] / scale;
            }
        }
        None => {
            for &(r, c, v) in &sys.a2.entries {
                a.push((r as usize, k + c as usize, v));
            }
        }
    }
    b.extend(rhs);
    let mut row = 2 * g;
    if fixed_ft.is_none() {
        // Torque rows: incidence (A₃ divided by the radii).
        for (c, con) in net.contacts.iter().enumerate() {
            for v in [con.a, con.b] {
                if v != net.wall() {
                    a.push((row + v as usize, k + c, 1.0));
                }
            }
            if moments.is_some() {
                // + M on a, − M on b, divided by the grain's radius (scaled: r̄ / r_i).
                a.push((
                    row + con.a as usize,
                    2 * k + c,
                    rbar / sys.radius[con.a as usize],
                ));
                if con.b != net.wall() {
                    a.push((
                        row + con.b as usize,
                        2 * k + c,
                        -rbar / sys.radius[con.b as usize],
                    ));
                }
            }
        }
        b.extend(std::iter::repeat_n(0.0, g));
        row += g;
    }
    let n_zero = row;
    // Inequalities: s = b − A x ≥ 0.
    for c in 0..k {
        match fixed_ft {
            Some(ft) => {
                // f_n ≥ |f_t| / μ  ⇔  −f_n + s = −|f_t|/μ
                a.push((row, c, -1.0));
                b.push(-(ft[c].abs() / scale) / mu);
                row += 1;
            }
            None => {
                // μ f_n ≥ f_t and μ f_n ≥ −f_t (together they imply f_n ≥ 0).
                a.push((row, c, -mu));
                a.push((row, k + c, 1.0));
                b.push(0.0);
                a.push((row + 1, c, -mu));
                a.push((row + 1, k + c, -1.0));
                b.push(0.0);
                row += 2;
                if let Some(mr) = moments {
                    // |M| ≤ μ_r R_eff f_n, scaled: |M_s| r̄ ≤ μ_r R_eff f_n,s.
                    let lever = mr * sys.r_eff[c] / rbar;
                    a.push((row, c, -lever));
                    a.push((row, 2 * k + c, 1.0));
                    b.push(0.0);
                    a.push((row + 1, c, -lever));
                    a.push((row + 1, 2 * k + c, -1.0));
                    b.push(0.0);
                    row += 2;
                }
            }
        }
    }
    let n_ineq = row - n_zero;
    let amat = csc(row, nvar, &a);
    // Objective ½ ‖f‖²: the smallest force network in the cone (unique, and inside the cone
    // wherever it can be, so its mobilization means something; an LP vertex sits on edges).
    let pmat = csc(
        nvar,
        nvar,
        &(0..nvar).map(|i| (i, i, 1.0)).collect::<Vec<_>>(),
    );
    let q = vec![0.0; nvar];
    let cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(n_zero), NonnegativeConeT(n_ineq)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .time_limit(p.time_limit)
        .tol_feas(p.tol)
        .tol_gap_abs(p.tol)
        .tol_gap_rel(p.tol)
        .build()
        .expect("valid Clarabel settings");
    let Ok(mut solver) = DefaultSolver::new(&pmat, &q, &amat, &b, &cones, settings) else {
        return ConeResult {
            model: if moments.is_some() {
                "rigid+moments"
            } else {
                "rigid"
            },
            mu_roll: moments,
            max_rolling_mobilization: None,
            mu,
            feasible: Feasibility::NumericalTrouble,
            status: "SetupError".into(),
            max_mobilization: None,
            at_cone_edge: None,
            iterations: 0,
            time_s: t0.elapsed().as_secs_f64(),
            f_n: None,
            f_t: None,
        };
    };
    solver.solve();
    let sol = &solver.solution;
    let feasible = verdict(sol.status);
    let m_out: Option<Vec<f64>> =
        moments.map(|_| sol.x[2 * k..].iter().map(|v| v * scale * rbar).collect());
    let (f_n, f_t): (Vec<f64>, Vec<f64>) = match fixed_ft {
        Some(ft) => (sol.x[..k].iter().map(|v| v * scale).collect(), ft.to_vec()),
        None => (
            sol.x[..k].iter().map(|v| v * scale).collect(),
            sol.x[k..].iter().map(|v| v * scale).collect(),
        ),
    };
    let (mob, edge) = if matches!(feasible, Feasibility::Feasible | Feasibility::Almost) {
        let fmax = f_n.iter().fold(0.0f64, |a, &b| a.max(b));
        let mobs: Vec<f64> = f_n
            .iter()
            .zip(&f_t)
            // Contacts carrying less than 1e-6 of the largest force are at the solver's tolerance.
            .filter(|(n, _)| **n > 1e-6 * fmax)
            .map(|(n, t)| t.abs() / (mu * n))
            .collect();
        (
            Some(mobs.iter().fold(0.0f64, |a, &b| a.max(b))),
            Some(mobs.iter().filter(|&&m| m > 1.0 - 1e-6).count()),
        )
    } else {
        (None, None)
    };
    let ok = matches!(feasible, Feasibility::Feasible | Feasibility::Almost);
    let rolling_mobilization = match (&m_out, moments) {
        (Some(m), Some(mr)) if ok => {
            let fmax = f_n.iter().fold(0.0f64, |a, &b| a.max(b));
            Some(
                (0..k)
                    .filter(|&c| f_n[c] > 1e-6 * fmax)
                    .map(|c| m[c].abs() / (mr * sys.r_eff[c] * f_n[c]))
                    .fold(0.0f64, f64::max),
            )
        }
        _ => None,
    };
    ConeResult {
        model: if moments.is_some() {
            "rigid+moments"
        } else {
            "rigid"
        },
        mu_roll: moments,
        max_rolling_mobilization: rolling_mobilization,
        mu,
        feasible,
        status: format!("{:?}", sol.status),
        max_mobilization: mob,
        at_cone_edge: edge,
        iterations: sol.iterations,
        time_s: t0.elapsed().as_secs_f64(),
        f_n: ok.then_some(f_n),
        f_t: ok.then_some(f_t),
    }
}

/// The smallest μ at which the packing can stand, by bisection on log μ.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MuMin {
    /// Upper end of the final bracket: feasible here.
    pub mu_min: Option<f64>,
    /// Lower end: infeasible here (`None`: feasible down to the floor).
    pub infeasible_below: Option<f64>,
    /// The stated tolerance on hi/lo − 1.
    pub rel_tol: f64,
    pub solves: usize,
    /// Why the search stopped early, if it did (a numerical-trouble status, no feasible μ).
    pub note: Option<String>,
    pub time_s: f64,
}

/// Bisection for μ_min: feasible for μ ≥ μ_min (the feasible set grows with μ).
pub fn mu_min(net: &ContactNetwork, sys: &StabilitySystem, p: &ConeParams) -> MuMin {
    bisect(|mu| check(net, sys, mu, None, p).feasible, p)
}

/// The smallest μ at a given μ_r (model `rigid+moments`).
pub fn mu_min_rolling(
    net: &ContactNetwork,
    sys: &StabilitySystem,
    mu_roll: f64,
    p: &ConeParams,
) -> MuMin {
    bisect(
        |mu| check_model(net, sys, mu, Some(mu_roll), None, p).feasible,
        p,
    )
}

/// The smallest μ_r at a given μ (model `rigid+moments`). μ_r = 0 is the rigid model.
pub fn mu_roll_min(net: &ContactNetwork, sys: &StabilitySystem, mu: f64, p: &ConeParams) -> MuMin {
    bisect(
        |mr| check_model(net, sys, mu, Some(mr), None, p).feasible,
        p,
    )
}

/// Bisection on log x for the smallest x with `feasible(x)` (monotone in x).
fn bisect(feasible: impl Fn(f64) -> Feasibility, p: &ConeParams) -> MuMin {
    let t0 = std::time::Instant::now();
    let mut solves = 0;
    let at = |mu: f64, solves: &mut usize| {
        *solves += 1;
        feasible(mu)
    };
    let done = |mu_min, below, solves, note: Option<String>| MuMin {
        mu_min,
        infeasible_below: below,
        rel_tol: p.mu_rel_tol,
        solves,
        note,
        time_s: t0.elapsed().as_secs_f64(),
    };
    // Bracket by decades from μ = 1.
    let (mut lo, mut hi);
    match at(1.0, &mut solves) {
        Feasibility::Feasible => {
            hi = 1.0;
            lo = 0.1;
            loop {
                if lo < p.mu_min_floor {
                    return done(
                        Some(hi),
                        None,
                        solves,
                        Some(format!("feasible down to μ = {}", p.mu_min_floor)),
                    );
                }
                match at(lo, &mut solves) {
                    Feasibility::Feasible => {
                        hi = lo;
                        lo /= 10.0;
                    }
                    Feasibility::Infeasible => break,
                    f => return done(Some(hi), None, solves, Some(format!("{f:?} at μ = {lo}"))),
                }
            }
        }
        Feasibility::Infeasible => {
            lo = 1.0;
            hi = 10.0;
            loop {
                if hi > p.mu_max {
                    return done(
                        None,
                        Some(lo),
                        solves,
                        Some(format!("infeasible up to μ = {}", p.mu_max)),
                    );
                }
                match at(hi, &mut solves) {
                    Feasibility::Infeasible => {
                        lo = hi;
                        hi *= 10.0;
                    }
                    Feasibility::Feasible => break,
                    f => return done(None, Some(lo), solves, Some(format!("{f:?} at μ = {hi}"))),
                }
            }
        }
        f => return done(None, None, solves, Some(format!("{f:?} at μ = 1"))),
    }
    while hi / lo - 1.0 > p.mu_rel_tol {
        let mid = (lo * hi).sqrt();
        match at(mid, &mut solves) {
            Feasibility::Feasible => hi = mid,
            Feasibility::Infeasible => lo = mid,
            f => {
                return done(
                    Some(hi),
                    Some(lo),
                    solves,
                    Some(format!("{f:?} at μ = {mid}")),
                )
            }
        }
    }
    done(Some(hi), Some(lo), solves, None)
}
