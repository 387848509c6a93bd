//! Validation of a parsed packing: the checks every reader shares.
//!
//! # Supported magnitudes
//! Lengths (radii, coordinates, box bounds) must lie within [`LENGTH_RANGE`] in magnitude
//! (coordinates may also be 0), so that squared distances, areas and masses (ρ π r²) neither
//! overflow nor underflow in f64: (10¹⁰⁰)² = 10²⁰⁰ and (10⁻¹⁰⁰)² = 10⁻²⁰⁰ are far from the f64
//! limits of 10^±308. Masses, densities and the weights m g must be finite, positive and normal.
//! Whether the coordinates resolve contacts to the gap tolerance is checked by contact detection
//! (it depends on `--gap-tol`).

use super::{Body, Boundary, BoxWalls, Packing, Wall};
use crate::error::{Error, Result};
use std::collections::HashMap;

/// A grain whose disk crosses a wall by more than this fraction of its radius is outside the box
/// whatever the overlap limit of contact detection (which checks the finer limit).
pub const HARD_WALL_PENETRATION: f64 = 0.5;

/// Smallest and largest magnitude of a length (m).
pub const LENGTH_RANGE: (f64, f64) = (1e-100, 1e100);
const LENGTH_RANGE_TEXT: &str = "1e-100 to 1e100 m";

fn length_ok(v: f64, zero_ok: bool) -> bool {
    let a = v.abs();
    (zero_ok && a == 0.0) || (LENGTH_RANGE.0..=LENGTH_RANGE.1).contains(&a)
}

/// Check a box (from a file, or `--box`: `file` names where it came from).
pub fn check_box(file: &str, b: &BoxWalls) -> Result<()> {
    let top = b.ymax.unwrap_or(f64::INFINITY);
    let finite = b.xmin.is_finite() && b.xmax.is_finite() && b.ymin.is_finite() && !top.is_nan();
    if !finite || b.xmax <= b.xmin || top <= b.ymin {
        return Err(Error::BadBox {
            file: file.into(),
            reason: format!(
                "the box must have finite xmin < xmax and ymin < ymax, got x [{}, {}], y [{}, {}]",
                b.xmin, b.xmax, b.ymin, top
            ),
        });
    }
    for (field, v) in [("xmin", b.xmin), ("xmax", b.xmax), ("ymin", b.ymin)]
        .into_iter()
        .chain(b.ymax.map(|t| ("ymax", t)))
    {
        if !length_ok(v, true) {
            return Err(Error::OutOfRange {
                file: file.into(),
                what: format!("field `boundary.{field}`"),
                value: v,
                range: LENGTH_RANGE_TEXT,
            });
        }
    }
    Ok(())
}

/// Check a periodic cell: finite corner, lengths positive and within the supported range.
pub fn check_cell(file: &str, c: &super::Cell) -> Result<()> {
    for (field, v, zero_ok) in [
        ("x0", c.x0, true),
        ("y0", c.y0, true),
        ("lx", c.lx, false),
        ("ly", c.ly, false),
    ] {
        if !v.is_finite() || (!zero_ok && v <= 0.0) {
            return Err(Error::BadBox {
                file: file.into(),
                reason: format!(
                    "field `boundary.{field}` must be finite{}, got {v}",
                    if zero_ok { "" } else { " and > 0" }
                ),
            });
        }
        if !length_ok(v, zero_ok) {
            return Err(Error::OutOfRange {
                file: file.into(),
                what: format!("field `boundary.{field}`"),
                value: v,
                range: LENGTH_RANGE_TEXT,
            });
        }
    }
    Ok(())
}

/// The most segment pieces contact detection may cut the segments into (each piece at most
/// two largest diameters long): a longer wall, for the grains' size, is refused.
pub const MAX_SEGMENT_PIECES: f64 = 5e7;

/// Check the rigid bodies: finite segment ends within the supported lengths, segments of
/// nonzero length, no segments in a periodic cell (an open plane without a body is a free patch), each fixed
/// grain in one body, and at least one free grain.
fn check_rigid(p: &Packing) -> Result<()> {
    let file = &p.source;
    let bad = |reason: String| Error::BadBox {
        file: file.clone(),
        reason,
    };
    let r_max = p.disks.iter().map(|d| d.r).fold(0.0f64, f64::max);
    let mut pieces = 0.0;
    let mut fixed = vec![false; p.disks.len()];
    for b in &p.rigid {
        for (k, s) in b.segments.iter().enumerate() {
            if let Boundary::Periodic(_) = p.boundary {
                return Err(bad(format!(
                    "body {:?}: line segments in a periodic cell are not supported (fixed grains are)",
                    b.name
                )));
            }
            for (end, v) in [("a", s[0]), ("b", s[1])] {
                for c in v {
                    if !c.is_finite() || !length_ok(c, true) {
                        return Err(Error::OutOfRange {
                            file: file.clone(),
                            what: format!("body {:?}: segment {k}: field `{end}`", b.name),
                            value: c,
                            range: LENGTH_RANGE_TEXT,
                        });
                    }
                }
            }
            let len = (s[1][0] - s[0][0]).hypot(s[1][1] - s[0][1]);
            if len.is_nan() || len <= 0.0 || !len.is_finite() {
                return Err(bad(format!(
                    "body {:?}: segment {k} has zero length (a == b)",
                    b.name
                )));
            }
            pieces += len / (4.0 * r_max) + 1.0;
        }
        for g in &b.grains {
            if std::mem::replace(&mut fixed[g.idx()], true) {
                return Err(bad(format!(
                    "grain {} is fixed to two bodies",
                    p.disks[g.idx()].id
                )));
            }
        }
    }
    if pieces > MAX_SEGMENT_PIECES {
        return Err(bad(format!(
            "the segments are {pieces:.3e} times the largest diameter long in all, more than the {MAX_SEGMENT_PIECES:e} this build handles"
        )));
    }
    if !p.rigid.is_empty() && fixed.iter().all(|f| *f) {
        return Err(Error::Empty { file: file.clone() });
    }
    Ok(())
}

/// Check a packing: at least one grain; finite centres; radii and masses > 0 and within the
/// supported range; unique ids; a valid box; every grain inside it; μ, μ_r ≥ 0; finite gravity;
/// listed contacts between distinct bodies with finite forces.
pub fn validate(p: &Packing) -> Result<()> {
    let file = &p.source;
    if p.disks.is_empty() {
        return Err(Error::Empty { file: file.clone() });
    }
    check_grains(p)?;
    check_material(p)?;
    check_rigid(p)?;
    check_ids(p)?;
    check_boundary(p)?;
    check_listed_contacts(p)?;
    Ok(())
}

/// Every grain: finite position and radius, a positive radius, lengths in range, a normal mass.
fn check_grains(p: &Packing) -> Result<()> {
    let file = &p.source;
    let range = |what: String, value: f64| Error::OutOfRange {
        file: file.clone(),
        what,
        value,
        range: LENGTH_RANGE_TEXT,
    };
    for d in &p.disks {
        for (field, value) in [("x", d.x), ("y", d.y), ("r", d.r)] {
            if !value.is_finite() {
                return Err(Error::NonFinite {
                    file: file.clone(),
                    grain: d.id,
                    field,
                    value,
                });
            }
        }
        if d.r <= 0.0 {
            return Err(Error::BadRadius {
                file: file.clone(),
                grain: d.id,
                value: d.r,
            });
        }
        for (field, value, zero_ok) in [("x", d.x, true), ("y", d.y, true), ("r", d.r, false)] {
            if !length_ok(value, zero_ok) {
                return Err(range(format!("grain {}: field `{field}`", d.id), value));
            }
        }
        if let Some(m) = d.mass {
            if !(m.is_finite() && m >= f64::MIN_POSITIVE) {
                return Err(Error::BadMass {
                    file: file.clone(),
                    field: format!("grains[id={}].mass", d.id),
                    value: m,
                });
            }
        }
    }
    Ok(())
}

/// The density, μ, μ_r and gravity (none on a torus), and every grain's mass and weight.
fn check_material(p: &Packing) -> Result<()> {
    let file = &p.source;
    if let Some(rho) = p.density {
        if !(rho.is_finite() && rho > 0.0) {
            return Err(Error::BadMass {
                file: file.clone(),
                field: "density".into(),
                value: rho,
            });
        }
    }
    for (field, v) in [("mu", p.mu), ("mu_roll", p.mu_roll)] {
        if let Some(v) = v {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::BadParam {
                    name: if field == "mu" { "mu" } else { "mu-roll" },
                    reason: format!("{file}: field `{field}` must be finite and >= 0, got {v}"),
                });
            }
        }
    }
    for (k, g) in p.gravity.iter().enumerate() {
        if !g.is_finite() || g.abs() > 1e100 {
            return Err(Error::BadParam {
                name: "gravity",
                reason: format!(
                    "{file}: field `gravity[{k}]` must be finite (|g| <= 1e100), got {g}"
                ),
            });
        }
    }
    // On a torus every contact force is internal: the grains' forces sum to zero, so no
    // network can carry a net weight.
    if p.bodies().is_empty() && p.gravity != [0.0, 0.0] {
        return Err(Error::BadParam {
            name: "gravity",
            reason: format!(
                "{file}: field `gravity`: [{:e}, {:e}] in a cell periodic along both axes: no force network carries a net weight there (every contact force is internal); give [0, 0]",
                p.gravity[0], p.gravity[1]
            ),
        });
    }
    // Masses and weights computed from the density must be normal numbers.
    for (k, d) in p.disks.iter().enumerate() {
        let m = p.mass(crate::ids::GrainId::from(k));
        let w = m * p.gravity[0].abs().max(p.gravity[1].abs());
        if !(m.is_finite() && m >= f64::MIN_POSITIVE && w.is_finite()) {
            return Err(Error::BadMass {
                file: file.clone(),
                field: format!(
                    "grains[id={}].mass (from the density and r = {:e})",
                    d.id, d.r
                ),
                value: m,
            });
        }
    }
    Ok(())
}

/// No grain id listed twice.
fn check_ids(p: &Packing) -> Result<()> {
    let file = &p.source;
    let mut seen = HashMap::with_capacity(p.disks.len());
    for d in &p.disks {
        if seen.insert(d.id, ()).is_some() {
            return Err(Error::DuplicateId {
                file: file.clone(),
                id: d.id,
            });
        }
    }
    Ok(())
}

/// The cell or the box, and every grain between its walls.
fn check_boundary(p: &Packing) -> Result<()> {
    let file = &p.source;
    match &p.boundary {
        Boundary::Periodic(c) => {
            check_cell(file, c)?;
            // Along the bounded axis the grains must be between the walls, as in a box.
            for d in &p.disks {
                for w in c.walls() {
                    let Some(gap) = c.gap(d, w) else { continue };
                    if gap < -HARD_WALL_PENETRATION * d.r {
                        return Err(Error::OutsideBox {
                            file: file.clone(),
                            grain: d.id,
                            x: d.x,
                            y: d.y,
                            r: d.r,
                            wall: w.name(),
                            by: -gap,
                        });
                    }
                }
            }
        }
        Boundary::Open => {}
        Boundary::Box(b) => {
            check_box(file, b)?;
            for d in &p.disks {
                for w in Wall::ALL {
                    let Some(gap) = b.gap(d, w) else { continue };
                    // The centre must be inside, and the disk may not cross a wall by half its radius.
                    if gap < -HARD_WALL_PENETRATION * d.r {
                        return Err(Error::OutsideBox {
                            file: file.clone(),
                            grain: d.id,
                            x: d.x,
                            y: d.y,
                            r: d.r,
                            wall: w.name(),
                            by: -gap,
                        });
                    }
                }
            }
        }
    }
    Ok(())
}

/// The listed contacts: no grain with itself, walls the boundary has, finite forces.
fn check_listed_contacts(p: &Packing) -> Result<()> {
    if let Some(cs) = &p.contacts {
        let cfile = p.contacts_source();
        for (index, c) in cs.iter().enumerate() {
            if c.j == Body::Grain(c.i) {
                return Err(Error::BadContact {
                    file: cfile.clone(),
                    index,
                    reason: format!("grain {} is in contact with itself", p.disks[c.i.idx()].id),
                });
            }
            if let Body::Wall(w) = c.j {
                let has = match &p.boundary {
                    Boundary::Box(b) => w != Wall::Top || b.ymax.is_some(),
                    Boundary::Periodic(cell) => cell.walls().contains(&w),
                    Boundary::Open => false,
                };
                if !has {
                    return Err(Error::BadContact {
                        file: cfile.clone(),
                        index,
                        reason: format!(
                            "contact with the {} wall, which this boundary does not have",
                            w.name()
                        ),
                    });
                }
            }
            if let Some(f) = c.force {
                for (field, v) in [("fn", f.f_n), ("ft", f.f_t), ("m", f.moment)] {
                    if !v.is_finite() || v.abs() > 1e200 {
                        return Err(Error::BadContact {
                            file: cfile.clone(),
                            index,
                            reason: format!(
                                "field `{field}` must be finite (|value| <= 1e200), got {v}"
                            ),
                        });
                    }
                }
            }
        }
    }
    Ok(())
}
