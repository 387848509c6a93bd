//! The rigid clusters of a packing in SVG: grains and contacts coloured by cluster (Paul
//! Tol's colour-blind-safe "muted" set, repeated), floppy contacts thin and grey,
//! over-constrained contacts thick, the boundary black.

use super::packing::{branch, extent, open_svg, wall_point};
use crate::contact::ContactNetwork;
use crate::rigidity::{MethodResult, Rigidity, Status};
use crate::scene::Packing;
use std::fmt::Write as _;

/// Cluster colours (Tol's muted palette).
pub const CLUSTER: [&str; 9] = [
    "#332288", "#88ccee", "#44aa99", "#117733", "#999933", "#ddcc77", "#cc6677", "#882255",
    "#aa4499",
];

/// The method drawn: exact when it ran, else the pebble game.
pub fn drawn(r: &Rigidity) -> Option<(&'static str, &MethodResult)> {
    fn ok(m: &Option<MethodResult>) -> Option<&MethodResult> {
        m.as_ref().filter(|m| m.status == Status::Computed)
    }
    ok(&r.exact)
        .map(|m| ("exact", m))
        .or_else(|| ok(&r.pebble).map(|m| ("pebble", m)))
}

/// Draw the clusters of `r` (see [`drawn`]). O(g + k).
pub fn clusters_svg(p: &Packing, net: &ContactNetwork, r: &Rigidity, title: &str) -> String {
    let (f, mut out, h_px) = open_svg(p);
    let (s, top) = (f.s, extent(p)[3]);
    let Some((method, m)) = drawn(r) else {
        let _ = writeln!(out, "</svg>");
        return out;
    };
    let colour = |c: i64| {
        if c < 0 {
            "none"
        } else {
            CLUSTER[c as usize % CLUSTER.len()]
        }
    };
    let mut in_net = vec![None; p.disks.len()];
    for (v, gid) in net.grain.iter().enumerate() {
        in_net[gid.idx()] = Some(v);
    }
    for (k, d) in p.disks.iter().enumerate() {
        let (x, y) = f.p(d.x, d.y);
        let c = in_net[k].map_or(-1, |v| m.grain_cluster.get(v).copied().unwrap_or(-1));
        let _ = writeln!(
            out,
            r##"<circle cx="{x:.2}" cy="{y:.2}" r="{:.2}" fill="{}" fill-opacity="0.45" stroke="#555" stroke-width="0.5"><title>grain {} cluster {}</title></circle>"##,
            d.r * s,
            colour(c),
            d.id,
            if c < 0 {
                "none".to_string()
            } else {
                c.to_string()
            }
        );
    }
    for (c, con) in net.contacts.iter().enumerate() {
        let da = &p.disks[net.grain[con.a as usize].idx()];
        let (x1, y1) = f.p(da.x, da.y);
        let (x2, y2) = if con.normal.is_some() {
            let (x, y, _) = wall_point(p, net, c);
            f.p(x, y)
        } else {
            let b = branch(p, net, c);
            f.p(da.x + b[0], da.y + b[1])
        };
        let cl = m.contact_cluster.get(c).copied().unwrap_or(-1);
        let stressed = m.contact_stressed.get(c).copied().unwrap_or(false);
        let (stroke, width) = match (cl, stressed) {
            (c, _) if c < 0 => ("#bbbbbb".to_string(), 0.8),
            (c, true) => (colour(c).to_string(), 3.0),
            (c, false) => (colour(c).to_string(), 1.6),
        };
        let _ = writeln!(
            out,
            r##"<line x1="{x1:.2}" y1="{y1:.2}" x2="{x2:.2}" y2="{y2:.2}" stroke="{stroke}" stroke-width="{width}"><title>contact {c}{}</title></line>"##,
            if stressed { " over-constrained" } else { "" }
        );
    }
    for s in p.rigid.iter().flat_map(|b| &b.segments) {
        let (x1, y1) = f.p(s[0][0], s[0][1]);
        let (x2, y2) = f.p(s[1][0], s[1][1]);
        let _ = writeln!(
            out,
            r##"<line x1="{x1:.2}" y1="{y1:.2}" x2="{x2:.2}" y2="{y2:.2}" stroke="#000" stroke-width="2.5"/>"##
        );
    }
    if let Some(b) = p.walls() {
        let (bx0, by0) = f.p(b.xmin, b.ymin);
        let (bx1, by1) = f.p(b.xmax, top);
        let _ = writeln!(
            out,
            r##"<polyline points="{bx0:.1},{by1:.1} {bx0:.1},{by0:.1} {bx1:.1},{by0:.1} {bx1:.1},{by1:.1}" fill="none" stroke="#000" stroke-width="2"/>"##
        );
    }
    let _ = writeln!(
        out,
        r##"<text x="10" y="{:.0}" font-family="sans-serif" font-size="13">{}: {} — {} rigid clusters ({method}), largest {} grains; {} floppy modes; {} over-constrained contacts (thick); floppy contacts grey</text>"##,
        h_px + 38.0,
        super::xml_escape(title),
        crate::names::name_of(&r.model.friction),
        m.clusters,
        m.largest.grains,
        m.floppy_modes,
        m.overconstrained
    );
    let _ = writeln!(out, "</svg>");
    out
}

/// A frame's (⟨Z⟩, largest rigid fraction by the pebble game, exactly).
pub type RigidPoint = (Option<f64>, Option<f64>, Option<f64>);

/// The largest rigid cluster's share of the grains against ⟨Z⟩ over a series of frames: one
/// point a frame for each method, from `(⟨Z⟩, pebble, exact)` rows (a frame without a value is
/// left out). Linear axes; O(rows).
pub fn fraction_against_z(title: &str, rows: &[RigidPoint]) -> String {
    use super::chart::{chart, Series, PALETTE};
    let pick = |f: &dyn Fn(&RigidPoint) -> Option<f64>| {
        rows.iter()
            .filter_map(|r| Some((r.0?, f(r)?)))
            .collect::<Vec<_>>()
    };
    let mut series = Vec::new();
    for (name, colour, points) in [
        ("pebble game", PALETTE[0], pick(&|r| r.1)),
        ("exact", PALETTE[1], pick(&|r| r.2)),
    ] {
        if !points.is_empty() {
            series.push(Series {
                name: name.into(),
                colour,
                points,
            });
        }
    }
    chart(
        &format!("largest rigid cluster against ⟨Z⟩: {title}"),
        "⟨Z⟩ = 2k/g",
        "largest rigid cluster / g",
        &series,
        false,
        false,
        false,
    )
}
