//! `hyperstat loop G`: the single-loop theorems on a ring of G touching disks, for teaching.

use hyperstat::exact::{bareiss, ring, IntMatrix};
use num_rational::BigRational;
use num_traits::{ToPrimitive, Zero};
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

const EXPLAIN_ODD: &str = "An odd loop is like an odd ring of gears: it cannot turn, so its torque equations have exactly one solution (det = 2) and the exterior loads fix every tangential force, α and β included. \
The plain sum α = Σ f_t is half the sum of the exterior loads, as on every loop.";
const EXPLAIN_EVEN: &str = "An even loop can counter-rotate: the alternating vector (+1, −1, …) solves its torque equations with no load (det = 0), so they fix α = ½ Σ e but leave the alternating sum β free. \
β is the loop's hyperstatic unknown: one extra equation per even loop (its β row) is what makes the packing's torque system square.";

fn q(v: &BigRational) -> String {
    if v.is_integer() {
        v.numer().to_string()
    } else {
        format!("{}/{}", v.numer(), v.denom())
    }
}

/// Run `loop`.
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let g = a.g as usize;
    let r = 1e-3; // metres
    let m = ring::ring_matrix(g);
    let det = bareiss::determinant(&m);
    let even = g % 2 == 0;
    // Null space, checked: the alternating vector for even G (rank G − 1, certified mod p).
    let rank = m
        .echelon(
            hyperstat::exact::modp::Field::new(hyperstat::exact::modp::P61),
            None,
        )
        .rank();
    let alt = ring::alternating(g);
    let alt_ok = m
        .rows
        .iter()
        .all(|row| row.iter().map(|&(c, v)| v * alt[c as usize]).sum::<i64>() == 0);
    let loads = ring::sample_loads(g, a.seed, true);
    let sol = ring::solve_ring(&loads).expect("balanced loads");
    let mut s = String::new();
    let _ = writeln!(
        s,
        "A ring of G = {g} grains of radius r = 1 mm; contact n joins grains n and n+1 (mod G)."
    );
    let _ = writeln!(
        s,
        "Torque balance of grain n: r (f_(n-1) + f_n) = -τ_n, i.e. A f = r e with e_n = -τ_n / r."
    );
    if g <= 12 {
        let _ = writeln!(s, "A = r ×");
        for row in &m.rows {
            let mut line = vec!["0"; g];
            for &(c, _) in row {
                line[c as usize] = "1";
            }
            let _ = writeln!(s, "    [{}]", line.join(" "));
        }
    } else {
        let _ = writeln!(
            s,
            "A = r × (I + S), S the cyclic shift ({g} × {g}, two ones per row)"
        );
    }
    let det_a = if det.is_zero() {
        "0".to_string()
    } else {
        format!("{det} r^{g}")
    };
    let _ = writeln!(
        s,
        "det(A / r) = {det} (exact, Bareiss), so det A = {det_a}; rank {rank} of {g}"
    );
    if even {
        let _ = writeln!(
            s,
            "null space: spanned by the alternating vector (+1, -1, ...): {}",
            if alt_ok && rank == g - 1 {
                "checked exactly"
            } else {
                "CHECK FAILED"
            }
        );
    } else {
        let _ = writeln!(s, "null space: {{0}} (A is invertible)");
    }
    let show = |v: &[BigRational]| -> String {
        let items: Vec<String> = v.iter().take(12).map(q).collect();
        format!(
            "{}{}",
            items.join(", "),
            if v.len() > 12 { ", ..." } else { "" }
        )
    };
    let _ = writeln!(
        s,
        "exterior loads e (N){}: {}",
        if even {
            ", balanced: Σ (-1)^n e_n = 0"
        } else {
            ""
        },
        show(&loads)
    );
    let _ = writeln!(
        s,
        "tangential forces f_t (N){}: {}",
        if even {
            ", the solution with f_(G-1) = 0"
        } else {
            ""
        },
        show(&sol.f)
    );
    let _ = writeln!(
        s,
        "α = Σ f_t = {}   (½ Σ e = {})",
        q(&sol.alpha),
        q(&ring::half_sum(&loads))
    );
    if even {
        let _ = writeln!(s, "β = Σ (-1)^n f_t = {} for this solution; f + t(+1, -1, ...) solves too, with β + {g} t: β is free", q(&sol.beta));
    } else {
        let _ = writeln!(s, "β = Σ (-1)^n f_t = {} (fixed)", q(&sol.beta));
    }
    let _ = writeln!(s, "{}", if even { EXPLAIN_EVEN } else { EXPLAIN_ODD });
    if let Some(path) = &a.svg {
        std::fs::write(path, ring_svg(g, r, &sol.f)).map_err(|source| hyperstat::Error::Write {
            file: path.display().to_string(),
            source,
        })?;
    }
    match &a.json {
        Some(path) => {
            let doc = serde_json::json!({
                "g": g,
                "parity": if even { "even" } else { "odd" },
                "radius": r,
                "det": det.to_string(),
                "det_statement": "det(A / r) where A = diag(r) (I + S); det A = det · r^G",
                "rank": rank,
                "matrix": if g <= 64 { serde_json::to_value(dense(&m)).unwrap() } else { serde_json::Value::Null },
                "null_space": if even { serde_json::to_value(&alt).unwrap() } else { serde_json::json!([]) },
                "null_space_checked": if even { alt_ok && rank == g - 1 } else { rank == g },
                "loads": loads.iter().map(q).collect::<Vec<_>>(),
                "f_t": sol.f.iter().map(q).collect::<Vec<_>>(),
                "alpha": q(&sol.alpha),
                "half_sum_of_loads": q(&ring::half_sum(&loads)),
                "beta": q(&sol.beta),
                "beta_free": even,
                "explanation": if even { EXPLAIN_EVEN } else { EXPLAIN_ODD },
            });
            super::emit(path, &serde_json::to_string_pretty(&doc)?)?;
            if path.as_os_str() != "-" {
                out!("{s}");
            }
        }
        None => out!("{s}"),
    }
    Ok(ExitCode::SUCCESS)
}

fn dense(m: &IntMatrix) -> Vec<Vec<i64>> {
    m.rows
        .iter()
        .map(|r| {
            let mut v = vec![0; m.ncols];
            for &(c, x) in r {
                v[c as usize] = x;
            }
            v
        })
        .collect()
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
