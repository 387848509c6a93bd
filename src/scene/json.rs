//! The native JSON packing format, version 2 (schema: `schema/hyperstat-packing.schema.json`);
//! version 1 files (the box only) are read unchanged.
//!
//! ```json
//! {
//!   "format": "hyperstat-packing", "version": 2,
//!   "boundary": {"type": "box", "xmin": 0, "xmax": 0.01, "ymin": 0, "ymax": null},
//!   "gravity": [0, -9.81], "mu": 0.5, "density": 2650,
//!   "grains": [{"id": 1, "x": 0.001, "y": 0.001, "r": 0.001}],
//!   "contacts": [{"i": 1, "j": "bottom", "fn": 0.08, "ft": 0.0, "m": 0.0}]
//! }
//! ```
//! `j` is a grain id or a wall name (`left`, `right`, `bottom`, `top`). `contacts`, `mu`,
//! `mu_roll`, `density`, `gravity` (default `[0, -9.81]`; `[0, 0]` on a torus), per-grain `mass` and `meta` are
//! optional. `ymax: null` (or absent) is a box without a lid.
//!
//! Version 2 adds the periodic cell:
//! `{"type": "periodic", "x0": 0, "y0": 0, "lx": 0.01, "ly": 0.01, "axes": "xy", "lid": true}`
//! (`x0`, `y0` default 0; `axes` is `"xy"` (the torus, default), `"x"` or `"y"`; a bounded axis
//! has a wall at its lower end and, when `lid` (default true), one at its upper end, each a
//! rigid body of its own: `left`/`right` or `bottom`/`top` (`floor`/`lid`)). Positions are
//! wrapped into the cell on reading.
//!
//! Version 3 adds rigid bodies — line-segment walls and fixed grains — and the open plane:
//! `{"type": "open"}` (no box, no cell: the rigid bodies hold the grains). A top-level
//! `"segments": [{"a": [x, y], "b": [x, y], "body": "hopper"}]` lists the walls of any polygonal
//! container; a grain with `"fixed": true` is part of a body, never an unknown. Segments and
//! fixed grains with the same `"body"` label are one rigid body, one vertex of the contact graph
//! (default labels: `segments` for segments, `fixed` for grains). In `contacts`, `j` may name a
//! segment body (the contact is with its nearest segment); a fixed grain is named by its id.
//! Segments are refused in a periodic cell (fixed grains are not). Files are written as
//! version 2 unless they use a version 3 feature, so older builds still read them.

use super::{Body, Boundary, BoxWalls, Cell, ContactForce, Disk, ListedContact, Packing, Wall};
use crate::error::{Error, Result};
use crate::ids::GrainId;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// The value of the `format` field.
pub const FORMAT_NAME: &str = "hyperstat-packing";
/// The newest version this build writes (version 3: rigid bodies and the open plane); it reads
/// 1, 2 and 3, and writes 2 for a packing without version 3 features.
pub const FORMAT_VERSION: u64 = 3;

/// The body names a rigid body may not take (the box frame and the cell walls have them).
pub const RESERVED_BODY_NAMES: &[&str] =
    &["wall", "left", "right", "bottom", "top", "floor", "lid"];

#[derive(Deserialize)]
struct Header {
    format: Option<String>,
    version: Option<serde_json::Value>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    format: String,
    version: u64,
    boundary: RawBoundary,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    gravity: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mu: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mu_roll: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    density: Option<f64>,
    grains: Vec<RawGrain>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    segments: Vec<RawSegment>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    contacts: Option<Vec<RawContact>>,
    #[serde(default, skip_serializing_if = "serde_json::Value::is_null")]
    meta: serde_json::Value,
}

#[derive(Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
enum RawBoundary {
    Box {
        xmin: f64,
        xmax: f64,
        ymin: f64,
        #[serde(default)]
        ymax: Option<f64>,
    },
    Periodic {
        #[serde(default)]
        x0: f64,
        #[serde(default)]
        y0: f64,
        lx: f64,
        ly: f64,
        /// The periodic axes: "xy" (the torus, default), "x" or "y".
        #[serde(default = "both_axes", skip_serializing_if = "is_both")]
        axes: String,
        /// Whether the bounded axis has its upper wall (default true).
        #[serde(default = "yes", skip_serializing_if = "is_yes")]
        lid: bool,
    },
    /// No box, no cell (version 3).
    Open {},
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    a: [f64; 2],
    b: [f64; 2],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    body: Option<String>,
}

fn both_axes() -> String {
    "xy".into()
}

fn is_both(s: &String) -> bool {
    s == "xy"
}

fn yes() -> bool {
    true
}

fn is_yes(b: &bool) -> bool {
    *b
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrain {
    id: i64,
    x: f64,
    y: f64,
    r: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mass: Option<f64>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    fixed: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    body: Option<String>,
}

/// The other body of a listed contact: a grain id or a wall name.
#[derive(Serialize)]
#[serde(untagged)]
enum RawOther {
    Grain(i64),
    Wall(String),
}

/// Written by hand (not `untagged`) so that a bad value gets a message a user can act on.
impl<'de> Deserialize<'de> for RawOther {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = RawOther;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a grain id (an integer) or a wall name (left, right, bottom, top)")
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<RawOther, E> {
                Ok(RawOther::Grain(v))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> std::result::Result<RawOther, E> {
                i64::try_from(v)
                    .map(RawOther::Grain)
                    .map_err(|_| E::custom(format!("grain id {v} is too large")))
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> std::result::Result<RawOther, E> {
                Err(E::custom(format!(
                    "{v} is not a grain id (an integer) or a wall name"
                )))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> std::result::Result<RawOther, E> {
                Ok(RawOther::Wall(v.to_string()))
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawContact {
    i: i64,
    j: RawOther,
    /// For a body of segments: which of its segments (default: the nearest).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    seg: Option<u32>,
    #[serde(rename = "fn", default, skip_serializing_if = "Option::is_none")]
    f_n: Option<f64>,
    #[serde(rename = "ft", default, skip_serializing_if = "Option::is_none")]
    f_t: Option<f64>,
    #[serde(rename = "m", default, skip_serializing_if = "Option::is_none")]
    moment: Option<f64>,
}

fn json_error(file: &str, e: serde_json::Error) -> Error {
    Error::Json {
        file: file.to_string(),
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    }
}

/// Parse the native format (not yet validated; [`super::parse`] validates).
pub fn parse(file: &str, content: &str) -> Result<Packing> {
    let version = check_header(file, content)?;
    let raw: Raw = serde_json::from_str(content).map_err(|e| json_error(file, e))?;
    check_v3(file, version, &raw)?;
    let rigid = rigid_bodies(file, &raw)?;
    let boundary = boundary_of(file, raw.boundary)?;
    let disks: Vec<Disk> = raw
        .grains
        .iter()
        .map(|g| Disk {
            id: g.id,
            x: g.x,
            y: g.y,
            r: g.r,
            mass: g.mass,
        })
        .collect();
    let index: HashMap<i64, usize> = disks.iter().enumerate().map(|(k, d)| (d.id, k)).collect();
    let contacts = match raw.contacts {
        None => None,
        Some(cs) => Some(listed_contacts(file, cs, &index, &rigid, &disks)?),
    };
    Ok(Packing {
        source: file.into(),
        disks,
        boundary,
        // A torus has no body to carry a weight: its default gravity is zero.
        gravity: raw
            .gravity
            .unwrap_or(if boundary.bodies().is_empty() && rigid.is_empty() {
                [0.0, 0.0]
            } else {
                [0.0, -super::STANDARD_GRAVITY]
            }),
        mu: raw.mu,
        mu_roll: raw.mu_roll,
        density: raw.density,
        walls_listed: contacts.is_some(),
        contacts_file: None,
        contacts,
        meta: raw.meta,
        rigid,
    })
}

/// The header checked first, so an old or foreign file gets a clear message: the format's
/// name and its version (returned).
fn check_header(file: &str, content: &str) -> Result<u64> {
    let header: Header = serde_json::from_str(content).map_err(|e| json_error(file, e))?;
    match header.format.as_deref() {
        Some(FORMAT_NAME) => {}
        other => {
            return Err(Error::UnsupportedVersion {
                file: file.into(),
                field: "format",
                found: other.map_or("missing".into(), |s| format!("{s:?}")),
                expected: "\"hyperstat-packing\"",
            })
        }
    }
    let version = match header.version.as_ref().and_then(|v| v.as_u64()) {
        Some(v @ 1..=FORMAT_VERSION) => v,
        _ => {
            return Err(Error::UnsupportedVersion {
                file: file.into(),
                field: "version",
                found: header.version.map_or("missing".into(), |v| v.to_string()),
                expected: "1, 2 or 3",
            })
        }
    };
    Ok(version)
}

/// The features of version 3 (an open boundary, segments, fixed grains) need version 3.
fn check_v3(file: &str, version: u64, raw: &Raw) -> Result<()> {
    let v3 = |what: &str| -> Result<()> {
        if version < 3 {
            return Err(Error::BadBox {
                file: file.into(),
                reason: format!("{what} needs \"version\": 3 (the file says {version})"),
            });
        }
        Ok(())
    };
    if matches!(raw.boundary, RawBoundary::Open {}) {
        v3("the open boundary")?;
    }
    if !raw.segments.is_empty() {
        v3("field `segments`")?;
    }
    if raw.grains.iter().any(|g| g.fixed || g.body.is_some()) {
        v3("a fixed grain")?;
    }
    Ok(())
}

/// The boundary of the file: a box, a cell (its periodic axes checked) or none.
fn boundary_of(file: &str, boundary: RawBoundary) -> Result<Boundary> {
    Ok(match boundary {
        RawBoundary::Box {
            xmin,
            xmax,
            ymin,
            ymax,
        } => Boundary::Box(BoxWalls {
            xmin,
            xmax,
            ymin,
            ymax,
        }),
        RawBoundary::Periodic {
            x0,
            y0,
            lx,
            ly,
            axes,
            lid,
        } => {
            let periodic = match axes.as_str() {
                "xy" | "yx" => [true, true],
                "x" => [true, false],
                "y" => [false, true],
                other => {
                    return Err(Error::BadBox {
                        file: file.into(),
                        reason: format!("field `axes`: {other:?} is not \"xy\", \"x\" or \"y\""),
                    })
                }
            };
            Boundary::Periodic(Cell {
                x0,
                y0,
                lx,
                ly,
                periodic,
                upper_wall: lid,
            })
        }
        RawBoundary::Open {} => Boundary::Open,
    })
}

/// The listed contacts resolved: grain ids to indices, walls and bodies of segments (the
/// nearest segment when none is given), forces.
fn listed_contacts(
    file: &str,
    cs: Vec<RawContact>,
    index: &HashMap<i64, usize>,
    rigid: &[super::RigidBody],
    disks: &[Disk],
) -> Result<Vec<ListedContact>> {
    let mut out = Vec::with_capacity(cs.len());
    for (k, c) in cs.into_iter().enumerate() {
        let i = *index.get(&c.i).ok_or_else(|| Error::UnknownGrain {
            file: file.into(),
            index: k,
            field: "i",
            id: c.i,
        })?;
        let j = match c.j {
            RawOther::Grain(id) => {
                Body::Grain(GrainId::from(*index.get(&id).ok_or_else(|| {
                    Error::UnknownGrain {
                        file: file.into(),
                        index: k,
                        field: "j",
                        id,
                    }
                })?))
            }
            RawOther::Wall(name) => match Wall::parse(&name) {
                Some(w) => Body::Wall(w),
                None => {
                    let b = rigid
                        .iter()
                        .position(|r| r.name == name && !r.segments.is_empty())
                        .ok_or_else(|| Error::BadContact {
                            file: file.into(),
                            index: k,
                            reason: format!("field `j`: {name:?} is neither a grain id nor a wall (left, right, bottom, top) nor a body of segments"),
                        })?;
                    let seg = match c.seg {
                        Some(s) if (s as usize) < rigid[b].segments.len() => s,
                        Some(s) => {
                            return Err(Error::BadContact {
                                file: file.into(),
                                index: k,
                                reason: format!(
                                    "field `seg`: body {name:?} has {} segments, not segment {s}",
                                    rigid[b].segments.len()
                                ),
                            })
                        }
                        None => nearest_segment(&rigid[b], &disks[i]),
                    };
                    Body::Segment {
                        body: b as u32,
                        seg,
                    }
                }
            },
        };
        let force = match (c.f_n, c.f_t, c.moment) {
            (None, None, None) => None,
            (f_n, f_t, m) => Some(ContactForce {
                f_n: f_n.unwrap_or(0.0),
                f_t: f_t.unwrap_or(0.0),
                moment: m.unwrap_or(0.0),
            }),
        };
        out.push(ListedContact {
            i: GrainId::from(i),
            j,
            force,
        });
    }
    Ok(out)
}

/// The index of the segment of `body` nearest to disk `d`'s centre.
fn nearest_segment(body: &super::RigidBody, d: &Disk) -> u32 {
    let dist = |s: &[[f64; 2]; 2]| {
        let q = super::nearest_on_segment(s, [d.x, d.y]);
        (q[0] - d.x).hypot(q[1] - d.y)
    };
    (0..body.segments.len())
        .min_by(|&a, &b| dist(&body.segments[a]).total_cmp(&dist(&body.segments[b])))
        .unwrap_or(0) as u32
}

/// The rigid bodies from the segments' and the fixed grains' `body` labels, in order of first
/// appearance (segments first). A label on a grain that is not fixed is an error.
fn rigid_bodies(file: &str, raw: &Raw) -> Result<Vec<super::RigidBody>> {
    let mut out: Vec<super::RigidBody> = Vec::new();
    let mut slot = |name: &str| -> Result<usize> {
        if RESERVED_BODY_NAMES.contains(&name.to_ascii_lowercase().as_str()) || name.is_empty() {
            return Err(Error::BadBox {
                file: file.into(),
                reason: format!(
                    "field `body`: {name:?} is reserved for the box and the cell walls (or empty); name the body otherwise"
                ),
            });
        }
        Ok(match out.iter().position(|r| r.name == name) {
            Some(k) => k,
            None => {
                out.push(super::RigidBody {
                    name: name.to_string(),
                    ..Default::default()
                });
                out.len() - 1
            }
        })
    };
    /// A part of a body: a segment or a fixed grain, with its body's slot.
    type Part = (usize, Option<[[f64; 2]; 2]>, Option<GrainId>);
    let mut parts: Vec<Part> = Vec::new();
    for s in &raw.segments {
        let k = slot(s.body.as_deref().unwrap_or("segments"))?;
        parts.push((k, Some([s.a, s.b]), None));
    }
    for (n, g) in raw.grains.iter().enumerate() {
        if g.body.is_some() && !g.fixed {
            return Err(Error::BadBox {
                file: file.into(),
                reason: format!(
                    "grain {}: field `body` is given but the grain is not `\"fixed\": true`",
                    g.id
                ),
            });
        }
        if g.fixed {
            let k = slot(g.body.as_deref().unwrap_or("fixed"))?;
            parts.push((k, None, Some(GrainId::from(n))));
        }
    }
    for (k, s, g) in parts {
        out[k].segments.extend(s);
        out[k].grains.extend(g);
    }
    Ok(out)
}

/// Write a packing in the native format (pretty-printed; f64 values round-trip exactly).
pub fn to_string(p: &Packing) -> String {
    let boundary = match p.boundary {
        Boundary::Box(b) => RawBoundary::Box {
            xmin: b.xmin,
            xmax: b.xmax,
            ymin: b.ymin,
            ymax: b.ymax,
        },
        Boundary::Periodic(c) => RawBoundary::Periodic {
            x0: c.x0,
            y0: c.y0,
            lx: c.lx,
            ly: c.ly,
            axes: c.axes_name().into(),
            lid: c.upper_wall,
        },
        Boundary::Open => RawBoundary::Open {},
    };
    let fixed = p.fixed_body();
    let raw = Raw {
        format: FORMAT_NAME.into(),
        version: if p.has_rigid_bodies() { 3 } else { 2 },
        boundary,
        gravity: Some(p.gravity),
        mu: p.mu,
        mu_roll: p.mu_roll,
        density: p.density,
        grains: p
            .disks
            .iter()
            .map(|d| RawGrain {
                id: d.id,
                x: d.x,
                y: d.y,
                r: d.r,
                mass: d.mass,
                fixed: false,
                body: None,
            })
            .zip(&fixed)
            .map(|(mut g, b)| {
                if let Some(b) = b {
                    g.fixed = true;
                    g.body = Some(p.rigid[*b as usize].name.clone());
                }
                g
            })
            .collect(),
        segments: p
            .rigid
            .iter()
            .flat_map(|r| {
                r.segments.iter().map(|s| RawSegment {
                    a: s[0],
                    b: s[1],
                    body: Some(r.name.clone()),
                })
            })
            .collect(),
        contacts: p.contacts.as_ref().map(|cs| {
            cs.iter()
                .map(|c| RawContact {
                    i: p.disks[c.i.idx()].id,
                    j: match c.j {
                        Body::Grain(g) => RawOther::Grain(p.disks[g.idx()].id),
                        Body::Wall(w) => RawOther::Wall(w.name().into()),
                        Body::Segment { body, .. } => {
                            RawOther::Wall(p.rigid[body as usize].name.clone())
                        }
                    },
                    seg: match c.j {
                        Body::Segment { seg, .. } => Some(seg),
                        _ => None,
                    },
                    f_n: c.force.map(|f| f.f_n),
                    f_t: c.force.map(|f| f.f_t),
                    moment: c.force.map(|f| f.moment),
                })
                .collect()
        }),
        meta: p.meta.clone(),
    };
    let mut s = compact_grains(&raw);
    s.push('\n');
    s
}

/// Pretty JSON, but one grain or contact per line (a 1681-grain file stays readable and small).
fn compact_grains(raw: &Raw) -> String {
    let mut v = serde_json::to_value(raw).expect("packing serialises");
    let mut out = String::from("{\n");
    let obj = v.as_object_mut().expect("object");
    let n = obj.len();
    for (k, (key, val)) in obj.iter().enumerate() {
        out.push_str(&format!("  {}: ", serde_json::to_string(key).unwrap()));
        match val {
            serde_json::Value::Array(items)
                if key == "grains" || key == "contacts" || key == "segments" =>
            {
                out.push_str("[\n");
                for (m, it) in items.iter().enumerate() {
                    out.push_str("    ");
                    out.push_str(&serde_json::to_string(it).unwrap());
                    out.push_str(if m + 1 < items.len() { ",\n" } else { "\n" });
                }
                out.push_str("  ]");
            }
            _ => out.push_str(&serde_json::to_string(val).unwrap()),
        }
        out.push_str(if k + 1 < n { ",\n" } else { "\n" });
    }
    out.push('}');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Writing and reading back keeps the rigid bodies (segments, fixed grains, labels), and a
    /// packing without version 3 features is written as version 2 (older builds read it).
    #[test]
    fn version_3_round_trips_and_plain_packings_stay_version_2() {
        for name in [
            "hopper.json",
            "ring-two-bodies.json",
            "pfp-rough-floor.json",
        ] {
            let path = format!("{}/fixtures/boundaries/{name}", env!("CARGO_MANIFEST_DIR"));
            let text = std::fs::read_to_string(&path).unwrap();
            let p = parse(name, &text).unwrap();
            assert!(!p.rigid.is_empty(), "{name}");
            let out = to_string(&p);
            assert!(out.contains("\"version\": 3"), "{name}");
            let q = parse(name, &out).unwrap();
            assert_eq!(p.rigid, q.rigid, "{name}");
            assert_eq!(p.boundary, q.boundary, "{name}");
            assert_eq!(p.disks, q.disks, "{name}");
        }
        let p = crate::scene::generate::triangle();
        let out = to_string(&p);
        assert!(out.contains("\"version\": 2"));
        assert!(!out.contains("segments") && !out.contains("fixed"));
    }
}
