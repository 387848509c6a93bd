//! Measured forces (an experiment's photoelastic fit, a DEM's output): how far each grain is
//! from balance, and the nearest balanced network in the friction cone.
//!
//! **Residuals.** For grain v with the file's forces, the force residual is
//! |A₁ f_n + A₂ f_t − w|_v (the 2-vector of the net force plus its weight) and the torque
//! residual |A₃ f_t + C M|_v, both relative to the grain's load L_v = Σ_c |f_c| + |w_v| (the
//! torque divided by r_v L_v). A balanced network has zero residuals; photoelastic fits leave
//! some per cent (their force solver fits each grain's fringes, not the network's balance).
//! O(k).
//!
//! **The nearest balanced network.** min ‖f − f_meas‖² over (f_n, f_t) with A₁ f_n + A₂ f_t = w,
//! A₃ f_t = 0 and each contact in its cone, |f_t| ≤ μ f_n (μ = 0: f_t = 0; μ unknown: f_n ≥ 0
//! only): a convex quadratic program with one second-order cone per contact, solved by
//! Clarabel (Goulart & Chen, 2024). Moments are left out (the rigid model). The answer is
//! re-checked on what Clarabel returns (balance residual and cone violation relative to the
//! force scale, below [`RECHECK_TOL`]) before it is reported as `balanced`; Clarabel's
//! infeasibility certificate is reported as `infeasible` (no balanced network in the cone at
//! this μ), anything else as `numerical-trouble` with Clarabel's status.

use super::cone::ConeParams;
use crate::contact::ContactNetwork;
use crate::scene::Packing;
use crate::stability::{assemble, StabilitySystem};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT,
    SolverStatus, SupportedConeT, ZeroConeT,
};
use serde::Serialize;

/// Relative tolerance of the re-check of the nearest network.
pub const RECHECK_TOL: f64 = 1e-6;

/// Median, 90th percentile and maximum of a per-grain quantity, and the grain (file id) at the
/// maximum.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spread {
    /// Median over the grains.
    pub median: f64,
    /// 90th percentile over the grains.
    pub p90: f64,
    /// Maximum over the grains.
    pub max: f64,
    /// File id of the grain at the maximum.
    pub worst_grain: Option<i64>,
}

fn spread(v: &[f64], ids: &[i64]) -> Spread {
    let mut s: Vec<f64> = v.to_vec();
    s.sort_by(f64::total_cmp);
    let at = |q: f64| {
        if s.is_empty() {
            0.0
        } else {
            s[((s.len() - 1) as f64 * q).round() as usize]
        }
    };
    let worst = v
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(k, _)| ids[k]);
    Spread {
        median: at(0.5),
        p90: at(0.9),
        max: at(1.0),
        worst_grain: worst,
    }
}

/// The nearest balanced network's outcome.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum NearestStatus {
    /// Found and re-checked.
    Balanced,
    /// Clarabel's certificate: no balanced network in the cone at this μ.
    Infeasible,
    /// Not solved, or the re-check failed.
    NumericalTrouble,
}

/// The nearest balanced network in the cone.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Nearest {
    /// Whether a balanced network was found and re-checked.
    pub status: NearestStatus,
    /// Clarabel's own status.
    pub solver_status: super::ClarabelStatus,
    /// The cone used: μ (None: f_n ≥ 0 only).
    pub mu: Option<f64>,
    /// ‖f − f_meas‖ / ‖f_meas‖ over all contacts (both components).
    pub relative_distance: Option<f64>,
    /// The largest change of one contact's force, relative to the mean measured |f|.
    pub max_change: Option<f64>,
    /// Its re-check: largest balance residual and cone violation relative to the force scale.
    pub recheck_residual: Option<f64>,
    /// Contacts at the cone's edge (|f_t| ≥ (1 − 10⁻⁶) μ f_n) in it.
    pub at_cone_edge: Option<usize>,
    /// Clarabel's iterations.
    pub iterations: u32,
    /// Wall time of the solve (ms).
    pub time_ms: f64,
    /// The network itself (contact order), for output; not in the JSON.
    #[serde(skip)]
    pub f_n: Vec<f64>,
    /// The network's tangential forces (contact order), for output; not in the JSON.
    #[serde(skip)]
    pub f_t: Vec<f64>,
}

/// The `measured` section: the file's forces against balance.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Measured {
    /// What the residuals are, in words.
    pub note: &'static str,
    /// Grains with a contact.
    pub grains: usize,
    /// Per-grain force residual relative to its load.
    pub force_residual: Spread,
    /// Per-grain torque residual relative to r L.
    pub torque_residual: Spread,
    /// Grains whose force residual exceeds 10 % of their load.
    pub grains_over_10_percent: usize,
    /// The balanced network in the cone closest to the file's forces, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nearest: Option<Nearest>,
    /// Per network grain: the relative force and torque residuals (not in the JSON).
    #[serde(skip)]
    pub per_grain: Vec<[f64; 2]>,
}

/// The residuals of the file's forces, and (with `nearest`) the nearest balanced network at
/// `mu`. `None` when the input carries no forces. O(k), plus the solve.
pub fn measured(
    p: &Packing,
    net: &ContactNetwork,
    mu: Option<f64>,
    nearest: bool,
    params: &ConeParams,
) -> Option<Measured> {
    if !net.contacts.iter().any(|c| c.force.is_some()) {
        return None;
    }
    let (g, k) = (net.g, net.k());
    let sys = assemble(p, net);
    let force = |c: usize| net.contacts[c].force.unwrap_or_default();
    let f_n: Vec<f64> = (0..k).map(|c| force(c).f_n).collect();
    let f_t: Vec<f64> = (0..k).map(|c| force(c).f_t).collect();
    let mut net_force = vec![0.0; 2 * g];
    for t in [(&sys.a1, &f_n), (&sys.a2, &f_t)] {
        for &(r, c, v) in &t.0.entries {
            net_force[r as usize] += v * t.1[c as usize];
        }
    }
    let mut torque = vec![0.0; g];
    for &(r, c, v) in &sys.a3.entries {
        torque[r as usize] += v * f_t[c as usize];
    }
    let mut load = vec![0.0; g];
    for (c, con) in net.contacts.iter().enumerate() {
        let f = force(c);
        let m = f.f_n.hypot(f.f_t);
        torque[con.a as usize] += f.moment;
        load[con.a as usize] += m;
        if !net.is_body(con.b) {
            torque[con.b as usize] -= f.moment;
            load[con.b as usize] += m;
        }
    }
    let ids: Vec<i64> = net.grain.iter().map(|g| p.disks[g.idx()].id).collect();
    let mut per_grain = Vec::with_capacity(g);
    for v in 0..g {
        let w = sys.w[2 * v].hypot(sys.w[2 * v + 1]);
        let l = (load[v] + w).max(f64::MIN_POSITIVE);
        let rf = (net_force[2 * v] - sys.w[2 * v]).hypot(net_force[2 * v + 1] - sys.w[2 * v + 1]);
        per_grain.push([rf / l, torque[v].abs() / (sys.radius[v] * l)]);
    }
    let fr: Vec<f64> = per_grain.iter().map(|x| x[0]).collect();
    let tr: Vec<f64> = per_grain.iter().map(|x| x[1]).collect();
    Some(Measured {
        note: "per grain: |net force + weight| / load and |net torque| / (r load), load = Σ|f| + |w|, from the file's forces; `nearest`: the balanced network in the friction cone closest to them (least squares)",
        grains: g,
        force_residual: spread(&fr, &ids),
        torque_residual: spread(&tr, &ids),
        grains_over_10_percent: fr.iter().filter(|&&x| x > 0.1).count(),
        nearest: nearest.then(|| nearest_network(net, &sys, &f_n, &f_t, mu, params)),
        per_grain,
    })
}

fn csc(m: usize, n: usize, e: &[(usize, usize, f64)]) -> CscMatrix<f64> {
    let mut i = Vec::with_capacity(e.len());
    let mut j = Vec::with_capacity(e.len());
    let mut v = Vec::with_capacity(e.len());
    for &(r, c, x) in e {
        i.push(r);
        j.push(c);
        v.push(x);
    }
    CscMatrix::new_from_triplets(m, n, i, j, v)
}

/// min ½‖x − x_m‖² (x = (f_n, f_t) / s, s the mean measured |f|) subject to the balance and
/// the cones; see the module docs.
fn nearest_network(
    net: &ContactNetwork,
    sys: &StabilitySystem,
    f_n: &[f64],
    f_t: &[f64],
    mu: Option<f64>,
    params: &ConeParams,
) -> Nearest {
    let t0 = std::time::Instant::now();
    let (g, k) = (net.g, net.k());
    let s = ((0..k).map(|c| f_n[c].hypot(f_t[c])).sum::<f64>() / k.max(1) as f64)
        .max(f64::MIN_POSITIVE);
    let n = 2 * k;
    let (mut a, mut b) = balance_rows(sys, g, k, s);
    let row0 = 2 * g;
    let (rows, cones) = cone_rows(&mut a, &mut b, row0 + g, k, mu);
    let xm: Vec<f64> = f_n.iter().chain(f_t).map(|v| v / s).collect();
    let q: Vec<f64> = xm.iter().map(|v| -v).collect();
    let pmat = csc(n, n, &(0..n).map(|i| (i, i, 1.0)).collect::<Vec<_>>());
    let amat = csc(rows, n, &a);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .time_limit(params.time_limit)
        .max_iter(200)
        .build()
        .expect("valid Clarabel settings");
    let mut out = Nearest {
        status: NearestStatus::NumericalTrouble,
        solver_status: super::ClarabelStatus::SetupError,
        mu,
        relative_distance: None,
        max_change: None,
        recheck_residual: None,
        at_cone_edge: None,
        iterations: 0,
        time_ms: 0.0,
        f_n: vec![],
        f_t: vec![],
    };
    let Ok(mut solver) = DefaultSolver::new(&pmat, &q, &amat, &b, &cones, settings) else {
        out.time_ms = t0.elapsed().as_secs_f64() * 1e3;
        return out;
    };
    solver.solve();
    let sol = &solver.solution;
    out.solver_status = sol.status.into();
    out.iterations = sol.iterations;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = &sol.x;
            let worst = recheck(&a, &b, x, row0 + g, k, mu);
            out.recheck_residual = Some(worst);
            let d2: f64 = x.iter().zip(&xm).map(|(a, b)| (a - b) * (a - b)).sum();
            let m2: f64 = xm.iter().map(|v| v * v).sum();
            out.relative_distance = Some((d2 / m2.max(f64::MIN_POSITIVE)).sqrt());
            out.max_change = Some(
                (0..k)
                    .map(|c| (x[c] - xm[c]).hypot(x[k + c] - xm[k + c]))
                    .fold(0.0, f64::max),
            );
            if let Some(m) = mu.filter(|&m| m > 0.0) {
                out.at_cone_edge = Some(
                    (0..k)
                        .filter(|&c| x[c] > 0.0 && x[k + c].abs() >= (1.0 - 1e-6) * m * x[c])
                        .count(),
                );
            }
            out.status = if worst <= RECHECK_TOL.max(params.tol * 10.0) {
                NearestStatus::Balanced
            } else {
                NearestStatus::NumericalTrouble
            };
            out.f_n = x[..k].iter().map(|v| v * s).collect();
            out.f_t = x[k..].iter().map(|v| v * s).collect();
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            out.status = NearestStatus::Infeasible;
        }
        _ => {}
    }
    out.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    out
}

/// The balance rows (force rows, torque rows divided by the radius: the incidence) of the
/// unknowns (f_n, f_t) / `s`, and their right-hand side.
fn balance_rows(
    sys: &StabilitySystem,
    g: usize,
    k: usize,
    s: f64,
) -> (Vec<(usize, usize, f64)>, Vec<f64>) {
    let mut a: Vec<(usize, usize, f64)> = Vec::with_capacity(8 * k);
    let mut b: Vec<f64> = sys.w.iter().map(|w| w / s).collect();
    for &(r, c, v) in &sys.a1.entries {
        a.push((r as usize, c as usize, v));
    }
    for &(r, c, v) in &sys.a2.entries {
        a.push((r as usize, k + c as usize, v));
    }
    // Torque rows divided by the radius (the incidence).
    let row0 = 2 * g;
    for &(r, c, v) in &sys.a3.entries {
        a.push((
            row0 + r as usize,
            k + c as usize,
            v / sys.radius[r as usize],
        ));
    }
    b.extend(std::iter::repeat_n(0.0, g));
    (a, b)
}

/// The cone rows after the `rows` balance rows: f_t = 0 and f_n ≥ 0 at μ = 0, the Coulomb
/// cones at μ > 0, f_n ≥ 0 without μ; returns the rows in all and the cones.
fn cone_rows(
    a: &mut Vec<(usize, usize, f64)>,
    b: &mut Vec<f64>,
    mut rows: usize,
    k: usize,
    mu: Option<f64>,
) -> (usize, Vec<SupportedConeT<f64>>) {
    let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
    // f_n ≥ 0: −f_n + s = 0 with s in the nonnegative cone, k rows from `rows`.
    let nonnegative_fn = |a: &mut Vec<(usize, usize, f64)>, b: &mut Vec<f64>, rows: usize| {
        a.extend((0..k).map(|c| (rows + c, c, -1.0)));
        b.extend(std::iter::repeat_n(0.0, k));
        rows + k
    };
    match mu {
        Some(0.0) => {
            // f_t = 0, f_n ≥ 0.
            for c in 0..k {
                a.push((rows + c, k + c, 1.0));
            }
            b.extend(std::iter::repeat_n(0.0, k));
            rows += k;
            cones.push(ZeroConeT(rows));
            rows = nonnegative_fn(a, b, rows);
            cones.push(NonnegativeConeT(k));
        }
        Some(m) => {
            cones.push(ZeroConeT(rows));
            for c in 0..k {
                a.push((rows, c, -m));
                a.push((rows + 1, k + c, -1.0));
                b.extend([0.0, 0.0]);
                rows += 2;
                cones.push(SecondOrderConeT(2));
            }
        }
        None => {
            cones.push(ZeroConeT(rows));
            rows = nonnegative_fn(a, b, rows);
            cones.push(NonnegativeConeT(k));
        }
    }
    (rows, cones)
}

/// The largest violation of the first `balance` rows and of the cones by the solution `x`,
/// relative to the unit force scale.
fn recheck(
    a: &[(usize, usize, f64)],
    b: &[f64],
    x: &[f64],
    balance: usize,
    k: usize,
    mu: Option<f64>,
) -> f64 {
    let mut res = vec![0.0; balance];
    for &(r, c, v) in a.iter().filter(|e| e.0 < balance) {
        res[r] += v * x[c];
    }
    let mut worst = res
        .iter()
        .zip(b)
        .map(|(r, b)| (r - b).abs())
        .fold(0.0f64, f64::max);
    for c in 0..k {
        let (xn, xt) = (x[c], x[k + c]);
        let viol = match mu {
            Some(0.0) => xt.abs().max(-xn),
            Some(m) => xt.abs() - m * xn,
            None => -xn,
        };
        worst = worst.max(viol);
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{self, ContactParams};

    fn triangle_on_floor(f_t_top: f64) -> (Packing, ContactNetwork) {
        // Three disks: two on the floor, one on them, with the balanced network of the cone
        // check at μ = 0.5, or with a tangential force added on the grain contacts (a torque
        // left over).
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/triangle.json");
        let p = crate::scene::load(&path, None, &Default::default())
            .unwrap()
            .0;
        let params = ContactParams::default();
        let c = contact::detect(&p, &params).unwrap();
        let mut net = ContactNetwork::build(&p, &c, &params);
        let sys = assemble(&p, &net);
        let cone = crate::solve::cone::check(&net, &sys, 0.5, None, &ConeParams::default());
        let f_n = cone.f_n.expect("the triangle stands at μ = 0.5");
        let f_t0 = cone.f_t.expect("with its tangential forces");
        let bodies: Vec<bool> = net.contacts.iter().map(|c| net.is_body(c.b)).collect();
        for (k, con) in net.contacts.iter_mut().enumerate() {
            con.force = Some(crate::scene::ContactForce {
                f_n: f_n[k],
                f_t: f_t0[k] + if bodies[k] { 0.0 } else { f_t_top },
                moment: 0.0,
            });
        }
        (p, net)
    }

    /// A balanced network has zero residuals and is its own nearest balanced network; an added
    /// tangential force leaves a torque residual that the nearest network removes.
    #[test]
    fn a_balanced_network_is_its_own_nearest_and_an_unbalanced_one_is_moved() {
        let (p, net) = triangle_on_floor(0.0);
        let m = measured(&p, &net, Some(0.5), true, &ConeParams::default()).unwrap();
        assert!(m.force_residual.max < 1e-12, "{:?}", m.force_residual);
        assert!(m.torque_residual.max < 1e-12);
        let n = m.nearest.unwrap();
        assert_eq!(n.status, NearestStatus::Balanced);
        // (Interior-point accuracy near the cone's apex: one contact carries almost nothing.)
        assert!(n.relative_distance.unwrap() < 1e-3, "{n:?}");
        let (p, net) = triangle_on_floor(5e-3);
        let m = measured(&p, &net, Some(0.5), true, &ConeParams::default()).unwrap();
        assert!(m.torque_residual.max > 1e-3, "{:?}", m.torque_residual);
        let n = m.nearest.unwrap();
        assert_eq!(n.status, NearestStatus::Balanced);
        assert!(n.relative_distance.unwrap() > 1e-2, "{n:?}");
        // The pile needs friction (its base grains would slide apart): at μ = 0 no balanced
        // network exists, and Clarabel's certificate says so.
        let m0 = measured(&p, &net, Some(0.0), true, &ConeParams::default()).unwrap();
        assert_eq!(m0.nearest.unwrap().status, NearestStatus::Infeasible);
    }
}
