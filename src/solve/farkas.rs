//! The exact check of an infeasibility (Farkas) certificate of the cone problem.
//!
//! The primal problem (see [`super::cone`]) is A x + s = b, s ∈ {0}^{n₀} × ℝ₊^m, in the
//! unknowns x = (f_n, s, q) scaled to the mean weight. By Farkas' lemma it has no solution iff
//! there is a *virtual motion* u of the grains (a multiplier of the n₀ balance rows) with
//! bᵀu < 0 that every contact admits: with a_c, b_c, d_c the virtual work of u on contact c's
//! f_n, s and q columns (the columns of Aᵀu), a_c ≥ w₀ |b_c| + w₁ |d_c| (w the cone's widths;
//! a_c ≥ 0 without friction). [`exact_check`] decides that in rational arithmetic on the
//! problem's doubles (each read as the rational it is), so a certificate it accepts proves
//! the infeasibility of the posed problem, with no rounding. O(nnz(A)) products of 53-bit
//! rationals.
//!
//! Reference: the certificate of infeasibility, e.g. Boyd & Vandenberghe, *Convex
//! Optimization* (2004), §5.8.

use num_rational::BigRational;
use num_traits::{Signed, Zero};

/// The cone problem's data, as [`super::cone`] poses it.
pub(crate) struct Posed<'a> {
    /// Triplets of A (rows below `n_zero` are the balances).
    pub a: &'a [(usize, usize, f64)],
    pub b: &'a [f64],
    pub n_zero: usize,
    pub nvar: usize,
    pub k: usize,
    pub width: [f64; 2],
}

/// Whether u is an exact certificate: bᵀu < 0 and a_c ≥ Σ_j w_j |col_{j,c}| at every contact,
/// in rational arithmetic on the doubles of A, b, w and u.
pub(crate) fn exact_check(p: &Posed, u: &[f64]) -> bool {
    let q = |v: f64| BigRational::from_float(v);
    let (k, n0) = (p.k, p.n_zero);
    if u.len() != n0 || u.iter().any(|v| !v.is_finite()) {
        return false;
    }
    let uq: Vec<BigRational> = u.iter().map(|&v| q(v).expect("finite")).collect();
    let mut bz = BigRational::zero();
    for (bv, ur) in p.b[..n0].iter().zip(&uq) {
        if *bv != 0.0 {
            bz += q(*bv).expect("finite data") * ur;
        }
    }
    if !bz.is_negative() {
        return false;
    }
    let mut atu: Vec<BigRational> = vec![BigRational::zero(); p.nvar];
    for &(r, c, v) in p.a {
        if r < n0 && v != 0.0 {
            atu[c] += q(v).expect("finite data") * &uq[r];
        }
    }
    let blocks = p.nvar / k;
    (0..k).all(|c| {
        let mut side = BigRational::zero();
        for j in 0..blocks - 1 {
            side += q(p.width[j]).expect("finite width") * atu[(j + 1) * k + c].abs();
        }
        atu[c] >= side
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One grain on a frictionless floor whose weight pushes it down (balance f_n = −1, no
    /// solution with f_n ≥ 0): lifting it (u = 1) is an exact certificate, pushing it (u = −1)
    /// is not; with the balance f_n = +1 (feasible) lifting is no certificate either.
    #[test]
    fn a_lifting_motion_proves_infeasibility_exactly() {
        let a = [(0, 0, 1.0), (1, 0, -1.0)];
        let infeasible = Posed {
            a: &a,
            b: &[-1.0, 0.0],
            n_zero: 1,
            nvar: 1,
            k: 1,
            width: [0.0; 2],
        };
        assert!(exact_check(&infeasible, &[1.0]));
        assert!(!exact_check(&infeasible, &[-1.0]));
        let feasible = Posed {
            b: &[1.0, 0.0],
            ..infeasible
        };
        assert!(!exact_check(&feasible, &[1.0]));
    }

    /// With friction the slip must be paid for: a contact whose f_n column gets work 1 and
    /// whose s column gets work 0.5 is admitted at width 1 (1 ≥ 0.5), not at width 3
    /// (1 < 1.5) — decided exactly, one ulp either way.
    #[test]
    fn the_exact_check_weighs_slip_against_the_cone_width() {
        let a = [(0, 0, 1.0), (0, 1, 0.5)];
        let at = |w: f64| Posed {
            a: &a,
            b: &[-1.0],
            n_zero: 1,
            nvar: 2,
            k: 1,
            width: [w, 0.0],
        };
        assert!(exact_check(&at(1.0), &[1.0]));
        assert!(exact_check(&at(2.0), &[1.0]));
        assert!(!exact_check(
            &at(f64::from_bits(2.0f64.to_bits() + 1)),
            &[1.0]
        ));
        assert!(!exact_check(&at(3.0), &[1.0]));
    }
}
