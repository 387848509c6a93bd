//! `hyperstat bench`: speed against accuracy of every solver, and where each one breaks.
//!
//! Writes `DIR/speed_accuracy.csv`, `DIR/speed_accuracy.svg`, `DIR/failures.csv` and
//! `DIR/failures.md`. Packings are rolling depositions (square boxes, radii U[0.1, 0.15] mm,
//! seed 7); the right-hand side is random loop sums in [−1, 1] N (seed 11), so that the exact
//! rational solution is the reference wherever it is computed.

use hyperstat::contact::{self, ContactNetwork, ContactParams};
use hyperstat::draw::chart::{loglog, Series, PALETTE};
use hyperstat::exact::{ring, IntMatrix};
use hyperstat::loops::{faces::faces, Loop};
use hyperstat::scene::{generate, Packing};
use hyperstat::solve::linear::{self, System};
use hyperstat::solve::{cone, forces, Method, Solution, SolveParams, SolveStatus};
use hyperstat::stability::{self, rows::LoopChoice, rows::LoopRows};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `bench`.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "out/bench")]
    pub out: PathBuf,
    /// Small sizes only (10 … 1000 grains), under two minutes.
    #[arg(long)]
    pub quick: bool,
}

/// A row of `speed_accuracy.csv`.
#[derive(serde::Serialize)]
struct Row {
    method: String,
    grains: usize,
    unknowns: usize,
    time_s: f64,
    error: Option<f64>,
    #[serde(rename = "error_kind")]
    kind: &'static str,
    status: String,
}

/// A row of `failures.csv`.
#[derive(serde::Serialize)]
struct FailureRow<'a> {
    scenario: &'a str,
    method: &'a str,
    status: &'a str,
    error: &'a str,
    detail: &'a str,
}

fn network(p: &Packing) -> ContactNetwork {
    let params = ContactParams::default();
    ContactNetwork::build(
        p,
        &contact::detect(p, &params).expect("generated packings are valid"),
        &params,
    )
}

/// The augmented system of a packing with a safe drop and random loop sums.
fn system(p: &Packing, net: &ContactNetwork, seed: u64, spread: f64) -> System {
    let f = faces(p, net);
    let lr = LoopRows::build(p, net, &f, LoopChoice::Faces(None));
    let rows = lr.row_loops();
    let mut sys = forces::tangential_system(
        p,
        net,
        &rows,
        &lr.torque_rows_dropped,
        forces::LoopSums::Zero,
        None,
    );
    let mut rng = hyperstat::rng::Rng::new(seed);
    for v in sys.b.iter_mut().skip(net.g) {
        let mag = if spread > 0.0 {
            10f64.powf(rng.range(-spread, spread))
        } else {
            1.0
        };
        *v = rng.range(-1.0, 1.0) * mag;
    }
    sys
}

fn error_of(s: &Solution, exact: Option<&[f64]>) -> (Option<f64>, &'static str) {
    match (&s.x, exact) {
        (Some(x), Some(e)) => {
            let emax = e
                .iter()
                .map(|v| v.abs())
                .fold(0.0, f64::max)
                .max(f64::MIN_POSITIVE);
            (
                Some(
                    x.iter()
                        .zip(e)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max)
                        / emax,
                ),
                "vs-exact",
            )
        }
        (Some(_), None) => (s.residual, "residual"),
        _ => (None, "none"),
    }
}

/// A CSV row of one solve.
fn row(method: String, grains: usize, unknowns: usize, s: &Solution, exact: Option<&[f64]>) -> Row {
    let (error, kind) = error_of(s, exact);
    Row {
        method,
        grains,
        unknowns,
        time_s: s.time_s,
        error,
        kind,
        status: status(s),
    }
}

fn status(s: &Solution) -> String {
    format!("{:?}", s.status)
}

/// Run `bench`.
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    std::fs::create_dir_all(&a.out).map_err(|source| hyperstat::Error::Write {
        file: a.out.display().to_string(),
        source,
    })?;
    let sizes: &[usize] = if a.quick {
        &[10, 30, 100, 300, 1000]
    } else {
        &[10, 30, 100, 300, 1000, 3000, 10_000, 30_000, 100_000]
    };
    let p = SolveParams {
        // The exact rational elimination grows fast (1 s at 600 unknowns, 80 s at 2000).
        exact_max: if a.quick { 700 } else { 2500 },
        ..Default::default()
    };
    let t_all = std::time::Instant::now();
    let mut rows: Vec<Row> = Vec::new();
    for &n in sizes {
        let pk = generate::deposition(&generate::DepositionParams::square(n, 7));
        let net = network(&pk);
        let sys = system(&pk, &net, 11, 0.0);
        let exact = linear::solve(&sys, Method::Exact, &p);
        let xe = exact.x.clone();
        for s in [
            exact,
            linear::solve(&sys, Method::SparseLu, &p),
            linear::solve(&sys, Method::DenseLu, &p),
            linear::solve(&sys, Method::DenseQr, &p),
        ] {
            if s.status == SolveStatus::Skipped {
                continue;
            }
            rows.push(row(s.method.name().into(), n, sys.n, &s, xe.as_deref()));
        }
        if sys.n <= 70_000 {
            for tol in [1e-4, 1e-8, 1e-12] {
                let s = linear::clarabel(&sys, tol, &p);
                rows.push(row(
                    format!("clarabel-{tol:e}"),
                    n,
                    sys.n,
                    &s,
                    xe.as_deref(),
                ));
            }
        }
        note!(
            "bench: {n} grains ({} unknowns) done, {:.1} s so far",
            sys.n,
            t_all.elapsed().as_secs_f64()
        );
    }
    hyperstat::output::write_csv(&a.out.join("speed_accuracy.csv"), &[], &rows)?;
    let mut names: Vec<String> = rows.iter().map(|r| r.method.clone()).collect();
    names.dedup();
    names.sort();
    names.dedup();
    let series: Vec<Series> = names
        .iter()
        .enumerate()
        .map(|(k, name)| Series {
            name: name.clone(),
            colour: PALETTE[k % PALETTE.len()],
            // Exact errors are 0 (or rounding): drawn at 1e-17 so they show.
            points: rows
                .iter()
                .filter(|r| &r.method == name)
                .filter_map(|r| r.error.map(|e| (r.time_s, e.max(1e-17))))
                .collect(),
        })
        .collect();
    write(
        &a.out.join("speed_accuracy.svg"),
        &loglog(
            "Tangential forces from loop sums: time against error",
            "wall time (s)",
            "max error / max |f_t| (vs exact; residual where no exact)",
            &series,
        ),
    )?;
    let failures = failure_table(&p);
    let mut md = String::from(
        "| scenario | method | status | error | what the tool does |\n|---|---|---|---|---|\n",
    );
    for f in &failures {
        let _ = writeln!(md, "| {} | {} | {} | {} | {} |", f.0, f.1, f.2, f.3, f.4);
    }
    let frows: Vec<FailureRow> = failures
        .iter()
        .map(|f| FailureRow {
            scenario: &f.0,
            method: &f.1,
            status: &f.2,
            error: &f.3,
            detail: &f.4,
        })
        .collect();
    hyperstat::output::write_csv(&a.out.join("failures.csv"), &[], &frows)?;
    write(&a.out.join("failures.md"), &md)?;
    outln!("{md}");
    outln!(
        "wrote {}/speed_accuracy.csv, speed_accuracy.svg, failures.csv, failures.md in {:.1} s",
        a.out.display(),
        t_all.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

fn write(path: &std::path::Path, s: &str) -> anyhow::Result<()> {
    std::fs::write(path, s).map_err(|source| hyperstat::Error::Write {
        file: path.display().to_string(),
        source,
    })?;
    Ok(())
}

fn int_system(m: IntMatrix, b: Vec<f64>) -> System {
    System::from_int(m, b, None)
}

type Failure = (String, String, String, String, String);

/// Scenes that push each method to its limit, and what each method says.
fn failure_table(p: &SolveParams) -> Vec<Failure> {
    let mut out: Vec<Failure> = Vec::new();
    let e = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.1e}"));
    let mut run_all = |name: &str, sys: &System, detail_ok: &str| {
        let exact = linear::solve(sys, Method::Exact, p);
        let xe = exact.x.clone();
        let runs: Vec<(String, Solution)> = vec![
            ("exact".into(), exact),
            ("sparse-lu".into(), linear::solve(sys, Method::SparseLu, p)),
            ("dense-lu".into(), linear::solve(sys, Method::DenseLu, p)),
            ("dense-qr".into(), linear::solve(sys, Method::DenseQr, p)),
            ("clarabel-1e-8".into(), linear::clarabel(sys, 1e-8, p)),
        ];
        for (label, s) in runs {
            let (err, _) = error_of(&s, xe.as_deref());
            let detail = match s.status {
                SolveStatus::Solved => detail_ok.to_string(),
                SolveStatus::Singular => "reported singular (non-finite solve, zero pivot or exact elimination); no forces given".into(),
                SolveStatus::IllConditioned => format!("flagged ill-conditioned (condition {})", e(s.condition)),
                SolveStatus::Inaccurate => format!("flagged inaccurate (residual {})", e(s.residual)),
                SolveStatus::Skipped => "skipped (too large)".into(),
            };
            out.push((
                name.into(),
                label,
                format!("{:?}", s.status),
                e(err),
                detail,
            ));
        }
    };
    // 1. A singular augmented system: the hexagonal patch, every drop singular.
    let hex = generate::hex_patch(4, 3);
    let net = network(&hex);
    let f = faces(&hex, &net);
    let loops: Vec<&Loop> = f.cycles.iter().flatten().collect();
    let rows: Vec<&Loop> = loops.iter().take(loops.len() - 1).copied().collect();
    let mut sys = forces::tangential_system(&hex, &net, &rows, &[], forces::LoopSums::Zero, None);
    for (i, v) in sys.b.iter_mut().enumerate().skip(net.g) {
        *v = (i % 3) as f64 - 1.0;
    }
    run_all(
        "singular augmented system (hex patch)",
        &sys,
        "solved: the right-hand side happens to be consistent",
    );
    // 2. An even ring (singular) and a very long odd ring.
    run_all(
        "even ring, G = 1000 (singular)",
        &int_system(
            ring::ring_matrix(1000),
            (0..1000).map(|i| (i % 7) as f64).collect(),
        ),
        "solved",
    );
    run_all(
        "odd ring, G = 100001 (very long loop)",
        &int_system(
            ring::ring_matrix(100_001),
            (0..100_001).map(|i| (i % 7) as f64 - 3.0).collect(),
        ),
        "solved; condition grows like G",
    );
    // 3. Loop sums spread over 10 orders of magnitude.
    let pk = generate::deposition(&generate::DepositionParams::square(1681, 7));
    let net = network(&pk);
    run_all(
        "loop sums over 10 decades (1681 grains)",
        &system(&pk, &net, 5, 5.0),
        "solved; normwise error small, small loops lose relative digits",
    );
    // 4. The friction coefficient from 1e-9 to 1e6 (cone check, 300 grains).
    let pk = generate::deposition(&generate::DepositionParams::square(300, 7));
    let net = network(&pk);
    let st = stability::assemble(&pk, &net);
    for mu in [1e-9, 1e-6, 1e-3, 0.1, 1.0, 1e3, 1e6] {
        let c = cone::check(&net, &st, mu, None, &cone::ConeParams::default());
        out.push((
            format!("friction cone, μ = {mu:e} (300 grains)"),
            "clarabel".into(),
            format!("{:?}", c.feasible),
            c.max_mobilization
                .map_or("-".into(), |m| format!("mobilization {m:.3}")),
            format!(
                "Clarabel {} in {} iterations, {:.2} s; {}",
                c.status,
                c.iterations,
                c.time_s,
                c.recheck()
            ),
        ));
    }
    // 5. Near-degenerate contact geometry: a grain held by two nearly horizontal contacts (a
    // flat arch between walls): the forces grow like 1/sag and the normal matrix's condition
    // like 1/sag².
    for sag in [1e-1, 1e-3, 1e-5] {
        let pk = generate::near_flat_arch(sag);
        let net = network(&pk);
        let st = stability::assemble(&pk, &net);
        let nf = forces::normal(&st, &vec![0.0; net.k()], p);
        out.push((
            format!("near-flat support, sag {sag:e} r"),
            format!("normal forces, f_t = 0 ({})", nf.kind),
            format!("{:?}", nf.status),
            format!("residual {}", e(nf.residual)),
            format!(
                "condition of the augmented system {} (about κ(A₁); flagged above {:.0e})",
                e(nf.condition),
                p.cond_max
            ),
        ));
        let c = cone::check(&net, &st, 0.5, None, &cone::ConeParams::default());
        let wmax = st.w.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let fmax = c
            .f_n
            .as_ref()
            .map(|f| f.iter().fold(0.0f64, |a, b| a.max(*b)) / wmax);
        out.push((
            format!("near-flat support, sag {sag:e} r"),
            "clarabel, μ = 0.5".into(),
            format!("{:?}", c.feasible),
            fmax.map_or("-".into(), |m| format!("max f_n / weight {m:.1e}")),
            format!(
                "Clarabel {} in {} iterations; {}",
                c.status,
                c.iterations,
                c.recheck()
            ),
        ));
    }
    out
}
