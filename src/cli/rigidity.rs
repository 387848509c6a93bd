//! `hyperstat rigidity`: rigid clusters, floppy modes and over-constrained contacts.

use super::analyze::{contact_params, load, read_options, InputArgs};
use hyperstat::analyze::analyze;
use hyperstat::params::AnalyzeParams;
use hyperstat::rigidity::{Method, ModelParams, RigidityParams};
use std::path::PathBuf;
use std::process::ExitCode;

/// The constraint model's options (shared with `analyze --rigidity`).
#[derive(clap::Args, Clone)]
pub struct ModelArgs {
    /// Which method: the pebble game (the generic count), exact (this geometry's rank, mod two primes, certified), or both and their comparison.
    #[arg(id = "rigidity_method", long = "rigidity-method", value_name = "METHOD", value_parser = super::named::<Method>(Method::NAMES), default_value = "both")]
    pub method: Method,
    /// A contact slides (one constraint, not two) when |f_t| ≥ (1 − TOL) μ f_n, forces known.
    #[arg(long, value_name = "TOL", default_value_t = ModelParams::default().sliding_tol)]
    pub sliding_tol: f64,
    /// Seed of the exact method's random motion and self-stress.
    #[arg(
        id = "rigidity_seed",
        long = "rigidity-seed",
        value_name = "N",
        default_value_t = 1
    )]
    pub seed: u64,
}

impl ModelArgs {
    /// The rigidity parameters at friction `mu` (None: the file's).
    pub fn params(&self, mu: Option<f64>) -> RigidityParams {
        RigidityParams {
            model: ModelParams {
                mu,
                sliding_tol: self.sliding_tol,
            },
            method: self.method,
            seed: self.seed,
        }
    }
}

/// Arguments of `rigidity`.
#[derive(clap::Args)]
pub struct Args {
    /// Packing file (JSON, LAMMPS dump, x y r text, or an experiment's tables or lab folder). Without one: the embedded 1681-grain scene.
    pub file: Option<PathBuf>,
    #[command(flatten)]
    pub input: InputArgs,
    /// Friction coefficient of the model: 0 is the frictionless (2, 3) game; default the file's (none: frictional, no contact sliding).
    #[arg(long)]
    pub mu: Option<f64>,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Write the JSON report to PATH (`-` for stdout; the text then goes to stderr).
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
    /// Draw the rigid clusters (exact, else pebble) to an SVG file.
    #[arg(long, value_name = "PATH")]
    pub svg: Option<PathBuf>,
    /// Write per-contact labels (ends, kind, mobilization, cluster and over-constrained flag of each method) to a CSV file.
    #[arg(long, value_name = "PATH")]
    pub labels: Option<PathBuf>,
    /// Skip the nearest balanced network to the file's forces (a quadratic program in the cone).
    #[arg(long)]
    pub no_nearest: bool,
    /// Print nothing but the JSON (when --json is given).
    #[arg(long, short)]
    pub quiet: bool,
}

/// Run `rigidity`.
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let opts = hyperstat::scene::ReadOptions {
        mu: a.mu,
        ..read_options(&a.input)
    };
    let params = AnalyzeParams {
        contacts: contact_params(&a.input),
        allow_disconnected: true,
        theorems: false,
        skip_forces: true,
        nearest: !a.no_nearest,
        rigidity: Some(a.model.params(a.mu)),
        threads: 1,
        ..Default::default()
    };
    params.validate()?;
    let (packing, format) = load(a.file.as_ref(), a.input.format, &opts)?;
    // Measured (the guide's rigidity page): the frictionless game, uncontracted, took 12 s at
    // 10⁵ deposition grains and had not finished after 1 h at 10⁶.
    if a.mu == Some(0.0) && a.model.method != Method::Exact && packing.len() > 200_000 {
        note!(
            "{}: the frictionless (2, 3) pebble game is not contracted and grows about as n^1.8 (12 s at 10⁵ grains; not finished in 1 h at 10⁶): expect a long run",
            packing.source
        );
    }
    let analysis = analyze(packing, format, &params)?;
    let r = analysis
        .report
        .rigidity
        .as_ref()
        .expect("the rigidity stage ran");
    if let Some(path) = &a.svg {
        let svg = hyperstat::draw::rigidity::clusters_svg(
            &analysis.packing,
            &analysis.network,
            r,
            &analysis.packing.source,
        );
        write(path, svg)?;
    }
    if let Some(path) = &a.labels {
        write(
            path,
            hyperstat::rigidity::labels_csv(&analysis.packing, &analysis.network, r),
        )?;
    }
    super::analyze::print_report(&analysis.report, a.json.as_deref(), a.quiet)?;
    Ok(ExitCode::SUCCESS)
}

fn write(path: &std::path::Path, text: String) -> anyhow::Result<()> {
    std::fs::write(path, text).map_err(|source| hyperstat::Error::Write {
        file: path.display().to_string(),
        source,
    })?;
    Ok(())
}
