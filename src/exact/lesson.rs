//! The teaching example of `hyperstat loop G` (and `hyperstat.loop(G)` in Python): one ring of
//! G touching disks, its torque matrix, determinant, null space and loop sums, all exact.
//!
//! The numbers come from [`super::ring`] (the matrix, Bareiss' determinant, the rank mod p, the
//! exact ring solve); this module gathers them into one value that the command line prints as
//! text or JSON and the Python package returns as a dict. Cost: O(G³) for the determinant's
//! Bareiss elimination (bounded by the G ≤ 100 000 the callers accept; the ring matrix is sparse
//! but Bareiss fills it), O(G) for the rest.

use super::modp::{Field, P61};
use super::ring;
use super::{bareiss, IntMatrix};
use num_rational::BigRational;
use num_traits::Zero;
use std::fmt::Write as _;

/// The largest ring accepted.
pub const MAX_G: usize = 100_000;

/// Why an odd loop fixes its forces.
pub const EXPLAIN_ODD: &str = "An odd loop is like an odd ring of gears: it cannot turn, so its torque equations have exactly one solution (det = 2) and the exterior loads fix every tangential force, α and β included. \
The plain sum α = Σ f_t is half the sum of the exterior loads, as on every loop.";
/// Why an even loop leaves β free.
pub const EXPLAIN_EVEN: &str = "An even loop can counter-rotate: the alternating vector (+1, −1, …) solves its torque equations with no load (det = 0), so they fix α = ½ Σ e but leave the alternating sum β free. \
β is the loop's hyperstatic unknown: one extra equation per even loop (its β row) is what makes the packing's torque system square.";

/// Everything the lesson of one ring computes.
#[derive(Clone, Debug)]
pub struct Lesson {
    /// Grains in the ring.
    pub g: usize,
    /// Their common radius (m).
    pub radius: f64,
    /// The matrix A / r = I + S.
    pub matrix: IntMatrix,
    /// det(A / r), exact.
    pub det: num_bigint::BigInt,
    /// Rank of A / r (mod the prime 2⁶¹ − 1, which certifies it for this 0/1 matrix: the
    /// determinant is exact and the even case's null vector is checked with integers).
    pub rank: usize,
    /// The alternating vector (the null space for even G).
    pub alternating: Vec<i64>,
    /// Whether the null space was checked exactly: A · alt = 0 and rank G − 1 (even), rank G (odd).
    pub null_space_checked: bool,
    /// The exterior loads e (N), balanced for even G.
    pub loads: Vec<BigRational>,
    /// The tangential forces (for even G the solution with f_(G−1) = 0).
    pub f_t: Vec<BigRational>,
    pub alpha: BigRational,
    pub half_sum_of_loads: BigRational,
    pub beta: BigRational,
}

/// A rational as `p` or `p/q`.
pub fn rational_string(v: &BigRational) -> String {
    if v.is_integer() {
        v.numer().to_string()
    } else {
        format!("{}/{}", v.numer(), v.denom())
    }
}

impl Lesson {
    /// The lesson of a ring of `g` grains (2 ≤ g ≤ [`MAX_G`]) with exterior loads from `seed`.
    pub fn new(g: usize, seed: u64) -> crate::Result<Lesson> {
        if !(2..=MAX_G).contains(&g) {
            return Err(crate::Error::BadParam {
                name: "G",
                reason: format!("a ring has 2 to {MAX_G} grains, got {g}"),
            });
        }
        let matrix = ring::ring_matrix(g);
        let det = bareiss::determinant(&matrix);
        let rank = matrix.echelon(Field::new(P61), None).rank();
        let alternating = ring::alternating(g);
        let alt_zero = matrix.rows.iter().all(|row| {
            row.iter()
                .map(|&(c, v)| v * alternating[c as usize])
                .sum::<i64>()
                == 0
        });
        let even = g % 2 == 0;
        let loads = ring::sample_loads(g, seed, true);
        let sol = ring::solve_ring(&loads).expect("balanced loads have a solution");
        Ok(Lesson {
            g,
            radius: 1e-3,
            null_space_checked: if even {
                alt_zero && rank == g - 1
            } else {
                rank == g
            },
            half_sum_of_loads: ring::half_sum(&loads),
            matrix,
            det,
            rank,
            alternating,
            loads,
            f_t: sol.f,
            alpha: sol.alpha,
            beta: sol.beta,
        })
    }

    /// Whether G is even.
    pub fn even(&self) -> bool {
        self.g % 2 == 0
    }

    /// The explanation of its parity.
    pub fn explanation(&self) -> &'static str {
        if self.even() {
            EXPLAIN_EVEN
        } else {
            EXPLAIN_ODD
        }
    }

    /// The matrix as dense rows.
    pub fn dense(&self) -> Vec<Vec<i64>> {
        let m = &self.matrix;
        m.rows
            .iter()
            .map(|r| {
                let mut v = vec![0; m.ncols];
                for &(c, x) in r {
                    v[c as usize] = x;
                }
                v
            })
            .collect()
    }

    /// The machine form (`hyperstat loop G --json`): the matrix up to G = 64, rationals as strings.
    pub fn to_json(&self) -> serde_json::Value {
        let even = self.even();
        let q = |v: &[BigRational]| v.iter().map(rational_string).collect::<Vec<_>>();
        serde_json::json!({
            "g": self.g,
            "parity": if even { "even" } else { "odd" },
            "radius": self.radius,
            "det": self.det.to_string(),
            "det_statement": "det(A / r) where A = diag(r) (I + S); det A = det · r^G",
            "rank": self.rank,
            "matrix": if self.g <= 64 { serde_json::json!(self.dense()) } else { serde_json::Value::Null },
            "null_space": if even { serde_json::json!(self.alternating) } else { serde_json::json!([]) },
            "null_space_checked": self.null_space_checked,
            "loads": q(&self.loads),
            "f_t": q(&self.f_t),
            "alpha": rational_string(&self.alpha),
            "half_sum_of_loads": rational_string(&self.half_sum_of_loads),
            "beta": rational_string(&self.beta),
            "beta_free": even,
            "explanation": self.explanation(),
        })
    }

    /// The readable form (`hyperstat loop G`).
    pub fn text(&self) -> String {
        let g = self.g;
        let even = self.even();
        let mut s = String::new();
        let _ = writeln!(
            s,
            "A ring of G = {g} grains of radius r = 1 mm; contact n joins grains n and n+1 (mod G)."
        );
        let _ = writeln!(
            s,
            "Torque balance of grain n: r (f_(n-1) + f_n) = -τ_n, i.e. A f = r e with e_n = -τ_n / r."
        );
        if g <= 12 {
            let _ = writeln!(s, "A = r ×");
            for row in self.dense() {
                let line: Vec<String> = row.iter().map(|v| v.to_string()).collect();
                let _ = writeln!(s, "    [{}]", line.join(" "));
            }
        } else {
            let _ = writeln!(
                s,
                "A = r × (I + S), S the cyclic shift ({g} × {g}, two ones per row)"
            );
        }
        let det_a = if self.det.is_zero() {
            "0".to_string()
        } else {
            format!("{} r^{g}", self.det)
        };
        let _ = writeln!(
            s,
            "det(A / r) = {} (exact, Bareiss), so det A = {det_a}; rank {} of {g}",
            self.det, self.rank
        );
        if even {
            let _ = writeln!(
                s,
                "null space: spanned by the alternating vector (+1, -1, ...): {}",
                if self.null_space_checked {
                    "checked exactly"
                } else {
                    "CHECK FAILED"
                }
            );
        } else {
            let _ = writeln!(
                s,
                "null space: {{0}} (A is invertible){}",
                if self.null_space_checked {
                    ""
                } else {
                    " — RANK CHECK FAILED"
                }
            );
        }
        let show = |v: &[BigRational]| -> String {
            let items: Vec<String> = v.iter().take(12).map(rational_string).collect();
            format!(
                "{}{}",
                items.join(", "),
                if v.len() > 12 { ", ..." } else { "" }
            )
        };
        let _ = writeln!(
            s,
            "exterior loads e (N){}: {}",
            if even {
                ", balanced: Σ (-1)^n e_n = 0"
            } else {
                ""
            },
            show(&self.loads)
        );
        let _ = writeln!(
            s,
            "tangential forces f_t (N){}: {}",
            if even {
                ", the solution with f_(G-1) = 0"
            } else {
                ""
            },
            show(&self.f_t)
        );
        let _ = writeln!(
            s,
            "α = Σ f_t = {}   (½ Σ e = {})",
            rational_string(&self.alpha),
            rational_string(&self.half_sum_of_loads)
        );
        if even {
            let _ = writeln!(s, "β = Σ (-1)^n f_t = {} for this solution; f + t(+1, -1, ...) solves too, with β + {g} t: β is free", rational_string(&self.beta));
        } else {
            let _ = writeln!(
                s,
                "β = Σ (-1)^n f_t = {} (fixed)",
                rational_string(&self.beta)
            );
        }
        let _ = writeln!(s, "{}", self.explanation());
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lesson_det_and_null_space_follow_parity() {
        for g in 2..=9 {
            let l = Lesson::new(g, 1).unwrap();
            let want = if g % 2 == 0 { 0 } else { 2 };
            assert_eq!(l.det, want.into(), "G = {g}");
            assert!(l.null_space_checked, "G = {g}");
            assert_eq!(l.alpha, l.half_sum_of_loads, "G = {g}");
            let j = l.to_json();
            assert_eq!(j["beta_free"], g % 2 == 0);
        }
        assert!(Lesson::new(1, 1).is_err());
    }
}
