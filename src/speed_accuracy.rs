//! The speed-against-accuracy sweep of `hyperstat bench`: every solver of the tangential loop
//! system on rolling depositions of growing size, each solve timed and its error measured.
//!
//! Packings are rolling depositions ([`generate::deposition`], square boxes, radii
//! U[0.1, 0.15] mm, seed 7); the right-hand side is random loop sums in [−1, 1] N (seed 11,
//! [`loop_sum_system`]), so that the exact rational solution is the reference wherever it is
//! computed ([`SolveParams::exact_max`] unknowns at most). Each size runs the exact solve, sparse
//! LU, dense LU and dense QR (a method that declines its size is left out), and Clarabel at the
//! tolerances 10⁻⁴, 10⁻⁸ and 10⁻¹² up to [`CLARABEL_MAX_UNKNOWNS`]. The error is
//! max |x − x_exact| / max |x_exact| where the exact solution exists, else the solve's relative
//! residual ([`error_of`], which says which). Time: the sum of the solves, dominated by the
//! exact elimination at its largest size and by the dense methods beyond it.

use crate::draw::chart::{loglog, Series, PALETTE};
use crate::failure_table::{error_of, loop_sum_system, network, ErrorKind, Verdict};
use crate::scene::generate;
use crate::solve::linear;
use crate::solve::{Method, Solution, SolveParams, SolveStatus};
use serde::Serialize;

/// Clarabel is run on systems of at most this many unknowns (past it one solve takes minutes).
pub const CLARABEL_MAX_UNKNOWNS: usize = 70_000;

/// The packing sizes of the quick sweep (`bench --quick`, under two minutes).
pub const QUICK_SIZES: [usize; 5] = [10, 30, 100, 300, 1000];

/// The packing sizes of the full sweep.
pub const FULL_SIZES: [usize; 9] = [10, 30, 100, 300, 1000, 3000, 10_000, 30_000, 100_000];

/// One solve of the sweep: a row of `speed_accuracy.csv`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpeedRow {
    /// The method (`exact`, `sparse-lu`, …, `clarabel-1e-8`).
    pub method: String,
    /// Grains of the packing.
    pub grains: usize,
    /// Unknowns of the system (its contacts).
    pub unknowns: usize,
    /// Wall time of the solve in seconds.
    pub time_s: f64,
    /// The error measure (`None` when the solve gave no solution).
    pub error: Option<f64>,
    /// What the error was measured against.
    #[serde(rename = "error_kind")]
    pub kind: ErrorKind,
    /// The solve's status.
    pub status: Verdict,
}

/// A row of one solve.
fn row(
    method: String,
    grains: usize,
    unknowns: usize,
    s: &Solution,
    exact: Option<&[f64]>,
) -> SpeedRow {
    let (error, kind) = error_of(s, exact);
    SpeedRow {
        method,
        grains,
        unknowns,
        time_s: s.time_s,
        error,
        kind,
        status: Verdict::Solve(s.status),
    }
}

/// The solves of one packing size (module docs).
pub fn sweep_size(n: usize, p: &SolveParams) -> Vec<SpeedRow> {
    let pk = generate::deposition(&generate::DepositionParams::square(n, 7));
    let net = network(&pk);
    let sys = loop_sum_system(&pk, &net, 11, 0.0);
    let exact = linear::solve(&sys, Method::Exact, p);
    let xe = exact.x.clone();
    let mut rows = Vec::new();
    for s in [
        exact,
        linear::solve(&sys, Method::SparseLu, p),
        linear::solve(&sys, Method::DenseLu, p),
        linear::solve(&sys, Method::DenseQr, p),
    ] {
        if s.status == SolveStatus::Skipped {
            continue;
        }
        rows.push(row(s.method.name().into(), n, sys.n, &s, xe.as_deref()));
    }
    if sys.n <= CLARABEL_MAX_UNKNOWNS {
        for tol in [1e-4, 1e-8, 1e-12] {
            let s = linear::clarabel(&sys, tol, p);
            rows.push(row(
                format!("clarabel-{tol:e}"),
                n,
                sys.n,
                &s,
                xe.as_deref(),
            ));
        }
    }
    rows
}

/// The sweep over `sizes`, `done(n, unknowns)` called after each size (progress).
pub fn sweep(
    sizes: &[usize],
    p: &SolveParams,
    mut done: impl FnMut(usize, usize),
) -> Vec<SpeedRow> {
    let mut rows = Vec::new();
    for &n in sizes {
        let these = sweep_size(n, p);
        done(n, these.first().map_or(0, |r| r.unknowns));
        rows.extend(these);
    }
    rows
}

/// The sweep's chart (SVG): one series a method, time against error on log axes. Exact errors
/// (0, or rounding) are drawn at 10⁻¹⁷ so that they show.
pub fn chart(rows: &[SpeedRow]) -> String {
    let mut names: Vec<String> = rows.iter().map(|r| r.method.clone()).collect();
    names.sort();
    names.dedup();
    let series: Vec<Series> = names
        .iter()
        .enumerate()
        .map(|(k, name)| Series {
            name: name.clone(),
            colour: PALETTE[k % PALETTE.len()],
            points: rows
                .iter()
                .filter(|r| &r.method == name)
                .filter_map(|r| r.error.map(|e| (r.time_s, e.max(1e-17))))
                .collect(),
        })
        .collect();
    loglog(
        "Tangential forces from loop sums: time against error",
        "wall time (s)",
        "max error / max |f_t| (vs exact; residual where no exact)",
        &series,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every method that ran on a small packing has one row, and the exact solve is its own
    /// reference (error 0 against itself); the chart draws a series for each method.
    #[test]
    fn each_method_has_one_row_and_exact_is_its_own_reference() {
        let rows = sweep_size(30, &SolveParams::default());
        let mut methods: Vec<&str> = rows.iter().map(|r| r.method.as_str()).collect();
        let n = methods.len();
        methods.sort_unstable();
        methods.dedup();
        assert_eq!(methods.len(), n, "one row a method: {methods:?}");
        let exact = rows
            .iter()
            .find(|r| r.method == "exact")
            .expect("exact ran");
        assert_eq!((exact.error, exact.kind), (Some(0.0), ErrorKind::VsExact));
        for r in &rows {
            assert_eq!(r.grains, 30);
            let e = r
                .error
                .expect("every method solves a small nonsingular system");
            assert!(e < 1e-3, "{}: error {e}", r.method);
        }
        let svg = chart(&rows);
        for m in &methods {
            assert!(svg.contains(m), "{m} missing from the chart");
        }
    }
}
