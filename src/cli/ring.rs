//! `hyperstat loop G`: the single-loop theorems on a ring of G touching disks, for teaching.

use hyperstat::exact::lesson::{parse_loads, parse_rational, Lesson, MAX_G};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `loop`.
#[derive(clap::Args)]
pub struct Args {
    /// Number of grains in the ring (≥ 2).
    #[arg(value_parser = clap::value_parser!(u32).range(2..=100_000))]
    pub g: u32,
    /// Seed of the exterior loads.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The exterior loads e_n (N), G comma-separated rationals (`3`, `-1/2`, `0.25`), instead of
    /// seeded ones.
    #[arg(long, value_name = "E0,E1,...", allow_hyphen_values = true)]
    pub loads: Option<String>,
    /// For an even ring: the member of the family of solutions with this β = Σ (−1)ⁿ f_t (a
    /// rational), instead of the one with f_(G−1) = 0.
    #[arg(long, value_name = "B", allow_hyphen_values = true)]
    pub beta: Option<String>,
    /// Write the same as JSON to PATH (`-` for stdout).
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
    /// Draw the slide figure to an SVG file: rings of G and G + 1 grains (G − 1 at the largest
    /// G) side by side, odd left, with their rotations, the frustrated contact and captions.
    #[arg(long, value_name = "PATH")]
    pub svg: Option<PathBuf>,
}

/// Run `loop`.
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let g = a.g as usize;
    let beta = match &a.beta {
        Some(b) => Some(parse_rational(b).ok_or_else(|| hyperstat::Error::BadParam {
            name: "beta",
            reason: format!("{b:?} is not a rational (p, p/q or a decimal)"),
        })?),
        None => None,
    };
    let lesson = match &a.loads {
        Some(text) => {
            let e = parse_loads("loads", text)?;
            hyperstat::error::require(e.len() == g, "loads", || {
                format!("{} values for G = {g} grains (one load per grain)", e.len())
            })?;
            Lesson::with_loads(e, beta)?
        }
        None => match beta {
            Some(b) => Lesson::with_loads(Lesson::new(g, a.seed)?.loads, Some(b))?,
            None => Lesson::new(g, a.seed)?,
        },
    };
    let s = lesson.text();
    if let Some(path) = &a.svg {
        let other = if g < MAX_G { g + 1 } else { g - 1 };
        let partner = Lesson::new(other, a.seed)?;
        let svg = hyperstat::draw::ring::ring_pair_svg(&lesson, &partner);
        std::fs::write(path, svg).map_err(|source| hyperstat::Error::Write {
            file: path.display().to_string(),
            source,
        })?;
    }
    match &a.json {
        Some(path) => {
            super::emit(path, &serde_json::to_string_pretty(&lesson.to_json())?)?;
            if path.as_os_str() != "-" {
                out!("{s}");
            }
        }
        None => out!("{s}"),
    }
    Ok(ExitCode::SUCCESS)
}
