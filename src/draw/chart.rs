//! A small log–log scatter chart in plain SVG (axes, decade ticks, labels as text, a legend).

use std::fmt::Write as _;

/// One series of points.
#[derive(Clone, Debug)]
pub struct Series {
    /// The legend's text.
    pub name: String,
    /// Its SVG colour.
    pub colour: &'static str,
    /// Its points (x, y); on a log axis those not positive and finite are left out.
    pub points: Vec<(f64, f64)>,
}

/// Colours for series, in order.
pub const PALETTE: [&str; 8] = [
    "#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d", "#666666",
];

/// A log–log scatter of `series`; points that are not positive and finite are left out.
pub fn loglog(title: &str, xlabel: &str, ylabel: &str, series: &[Series]) -> String {
    chart(title, xlabel, ylabel, series, true, true, false)
}

/// A scatter (optionally joined by lines) with log or linear axes; on a log axis, points that
/// are not positive are left out, and ticks are at the decades.
fn nice_range(lo: f64, hi: f64) -> (f64, f64) {
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// A scatter (optionally joined by lines) with log or linear axes; on a log axis, points that
/// are not positive are left out, and ticks are at the decades.
pub fn chart(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
    logx: bool,
    logy: bool,
    lines: bool,
) -> String {
    chart_with_errors(title, xlabel, ylabel, series, &[], logx, logy, lines)
}

/// [`chart`] with vertical error bars: `errors[k][i]` is the half-length of point i of series
/// k (a missing vector, or a missing, zero or non-finite entry, draws no bar). The range covers
/// the bars.
#[allow(clippy::too_many_arguments)]
pub fn chart_with_errors(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
    errors: &[Vec<f64>],
    logx: bool,
    logy: bool,
    lines: bool,
) -> String {
    let (x0, x1, y0, y1) = axis_ranges(series, errors, logx, logy);
    let ax = Axes {
        logx,
        logy,
        x0,
        x1,
        y0,
        y1,
    };
    let mut s = String::new();
    draw_axes(&mut s, &ax, title, xlabel, ylabel);
    for (k, se) in series.iter().enumerate() {
        draw_series(&mut s, &ax, k, se, errors.get(k), lines);
    }
    s.push_str("</svg>\n");
    s
}

/// The picture's size and margins (px): width, height, left, top, right, bottom.
const FRAME: (f64, f64, f64, f64, f64, f64) = (760.0, 480.0, 80.0, 40.0, 220.0, 60.0);

/// The half-length of bar `i` from a series' errors: `None` when missing, zero or not finite.
fn error_at(errors: Option<&Vec<f64>>, i: usize) -> Option<f64> {
    errors
        .and_then(|e| e.get(i))
        .copied()
        .filter(|e| e.is_finite() && *e > 0.0)
}

/// The axes' ranges (log₁₀ on a log axis; decades there, else nice numbers), covering the
/// points that can be drawn and their bars.
fn axis_ranges(
    series: &[Series],
    errors: &[Vec<f64>],
    logx: bool,
    logy: bool,
) -> (f64, f64, f64, f64) {
    let ax = Axes {
        logx,
        logy,
        x0: 0.0,
        x1: 0.0,
        y0: 0.0,
        y1: 0.0,
    };
    let (ok, tx, ty) = (|x, y| ax.ok(x, y), |x| ax.tx(x), |y| ax.ty(y));
    let err = |k: usize, i: usize| error_at(errors.get(k), i);
    let pts = || {
        series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|(x, y)| ok(*x, *y))
    };
    let (xmin, xmax) = pts().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
        (a.0.min(tx(p.0)), a.1.max(tx(p.0)))
    });
    let (mut ymin, mut ymax) = pts().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
        (a.0.min(ty(p.1)), a.1.max(ty(p.1)))
    });
    for (k, se) in series.iter().enumerate() {
        for (i, &(x, y)) in se.points.iter().enumerate() {
            if let (true, Some(e)) = (ok(x, y), err(k, i)) {
                if !logy || y - e > 0.0 {
                    ymin = ymin.min(ty(y - e));
                }
                ymax = ymax.max(ty(y + e));
            }
        }
    }
    let (x0, x1) = if logx {
        (xmin.floor(), xmax.ceil().max(xmin.floor() + 1.0))
    } else {
        nice_range(xmin, xmax)
    };
    let (y0, y1) = if logy {
        (ymin.floor(), ymax.ceil().max(ymin.floor() + 1.0))
    } else {
        nice_range(ymin, ymax)
    };
    (x0, x1, y0, y1)
}

/// A chart's axes: log or linear, and their ranges (log₁₀ on a log axis).
struct Axes {
    logx: bool,
    logy: bool,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Axes {
    /// Whether a point can be drawn (finite, positive on a log axis).
    fn ok(&self, x: f64, y: f64) -> bool {
        x.is_finite() && y.is_finite() && (!self.logx || x > 0.0) && (!self.logy || y > 0.0)
    }

    /// x on its axis' scale.
    fn tx(&self, x: f64) -> f64 {
        if self.logx {
            x.log10()
        } else {
            x
        }
    }

    /// y on its axis' scale.
    fn ty(&self, y: f64) -> f64 {
        if self.logy {
            y.log10()
        } else {
            y
        }
    }

    /// The pixel column of x.
    fn px(&self, x: f64) -> f64 {
        let (w, _, l, _, r, _) = FRAME;
        l + (self.tx(x) - self.x0) / (self.x1 - self.x0) * (w - l - r)
    }

    /// The pixel row of y.
    fn py(&self, y: f64) -> f64 {
        let (_, h, _, t, _, b) = FRAME;
        t + (self.y1 - self.ty(y)) / (self.y1 - self.y0) * (h - t - b)
    }
}

/// The SVG's head, the title, the ticks and grid, the plot's box and the axis labels.
fn draw_axes(s: &mut String, ax: &Axes, title: &str, xlabel: &str, ylabel: &str) {
    let (w, h, l, t, r, b) = FRAME;
    let (logx, logy, x0, x1, y0, y1) = (ax.logx, ax.logy, ax.x0, ax.x1, ax.y0, ax.y1);
    let (px, py) = (|x| ax.px(x), |y| ax.py(y));
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="24" font-size="15" text-anchor="middle">{}</text>"#,
        (l + w - r) / 2.0,
        super::xml_escape(title)
    );
    let ticks = |a: f64, b: f64, log: bool| -> Vec<f64> {
        if log {
            (a as i32..=b as i32).map(|d| 10f64.powi(d)).collect()
        } else {
            (0..=5).map(|k| a + (b - a) * k as f64 / 5.0).collect()
        }
    };
    let label = |v: f64, log: bool| {
        if log {
            format!("1e{}", v.log10().round() as i32)
        } else {
            format!("{v:.3}")
        }
    };
    for v in ticks(x0, x1, logx) {
        let x = px(v);
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{t}" x2="{x:.1}" y2="{}" stroke="#ddd"/><text x="{x:.1}" y="{}" font-size="11" text-anchor="middle">{}</text>"##,
            h - b,
            h - b + 16.0,
            label(v, logx)
        );
    }
    for v in ticks(y0, y1, logy) {
        let y = py(v);
        let _ = writeln!(
            s,
            r##"<line x1="{l}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" font-size="11" text-anchor="end">{}</text>"##,
            w - r,
            l - 6.0,
            y + 4.0,
            label(v, logy)
        );
    }
    let _ = writeln!(
        s,
        r##"<rect x="{l}" y="{t}" width="{}" height="{}" fill="none" stroke="#000"/>"##,
        w - l - r,
        h - t - b
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" font-size="13" text-anchor="middle">{}</text>"#,
        (l + w - r) / 2.0,
        h - 14.0,
        super::xml_escape(xlabel)
    );
    let _ = writeln!(
        s,
        r#"<text x="18" y="{}" font-size="13" text-anchor="middle" transform="rotate(-90 18 {})">{}</text>"#,
        (t + h - b) / 2.0,
        (t + h - b) / 2.0,
        super::xml_escape(ylabel)
    );
}

/// One series: its error bars, its line (when `lines`), its points and its legend entry (row
/// `k`).
fn draw_series(
    s: &mut String,
    ax: &Axes,
    k: usize,
    se: &Series,
    errors: Option<&Vec<f64>>,
    lines: bool,
) {
    let (w, _, _, t, r, _) = FRAME;
    let (ok, px, py) = (|x, y| ax.ok(x, y), |x| ax.px(x), |y| ax.py(y));
    let (logy, y0) = (ax.logy, ax.y0);
    for (i, &(x, y)) in se.points.iter().enumerate() {
        if let (true, Some(e)) = (ok(x, y), error_at(errors, i)) {
            let lo = if logy && y - e <= 0.0 {
                10f64.powf(y0)
            } else {
                y - e
            };
            let _ = writeln!(
                s,
                r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{}" stroke-width="1.2"/>"#,
                px(x),
                py(lo),
                px(x),
                py(y + e),
                se.colour
            );
        }
    }
    let p: Vec<(f64, f64)> = se
        .points
        .iter()
        .copied()
        .filter(|(x, y)| ok(*x, *y))
        .collect();
    if lines && p.len() > 1 {
        let d: Vec<String> = p
            .iter()
            .map(|&(x, y)| format!("{:.1},{:.1}", px(x), py(y)))
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="1.5"/>"#,
            d.join(" "),
            se.colour
        );
    }
    for &(x, y) in &p {
        let _ = writeln!(
            s,
            r#"<circle cx="{:.1}" cy="{:.1}" r="3.5" fill="{}"/>"#,
            px(x),
            py(y),
            se.colour
        );
    }
    let ly = t + 10.0 + 20.0 * k as f64;
    let _ = writeln!(
        s,
        r#"<circle cx="{}" cy="{ly}" r="5" fill="{}"/><text x="{}" y="{}" font-size="12">{}</text>"#,
        w - r + 16.0,
        se.colour,
        w - r + 28.0,
        ly + 4.0,
        super::xml_escape(&se.name)
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bar is drawn for each point with a positive, finite error and none for a zero or NaN
    /// one; the y range covers the bars.
    #[test]
    fn error_bars_are_drawn_where_errors_are_given() {
        let s = Series {
            name: "a".into(),
            colour: PALETTE[0],
            points: vec![(1.0, 1.0), (2.0, 2.0), (3.0, 3.0)],
        };
        let svg = chart_with_errors(
            "t",
            "x",
            "y",
            std::slice::from_ref(&s),
            &[vec![0.5, 0.0, f64::NAN]],
            false,
            false,
            false,
        );
        let bars = svg
            .lines()
            .filter(|l| l.starts_with("<line") && l.contains(PALETTE[0]))
            .count();
        assert_eq!(bars, 1, "{svg}");
        let plain = chart("t", "x", "y", &[s], false, false, false);
        assert!(!plain
            .lines()
            .any(|l| l.starts_with("<line") && l.contains(PALETTE[0])));
        // The bar reaches y = 0.5, below every point: the axis starts at or below it (and
        // without the bar above it).
        let lowest_tick = |svg: &str| -> f64 {
            svg.lines()
                .filter(|l| l.contains(r#"text-anchor="end">"#))
                .filter_map(|l| {
                    l.split(r#"text-anchor="end">"#)
                        .nth(1)?
                        .split('<')
                        .next()?
                        .parse()
                        .ok()
                })
                .fold(f64::INFINITY, f64::min)
        };
        assert!(lowest_tick(&svg) <= 0.5, "{svg}");
        assert!(lowest_tick(&plain) > 0.5, "{plain}");
    }
}
