//! The exact solution operator of a ring's lesson: what the static copy applies to typed loads.
//!
//! The answers of `ring?g=G&loads=E0,…[&beta=B]` ([`super::ring`], [`Lesson::with_loads`]) are
//! linear in the loads e and the chosen β: with x = (e₀ … e_(G−1)) (no β) or x = (e₀ … e_(G−1), β)
//! (an even ring with β chosen), the outputs y = (f₀ … f_(G−1), α, β) are y = M x for a rational
//! matrix M of G + 2 rows, and the condition Σ (−1)ⁿ e_n and ½ Σ e_n are rows c and h. So the
//! static lesson (`hyperstat lesson`), which cannot run the library in the browser, exports M, c
//! and h for every G of the page (`ring_operator?g=G` in `data.js`) and its script multiplies
//! them with the typed rationals in exact fraction arithmetic; the server solves each request.
//!
//! M is not written down by hand: its columns are answers of [`Lesson::with_loads`] (which
//! calls [`crate::exact::ring::solve_ring`]) for a basis of the loads, exactly.
//! - Odd G: column k is the answer for the unit load u_k (the unique solution, f = S e).
//! - Even G: only balanced loads (c · e = 0) have a solution, so the basis is that of the
//!   balanced loads, b_k = u_k + (−1)^k u_(G−1) for k < G − 1; column k is the answer for b_k
//!   and column G − 1 is zero (on balanced loads e = Σ_(k<G−1) e_k b_k: e_(G−1) is fixed by the
//!   others). Without β that is the particular solution with f_(G−1) = 0 (f = P e); with β,
//!   columns 0 … G − 1 are the answers for b_k at β = 0 and column G the answer for e = 0 at β = 1
//!   (f = P′ e + β v / G, v = (+1, −1, …) the null vector).
//!
//! Cost: G + 1 exact ring solves of O(G) each, O(G²) numbers (G ≤ 16 on the page).

use crate::exact::lesson::{rational_string, Lesson};
use num_rational::BigRational;
use num_traits::{One, Zero};
use serde_json::{json, Value};

/// The linear maps of one ring's lesson (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct RingOperator {
    /// Grains in the ring.
    pub g: usize,
    /// The condition row c: c · e = Σ (−1)ⁿ e_n (an even ring is solvable iff it is 0).
    pub condition: Vec<BigRational>,
    /// The row h: h · e = ½ Σ e_n.
    pub half_sum: Vec<BigRational>,
    /// Without β: G + 2 rows (f₀ … f_(G−1), α, β) of G columns (the loads).
    pub plain: Vec<Vec<BigRational>>,
    /// An even ring with β chosen: G + 2 rows of G + 1 columns (the loads, then β). `None` for
    /// odd G (its loads fix β).
    pub with_beta: Option<Vec<Vec<BigRational>>>,
}

/// The outputs of one answer, (f₀ … f_(G−1), α, β); `None` when it has no solution.
fn outputs(l: &Lesson) -> Option<Vec<BigRational>> {
    l.solvable.then(|| {
        let mut y = l.f_t.clone();
        y.push(l.alpha.clone());
        y.push(l.beta.clone());
        y
    })
}

/// The matrix whose columns are `cols` (each G + 2 outputs).
fn from_columns(cols: &[Vec<BigRational>]) -> Vec<Vec<BigRational>> {
    let rows = cols.first().map_or(0, Vec::len);
    (0..rows)
        .map(|i| cols.iter().map(|c| c[i].clone()).collect())
        .collect()
}

fn unit(g: usize, k: usize) -> Vec<BigRational> {
    let mut e = vec![BigRational::zero(); g];
    e[k] = BigRational::one();
    e
}

/// Σ_j row_j x_j, exactly.
fn dot(row: &[BigRational], x: &[BigRational]) -> BigRational {
    row.iter()
        .zip(x)
        .fold(BigRational::zero(), |acc, (a, b)| acc + a * b)
}

impl RingOperator {
    /// The operator of a ring of `g` grains (2 ≤ g ≤ [`crate::exact::lesson::MAX_G`]), from
    /// G + 1 exact solves of the library.
    pub fn new(g: usize) -> crate::Result<RingOperator> {
        let answer = |e: Vec<BigRational>, beta: Option<BigRational>| -> crate::Result<_> {
            let l = Lesson::with_loads(e, beta)?;
            Ok(outputs(&l).expect("a balanced load is solvable"))
        };
        let units = (0..g)
            .map(|k| Lesson::with_loads(unit(g, k), None))
            .collect::<crate::Result<Vec<_>>>()?;
        let condition = units
            .iter()
            .map(|l| l.alternating_sum_of_loads.clone())
            .collect();
        let half_sum = units.iter().map(|l| l.half_sum_of_loads.clone()).collect();
        if g % 2 == 1 {
            let cols: Vec<_> = units
                .iter()
                .map(|l| outputs(l).expect("an odd ring is always solvable"))
                .collect();
            return Ok(RingOperator {
                g,
                condition,
                half_sum,
                plain: from_columns(&cols),
                with_beta: None,
            });
        }
        // The balanced basis b_k = u_k + (−1)^k u_(G−1), k < G − 1.
        let balanced = |k: usize| {
            let mut e = unit(g, k);
            e[g - 1] = BigRational::from_integer(if k % 2 == 0 { 1 } else { -1 }.into());
            e
        };
        let zero = vec![BigRational::zero(); g + 2];
        let mut plain = Vec::with_capacity(g);
        let mut fixed = Vec::with_capacity(g + 1);
        for k in 0..g - 1 {
            plain.push(answer(balanced(k), None)?);
            fixed.push(answer(balanced(k), Some(BigRational::zero()))?);
        }
        plain.push(zero.clone());
        fixed.push(zero);
        fixed.push(answer(
            vec![BigRational::zero(); g],
            Some(BigRational::one()),
        )?);
        Ok(RingOperator {
            g,
            condition,
            half_sum,
            plain: from_columns(&plain),
            with_beta: Some(from_columns(&fixed)),
        })
    }

    /// Apply the operator to loads `e` (G of them) and an optional β: the condition's value,
    /// ½ Σ e, and the outputs (f₀ … f_(G−1), α, β) when there is a solution. A β for an odd
    /// ring is ignored here (the library refuses it; so does the page's script).
    pub fn apply(
        &self,
        e: &[BigRational],
        beta: Option<&BigRational>,
    ) -> (BigRational, BigRational, Option<Vec<BigRational>>) {
        let c = dot(&self.condition, e);
        let h = dot(&self.half_sum, e);
        if self.g % 2 == 0 && !c.is_zero() {
            return (c, h, None);
        }
        let y = match (beta, &self.with_beta) {
            (Some(b), Some(m)) => {
                let mut x = e.to_vec();
                x.push(b.clone());
                m.iter().map(|row| dot(row, &x)).collect()
            }
            _ => self.plain.iter().map(|row| dot(row, e)).collect(),
        };
        (c, h, Some(y))
    }

    /// The `ring_operator?g=G` answer: rationals as strings (`p` or `p/q`), rows as arrays.
    pub fn to_json(&self) -> Value {
        let row = |r: &[BigRational]| r.iter().map(rational_string).collect::<Vec<_>>();
        let mat = |m: &[Vec<BigRational>]| m.iter().map(|r| row(r)).collect::<Vec<_>>();
        json!({
            "g": self.g,
            "parity": if self.g % 2 == 0 { "even" } else { "odd" },
            "statement": "y = M x with y = (f_0 … f_(G−1), α, β); x = (e_0 … e_(G−1)) for `plain`, \
                (e_0 … e_(G−1), β) for `with_beta` (even G, β chosen); Σ (−1)ⁿ e_n = condition · e \
                (an even ring is solvable iff it is 0), ½ Σ e_n = half_sum · e. Columns are \
                hyperstat's exact solves of a basis of the loads (balanced ones for even G).",
            "condition": row(&self.condition),
            "half_sum": row(&self.half_sum),
            "plain": mat(&self.plain),
            "with_beta": self.with_beta.as_deref().map(mat),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_bigint::BigInt;
    use proptest::prelude::*;

    fn q(p: i64, d: i64) -> BigRational {
        BigRational::new(BigInt::from(p), BigInt::from(d))
    }

    fn check(op: &RingOperator, e: Vec<BigRational>, beta: Option<BigRational>) {
        let l = Lesson::with_loads(e.clone(), beta.clone()).unwrap();
        let (c, h, y) = op.apply(&e, beta.as_ref());
        assert_eq!(c, l.alternating_sum_of_loads, "{e:?}");
        assert_eq!(h, l.half_sum_of_loads, "{e:?}");
        assert_eq!(y, outputs(&l), "{e:?} β {beta:?}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        /// For any rational loads (balanced or not for even G) and any β, the operator gives
        /// the library's exact answer: forces, α, β, the condition and ½ Σ e.
        #[test]
        fn ring_operator_applied_to_loads_equals_the_librarys_exact_solve(
            g in 3usize..=16,
            raw in proptest::collection::vec((-60i64..=60, 1i64..=12), 16),
            balance in any::<bool>(),
            beta in proptest::option::of((-40i64..=40, 1i64..=7)),
        ) {
            let op = RingOperator::new(g).unwrap();
            let mut e: Vec<BigRational> = raw[..g].iter().map(|&(p, d)| q(p, d)).collect();
            if balance && g % 2 == 0 {
                let s = crate::exact::ring::alternating_sum(&e);
                e[g - 1] += s;
            }
            let beta = beta.filter(|_| g % 2 == 0).map(|(p, d)| q(p, d));
            check(&op, e, beta);
        }
    }

    #[test]
    fn odd_operator_is_the_closed_form_and_even_needs_balanced_loads() {
        // G = 3: f_n = ½ (e_(n+1) − e_(n+2) + e_n).
        let op = RingOperator::new(3).unwrap();
        assert_eq!(op.plain[0], vec![q(1, 2), q(1, 2), q(-1, 2)]);
        assert_eq!(op.plain[3], vec![q(1, 2); 3], "α = ½ Σ e");
        assert!(op.with_beta.is_none());
        let op = RingOperator::new(4).unwrap();
        assert_eq!(op.condition, vec![q(1, 1), q(-1, 1), q(1, 1), q(-1, 1)]);
        let (c, _, y) = op.apply(&[q(1, 1), q(0, 1), q(0, 1), q(0, 1)], None);
        assert_eq!((c, y), (q(1, 1), None));
        // With β: the β row is (0 … 0, 1), the null vector / G is the β column.
        let m = op.with_beta.as_ref().unwrap();
        assert_eq!(m[5], vec![q(0, 1), q(0, 1), q(0, 1), q(0, 1), q(1, 1)]);
        let col: Vec<_> = m.iter().take(4).map(|r| r[4].clone()).collect();
        assert_eq!(col, vec![q(1, 4), q(-1, 4), q(1, 4), q(-1, 4)]);
        let j = op.to_json();
        assert_eq!(j["with_beta"][0].as_array().unwrap().len(), 5);
    }
}
