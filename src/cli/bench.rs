//! `hyperstat bench`: speed against accuracy of every solver, and where each one breaks.
//!
//! Writes `DIR/speed_accuracy.csv`, `DIR/speed_accuracy.svg`, `DIR/failures.csv` and
//! `DIR/failures.md`. Packings are rolling depositions (square boxes, radii U[0.1, 0.15] mm,
//! seed 7); the right-hand side is random loop sums in [−1, 1] N (seed 11), so that the exact
//! rational solution is the reference wherever it is computed. The sweep is
//! [`hyperstat::speed_accuracy`] and the table [`hyperstat::failure_table`]; this file writes them.

use hyperstat::failure_table;
use hyperstat::solve::SolveParams;
use hyperstat::speed_accuracy::{self, FULL_SIZES, QUICK_SIZES};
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

/// Run `bench`.
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    std::fs::create_dir_all(&a.out).map_err(|source| hyperstat::Error::Write {
        file: a.out.display().to_string(),
        source,
    })?;
    let sizes: &[usize] = if a.quick { &QUICK_SIZES } else { &FULL_SIZES };
    let p = SolveParams {
        // The exact rational elimination grows fast (1 s at 600 unknowns, 80 s at 2000).
        exact_max: if a.quick { 700 } else { 2500 },
        ..Default::default()
    };
    let t_all = std::time::Instant::now();
    let rows = speed_accuracy::sweep(sizes, &p, |n, unknowns| {
        note!(
            "bench: {n} grains ({unknowns} unknowns) done, {:.1} s so far",
            t_all.elapsed().as_secs_f64()
        );
    });
    hyperstat::output::write_csv(&a.out.join("speed_accuracy.csv"), &[], &rows)?;
    write(
        &a.out.join("speed_accuracy.svg"),
        &speed_accuracy::chart(&rows),
    )?;
    let failures = failure_table::failure_table(&p);
    let mut md = String::from(
        "| scenario | method | status | error | what the tool does |\n|---|---|---|---|---|\n",
    );
    for f in &failures {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            f.scenario, f.method, f.status, f.error, f.detail
        );
    }
    hyperstat::output::write_csv(&a.out.join("failures.csv"), &[], &failures)?;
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
