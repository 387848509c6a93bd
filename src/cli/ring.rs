//! `hyperstat loop G`: the single-loop theorems on a ring of G touching disks, for teaching.

use hyperstat::exact::lesson::Lesson;
use num_rational::BigRational;
use num_traits::ToPrimitive;
use std::fmt::Write as _;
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
    /// Write the same as JSON to PATH (`-` for stdout).
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
    /// Draw the ring with its tangential forces to an SVG file.
    #[arg(long, value_name = "PATH")]
    pub svg: Option<PathBuf>,
}

/// Run `loop`.
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let lesson = Lesson::new(a.g as usize, a.seed)?;
    let s = lesson.text();
    if let Some(path) = &a.svg {
        std::fs::write(path, ring_svg(lesson.g, lesson.radius, &lesson.f_t)).map_err(|source| {
            hyperstat::Error::Write {
                file: path.display().to_string(),
                source,
            }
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

/// The ring with its contact points and tangential forces (arrows along t, length ∝ |f_t|).
fn ring_svg(g: usize, r: f64, f: &[BigRational]) -> String {
    use std::f64::consts::PI;
    let rc = r / (PI / g as f64).sin();
    let size = 2.0 * (rc + 2.0 * r);
    let s = 600.0 / size;
    let c = size / 2.0;
    let px = |x: f64, y: f64| ((x + c) * s, (c - y) * s);
    let fmax = f
        .iter()
        .filter_map(|v| v.to_f64())
        .map(f64::abs)
        .fold(0.0, f64::max)
        .max(1e-300);
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="620" height="650" viewBox="0 0 620 650">"#
    );
    let _ = writeln!(
        out,
        r##"<rect width="100%" height="100%" fill="white"/><defs><marker id="a" markerWidth="8" markerHeight="8" refX="6" refY="3" orient="auto"><path d="M0,0 L6,3 L0,6 z" fill="#c00"/></marker></defs>"##
    );
    for n in 0..g {
        let th = 2.0 * PI * n as f64 / g as f64;
        let (x, y) = px(rc * th.cos(), rc * th.sin());
        let _ = writeln!(
            out,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="{:.1}" fill="#eee" stroke="#333"/><text x="{x:.1}" y="{y:.1}" font-size="12" text-anchor="middle" font-family="sans-serif">{n}</text>"##,
            r * s
        );
    }
    for (n, fv) in f.iter().enumerate() {
        // Contact n between grains n and n+1: at the midpoint; n from n to n+1, t = n turned +90°.
        let (t0, t1) = (
            2.0 * PI * n as f64 / g as f64,
            2.0 * PI * (n + 1) as f64 / g as f64,
        );
        let (a, b) = (
            [rc * t0.cos(), rc * t0.sin()],
            [rc * t1.cos(), rc * t1.sin()],
        );
        let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
        let d = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let nn = [(b[0] - a[0]) / d, (b[1] - a[1]) / d];
        let t = [-nn[1], nn[0]];
        let v = fv.to_f64().unwrap_or(0.0) / fmax * 1.8 * r;
        let (x1, y1) = px(mid[0], mid[1]);
        let (x2, y2) = px(mid[0] + v * t[0], mid[1] + v * t[1]);
        let _ = writeln!(
            out,
            r##"<circle cx="{x1:.1}" cy="{y1:.1}" r="2.5" fill="#000"/><line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}" stroke="#c00" stroke-width="2" marker-end="url(#a)"/>"##
        );
    }
    let _ = writeln!(
        out,
        r#"<text x="10" y="635" font-family="sans-serif" font-size="14">G = {g} ({}): tangential forces f_t on grain n (red, along t)</text></svg>"#,
        if g % 2 == 0 { "even" } else { "odd" }
    );
    out
}
