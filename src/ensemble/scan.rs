//! The billiard walk's pass over the facets: move the slacks, reflect the rates, and find
//! the first facet reached, in one sweep.
//!
//! For every facet i (slack sᵢ ≥ 0, rate rᵢ along the direction):
//! sᵢ ← max(sᵢ + t rᵢ, 0), rᵢ ← rᵢ − coef gᵢ, and its time sᵢ / (−rᵢ) when rᵢ < 0 (∞
//! otherwise); the result is the smallest time and the first facet that has it. O(n), one
//! read of g and one read and write of s and r; no division result is stored.
//!
//! Written here rather than left to the compiler: the portable build targets x86-64 without
//! AVX, and the compiler's scalar loop (a branch and a scalar division per facet) made
//! this pass 90 % of a 1681-grain run. With AVX (detected at run time) four facets go
//! through each instruction, and each lane keeps its own earliest time and facet. Every
//! operation is the same IEEE operation in both paths (no fused multiply-add, the minimum
//! is exact, ties go to the lower index), so the two give the same bits; the tests compare
//! them on random data with ties, zeros and infinities.

/// One pass (module docs): returns (time, facet) of the first facet reached, or
/// (∞, usize::MAX) when no rate is negative.
pub fn step_and_scan(s: &mut [f64], r: &mut [f64], g: &[f64], t: f64, coef: f64) -> (f64, usize) {
    assert!(
        s.len() == r.len() && s.len() == g.len(),
        "one value per facet"
    );
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: AVX is present (checked just above); the slices have equal lengths.
            return unsafe { avx::step_and_scan(s, r, g, t, coef) };
        }
    }
    scalar(s, r, g, t, coef, 0, f64::INFINITY, usize::MAX)
}

/// The reference path, from facet `from` on, given the earliest (time, facet) so far.
#[allow(clippy::too_many_arguments)]
fn scalar(
    s: &mut [f64],
    r: &mut [f64],
    g: &[f64],
    t: f64,
    coef: f64,
    from: usize,
    mut best: f64,
    mut at: usize,
) -> (f64, usize) {
    for i in from..s.len() {
        let x = s[i] + t * r[i];
        let si = if x > 0.0 { x } else { 0.0 };
        let ri = r[i] - coef * g[i];
        s[i] = si;
        r[i] = ri;
        let q = si / -ri;
        let ti = if ri < 0.0 { q } else { f64::INFINITY };
        if ti < best {
            best = ti;
            at = i;
        }
    }
    if best.is_finite() {
        (best, at)
    } else {
        (f64::INFINITY, usize::MAX)
    }
}

#[cfg(target_arch = "x86_64")]
mod avx {
    use std::arch::x86_64::*;

    const PREFETCH: usize = 1024;

    /// The AVX path: four lanes, each with its earliest time and facet (facet numbers as
    /// f64, exact below 2⁵³); the lanes are merged (lowest facet on a tie), then the tail
    /// goes through the scalar path.
    ///
    /// # Safety
    /// The CPU must have AVX; the slices must have equal lengths.
    #[target_feature(enable = "avx")]
    pub unsafe fn step_and_scan(
        s: &mut [f64],
        r: &mut [f64],
        g: &[f64],
        t: f64,
        coef: f64,
    ) -> (f64, usize) {
        let n = s.len();
        let full = n / 4 * 4;
        let (sp, rp, gp) = (s.as_mut_ptr(), r.as_mut_ptr(), g.as_ptr());
        let (tv, cv) = (_mm256_set1_pd(t), _mm256_set1_pd(coef));
        let zero = _mm256_setzero_pd();
        let sign = _mm256_set1_pd(-0.0);
        let inf = _mm256_set1_pd(f64::INFINITY);
        let four = _mm256_set1_pd(4.0);
        let mut index = _mm256_set_pd(3.0, 2.0, 1.0, 0.0);
        let mut best = inf;
        let mut at = _mm256_set1_pd(-1.0);
        let mut i = 0;
        while i < full {
            // The Gram column streams from memory: ask for it PREFETCH bytes ahead (a
            // prefetch of an address past the end is harmless).
            _mm_prefetch::<_MM_HINT_T0>(gp.wrapping_add(i + PREFETCH / 8) as *const i8);
            // SAFETY: i + 4 ≤ full ≤ n for all three slices.
            let (sv, rv, gv) = unsafe {
                (
                    _mm256_loadu_pd(sp.add(i)),
                    _mm256_loadu_pd(rp.add(i)),
                    _mm256_loadu_pd(gp.add(i)),
                )
            };
            let x = _mm256_add_pd(sv, _mm256_mul_pd(tv, rv));
            // max(x, 0) returns its second operand when x is NaN or ±0: as the scalar
            // `if x > 0 { x } else { 0 }`.
            let si = _mm256_max_pd(x, zero);
            let ri = _mm256_sub_pd(rv, _mm256_mul_pd(cv, gv));
            // SAFETY: as above.
            unsafe {
                _mm256_storeu_pd(sp.add(i), si);
                _mm256_storeu_pd(rp.add(i), ri);
            }
            let q = _mm256_div_pd(si, _mm256_xor_pd(ri, sign));
            let neg = _mm256_cmp_pd::<_CMP_LT_OQ>(ri, zero);
            let ti = _mm256_blendv_pd(inf, q, neg);
            let better = _mm256_cmp_pd::<_CMP_LT_OQ>(ti, best);
            best = _mm256_blendv_pd(best, ti, better);
            at = _mm256_blendv_pd(at, index, better);
            index = _mm256_add_pd(index, four);
            i += 4;
        }
        let (mut b4, mut a4) = ([0.0f64; 4], [0.0f64; 4]);
        // SAFETY: four f64 each.
        unsafe {
            _mm256_storeu_pd(b4.as_mut_ptr(), best);
            _mm256_storeu_pd(a4.as_mut_ptr(), at);
        }
        let (mut tb, mut ta) = (f64::INFINITY, usize::MAX);
        for l in 0..4 {
            if b4[l] < f64::INFINITY {
                let a = a4[l] as usize;
                if b4[l] < tb || (b4[l] == tb && a < ta) {
                    tb = b4[l];
                    ta = a;
                }
            }
        }
        super::scalar(s, r, g, t, coef, full, tb, ta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Random slacks, rates and Gram columns, with exact ties, zero and negative-zero
    /// rates, infinities and lengths that leave every tail: the AVX path (when the CPU has
    /// it) and the scalar path give the same bits, in the result and in s and r.
    #[test]
    fn the_vector_pass_gives_the_scalar_bits() {
        let mut rng = Rng::new(11);
        for n in [0usize, 1, 3, 4, 5, 7, 8, 33, 1000, 1003] {
            for trial in 0..20 {
                let pick = |rng: &mut Rng, vals: &[f64]| {
                    vals[(rng.uniform() * vals.len() as f64) as usize % vals.len()]
                };
                let mut s: Vec<f64> = (0..n)
                    .map(|_| {
                        pick(&mut rng, &[0.0, 1.0, 0.5, 2.0, 1e-300]) * rng.uniform().max(0.25)
                    })
                    .collect();
                let mut r: Vec<f64> = (0..n)
                    .map(|_| pick(&mut rng, &[-1.0, 1.0, 0.0, -0.0, -2.0, 3.0]))
                    .collect();
                let g: Vec<f64> = (0..n)
                    .map(|_| pick(&mut rng, &[0.0, 1.0, -1.0, 0.5, f64::INFINITY]))
                    .collect();
                if trial % 2 == 0 {
                    // Exact ties: equal slacks and rates at several facets.
                    for i in (0..n).step_by(3) {
                        s[i] = 1.0;
                        r[i] = -2.0;
                    }
                }
                let (t, coef) = (
                    pick(&mut rng, &[0.0, 0.1, 0.5]),
                    pick(&mut rng, &[0.0, 0.3, -0.7]),
                );
                let (mut s2, mut r2) = (s.clone(), r.clone());
                let a = step_and_scan(&mut s, &mut r, &g, t, coef);
                let b = scalar(&mut s2, &mut r2, &g, t, coef, 0, f64::INFINITY, usize::MAX);
                assert_eq!(a.1, b.1, "n {n} trial {trial}");
                assert_eq!(a.0.to_bits(), b.0.to_bits());
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&s), bits(&s2));
                assert_eq!(bits(&r), bits(&r2));
            }
        }
    }

    /// Both paths answer the first facet of least time (brute force; small integers, so
    /// many ties).
    #[test]
    fn the_scan_returns_the_first_facet_of_least_time() {
        let mut rng = Rng::new(5);
        for (n, path) in [1usize, 2, 9, 64, 301]
            .into_iter()
            .flat_map(|n| [(n, 0), (n, 1)])
        {
            let s0: Vec<f64> = (0..n).map(|_| (rng.uniform() * 4.0).floor()).collect();
            let r0: Vec<f64> = (0..n)
                .map(|_| (rng.uniform() * 4.0).floor() - 2.0)
                .collect();
            let g = vec![0.0; n];
            let (mut s, mut r) = (s0.clone(), r0.clone());
            let (t, at) = if path == 0 {
                step_and_scan(&mut s, &mut r, &g, 0.0, 0.0)
            } else {
                scalar(&mut s, &mut r, &g, 0.0, 0.0, 0, f64::INFINITY, usize::MAX)
            };
            let times: Vec<f64> = s0
                .iter()
                .zip(&r0)
                .map(|(s, r)| if *r < 0.0 { s / -r } else { f64::INFINITY })
                .collect();
            let least = times.iter().cloned().fold(f64::INFINITY, f64::min);
            if least.is_finite() {
                assert_eq!(t, least);
                assert_eq!(at, times.iter().position(|&x| x == least).unwrap());
            } else {
                assert_eq!(at, usize::MAX);
            }
        }
    }
}
