//! `hyperstat reproduce`: the seed's protocol (the science is in `hyperstat::reproduce`).

use hyperstat::reproduce::{self, ReproduceParams};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `reproduce`.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder (figures, CSVs, report.md, and the sweeps' own folders).
    #[arg(long, default_value = "out/reproduce")]
    pub out: PathBuf,
    /// Small scenes (300 disks for tests 1–3, 150 disks for the kⁿ sweep over tests 1–12).
    #[arg(long)]
    pub quick: bool,
    /// Run the kⁿ sweep over tests 1..=K only (default: 15, quick: 12).
    #[arg(long)]
    pub kn_tests: Option<u32>,
    /// Leave out test 7's ladder (on by default in full mode, off in quick mode).
    #[arg(long)]
    pub no_test7: bool,
    /// Sweeps run side by side, one thread each (the results do not depend on it).
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
}

/// Run `reproduce`.
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let mut p = ReproduceParams::new(a.quick);
    if let Some(k) = a.kn_tests {
        p.kn_tests = k;
    }
    p.test7 &= !a.no_test7;
    p.jobs = a.jobs;
    let s = reproduce::run(&a.out, &p, &|m| note!("{m}"))?;
    outln!("{}", s.report.split("\n## ").next().unwrap_or(""));
    outln!(
        "wrote {}/report.md, table1.csv and {} figures in {:.0} s",
        a.out.display(),
        reproduce::FIGURES.len(),
        s.seconds
    );
    Ok(ExitCode::SUCCESS)
}
