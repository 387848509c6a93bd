//! `hyperstat generate`: the rolling-deposition packing of the fixtures and benchmarks, at any size.

use hyperstat::scene::generate::{deposition, DepositionParams};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `generate`.
#[derive(clap::Args)]
pub struct Args {
    /// Number of disks.
    #[arg(long, default_value_t = 1681)]
    pub grains: usize,
    /// Seed of the drop abscissae and the radii.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Box width in m (default 10 mm × √(grains / 1681): a square-ish pile).
    #[arg(long, value_name = "W")]
    pub width: Option<f64>,
    /// Smallest radius (m).
    #[arg(long, default_value_t = 1e-4)]
    pub r_min: f64,
    /// Largest radius (m); radii are uniform in [r_min, r_max].
    #[arg(long, default_value_t = 1.5e-4)]
    pub r_max: f64,
    /// Output packing (JSON; `-` for stdout).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// Run `generate`.
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let sq = DepositionParams::square(a.grains, a.seed);
    let p = DepositionParams {
        n: a.grains,
        width: a.width.unwrap_or(sq.width),
        r_min: a.r_min,
        r_max: a.r_max,
        seed: a.seed,
    };
    p.validate()?;
    let t = std::time::Instant::now();
    let mut pk = deposition(&p);
    let secs = t.elapsed().as_secs_f64();
    // The generator's own metadata (its parameters, unresolved rolls, redrops) and the command.
    if let serde_json::Value::Object(m) = &mut pk.meta {
        m.insert("command".into(), "hyperstat generate".into());
    }
    pk.source = a.out.display().to_string();
    super::emit(&a.out, &hyperstat::scene::json::to_string(&pk))?;
    let msg = format!(
        "{} disks in a box {:.4} mm wide, fill height {:.4} mm, deposited in {secs:.2} s → {}",
        p.n,
        p.width * 1e3,
        pk.fill_height() * 1e3,
        a.out.display()
    );
    if a.out.as_os_str() == "-" {
        note!("{msg}");
    } else {
        outln!("{msg}");
    }
    Ok(ExitCode::SUCCESS)
}
