//! Plain SVG drawings (no dependency): the packing with its loops coloured by parity.

use crate::contact::ContactNetwork;
use crate::scene::{Packing, Wall};
use std::fmt::Write as _;

/// Fill colours: odd loops, even loops, loops through the wall.
pub const ODD: &str = "#e66101";
pub const EVEN: &str = "#5e3c99";
pub const WALL: &str = "#b0b0b0";

struct Frame {
    x0: f64,
    y1: f64,
    s: f64,
}

impl Frame {
    fn p(&self, x: f64, y: f64) -> (f64, f64) {
        ((x - self.x0) * self.s + 10.0, (self.y1 - y) * self.s + 10.0)
    }
}

/// Where a wall contact touches the wall.
fn wall_point(p: &Packing, net: &ContactNetwork, c: usize) -> (f64, f64, Wall) {
    let b = p.walls().expect("box");
    let con = &net.contacts[c];
    let d = &p.disks[net.grain[con.a as usize].idx()];
    let w = con.wall.expect("wall contact");
    match w {
        Wall::Left => (b.xmin, d.y, w),
        Wall::Right => (b.xmax, d.y, w),
        Wall::Bottom => (d.x, b.ymin, w),
        Wall::Top => (d.x, b.ymax.unwrap_or(d.y + d.r), w),
    }
}

/// Draw the packing, its contacts and its loops (the outer face along the free surface, named
/// by [`crate::loops::faces::Faces::outer`], is left out).
pub fn loops_svg(
    p: &Packing,
    net: &ContactNetwork,
    faces: &crate::loops::faces::Faces,
    title: &str,
) -> String {
    let b = p.walls().expect("box");
    let top = b.ymax.unwrap_or(b.ymin + p.fill_height());
    let width_px = 900.0;
    let s = width_px / b.width();
    let f = Frame {
        x0: b.xmin,
        y1: top,
        s,
    };
    let h_px = (top - b.ymin) * s;
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" viewBox="0 0 {:.0} {:.0}">"#,
        width_px + 20.0,
        h_px + 50.0,
        width_px + 20.0,
        h_px + 50.0
    );
    let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let wall = net.wall();
    for (fi, cycles) in faces.cycles.iter().enumerate() {
        if Some(fi) == faces.outer {
            continue;
        }
        for l in cycles {
            let n = l.len();
            let mut pts: Vec<(f64, f64)> = Vec::new();
            for k in 0..n {
                let v = l.vertices[k];
                if v == wall {
                    // Enter the wall along contacts[k-1], leave along contacts[k].
                    let cin = l.contacts[(k + n - 1) % n].idx();
                    let cout = l.contacts[k].idx();
                    let (xa, ya, wa) = wall_point(p, net, cin);
                    let (xb, yb, wb) = wall_point(p, net, cout);
                    pts.push((xa, ya));
                    if wa != wb {
                        // Pass the corner between the two walls (counter-clockwise along the box).
                        let corner = match (wa, wb) {
                            (Wall::Bottom, Wall::Right) | (Wall::Right, Wall::Bottom) => {
                                (b.xmax, b.ymin)
                            }
                            (Wall::Right, Wall::Top) | (Wall::Top, Wall::Right) => (b.xmax, top),
                            (Wall::Top, Wall::Left) | (Wall::Left, Wall::Top) => (b.xmin, top),
                            _ => (b.xmin, b.ymin),
                        };
                        pts.push(corner);
                    }
                    pts.push((xb, yb));
                } else {
                    let d = &p.disks[net.grain[v as usize].idx()];
                    pts.push((d.x, d.y));
                }
            }
            let colour = if l.wall_visits(wall) > 0 {
                WALL
            } else if n % 2 == 1 {
                ODD
            } else {
                EVEN
            };
            let pts: Vec<String> = pts
                .iter()
                .map(|&(x, y)| {
                    let (a, b) = f.p(x, y);
                    format!("{a:.2},{b:.2}")
                })
                .collect();
            let _ = writeln!(
                out,
                r#"<polygon points="{}" fill="{colour}" fill-opacity="0.55" stroke="none"><title>G = {n}</title></polygon>"#,
                pts.join(" ")
            );
        }
    }
    for d in &p.disks {
        let (x, y) = f.p(d.x, d.y);
        let _ = writeln!(
            out,
            r##"<circle cx="{x:.2}" cy="{y:.2}" r="{:.2}" fill="none" stroke="#333" stroke-width="0.6"/>"##,
            d.r * s
        );
    }
    for c in &net.contacts {
        if c.wall.is_some() {
            continue;
        }
        let (da, db) = (
            &p.disks[net.grain[c.a as usize].idx()],
            &p.disks[net.grain[c.b as usize].idx()],
        );
        let (x1, y1) = f.p(da.x, da.y);
        let (x2, y2) = f.p(db.x, db.y);
        let _ = writeln!(
            out,
            r##"<line x1="{x1:.2}" y1="{y1:.2}" x2="{x2:.2}" y2="{y2:.2}" stroke="#000" stroke-width="0.8"/>"##
        );
    }
    let (bx0, by0) = f.p(b.xmin, b.ymin);
    let (bx1, by1) = f.p(b.xmax, top);
    let _ = writeln!(
        out,
        r##"<polyline points="{bx0:.1},{by1:.1} {bx0:.1},{by0:.1} {bx1:.1},{by0:.1} {bx1:.1},{by1:.1}" fill="none" stroke="#000" stroke-width="2"/>"##
    );
    let _ = writeln!(
        out,
        r##"<text x="10" y="{:.0}" font-family="sans-serif" font-size="14">{} — loops: <tspan fill="{ODD}">odd</tspan>, <tspan fill="{EVEN}">even</tspan>, <tspan fill="#888">through the wall</tspan></text>"##,
        h_px + 38.0,
        xml_escape(title)
    );
    out.push_str("</svg>\n");
    out
}

use super::xml_escape;
