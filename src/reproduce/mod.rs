//! The seed's protocol: the μ ladders of tests 1–3, the stiffness presets at μ = 10, the seven
//! figures, their data and a claims table judged by stated rules ([`claims`]).
//!
//! Each sweep reads and writes only its own folder under the output folder and resumes from its
//! checkpoint, so a killed reproduction continues where it stopped. The figures are computed
//! from the stage files the sweeps wrote (native packings with their contact forces), through
//! the same analysis as `hyperstat analyze`.

pub mod claims;

use crate::dem::params::{LADDER, PRESETS};
use crate::dem::sweep::{self, StageRecord, SweepParams};
use crate::draw::chart::{chart, Series, PALETTE};
use crate::error::{Error, Result};
use crate::output::write_csv;
use crate::params::AnalyzeParams;
use crate::stability::moments::alpha_beta;
use crate::stats::{gibbs_fit, power_law, GibbsFit, PowerLaw};
use claims::Claim;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Parameters of a reproduction.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReproduceParams {
    /// Small scenes (300 disks for tests 1–3, 150 disks for the kⁿ sweep, ⟨E*⟩ < 1e-6).
    pub quick: bool,
    /// The kⁿ sweep runs tests 1..=kn_tests.
    pub kn_tests: u32,
}

impl ReproduceParams {
    /// The defaults of a mode: full (1681 disks, all 15 presets) or quick.
    pub fn new(quick: bool) -> ReproduceParams {
        ReproduceParams {
            quick,
            kn_tests: if quick { 12 } else { 15 },
        }
    }

    /// Check the ranges.
    pub fn validate(&self) -> Result<()> {
        crate::error::require((1..=15).contains(&self.kn_tests), "kn-tests", || {
            format!("stiffness presets are 1 to 15, got {}", self.kn_tests)
        })
    }

    fn sizes(&self) -> (usize, usize, f64) {
        if self.quick {
            (300, 150, 1e-6)
        } else {
            (1681, 1681, 1e-8)
        }
    }
}

/// What one stage of a sweep gave.
#[derive(Clone, Debug, PartialEq)]
pub struct Stage {
    pub test: u32,
    pub mu: f64,
    /// Whether the stage settled (an unsettled stage is left out of every figure and claim).
    pub settled: bool,
    pub z: f64,
    pub rattler_fraction: f64,
    /// |α| of odd loops, |α| of even loops, |β| of even loops (from f_t).
    pub odd: Vec<f64>,
    pub even_a: Vec<f64>,
    pub even_b: Vec<f64>,
    /// Loop-length histogram.
    pub lengths: BTreeMap<usize, usize>,
}

/// Analyse one stage file of a sweep.
pub fn read_stage(dir: &Path, rec: &StageRecord, test: u32) -> Result<Stage> {
    let (p, _) = crate::scene::load(&dir.join(&rec.file), None, &Default::default())?;
    let n = p.len();
    let a = crate::analyze::analyze(
        p,
        None,
        &AnalyzeParams {
            allow_disconnected: true,
            ..Default::default()
        },
    )?;
    let ft: Vec<f64> = a
        .network
        .contacts
        .iter()
        .map(|c| c.force.map_or(0.0, |f| f.f_t))
        .collect();
    let (mut odd, mut even_a, mut even_b) = (Vec::new(), Vec::new(), Vec::new());
    // The outer face along the free surface is not a pore: left out of the loop statistics.
    for (_, l) in a
        .faces
        .loops()
        .into_iter()
        .filter(|(f, _)| Some(*f) != a.faces.outer)
    {
        let (al, be) = alpha_beta(l, &ft);
        match be {
            None => odd.push(al.abs()),
            Some(b) => {
                even_a.push(al.abs());
                even_b.push(b.abs());
            }
        }
    }
    Ok(Stage {
        test,
        mu: rec.mu,
        settled: rec.settled,
        z: a.network.z_mean(),
        rattler_fraction: a.network.rattlers.len() as f64 / n as f64,
        odd,
        even_a,
        even_b,
        lengths: a
            .report
            .loops
            .as_ref()
            .map(|l| l.stats.histogram.clone())
            .unwrap_or_default(),
    })
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

fn write_text(path: &Path, s: &str) -> Result<()> {
    std::fs::write(path, s).map_err(|source| Error::Write {
        file: path.display().to_string(),
        source,
    })
}

/// What a reproduction gave.
#[derive(Clone, Debug)]
pub struct Summary {
    pub claims: Vec<Claim>,
    /// `report.md`.
    pub report: String,
    pub seconds: f64,
}

/// Expected wall time (s) on this machine, from its measured rates (see the README).
pub fn expected_seconds(p: &ReproduceParams) -> f64 {
    let kn_factor: f64 = PRESETS
        .iter()
        .take(p.kn_tests as usize)
        .map(|q| (q.0 / PRESETS[0].0).sqrt())
        .sum();
    if p.quick {
        60.0 + 0.25 * kn_factor
    } else {
        3.0 * 222.0 + 45.0 * kn_factor
    }
}

/// Run the protocol, writing everything into `out`. `progress` gets one-line reports.
pub fn run(out: &Path, p: &ReproduceParams, progress: &mut dyn FnMut(&str)) -> Result<Summary> {
    p.validate()?;
    std::fs::create_dir_all(out).map_err(|source| Error::Write {
        file: out.display().to_string(),
        source,
    })?;
    let t0 = std::time::Instant::now();
    let (n_mu, n_kn, e_tol) = p.sizes();
    let width = |n: usize| 0.01 * (n as f64 / 1681.0).sqrt();
    progress(&format!(
        "reproduce: tests 1–3 over the {}-value ladder ({n_mu} disks) and tests 1–{} at μ = 10 ({n_kn} disks); expected about {:.0} min",
        LADDER.len(),
        p.kn_tests,
        expected_seconds(p) / 60.0
    ));
    let mut stages: Vec<Stage> = Vec::new();
    for test in 1..=3u32 {
        let dir = out.join(format!("mu-ladder/test-{test:02}"));
        let sp = SweepParams {
            n: n_mu,
            width: width(n_mu),
            e_tol,
            max_steps: if p.quick { 1_000_000 } else { 3_000_000 },
            ..SweepParams::seed_protocol(test)
        };
        let recs = sweep::sweep(&dir, &sp, true, |m| {
            progress(&format!("  test {test}: {m}"))
        })?;
        for r in &recs {
            stages.push(read_stage(&dir, r, test)?);
        }
        progress(&format!(
            "reproduce: test {test} ladder done ({:.0} s)",
            t0.elapsed().as_secs_f64()
        ));
    }
    let mut kn_stages: Vec<Stage> = Vec::new();
    for test in 1..=p.kn_tests {
        let dir = out.join(format!("kn/test-{test:02}"));
        let sp = SweepParams {
            n: n_kn,
            width: width(n_kn),
            e_tol,
            ladder: vec![1e6, 10.0],
            max_steps: 20_000_000,
            ..SweepParams::seed_protocol(test)
        };
        let recs = sweep::sweep(&dir, &sp, true, |m| {
            progress(&format!("  kn test {test}: {m}"))
        })?;
        let last = recs.last().ok_or_else(|| Error::BadParam {
            name: "kn-tests",
            reason: format!("the sweep of test {test} wrote no stage"),
        })?;
        kn_stages.push(read_stage(&dir, last, test)?);
        progress(&format!(
            "reproduce: kⁿ test {test} done ({:.0} s)",
            t0.elapsed().as_secs_f64()
        ));
    }
    let claims = figures(out, &stages, &kn_stages)?;
    let mut md = String::from("# hyperstat reproduce\n\n");
    let _ = writeln!(md, "{} mode: tests 1–3 over the μ ladder with {n_mu} disks, tests 1–{} at μ = 10 with {n_kn} disks; settled to ⟨E*⟩ < {e_tol:e}; {:.0} s in all. Loop sums are from the DEM's f_t (the contacts also carry rolling moments; see `analyze`'s `loop_sums.corrected`); the outer face along the free surface is left out of the loop statistics; stages that did not settle are left out of every figure and claim.\n", if p.quick { "Quick" } else { "Full" }, p.kn_tests, t0.elapsed().as_secs_f64());
    md.push_str("| # | the seed's claim | measured | verdict |\n|---|---|---|---|\n");
    for c in &claims {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} |",
            c.figure,
            c.claim,
            c.measured,
            c.verdict.word()
        );
    }
    let _ = writeln!(md, "\n{}\n", claims::RULES);
    for (f, t) in FIGURES {
        let _ = writeln!(
            md,
            "## {t}\n\n![{t}]({f}.svg)\n\nData: [{f}.csv]({f}.csv)\n"
        );
    }
    write_text(&out.join("report.md"), &md)?;
    Ok(Summary {
        claims,
        report: md,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// The seven figures: file stem and title.
pub const FIGURES: [(&str, &str); 7] = [
    ("fig1_z_vs_mu", "1. ⟨Z⟩ against μ"),
    ("fig2_z_vs_kn", "2. ⟨Z⟩ against kⁿ at μ = 10"),
    ("fig3_zmax_minus_z", "3. ⟨Z⟩max − ⟨Z⟩"),
    ("fig4_loop_sums_vs_mu", "4. Loop sums against μ"),
    ("fig5_odd_loop_sums_mu1e-5", "5. Odd-loop sums at μ = 10⁻⁵"),
    ("fig6_r2_vs_mu", "6. R² against μ"),
    ("fig7_loop_lengths", "7. Loop lengths against μ"),
];

#[derive(Serialize)]
struct Fig1Row {
    test: u32,
    mu: f64,
    z_mean: f64,
    rattler_fraction: f64,
}

#[derive(Serialize)]
struct Fig2Row {
    test: u32,
    kn: f64,
    z_mean: f64,
    rattler_fraction: f64,
}

#[derive(Serialize)]
struct Fig3Row {
    test: u32,
    mu: f64,
    zmax_minus_z: f64,
}

#[derive(Serialize)]
struct Fig4Row {
    mu: f64,
    abs_alpha_odd: f64,
    abs_alpha_even: f64,
    abs_beta_even: f64,
}

#[derive(Serialize)]
struct Fig5Row {
    x_over_mean: f64,
    density: f64,
    gibbs: f64,
}

#[derive(Serialize)]
struct Fig6Row {
    mu: f64,
    kind: &'static str,
    r2: f64,
    r2_gibbs_mean: f64,
    r2_gibbs_sd: f64,
    r2_gaussian: f64,
    excess_kurtosis: f64,
}

#[derive(Serialize)]
struct Fig7Row {
    mu: f64,
    #[serde(rename = "G")]
    g: usize,
    count: usize,
}

const NAMES: [&str; 3] = ["⟨|α|⟩ odd", "⟨|α|⟩ even", "⟨|β|⟩ even"];

/// Write the seven figures and their data; return the claims. Unsettled stages are left out.
pub fn figures(out: &Path, all_stages: &[Stage], kn_all: &[Stage]) -> Result<Vec<Claim>> {
    let stages: Vec<&Stage> = all_stages.iter().filter(|s| s.settled).collect();
    let kn: Vec<&Stage> = kn_all.iter().filter(|s| s.settled).collect();
    let of_test =
        |t: u32| -> Vec<&Stage> { stages.iter().copied().filter(|s| s.test == t).collect() };
    // 1. ⟨Z⟩ against μ.
    let mut rows = Vec::new();
    let mut series = Vec::new();
    for test in 1..=3u32 {
        let st = of_test(test);
        rows.extend(st.iter().map(|s| Fig1Row {
            test,
            mu: s.mu,
            z_mean: s.z,
            rattler_fraction: s.rattler_fraction,
        }));
        series.push(Series {
            name: format!(
                "test {test} (kⁿ = {:.2e} N/m)",
                PRESETS[test as usize - 1].0
            ),
            colour: PALETTE[test as usize - 1],
            points: st.iter().map(|s| (s.mu, s.z)).collect(),
        });
    }
    write_csv(
        &out.join("fig1_z_vs_mu.csv"),
        &["test", "mu", "z_mean", "rattler_fraction"],
        &rows,
    )?;
    write_text(
        &out.join("fig1_z_vs_mu.svg"),
        &chart(
            "⟨Z⟩ against μ",
            "friction coefficient μ",
            "⟨Z⟩ = 2k/g",
            &series,
            true,
            false,
            true,
        ),
    )?;
    // 2. ⟨Z⟩ against kⁿ at μ = 10.
    let kn_rows: Vec<Fig2Row> = kn
        .iter()
        .map(|s| Fig2Row {
            test: s.test,
            kn: PRESETS[s.test as usize - 1].0,
            z_mean: s.z,
            rattler_fraction: s.rattler_fraction,
        })
        .collect();
    write_csv(
        &out.join("fig2_z_vs_kn.csv"),
        &["test", "kn", "z_mean", "rattler_fraction"],
        &kn_rows,
    )?;
    let s2 = vec![
        Series {
            name: "⟨Z⟩".into(),
            colour: PALETTE[0],
            points: kn_rows.iter().map(|r| (r.kn, r.z_mean)).collect(),
        },
        Series {
            name: "3 + 10 × rattler fraction".into(),
            colour: PALETTE[1],
            points: kn_rows
                .iter()
                .map(|r| (r.kn, 3.0 + 10.0 * r.rattler_fraction))
                .collect(),
        },
    ];
    write_text(
        &out.join("fig2_z_vs_kn.svg"),
        &chart(
            "⟨Z⟩ against kⁿ at μ = 10",
            "normal stiffness kⁿ (N/m)",
            "⟨Z⟩ (and 3 + 10 × rattler fraction)",
            &s2,
            true,
            false,
            true,
        ),
    )?;
    // 3. ⟨Z⟩max − ⟨Z⟩ against μ, power law.
    let mut rows = Vec::new();
    let mut s3 = Vec::new();
    let mut fits3: Vec<Option<PowerLaw>> = Vec::new();
    for test in 1..=3u32 {
        let st = of_test(test);
        let zmax = st.iter().map(|s| s.z).fold(f64::NEG_INFINITY, f64::max);
        let pts: Vec<(f64, f64)> = st.iter().map(|s| (s.mu, zmax - s.z)).collect();
        rows.extend(pts.iter().map(|p| Fig3Row {
            test,
            mu: p.0,
            zmax_minus_z: p.1,
        }));
        // The fall: 10⁻³ ≤ μ ≤ 1.
        fits3.push(power_law(
            &pts.iter()
                .copied()
                .filter(|p| p.0 >= 1e-3 && p.0 <= 1.0)
                .collect::<Vec<_>>(),
        ));
        s3.push(Series {
            name: format!("test {test}"),
            colour: PALETTE[test as usize - 1],
            points: pts,
        });
    }
    write_csv(
        &out.join("fig3_zmax_minus_z.csv"),
        &["test", "mu", "zmax_minus_z"],
        &rows,
    )?;
    write_text(
        &out.join("fig3_zmax_minus_z.svg"),
        &chart(
            "⟨Z⟩max − ⟨Z⟩ against μ",
            "μ",
            "⟨Z⟩max − ⟨Z⟩",
            &s3,
            true,
            true,
            true,
        ),
    )?;
    // 4. loop sums against μ (test 1).
    let t1 = of_test(1);
    let rows: Vec<Fig4Row> = t1
        .iter()
        .map(|s| Fig4Row {
            mu: s.mu,
            abs_alpha_odd: mean(&s.odd),
            abs_alpha_even: mean(&s.even_a),
            abs_beta_even: mean(&s.even_b),
        })
        .collect();
    write_csv(
        &out.join("fig4_loop_sums_vs_mu.csv"),
        &["mu", "abs_alpha_odd", "abs_alpha_even", "abs_beta_even"],
        &rows,
    )?;
    let getters: [fn(&Stage) -> f64; 3] =
        [|s| mean(&s.odd), |s| mean(&s.even_a), |s| mean(&s.even_b)];
    let mut s4 = Vec::new();
    let mut fits4 = Vec::new();
    for k in 0..3 {
        let pts: Vec<(f64, f64)> = t1.iter().map(|s| (s.mu, getters[k](s))).collect();
        fits4.push(power_law(
            &pts.iter()
                .copied()
                .filter(|p| p.0 < 1.0 && p.0 >= 1e-9)
                .collect::<Vec<_>>(),
        ));
        s4.push(Series {
            name: NAMES[k].into(),
            colour: PALETTE[k],
            points: pts,
        });
    }
    write_text(
        &out.join("fig4_loop_sums_vs_mu.svg"),
        &chart(
            "Mean loop sums against μ (test 1; from f_t)",
            "μ",
            "mean |loop sum| (N)",
            &s4,
            true,
            true,
            true,
        ),
    )?;
    // 5. distribution of the odd-loop sums at μ = 10⁻⁵.
    let at5 = t1.iter().min_by(|a, b| {
        (a.mu.log10() + 5.0)
            .abs()
            .total_cmp(&(b.mu.log10() + 5.0).abs())
    });
    let fit5: Option<GibbsFit> = at5.and_then(|s| gibbs_fit(&s.odd, 20, 200, 5));
    let mut rows = Vec::new();
    if let Some(f) = &fit5 {
        let m = f.moments.mean;
        let dens = f.histogram.density(f.moments.n);
        rows.extend(
            f.histogram
                .centres()
                .iter()
                .zip(&dens)
                .map(|(c, d)| Fig5Row {
                    x_over_mean: c / m,
                    density: d * m,
                    gibbs: (-c / m).exp(),
                }),
        );
        let model: Vec<(f64, f64)> = (0..60)
            .map(|k| k as f64 * 0.1)
            .map(|x| (x, (-x).exp()))
            .collect();
        write_text(
            &out.join("fig5_odd_loop_sums_mu1e-5.svg"),
            &chart(
                "Odd-loop sums at μ = 10⁻⁵ (normalised) and the Gibbs form e^(−x)",
                "|α| / ⟨|α|⟩",
                "density",
                &[
                    Series {
                        name: "data".into(),
                        colour: PALETTE[0],
                        points: rows.iter().map(|r| (r.x_over_mean, r.density)).collect(),
                    },
                    Series {
                        name: "e^(−x)".into(),
                        colour: PALETTE[1],
                        points: model,
                    },
                ],
                false,
                true,
                true,
            ),
        )?;
    }
    write_csv(
        &out.join("fig5_odd_loop_sums_mu1e-5.csv"),
        &["x_over_mean", "density", "gibbs"],
        &rows,
    )?;
    // 6. R² against μ.
    let mut rows = Vec::new();
    let mut s6: Vec<Series> = (0..3)
        .map(|k| Series {
            name: format!("R² {}", NAMES[k]),
            colour: PALETTE[k],
            points: vec![],
        })
        .collect();
    s6.push(Series {
        name: "R² of a true Gibbs sample".into(),
        colour: PALETTE[7],
        points: vec![],
    });
    for s in &t1 {
        for (k, xs) in [&s.odd, &s.even_a, &s.even_b].into_iter().enumerate() {
            if let Some(f) = gibbs_fit(xs, 20, 100, 6) {
                rows.push(Fig6Row {
                    mu: s.mu,
                    kind: NAMES[k],
                    r2: f.r2,
                    r2_gibbs_mean: f.r2_gibbs_mean,
                    r2_gibbs_sd: f.r2_gibbs_sd,
                    r2_gaussian: f.r2_gaussian,
                    excess_kurtosis: f.moments.excess_kurtosis,
                });
                s6[k].points.push((s.mu, f.r2));
                if k == 0 {
                    s6[3].points.push((s.mu, f.r2_gibbs_mean));
                }
            }
        }
    }
    write_csv(
        &out.join("fig6_r2_vs_mu.csv"),
        &[
            "mu",
            "kind",
            "r2",
            "r2_gibbs_mean",
            "r2_gibbs_sd",
            "r2_gaussian",
            "excess_kurtosis",
        ],
        &rows,
    )?;
    write_text(
        &out.join("fig6_r2_vs_mu.svg"),
        &chart(
            "R² of the Gibbs fit against μ (test 1)",
            "μ",
            "R² summed over bins",
            &s6,
            true,
            false,
            true,
        ),
    )?;
    // 7. loop lengths per μ.
    let mut rows = Vec::new();
    let mut s7: Vec<Series> = [3usize, 4, 5, 6]
        .iter()
        .enumerate()
        .map(|(k, g)| Series {
            name: format!("fraction of G = {g}{}", if *g == 6 { "+" } else { "" }),
            colour: PALETTE[k],
            points: vec![],
        })
        .collect();
    for s in &t1 {
        let total: usize = s.lengths.values().sum();
        rows.extend(
            s.lengths
                .iter()
                .map(|(&g, &count)| Fig7Row { mu: s.mu, g, count }),
        );
        for (k, g) in [3usize, 4, 5, 6].iter().enumerate() {
            let c: usize = s
                .lengths
                .iter()
                .filter(|(&l, _)| if *g == 6 { l >= 6 } else { l == *g })
                .map(|(_, &c)| c)
                .sum();
            s7[k].points.push((s.mu, c as f64 / total.max(1) as f64));
        }
    }
    write_csv(
        &out.join("fig7_loop_lengths.csv"),
        &["mu", "G", "count"],
        &rows,
    )?;
    write_text(
        &out.join("fig7_loop_lengths.svg"),
        &chart(
            "Loop lengths against μ (test 1)",
            "μ",
            "fraction of loops",
            &s7,
            true,
            false,
            true,
        ),
    )?;
    // Claims.
    let plateau = |test: u32| -> (f64, f64) {
        let z: Vec<f64> = of_test(test)
            .iter()
            .filter(|s| s.mu <= 1e-3)
            .map(|s| s.z)
            .collect();
        (
            z.iter().copied().fold(f64::INFINITY, f64::min),
            z.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let high: Vec<f64> = t1.iter().filter(|s| s.mu >= 3.0).map(|s| s.z).collect();
    let at = |mu: f64| t1.iter().find(|s| (s.mu - mu).abs() < 1e-9 * mu.max(1.0));
    let drop = at(0.025).zip(at(1.0)).map(|(lo, hi)| lo.z - hi.z);
    let spread = (!high.is_empty()).then(|| {
        high.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - high.iter().copied().fold(f64::INFINITY, f64::min)
    });
    let mut kn_sorted: Vec<(f64, f64, f64)> = kn_rows
        .iter()
        .map(|r| (r.kn, r.z_mean, r.rattler_fraction))
        .collect();
    kn_sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(vec![
        claims::low_mu_plateau(&[plateau(1), plateau(2), plateau(3)]),
        claims::steep_fall(drop, spread),
        claims::stiffness_plunge(&kn_sorted),
        claims::zmax_exponent(fits3.first().and_then(|f| f.as_ref())),
        claims::loop_sums_proportional(&fits4, &NAMES),
        claims::gibbs(fit5.as_ref()),
    ])
}
