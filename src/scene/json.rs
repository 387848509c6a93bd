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

use super::{Body, Boundary, BoxWalls, Cell, ContactForce, Disk, ListedContact, Packing, Wall};
use crate::error::{Error, Result};
use crate::ids::GrainId;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// The value of the `format` field.
pub const FORMAT_NAME: &str = "hyperstat-packing";
/// The version this build writes (version 2: periodic cells); it reads 1 and 2.
pub const FORMAT_VERSION: u64 = 2;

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
    // Check the header first, so an old or foreign file gets a clear message.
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
    match header.version.as_ref().and_then(|v| v.as_u64()) {
        Some(1 | FORMAT_VERSION) => {}
        _ => {
            return Err(Error::UnsupportedVersion {
                file: file.into(),
                field: "version",
                found: header.version.map_or("missing".into(), |v| v.to_string()),
                expected: "1 or 2",
            })
        }
    }
    let raw: Raw = serde_json::from_str(content).map_err(|e| json_error(file, e))?;
    let boundary = match raw.boundary {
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
    };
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
        Some(cs) => {
            let mut out = Vec::with_capacity(cs.len());
            for (k, c) in cs.into_iter().enumerate() {
                let i = *index.get(&c.i).ok_or_else(|| Error::UnknownGrain {
                    file: file.into(),
                    index: k,
                    field: "i",
                    id: c.i,
                })?;
                let j = match c.j {
                    RawOther::Grain(id) => Body::Grain(GrainId::from(*index.get(&id).ok_or_else(|| {
                        Error::UnknownGrain {
                            file: file.into(),
                            index: k,
                            field: "j",
                            id,
                        }
                    })?)),
                    RawOther::Wall(name) => Body::Wall(Wall::parse(&name).ok_or_else(|| Error::BadContact {
                        file: file.into(),
                        index: k,
                        reason: format!("field `j`: {name:?} is neither a grain id nor a wall (left, right, bottom, top)"),
                    })?),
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
            Some(out)
        }
    };
    Ok(Packing {
        source: file.into(),
        disks,
        boundary,
        // A torus has no body to carry a weight: its default gravity is zero.
        gravity: raw.gravity.unwrap_or(if boundary.bodies().is_empty() {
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
    })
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
    };
    let raw = Raw {
        format: FORMAT_NAME.into(),
        version: FORMAT_VERSION,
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
            })
            .collect(),
        contacts: p.contacts.as_ref().map(|cs| {
            cs.iter()
                .map(|c| RawContact {
                    i: p.disks[c.i.idx()].id,
                    j: match c.j {
                        Body::Grain(g) => RawOther::Grain(p.disks[g.idx()].id),
                        Body::Wall(w) => RawOther::Wall(w.name().into()),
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
            serde_json::Value::Array(items) if key == "grains" || key == "contacts" => {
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
