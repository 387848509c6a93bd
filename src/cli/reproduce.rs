//! `hyperstat reproduce`: the seed's protocol, its seven figures, their data and a claims table.

use hyperstat::analyze::{analyze, AnalyzeParams};
use hyperstat::dem::params::{LADDER, PRESETS};
use hyperstat::dem::sweep::{self, SweepParams};
use hyperstat::draw::chart::{chart, Series, PALETTE};
use hyperstat::stability::moments::alpha_beta;
use hyperstat::stats::{gibbs_fit, power_law};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `reproduce`.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder (figures, CSVs, report.md, and the sweeps' own folders).
    #[arg(long, default_value = "out/reproduce")]
    pub out: PathBuf,
    /// Small scenes (300 disks for tests 1–3, 150 disks for the kⁿ sweep over tests 1–12), under
    /// two minutes.
    #[arg(long)]
    pub quick: bool,
    /// Run the kⁿ sweep over tests 1..=K only (default: 15, quick: 12). The stiffest presets
    /// dominate: the full 15-test sweep at 1681 disks is estimated at about 10 hours here.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=15))]
    pub kn_tests: Option<u32>,
}

struct Stage {
    test: u32,
    mu: f64,
    z: f64,
    rattler_fraction: f64,
    /// |α| of odd loops, |α| of even loops, |β| of even loops (from f_t).
    odd: Vec<f64>,
    even_a: Vec<f64>,
    even_b: Vec<f64>,
    /// Loop-length histogram.
    lengths: std::collections::BTreeMap<usize, usize>,
}

fn read_stage(dir: &Path, rec: &sweep::StageRecord, test: u32) -> anyhow::Result<Stage> {
    let (p, _) = hyperstat::scene::load(&dir.join(&rec.file), None, &Default::default())?;
    let n = p.len();
    let a = analyze(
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

fn write(path: &Path, s: &str) -> anyhow::Result<()> {
    std::fs::write(path, s).map_err(|source| hyperstat::Error::Write {
        file: path.display().to_string(),
        source,
    })?;
    Ok(())
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Run `reproduce`.
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    std::fs::create_dir_all(&a.out).map_err(|source| hyperstat::Error::Write {
        file: a.out.display().to_string(),
        source,
    })?;
    let t0 = std::time::Instant::now();
    let (n_mu, n_kn, kn_tests, e_tol) = if a.quick {
        (300usize, 150usize, 12u32, 1e-6)
    } else {
        (1681, 1681, 15, 1e-8)
    };
    let kn_tests = a.kn_tests.unwrap_or(kn_tests);
    let width = |n: usize| 0.01 * (n as f64 / 1681.0).sqrt();
    // Expected time from this machine's measured rate (3e7 particle-steps/s, test 1 ladder 222 s).
    let kn_factor: f64 = PRESETS
        .iter()
        .take(kn_tests as usize)
        .map(|p| (p.0 / PRESETS[0].0).sqrt())
        .sum();
    let est = if a.quick {
        60.0 + 0.25 * kn_factor
    } else {
        3.0 * 222.0 + 45.0 * kn_factor
    };
    note!("reproduce: tests 1–3 over the {}-value ladder ({n_mu} disks) and tests 1–{kn_tests} at μ = 10 ({n_kn} disks); expected about {:.0} min", LADDER.len(), est / 60.0);
    let mut stages: Vec<Stage> = Vec::new();
    for test in 1..=3u32 {
        let dir = a.out.join(format!("mu-ladder/test-{test:02}"));
        let sp = SweepParams {
            n: n_mu,
            width: width(n_mu),
            e_tol,
            max_steps: if a.quick { 1_000_000 } else { 3_000_000 },
            ..SweepParams::seed_protocol(test)
        };
        let recs = sweep::sweep(&dir, &sp, true, |m| note!("  test {test}: {m}"))?;
        for r in &recs {
            stages.push(read_stage(&dir, r, test)?);
        }
        note!(
            "reproduce: test {test} ladder done ({:.0} s)",
            t0.elapsed().as_secs_f64()
        );
    }
    let mut kn_rows: Vec<(u32, f64, f64, f64)> = Vec::new();
    for test in 1..=kn_tests {
        let dir = a.out.join(format!("kn/test-{test:02}"));
        let sp = SweepParams {
            n: n_kn,
            width: width(n_kn),
            e_tol,
            ladder: vec![1e6, 10.0],
            max_steps: 20_000_000,
            ..SweepParams::seed_protocol(test)
        };
        let recs = sweep::sweep(&dir, &sp, true, |m| note!("  kn test {test}: {m}"))?;
        let st = read_stage(&dir, recs.last().expect("two stages"), test)?;
        kn_rows.push((
            test,
            PRESETS[test as usize - 1].0,
            st.z,
            st.rattler_fraction,
        ));
        note!(
            "reproduce: kⁿ test {test} done ({:.0} s)",
            t0.elapsed().as_secs_f64()
        );
    }
    let out = &a.out;
    // 1. ⟨Z⟩ against μ.
    let mut csv = String::from("test,mu,z_mean,rattler_fraction\n");
    let mut series = Vec::new();
    for test in 1..=3u32 {
        let pts: Vec<(f64, f64)> = stages
            .iter()
            .filter(|s| s.test == test)
            .map(|s| (s.mu, s.z))
            .collect();
        for s in stages.iter().filter(|s| s.test == test) {
            let _ = writeln!(
                csv,
                "{test},{:e},{:.6},{:.5}",
                s.mu, s.z, s.rattler_fraction
            );
        }
        series.push(Series {
            name: format!(
                "test {test} (kⁿ = {:.2e} N/m)",
                PRESETS[test as usize - 1].0
            ),
            colour: PALETTE[test as usize - 1],
            points: pts,
        });
    }
    write(&out.join("fig1_z_vs_mu.csv"), &csv)?;
    write(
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
    let mut csv = String::from("test,kn,z_mean,rattler_fraction\n");
    for r in &kn_rows {
        let _ = writeln!(csv, "{},{:e},{:.6},{:.5}", r.0, r.1, r.2, r.3);
    }
    write(&out.join("fig2_z_vs_kn.csv"), &csv)?;
    let s2 = vec![
        Series {
            name: "⟨Z⟩".into(),
            colour: PALETTE[0],
            points: kn_rows.iter().map(|r| (r.1, r.2)).collect(),
        },
        Series {
            name: "3 + 10 × rattler fraction".into(),
            colour: PALETTE[1],
            points: kn_rows.iter().map(|r| (r.1, 3.0 + 10.0 * r.3)).collect(),
        },
    ];
    write(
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
    let mut csv = String::from("test,mu,zmax_minus_z\n");
    let mut s3 = Vec::new();
    let mut fits3 = Vec::new();
    for test in 1..=3u32 {
        let st: Vec<&Stage> = stages.iter().filter(|s| s.test == test).collect();
        let zmax = st.iter().map(|s| s.z).fold(f64::NEG_INFINITY, f64::max);
        let pts: Vec<(f64, f64)> = st.iter().map(|s| (s.mu, zmax - s.z)).collect();
        for p in &pts {
            let _ = writeln!(csv, "{test},{:e},{:.6}", p.0, p.1);
        }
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
    write(&out.join("fig3_zmax_minus_z.csv"), &csv)?;
    write(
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
    let t1: Vec<&Stage> = stages.iter().filter(|s| s.test == 1).collect();
    let mut csv = String::from("mu,abs_alpha_odd,abs_alpha_even,abs_beta_even\n");
    for s in &t1 {
        let _ = writeln!(
            csv,
            "{:e},{:.6e},{:.6e},{:.6e}",
            s.mu,
            mean(&s.odd),
            mean(&s.even_a),
            mean(&s.even_b)
        );
    }
    write(&out.join("fig4_loop_sums_vs_mu.csv"), &csv)?;
    let names = ["⟨|α|⟩ odd", "⟨|α|⟩ even", "⟨|β|⟩ even"];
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
            name: names[k].into(),
            colour: PALETTE[k],
            points: pts,
        });
    }
    write(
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
    let fit5 = at5.and_then(|s| gibbs_fit(&s.odd, 20, 200, 5));
    let mut csv = String::from("x_over_mean,density,gibbs\n");
    if let Some(f) = &fit5 {
        let m = f.moments.mean;
        for (c, d) in f
            .histogram
            .centres()
            .iter()
            .zip(f.histogram.density(f.moments.n))
        {
            let _ = writeln!(csv, "{:.5},{:.5e},{:.5e}", c / m, d * m, (-c / m).exp());
        }
        let pts: Vec<(f64, f64)> = f
            .histogram
            .centres()
            .iter()
            .zip(f.histogram.density(f.moments.n))
            .map(|(c, d)| (c / m, d * m))
            .collect();
        let model: Vec<(f64, f64)> = (0..60)
            .map(|k| k as f64 * 0.1)
            .map(|x| (x, (-x).exp()))
            .collect();
        write(
            &out.join("fig5_odd_loop_sums_mu1e-5.svg"),
            &chart(
                "Odd-loop sums at μ = 10⁻⁵ (normalised) and the Gibbs form e^(−x)",
                "|α| / ⟨|α|⟩",
                "density",
                &[
                    Series {
                        name: "data".into(),
                        colour: PALETTE[0],
                        points: pts,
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
    write(&out.join("fig5_odd_loop_sums_mu1e-5.csv"), &csv)?;
    // 6. R² against μ.
    let mut csv =
        String::from("mu,kind,r2,r2_gibbs_mean,r2_gibbs_sd,r2_gaussian,excess_kurtosis\n");
    let mut s6: Vec<Series> = (0..3)
        .map(|k| Series {
            name: format!("R² {}", names[k]),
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
                let _ = writeln!(
                    csv,
                    "{:e},{},{:.5},{:.5},{:.5},{:.5},{:.3}",
                    s.mu,
                    names[k],
                    f.r2,
                    f.r2_gibbs_mean,
                    f.r2_gibbs_sd,
                    f.r2_gaussian,
                    f.moments.excess_kurtosis
                );
                s6[k].points.push((s.mu, f.r2));
                if k == 0 {
                    s6[3].points.push((s.mu, f.r2_gibbs_mean));
                }
            }
        }
    }
    write(&out.join("fig6_r2_vs_mu.csv"), &csv)?;
    write(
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
    let mut csv = String::from("mu,G,count\n");
    let mut s7: Vec<Series> = Vec::new();
    for (k, g) in [3usize, 4, 5, 6].iter().enumerate() {
        s7.push(Series {
            name: format!("fraction of G = {g}{}", if *g == 6 { "+" } else { "" }),
            colour: PALETTE[k],
            points: vec![],
        });
    }
    for s in &t1 {
        let total: usize = s.lengths.values().sum();
        for (&g, &c) in &s.lengths {
            let _ = writeln!(csv, "{:e},{g},{c}", s.mu);
        }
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
    write(&out.join("fig7_loop_lengths.csv"), &csv)?;
    write(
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
    let verdict = |b: Option<bool>| match b {
        Some(true) => "holds",
        Some(false) => "does not",
        None => "partly",
    };
    let mut claims = Vec::new();
    let plateau = |test: u32| -> (f64, f64) {
        let z: Vec<f64> = stages
            .iter()
            .filter(|s| s.test == test && s.mu <= 1e-3)
            .map(|s| s.z)
            .collect();
        (
            z.iter().copied().fold(f64::INFINITY, f64::min),
            z.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let (p1, p2, p3) = (plateau(1), plateau(2), plateau(3));
    let flat = [p1, p2, p3].iter().all(|p| p.1 - p.0 < 0.02);
    let falls = p1.1 > p2.1 && p2.1 > p3.1;
    claims.push(("1", "a plateau of ⟨Z⟩ for μ from 10⁻⁹ to 10⁻³ that falls with stiffness", format!("spread over μ ≤ 10⁻³: {:.3}, {:.3}, {:.3}; plateau values {:.3}, {:.3}, {:.3} (tests 1, 2, 3)", p1.1 - p1.0, p2.1 - p2.0, p3.1 - p3.0, p1.1, p2.1, p3.1), verdict(if flat && falls { Some(true) } else if flat || falls { None } else { Some(false) })));
    let high: Vec<f64> = stages
        .iter()
        .filter(|s| s.test == 1 && s.mu >= 3.0)
        .map(|s| s.z)
        .collect();
    let fall_ok = t1
        .iter()
        .find(|s| (s.mu - 0.025).abs() < 1e-9)
        .zip(t1.iter().find(|s| (s.mu - 1.0).abs() < 1e-9))
        .map(|(lo, hi)| lo.z - hi.z);
    claims.push((
        "1",
        "a steep fall from about μ = 0.025 to 1, then a plateau",
        format!(
            "test 1: ⟨Z⟩(0.025) − ⟨Z⟩(1) = {:.3}; spread over μ ≥ 3: {:.3}",
            fall_ok.unwrap_or(f64::NAN),
            high.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - high.iter().copied().fold(f64::INFINITY, f64::min)
        ),
        verdict(fall_ok.map(|d| d > 0.3)),
    ));
    let (z_first, z_last) = (kn_rows.first().map(|r| r.2), kn_rows.last().map(|r| r.2));
    let ratt_hi = kn_rows
        .iter()
        .filter(|r| r.1 > 1e8)
        .map(|r| r.3)
        .fold(0.0, f64::max);
    let ratt_lo = kn_rows
        .iter()
        .filter(|r| r.1 <= 1e8)
        .map(|r| r.3)
        .fold(0.0, f64::max);
    claims.push(("2", "⟨Z⟩ at μ = 10 falls towards 3 as kⁿ grows; a plunge above 10⁸ from rattlers", format!("⟨Z⟩ {:.3} at kⁿ = {:.2e} to {:.3} at {:.2e}; max rattler fraction {:.3} above 10⁸, {:.3} below", z_first.unwrap_or(f64::NAN), kn_rows.first().map_or(0.0, |r| r.1), z_last.unwrap_or(f64::NAN), kn_rows.last().map_or(0.0, |r| r.1), ratt_hi, ratt_lo), verdict(z_first.zip(z_last).map(|(f, l)| l < f && (l - 3.0).abs() < (f - 3.0).abs()).and_then(|t| if t && ratt_hi > ratt_lo { Some(true) } else if t { None } else { Some(false) }))));
    let f3 = fits3.first().cloned().flatten();
    claims.push((
        "3",
        "⟨Z⟩max − ⟨Z⟩ ∝ μ^0.30 (fit over 10⁻³ ≤ μ ≤ 1)",
        f3.as_ref().map_or("no fit".into(), |f| {
            format!(
                "test 1: exponent {:.3} ± {:.3} ({} points)",
                f.exponent, f.exponent_se, f.points
            )
        }),
        verdict(
            f3.as_ref()
                .map(|f| (f.exponent - 0.30).abs() <= 2.0 * f.exponent_se.max(0.02)),
        ),
    ));
    let f4: Vec<String> = fits4
        .iter()
        .zip(names)
        .map(|(f, n)| {
            f.as_ref().map_or(format!("{n}: no fit"), |f| {
                format!("{n}: {:.3} ± {:.3}", f.exponent, f.exponent_se)
            })
        })
        .collect();
    let prop = fits4
        .iter()
        .all(|f| f.as_ref().is_some_and(|f| (f.exponent - 1.0).abs() < 0.2));
    let some = fits4
        .iter()
        .any(|f| f.as_ref().is_some_and(|f| (f.exponent - 1.0).abs() < 0.2));
    claims.push((
        "4",
        "mean loop sums ∝ μ below μ = 1",
        f4.join("; "),
        verdict(if prop {
            Some(true)
        } else if some {
            None
        } else {
            Some(false)
        }),
    ));
    claims.push(("5", "the odd-loop sums at μ = 10⁻⁵ are exponentially (Gibbs) distributed", fit5.as_ref().map_or("no data".into(), |f| format!("R² = {:.3} (a true Gibbs sample: {:.3} ± {:.3}); Gaussian R² = {:.3}; excess kurtosis {:.2} (Gibbs 6, Gaussian 0); {} loops", f.r2, f.r2_gibbs_mean, f.r2_gibbs_sd, f.r2_gaussian, f.moments.excess_kurtosis, f.moments.n)), verdict(fit5.as_ref().map(|f| f.r2 >= f.r2_gibbs_mean - 3.0 * f.r2_gibbs_sd).and_then(|ok| if ok { Some(true) } else if fit5.as_ref().is_some_and(|f| f.r2 > 0.8) { None } else { Some(false) }))));
    let mut md = String::from("# hyperstat reproduce\n\n");
    let _ = writeln!(md, "{} mode: tests 1–3 over the μ ladder with {n_mu} disks, tests 1–{kn_tests} at μ = 10 with {n_kn} disks; settled to ⟨E*⟩ < {e_tol:e}; {:.0} s in all. Loop sums are from the DEM's f_t (the contacts also carry rolling moments; see `analyze`'s `loop_sums.corrected`); the outer face along the free surface is left out of the loop statistics.\n", if a.quick { "Quick" } else { "Full" }, t0.elapsed().as_secs_f64());
    md.push_str("| # | the seed's claim | measured | verdict |\n|---|---|---|---|\n");
    for c in &claims {
        let _ = writeln!(md, "| {} | {} | {} | {} |", c.0, c.1, c.2, c.3);
    }
    md.push_str("\nVerdict rules: 1 holds when the spread over μ ≤ 10⁻³ is below 0.02 and the plateau falls from test 1 to 3; the fall holds when ⟨Z⟩ drops by more than 0.3 from μ = 0.025 to 1; 3 holds when the exponent is within two standard errors (at least 0.02) of 0.30; 4 when every exponent is within 0.2 of 1; 5 when R² is within three Monte Carlo standard deviations of a true Gibbs sample's. \"partly\": some of the claim.\n\n");
    for (f, t) in [
        ("fig1_z_vs_mu", "1. ⟨Z⟩ against μ"),
        ("fig2_z_vs_kn", "2. ⟨Z⟩ against kⁿ at μ = 10"),
        ("fig3_zmax_minus_z", "3. ⟨Z⟩max − ⟨Z⟩"),
        ("fig4_loop_sums_vs_mu", "4. Loop sums against μ"),
        ("fig5_odd_loop_sums_mu1e-5", "5. Odd-loop sums at μ = 10⁻⁵"),
        ("fig6_r2_vs_mu", "6. R² against μ"),
        ("fig7_loop_lengths", "7. Loop lengths against μ"),
    ] {
        let _ = writeln!(
            md,
            "## {t}\n\n![{t}]({f}.svg)\n\nData: [{f}.csv]({f}.csv)\n"
        );
    }
    write(&out.join("report.md"), &md)?;
    outln!("{}", md.split("\n## ").next().unwrap_or(""));
    outln!(
        "wrote {}/report.md and 7 figures in {:.0} s",
        out.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}
