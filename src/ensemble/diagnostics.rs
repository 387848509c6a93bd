//! Convergence diagnostics of several chains: split-R̂ and the effective sample size.
//!
//! **Split-R̂** (Gelman et al., *Bayesian Data Analysis*, 3rd ed., §11.4): each chain is cut in
//! halves; with W the mean within-half variance and B/n the variance of the half means,
//! var⁺ = (n − 1)/n W + B/n and R̂ = √(var⁺/W). Near 1 when the chains agree.
//!
//! **ESS** (the same book, §11.5, and Stan's reference manual): ρ_t = 1 − (W − mean_c acov_c(t))
//! / var⁺ over the (whole) chains, summed by Geyer's initial monotone positive sequence
//! (pairs ρ_{2m} + ρ_{2m+1} while positive, made non-increasing); τ = −1 + 2 Σ pairs, ESS =
//! C n / τ, at most C n log₁₀(C n) (Stan's cap). O(C n T) for the T lags used.

/// R̂, ESS and the integrated autocorrelation time τ of one observable.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Convergence {
    pub rhat: f64,
    pub ess: f64,
    pub tau: f64,
}

fn mean_var(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, v)
}

/// Split-R̂ of chains of equal length (at least 4 draws each).
pub fn split_rhat(chains: &[Vec<f64>]) -> f64 {
    let halves: Vec<&[f64]> = chains
        .iter()
        .flat_map(|c| {
            let h = c.len() / 2;
            [&c[..h], &c[c.len() - h..]]
        })
        .collect();
    rhat(&halves)
}

fn rhat(chains: &[&[f64]]) -> f64 {
    let n = chains.iter().map(|c| c.len()).min().unwrap_or(0);
    if n < 2 || chains.len() < 2 {
        return f64::NAN;
    }
    let stats: Vec<(f64, f64)> = chains.iter().map(|c| mean_var(&c[..n])).collect();
    let w = stats.iter().map(|s| s.1).sum::<f64>() / stats.len() as f64;
    let means: Vec<f64> = stats.iter().map(|s| s.0).collect();
    let (_, b_over_n) = mean_var(&means);
    let var_plus = (n as f64 - 1.0) / n as f64 * w + b_over_n;
    if w <= 0.0 {
        // Every half constant: equal means agree exactly, else they do not mix at all.
        return if b_over_n == 0.0 { 1.0 } else { f64::INFINITY };
    }
    (var_plus / w).sqrt()
}

/// R̂, ESS and τ of one observable over chains of equal length.
pub fn convergence(chains: &[Vec<f64>]) -> Convergence {
    let c = chains.len();
    let n = chains.iter().map(|x| x.len()).min().unwrap_or(0);
    let rh = split_rhat(chains);
    if n < 4 || c == 0 {
        return Convergence {
            rhat: rh,
            ess: 0.0,
            tau: f64::NAN,
        };
    }
    let stats: Vec<(f64, f64)> = chains.iter().map(|x| mean_var(&x[..n])).collect();
    let w = stats.iter().map(|s| s.1).sum::<f64>() / c as f64;
    let b_over_n = if c > 1 {
        mean_var(&stats.iter().map(|s| s.0).collect::<Vec<_>>()).1
    } else {
        0.0
    };
    let var_plus = (n as f64 - 1.0) / n as f64 * w + b_over_n;
    if var_plus <= 0.0 {
        return Convergence {
            rhat: rh,
            ess: (c * n) as f64,
            tau: 1.0,
        };
    }
    // Autocovariance at lag t averaged over chains (biased estimator, as Stan).
    let acov = |t: usize| -> f64 {
        chains
            .iter()
            .zip(&stats)
            .map(|(x, (m, _))| {
                (0..n - t).map(|i| (x[i] - m) * (x[i + t] - m)).sum::<f64>() / n as f64
            })
            .sum::<f64>()
            / c as f64
    };
    let rho = |t: usize| 1.0 - (w * (n as f64 - 1.0) / n as f64 - acov(t)) / var_plus;
    let mut sum = 0.0;
    let mut prev = f64::INFINITY;
    let mut t = 0;
    while t + 1 < n {
        let mut pair = rho(t) + rho(t + 1);
        if pair <= 0.0 {
            break;
        }
        pair = pair.min(prev);
        prev = pair;
        sum += pair;
        t += 2;
    }
    let tau = (-1.0 + 2.0 * sum).max(1.0 / ((c * n) as f64).log10().max(1.0));
    let total = (c * n) as f64;
    Convergence {
        rhat: rh,
        ess: (total / tau).min(total * total.log10().max(1.0)),
        tau,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Independent draws: ESS near the number of draws, R̂ near 1; an AR(1) chain with
    /// φ = 0.9: τ near (1 + φ)/(1 − φ) = 19; chains stuck at different levels: R̂ far above 1.
    #[test]
    fn ess_and_rhat_match_known_chains() {
        let mut rng = Rng::new(7);
        let iid: Vec<Vec<f64>> = (0..4)
            .map(|_| (0..2000).map(|_| rng.uniform()).collect())
            .collect();
        let c = convergence(&iid);
        assert!((c.rhat - 1.0).abs() < 0.01, "{c:?}");
        assert!(c.ess > 6000.0 && c.ess < 10000.0, "{c:?}");
        let ar: Vec<Vec<f64>> = (0..4)
            .map(|_| {
                let mut x = 0.0;
                (0..20000)
                    .map(|_| {
                        x = 0.9 * x + (rng.uniform() - 0.5);
                        x
                    })
                    .collect()
            })
            .collect();
        let c = convergence(&ar);
        assert!((c.tau - 19.0).abs() < 3.0, "{c:?}");
        let stuck: Vec<Vec<f64>> = (0..4)
            .map(|k| (0..500).map(|_| k as f64 + 0.1 * rng.uniform()).collect())
            .collect();
        assert!(convergence(&stuck).rhat > 3.0);
    }
}
