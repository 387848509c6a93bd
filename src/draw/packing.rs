//! Plain SVG drawings (no dependency): the packing with its loops coloured by parity.

use crate::contact::ContactNetwork;
use crate::scene::{Boundary, Packing, Wall};
use std::fmt::Write as _;

/// Fill colours: odd loops, even loops, loops through the wall.
pub const ODD: &str = "#e66101";
/// Fill colour of even loops.
pub const EVEN: &str = "#5e3c99";
/// Fill colour of loops through the wall.
pub const WALL: &str = "#b0b0b0";

pub(crate) struct Frame {
    pub x0: f64,
    pub y1: f64,
    pub s: f64,
}

impl Frame {
    pub(crate) fn p(&self, x: f64, y: f64) -> (f64, f64) {
        ((x - self.x0) * self.s + 10.0, (self.y1 - y) * self.s + 10.0)
    }
}

/// The drawn extent: x from, x to, y from, y to.
pub(crate) fn extent(p: &Packing) -> [f64; 4] {
    match &p.boundary {
        Boundary::Box(b) => [
            b.xmin,
            b.xmax,
            b.ymin,
            b.ymax.unwrap_or(b.ymin + p.fill_height()),
        ],
        Boundary::Periodic(c) => [c.x0, c.x0 + c.lx, c.y0, c.y0 + c.ly],
        Boundary::Open => {
            let mut e = [
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ];
            let mut add = |x: f64, y: f64, r: f64| {
                e = [
                    e[0].min(x - r),
                    e[1].max(x + r),
                    e[2].min(y - r),
                    e[3].max(y + r),
                ];
            };
            for d in &p.disks {
                add(d.x, d.y, d.r);
            }
            for s in p.rigid.iter().flat_map(|b| &b.segments) {
                add(s[0][0], s[0][1], 0.0);
                add(s[1][0], s[1][1], 0.0);
            }
            e
        }
    }
}

/// The drawing's frame (900 px wide over the packing's extent), the opened `<svg>` with its
/// white background, and the drawn height in px.
pub(crate) fn open_svg(p: &Packing) -> (Frame, String, f64) {
    let [xlo, xhi, ylo, top] = extent(p);
    let width_px = 900.0;
    let s = width_px / (xhi - xlo);
    let h_px = (top - ylo) * s;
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
    (
        Frame {
            x0: xlo,
            y1: top,
            s,
        },
        out,
        h_px,
    )
}

/// Where a body contact touches the body (and the wall, for a wall).
pub(crate) fn wall_point(p: &Packing, net: &ContactNetwork, c: usize) -> (f64, f64, Option<Wall>) {
    let [x0, x1, y0, y1] = extent(p);
    let con = &net.contacts[c];
    let d = &p.disks[net.grain[con.a as usize].idx()];
    match con.wall {
        Some(w @ Wall::Left) => (x0, d.y, Some(w)),
        Some(w @ Wall::Right) => (x1, d.y, Some(w)),
        Some(w @ Wall::Bottom) => (d.x, y0, Some(w)),
        Some(w @ Wall::Top) => (d.x, y1.max(d.y + d.r), Some(w)),
        None => {
            let n = con.normal.expect("a body contact");
            (d.x + d.r * n[0], d.y + d.r * n[1], None)
        }
    }
}

/// The branch vector of contact `c` from its grain `a` (through its image).
pub(crate) fn branch(p: &Packing, net: &ContactNetwork, c: usize) -> [f64; 2] {
    let con = &net.contacts[c];
    let (da, db) = (
        &p.disks[net.grain[con.a as usize].idx()],
        &p.disks[net.grain[con.b as usize].idx()],
    );
    p.boundary.min_image([db.x - da.x, db.y - da.y]).0
}

/// Draw the packing, its contacts and its loops (the outer face along the free surface, named
/// by [`crate::loops::faces::Faces::outer`], is left out). In a periodic cell the grains are
/// drawn wrapped into it, contacts and loops through their images (so they may cross the
/// cell's edge), and a face that winds around the cell is outlined, not filled.
pub fn loops_svg(
    p: &Packing,
    net: &ContactNetwork,
    faces: &crate::loops::faces::Faces,
    title: &str,
) -> String {
    let (f, mut out, h_px) = open_svg(p);
    let [xlo, xhi, ylo, top] = extent(p);
    let wall = net.g as u32;
    // The legend names only what the picture shows.
    let (mut shown_wall, mut shown_winding) = (false, false);
    for (fi, cycles) in faces.cycles.iter().enumerate() {
        if Some(fi) == faces.outer {
            continue;
        }
        let winds = faces.winding.get(fi).copied().unwrap_or(false);
        for l in cycles {
            let n = l.len();
            let pts = loop_points(p, net, l, [xlo, xhi, ylo, top]);
            let colour = if l.wall_visits(wall) > 0 {
                shown_wall = true;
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
            if winds {
                shown_winding = true;
                let _ = writeln!(
                    out,
                    r#"<polygon points="{}" fill="none" stroke="{colour}" stroke-width="2" stroke-dasharray="6 3"><title>G = {n}, winds around the cell</title></polygon>"#,
                    pts.join(" ")
                );
            } else {
                let _ = writeln!(
                    out,
                    r#"<polygon points="{}" fill="{colour}" fill-opacity="0.55" stroke="none"><title>G = {n}</title></polygon>"#,
                    pts.join(" ")
                );
            }
        }
    }
    draw_grains_and_contacts(&mut out, p, net, &f);
    draw_bodies_and_boundary(&mut out, p, &f);
    let _ = writeln!(
        out,
        r##"<text x="10" y="{:.0}" font-family="sans-serif" font-size="14">{} — loops: <tspan fill="{ODD}">odd</tspan>, <tspan fill="{EVEN}">even</tspan>{}{}</text>"##,
        h_px + 38.0,
        xml_escape(title),
        if shown_wall {
            r##", <tspan fill="#888">through a boundary body</tspan>"##
        } else {
            ""
        },
        if shown_winding {
            "; dashed outline: winds around the cell"
        } else {
            ""
        }
    );
    out.push_str("</svg>\n");
    out
}

/// The corners of a loop's polygon: its grains' positions accumulated along the walk through
/// the contacts' images, a boundary body by its contact points (and the box's corner between
/// two walls).
fn loop_points(
    p: &Packing,
    net: &ContactNetwork,
    l: &crate::loops::Loop,
    [xlo, xhi, ylo, top]: [f64; 4],
) -> Vec<(f64, f64)> {
    let wall = net.g as u32;
    let n = l.len();
    let mut pts: Vec<(f64, f64)> = Vec::new();
    // Grain positions accumulate along the walk through the contacts' images.
    let mut here: Option<[f64; 2]> = None;
    for k in 0..n {
        let v = l.vertices[k];
        if v >= wall {
            here = None;
            // Enter the wall along contacts[k-1], leave along contacts[k].
            let cin = l.contacts[(k + n - 1) % n].idx();
            let cout = l.contacts[k].idx();
            let (xa, ya, wa) = wall_point(p, net, cin);
            let (xb, yb, wb) = wall_point(p, net, cout);
            pts.push((xa, ya));
            if let (Some(wa), Some(wb)) = (wa, wb) {
                // Pass the corner between the two walls (counter-clockwise along the box).
                let corner = match (wa, wb) {
                    (Wall::Bottom, Wall::Right) | (Wall::Right, Wall::Bottom) => (xhi, ylo),
                    (Wall::Right, Wall::Top) | (Wall::Top, Wall::Right) => (xhi, top),
                    (Wall::Top, Wall::Left) | (Wall::Left, Wall::Top) => (xlo, top),
                    _ => (xlo, ylo),
                };
                if wa != wb {
                    pts.push(corner);
                }
            }
            pts.push((xb, yb));
        } else {
            let d = &p.disks[net.grain[v as usize].idx()];
            let at = here.unwrap_or([d.x, d.y]);
            pts.push((at[0], at[1]));
            let c = l.contacts[k].idx();
            let con = &net.contacts[c];
            if con.normal.is_none() {
                let b = branch(p, net, c);
                let sg = if con.a == v { 1.0 } else { -1.0 };
                here = Some([at[0] + sg * b[0], at[1] + sg * b[1]]);
            }
        }
    }
    pts
}

/// The grains (fixed ones filled) and the grain–grain contacts.
fn draw_grains_and_contacts(out: &mut String, p: &Packing, net: &ContactNetwork, f: &Frame) {
    let s = f.s;
    let fixed = p.fixed_body();
    for (d, fx) in p.disks.iter().zip(&fixed) {
        let (x, y) = f.p(d.x, d.y);
        if fx.is_some() {
            let _ = writeln!(
                out,
                r##"<circle cx="{x:.2}" cy="{y:.2}" r="{:.2}" fill="#999" stroke="#333" stroke-width="0.6"/>"##,
                d.r * s
            );
            continue;
        }
        let _ = writeln!(
            out,
            r##"<circle cx="{x:.2}" cy="{y:.2}" r="{:.2}" fill="none" stroke="#333" stroke-width="0.6"/>"##,
            d.r * s
        );
    }
    for (c, con) in net.contacts.iter().enumerate() {
        if con.normal.is_some() {
            continue;
        }
        let da = &p.disks[net.grain[con.a as usize].idx()];
        let b = branch(p, net, c);
        let (x1, y1) = f.p(da.x, da.y);
        let (x2, y2) = f.p(da.x + b[0], da.y + b[1]);
        let _ = writeln!(
            out,
            r##"<line x1="{x1:.2}" y1="{y1:.2}" x2="{x2:.2}" y2="{y2:.2}" stroke="#000" stroke-width="0.8"/>"##
        );
    }
}

/// The segments of the boundary bodies and the box or the cell's edges (periodic edges
/// dashed, walls solid).
fn draw_bodies_and_boundary(out: &mut String, p: &Packing, f: &Frame) {
    let [xlo, xhi, ylo, top] = extent(p);
    let (bx0, by0) = f.p(xlo, ylo);
    let (bx1, by1) = f.p(xhi, top);
    for s in p.rigid.iter().flat_map(|b| &b.segments) {
        let (x1, y1) = f.p(s[0][0], s[0][1]);
        let (x2, y2) = f.p(s[1][0], s[1][1]);
        let _ = writeln!(
            out,
            r##"<line x1="{x1:.2}" y1="{y1:.2}" x2="{x2:.2}" y2="{y2:.2}" stroke="#000" stroke-width="2.5"/>"##
        );
    }
    match &p.boundary {
        Boundary::Open => {}
        Boundary::Box(_) => {
            let _ = writeln!(
                out,
                r##"<polyline points="{bx0:.1},{by1:.1} {bx0:.1},{by0:.1} {bx1:.1},{by0:.1} {bx1:.1},{by1:.1}" fill="none" stroke="#000" stroke-width="2"/>"##
            );
        }
        Boundary::Periodic(c) => {
            // Periodic edges dashed, walls solid.
            let edge = |x1: f64, y1: f64, x2: f64, y2: f64, solid: bool| {
                format!(
                    r##"<line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}" stroke="#000" stroke-width="{}"{}/>"##,
                    if solid { 2 } else { 1 },
                    if solid {
                        ""
                    } else {
                        r#" stroke-dasharray="4 4""#
                    }
                )
            };
            let walls = c.walls();
            let _ = writeln!(
                out,
                "{}",
                edge(bx0, by0, bx1, by0, walls.contains(&Wall::Bottom))
            );
            let _ = writeln!(
                out,
                "{}",
                edge(bx0, by1, bx1, by1, walls.contains(&Wall::Top))
            );
            let _ = writeln!(
                out,
                "{}",
                edge(bx0, by0, bx0, by1, walls.contains(&Wall::Left))
            );
            let _ = writeln!(
                out,
                "{}",
                edge(bx1, by0, bx1, by1, walls.contains(&Wall::Right))
            );
        }
    }
}

use super::xml_escape;
