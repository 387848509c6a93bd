//! The packing model: disks held by a [`Boundary`] — a box of four rigid walls (one vertex of
//! the contact graph), a cell periodic along one or both axes (a cell periodic along one axis
//! has its two walls), or an open plane — and by the packing's [`RigidBody`]s (segment walls
//! and fixed grains, each one vertex).
//!
//! All quantities are SI: metres, kilograms, newtons. A [`Packing`] is always validated:
//! finite coordinates, positive radii, unique ids, every grain inside the box, at least one
//! grain. It is built by the readers in [`json`], [`lammps`], [`text`] and [`pegs`] (the
//! photoelastic labs' files; see [`load`]), by the generators in [`generate`], or by the DEM.
//!
//! # Contact force convention (the files' `fn`, `ft`, `m`)
//! For a contact between grain `i` and body `j` (a grain or a wall), `n` is the unit vector from
//! the centre of `i` towards `j` (for a wall: the outward wall normal seen from `i`, e.g.
//! `(0, -1)` for the floor) and `t = (-n_y, n_x)` is `n` turned by +90°. The force *on grain
//! `i`* is `-fn n + ft t`: `fn ≥ 0` is a compression, `ft` is the tangential component along
//! `t`. Its torque about the centre of `i` is `+r_i ft` (counter-clockwise positive). `m` is the
//! rolling moment that `j` exerts on `i` (counter-clockwise positive); `j` feels the opposite
//! force and moment.

pub mod generate;
pub mod json;
pub mod lammps;
pub mod pegs;
pub mod text;
mod validate;

use crate::error::{Error, Result, Source};
use crate::ids::GrainId;
use serde::{Deserialize, Serialize};
use std::path::Path;

pub use validate::validate;

/// Default grain density (kg/m³, quartz) when a file gives neither masses nor a density.
pub const DEFAULT_DENSITY: f64 = 2650.0;
/// Standard gravity (m/s²).
pub const STANDARD_GRAVITY: f64 = 9.81;

/// One disk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disk {
    /// The id the file gave it (kept for messages and output).
    pub id: i64,
    /// Centre x (m).
    pub x: f64,
    /// Centre y (m).
    pub y: f64,
    /// Radius (m), > 0.
    pub r: f64,
    /// Mass (kg), when the file gives it; else the packing's density makes it.
    pub mass: Option<f64>,
}

/// One of the four rigid walls of a box.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Wall {
    /// x = xmin.
    Left,
    /// x = xmax.
    Right,
    /// y = ymin (the floor).
    Bottom,
    /// y = ymax (the lid; absent for an open box).
    Top,
}

impl Wall {
    /// All four walls in a fixed order.
    pub const ALL: [Wall; 4] = [Wall::Left, Wall::Right, Wall::Bottom, Wall::Top];

    /// The lowercase name used in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Wall::Left => "left",
            Wall::Right => "right",
            Wall::Bottom => "bottom",
            Wall::Top => "top",
        }
    }

    /// Parse a wall name (`left`, `right`, `bottom`/`floor`, `top`/`lid`).
    pub fn parse(s: &str) -> Option<Wall> {
        match s.to_ascii_lowercase().as_str() {
            "left" => Some(Wall::Left),
            "right" => Some(Wall::Right),
            "bottom" | "floor" => Some(Wall::Bottom),
            "top" | "lid" => Some(Wall::Top),
            _ => None,
        }
    }

    /// Unit normal pointing from a grain inside the box into this wall.
    pub fn outward_normal(self) -> [f64; 2] {
        match self {
            Wall::Left => [-1.0, 0.0],
            Wall::Right => [1.0, 0.0],
            Wall::Bottom => [0.0, -1.0],
            Wall::Top => [0.0, 1.0],
        }
    }
}

/// A rectangular box of rigid walls. `ymax = None` is an open top (walls tall enough).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoxWalls {
    /// Left wall x (m).
    pub xmin: f64,
    /// Right wall x (m).
    pub xmax: f64,
    /// Floor y (m).
    pub ymin: f64,
    /// The lid; `None` when the box has no top wall.
    pub ymax: Option<f64>,
}

impl BoxWalls {
    /// Width (m).
    pub fn width(&self) -> f64 {
        self.xmax - self.xmin
    }

    /// Signed gap between a disk and a wall (negative: overlap). `None` for an absent lid.
    pub fn gap(&self, d: &Disk, w: Wall) -> Option<f64> {
        match w {
            Wall::Left => Some(d.x - d.r - self.xmin),
            Wall::Right => Some(self.xmax - d.x - d.r),
            Wall::Bottom => Some(d.y - d.r - self.ymin),
            Wall::Top => self.ymax.map(|t| t - d.y - d.r),
        }
    }
}

/// A periodic cell: the rectangle [x0, x0 + lx) × [y0, y0 + ly), periodic along the flagged
/// axes (the minimum-image convention). An axis that is not periodic is bounded by rigid walls
/// at its two ends — the floor and, when `upper_wall`, the lid (or the left and right walls when
/// x is the bounded axis) — and they are **separate bodies** (two vertices of the contact graph:
/// a shear cell's floor and lid move independently).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Lower-left corner x (m).
    pub x0: f64,
    /// Lower-left corner y (m).
    pub y0: f64,
    /// Side L_x along x (m).
    pub lx: f64,
    /// Side L_y along y (m).
    pub ly: f64,
    /// Periodic along x, along y.
    pub periodic: [bool; 2],
    /// For a bounded axis: whether its upper wall (the lid) exists.
    pub upper_wall: bool,
}

impl Cell {
    /// The periodic axes as files and reports name them: `xy`, `x` or `y`.
    pub fn axes_name(&self) -> &'static str {
        match self.periodic {
            [true, true] => "xy",
            [true, false] => "x",
            _ => "y",
        }
    }

    /// The periods of the axes (`None`: bounded), for the cell lists.
    pub fn period(&self) -> [Option<f64>; 2] {
        [
            self.periodic[0].then_some(self.lx),
            self.periodic[1].then_some(self.ly),
        ]
    }

    /// The bounded axis (0: x, 1: y), if one is.
    pub fn bounded_axis(&self) -> Option<usize> {
        (0..2).find(|&k| !self.periodic[k])
    }

    /// The minimum image of `d` = x_b − x_a and the image shift s of b (x_b + s·L − x_a = the
    /// minimum image): `(image, s)`.
    #[inline]
    pub fn min_image(&self, d: [f64; 2]) -> ([f64; 2], [i32; 2]) {
        let mut out = d;
        let mut shift = [0i32; 2];
        for k in 0..2 {
            if self.periodic[k] {
                let l = if k == 0 { self.lx } else { self.ly };
                out[k] = Cell::min_image_along(d[k], Some(l));
                shift[k] = -((d[k] / l).round() as i32);
            }
        }
        (out, shift)
    }

    /// The minimum image of a difference `d` along an axis of period `period` (`None`: a
    /// bounded axis, no wrap): d − L round(d / L). The crate's one minimum image (the cell lists
    /// of [`crate::contact::cells`] and the DEM's periodic cell use it).
    #[inline(always)]
    pub fn min_image_along(d: f64, period: Option<f64>) -> f64 {
        match period {
            Some(l) => d - l * (d / l).round(),
            None => d,
        }
    }

    /// A point moved into the cell along the periodic axes.
    pub fn wrap(&self, p: [f64; 2]) -> [f64; 2] {
        let w = |v: f64, lo: f64, l: f64| lo + (v - lo).rem_euclid(l);
        [
            if self.periodic[0] {
                w(p[0], self.x0, self.lx)
            } else {
                p[0]
            },
            if self.periodic[1] {
                w(p[1], self.y0, self.ly)
            } else {
                p[1]
            },
        ]
    }

    /// The cell's area (m², per metre of thickness).
    pub fn area(&self) -> f64 {
        self.lx * self.ly
    }

    /// The walls of the bounded axis (lower first), if any.
    pub fn walls(&self) -> Vec<Wall> {
        match self.bounded_axis() {
            None => vec![],
            Some(0) if self.upper_wall => vec![Wall::Left, Wall::Right],
            Some(0) => vec![Wall::Left],
            Some(_) if self.upper_wall => vec![Wall::Bottom, Wall::Top],
            Some(_) => vec![Wall::Bottom],
        }
    }

    /// Signed gap between a disk and a wall of the bounded axis; `None` for a wall it does not
    /// have.
    pub fn gap(&self, d: &Disk, w: Wall) -> Option<f64> {
        if !self.walls().contains(&w) {
            return None;
        }
        Some(match w {
            Wall::Left => d.x - d.r - self.x0,
            Wall::Right => self.x0 + self.lx - d.x - d.r,
            Wall::Bottom => d.y - d.r - self.y0,
            Wall::Top => self.y0 + self.ly - d.y - d.r,
        })
    }
}

/// The boundary of a packing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Boundary {
    /// Four rigid walls, counted as one vertex of the contact graph (ε = 1 in Euler's relation).
    Box(BoxWalls),
    /// A cell periodic along one or both axes (see [`Cell`]).
    Periodic(Cell),
    /// No box and no cell: the grains are held by the packing's [`RigidBody`]s alone (a
    /// polygon container, a hopper, a ring of fixed grains) in the plane.
    Open,
}

/// A boundary body: a rigid body that is one vertex of the contact graph.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BoundaryBody {
    /// Its name in reports (`wall` for the box frame; `bottom`, `top`, `left`, `right` for the
    /// separate walls of a cell's bounded axis; the file's label for a [`RigidBody`]).
    pub name: String,
    /// The walls it is made of (none for a rigid body of segments and fixed grains).
    pub walls: Vec<Wall>,
}

/// A rigid body of the file: line-segment walls and fixed grains that move as one (a polygon
/// container, a hopper's sides, a ring of glued grains). It is one vertex of the contact graph,
/// like the box frame; its name is the `"body"` label of its segments and fixed grains
/// (`segments` and `fixed` when the file gives none).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RigidBody {
    /// Its name (the `"body"` label of its segments and fixed grains).
    pub name: String,
    /// Line segments `[a, b]` (m).
    pub segments: Vec<[[f64; 2]; 2]>,
    /// Its fixed grains (indices into the packing's disks).
    pub grains: Vec<GrainId>,
}

/// The point of segment `[a, b]` nearest to `p`.
pub fn nearest_on_segment(s: &[[f64; 2]; 2], p: [f64; 2]) -> [f64; 2] {
    let [a, b] = *s;
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let t = (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0);
    [a[0] + t * d[0], a[1] + t * d[1]]
}

impl Boundary {
    /// The boundary bodies: the box frame (all its walls), or the separate walls of a cell's
    /// bounded axis, or none (a fully periodic cell).
    pub fn bodies(&self) -> Vec<BoundaryBody> {
        match self {
            Boundary::Box(_) => vec![BoundaryBody {
                name: "wall".into(),
                walls: Wall::ALL.to_vec(),
            }],
            Boundary::Periodic(c) => c
                .walls()
                .into_iter()
                .map(|w| BoundaryBody {
                    name: w.name().into(),
                    walls: vec![w],
                })
                .collect(),
            Boundary::Open => vec![],
        }
    }

    /// The periods of the axes (none for a box).
    pub fn period(&self) -> [Option<f64>; 2] {
        match self {
            Boundary::Box(_) | Boundary::Open => [None, None],
            Boundary::Periodic(c) => c.period(),
        }
    }

    /// The cell, for a periodic boundary.
    pub fn cell(&self) -> Option<&Cell> {
        match self {
            Boundary::Box(_) | Boundary::Open => None,
            Boundary::Periodic(c) => Some(c),
        }
    }

    /// The minimum image of x_b − x_a and b's image shift (identity for a box).
    pub fn min_image(&self, d: [f64; 2]) -> ([f64; 2], [i32; 2]) {
        match self {
            Boundary::Box(_) | Boundary::Open => (d, [0, 0]),
            Boundary::Periodic(c) => c.min_image(d),
        }
    }

    /// Signed gap between a disk and a wall (`None` for a wall the boundary does not have).
    pub fn gap(&self, d: &Disk, w: Wall) -> Option<f64> {
        match self {
            Boundary::Box(b) => b.gap(d, w),
            Boundary::Periodic(c) => c.gap(d, w),
            Boundary::Open => None,
        }
    }

    /// The topology of the closed surface the contact graph is embedded in, with the boundary
    /// bodies as vertices ([`Topology`]).
    pub fn topology(&self) -> Topology {
        match self {
            Boundary::Box(_) => Topology::Box,
            Boundary::Open => Topology::OpenPlane,
            Boundary::Periodic(c) if c.periodic == [true, true] => Topology::Torus,
            Boundary::Periodic(c) if c.periodic[0] => Topology::PeriodicX,
            Boundary::Periodic(_) => Topology::PeriodicY,
        }
    }
}

/// The closed surface the contact graph is embedded in, with the boundary bodies as vertices.
/// A box (its frame one vertex on the far side of the sphere) and a cell with one periodic
/// axis (its walls' circles each collapsed to a vertex, the open side to a point at infinity)
/// are spheres, χ = 2; a fully periodic cell is a torus, χ = 0. An open plane (rigid bodies
/// only) is a sphere with the point at infinity, χ = 2. Reports write it as [`Topology::name`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Topology {
    /// `box (sphere)`.
    Box,
    /// `open plane (sphere)`.
    OpenPlane,
    /// `torus`: a cell periodic in x and y.
    Torus,
    /// `periodic x (cylinder capped: sphere)`.
    PeriodicX,
    /// `periodic y (cylinder capped: sphere)`.
    PeriodicY,
}

impl Topology {
    /// The name reports give the surface.
    pub fn name(self) -> &'static str {
        match self {
            Topology::Box => "box (sphere)",
            Topology::OpenPlane => "open plane (sphere)",
            Topology::Torus => "torus",
            Topology::PeriodicX => "periodic x (cylinder capped: sphere)",
            Topology::PeriodicY => "periodic y (cylinder capped: sphere)",
        }
    }

    /// χ, the surface's Euler characteristic: 0 on the torus, 2 on every sphere.
    pub fn chi(self) -> i64 {
        if self.is_torus() {
            0
        } else {
            2
        }
    }

    /// Whether the surface is the torus (a fully periodic cell).
    pub fn is_torus(self) -> bool {
        self == Topology::Torus
    }
}

impl std::fmt::Display for Topology {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Serialize for Topology {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// The other body of a contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Body {
    /// Another grain.
    Grain(GrainId),
    /// One of the box's walls (or of a cell's bounded axis: the floor and the lid).
    Wall(Wall),
    /// Segment `seg` of rigid body `body` (indices into [`Packing::rigid`]).
    Segment {
        /// Index of the rigid body.
        body: u32,
        /// Index of the segment in the body.
        seg: u32,
    },
}

/// Forces carried by a contact, in the convention of the module docs.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct ContactForce {
    /// Normal force (N), compression positive.
    #[serde(rename = "fn")]
    pub f_n: f64,
    /// Tangential force on `i` along `t` (N).
    #[serde(rename = "ft")]
    pub f_t: f64,
    /// Rolling moment on `i` (N m), counter-clockwise positive.
    #[serde(rename = "m", default)]
    pub moment: f64,
}

/// A contact listed in the input file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ListedContact {
    /// The grain.
    pub i: GrainId,
    /// The other body.
    pub j: Body,
    /// The file's forces on `i`, when given, in the convention of [`crate::scene`].
    pub force: Option<ContactForce>,
}

/// A validated packing.
#[derive(Clone, Debug)]
pub struct Packing {
    /// Where it came from (a path or `<generated ...>`), for messages.
    pub source: Source,
    /// The grains, rattlers included.
    pub disks: Vec<Disk>,
    /// The box, periodic cell or open boundary.
    pub boundary: Boundary,
    /// Gravity vector (m/s²).
    pub gravity: [f64; 2],
    /// Friction coefficient μ the packing was made with, if known.
    pub mu: Option<f64>,
    /// Rolling friction coefficient, if known.
    pub mu_roll: Option<f64>,
    /// Density (kg/m³) for disks without a mass; disks are of unit thickness: m = ρ π r² (1 m).
    pub density: Option<f64>,
    /// Contacts listed in the file (with forces when a DEM run produced them).
    pub contacts: Option<Vec<ListedContact>>,
    /// Whether the listed contacts include the wall contacts (a LAMMPS `dump local` has only
    /// grain–grain pairs; the wall contacts then come from geometry).
    pub walls_listed: bool,
    /// The file the contact list came from, when it is not `source` (a LAMMPS `dump local`).
    pub contacts_file: Option<Source>,
    /// Free-form metadata carried through (generator, seed, DEM parameters).
    pub meta: serde_json::Value,
    /// The file's rigid bodies (segments and fixed grains), each one vertex of the contact graph
    /// after the boundary's own bodies.
    pub rigid: Vec<RigidBody>,
}

impl Packing {
    /// Number of grains.
    pub fn len(&self) -> usize {
        self.disks.len()
    }

    /// Whether there are no grains (never true for a validated packing).
    pub fn is_empty(&self) -> bool {
        self.disks.is_empty()
    }

    /// The box, or `None` for a periodic cell or an open plane.
    pub fn walls(&self) -> Option<&BoxWalls> {
        match &self.boundary {
            Boundary::Box(b) => Some(b),
            Boundary::Periodic(_) | Boundary::Open => None,
        }
    }

    /// Every boundary body: the boundary's own (box frame, cell walls), then the rigid bodies.
    pub fn bodies(&self) -> Vec<BoundaryBody> {
        let mut out = self.boundary.bodies();
        out.extend(self.rigid.iter().map(|r| BoundaryBody {
            name: r.name.clone(),
            walls: vec![],
        }));
        out
    }

    /// Per grain, the rigid body it is fixed to (`None`: a free grain).
    pub fn fixed_body(&self) -> Vec<Option<u32>> {
        let mut out = vec![None; self.disks.len()];
        for (b, r) in self.rigid.iter().enumerate() {
            for g in &r.grains {
                out[g.idx()] = Some(b as u32);
            }
        }
        out
    }

    /// Whether the packing has rigid bodies or no box or cell (a JSON version 3 feature).
    pub fn has_rigid_bodies(&self) -> bool {
        !self.rigid.is_empty() || self.boundary == Boundary::Open
    }

    /// The file that errors about listed contacts name.
    pub fn contacts_source(&self) -> &Source {
        self.contacts_file.as_ref().unwrap_or(&self.source)
    }

    /// Mean radius (m).
    pub fn mean_radius(&self) -> f64 {
        self.disks.iter().map(|d| d.r).sum::<f64>() / self.disks.len() as f64
    }

    /// Mass of grain `i` (kg): its own, or ρ π r² with the packing's density (default 2650).
    pub fn mass(&self, i: GrainId) -> f64 {
        let d = &self.disks[i.idx()];
        d.mass.unwrap_or_else(|| {
            self.density.unwrap_or(DEFAULT_DENSITY) * std::f64::consts::PI * d.r * d.r
        })
    }

    /// Height of the top of the highest grain above the floor (m): the fill height.
    pub fn fill_height(&self) -> f64 {
        let ymin = match &self.boundary {
            Boundary::Box(b) => b.ymin,
            Boundary::Periodic(c) => c.y0,
            Boundary::Open => self
                .disks
                .iter()
                .map(|d| d.y - d.r)
                .fold(f64::INFINITY, f64::min),
        };
        self.disks
            .iter()
            .map(|d| d.y + d.r)
            .fold(f64::NEG_INFINITY, f64::max)
            - ymin
    }
}

/// The input formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// Native JSON (`"format": "hyperstat-packing"`).
    Json,
    /// LAMMPS text dump (`ITEM: ATOMS id type x y radius ...`).
    Lammps,
    /// Columns x y r (CSV or whitespace), box from a `# box` header line or from flags.
    Text,
    /// A photoelastic experiment's particle and contact tables in the labs' layout ([`pegs`]).
    Pegs,
}

impl Format {
    /// The names accepted in files and on the command line.
    pub const NAMES: &'static [&'static str] = &["json", "lammps", "text", "pegs"];
}

/// Options for reading a file (the parts a format may not carry itself).
#[derive(Clone, Debug, Default)]
pub struct ReadOptions {
    /// Overrides the box (text formats need it unless the file has a `# box` line).
    pub boxed: Option<BoxWalls>,
    /// A LAMMPS `dump local` file with the grain–grain contacts.
    pub lammps_local: Option<std::path::PathBuf>,
    /// Friction coefficient to record when the file has none.
    pub mu: Option<f64>,
    /// LAMMPS atom types that are fixed grains (a frozen wall or floor group): each type one
    /// rigid body, named `type T`.
    pub fixed_types: Vec<i64>,
    /// The contact table, frame and scale of the `pegs` format.
    pub pegs: pegs::PegsOptions,
}

/// The embedded default scene: 1681 disks of radius U[0.1, 0.15] mm in a box 10 mm wide, made by
/// rolling deposition (`cargo run --example make_fixtures`).
pub const EMBEDDED: &str = include_str!("../../fixtures/dense-1681.json");
/// Name of the embedded scene in messages and reports.
pub const EMBEDDED_NAME: &str = "<embedded fixtures/dense-1681.json>";

/// The embedded default scene, parsed.
pub fn embedded() -> Result<Packing> {
    parse(
        EMBEDDED_NAME,
        EMBEDDED,
        Format::Json,
        &ReadOptions::default(),
    )
}

/// The largest input file read whole (bytes): 4 GiB. A 10⁶-grain JSON packing is about 80 MB.
pub const MAX_INPUT_BYTES: u64 = 4 << 30;

/// How much of a file is looked at before the rest is read: binary data (a NUL byte, invalid
/// UTF-8) is rejected here, so `/dev/zero` or a binary file costs one small read.
const SNIFF_BYTES: usize = 64 << 10;

/// Guess the format from the extension, then from the content (its first content line).
pub fn detect_format(path: &Path, content: &str) -> Option<Format> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("json") => return Some(Format::Json),
        Some("dump") | Some("lammpstrj") => return Some(Format::Lammps),
        Some("csv") | Some("xyr") | Some("tsv") => return Some(Format::Text),
        _ => {}
    }
    // Only the leading whitespace and the first content line are looked at (no slicing at a
    // byte offset, which could split a character).
    let t = content.trim_start();
    if t.starts_with('{') {
        Some(Format::Json)
    } else if t.starts_with("ITEM:") {
        Some(Format::Lammps)
    } else if t
        .lines()
        .find(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .is_some_and(|l| {
            l.split([',', ' ', '\t', ';'])
                .filter(|s| !s.is_empty())
                .count()
                >= 3
        })
    {
        Some(Format::Text)
    } else {
        None
    }
}

/// Open `path` and read its first [`SNIFF_BYTES`]: a directory, a NUL byte or invalid UTF-8
/// there (an incomplete character at the very end is fine) is an error. Returns the open file
/// (positioned after those bytes) and the bytes. One read: a FIFO works.
fn open_sniffed(path: &Path) -> Result<(std::fs::File, Vec<u8>)> {
    use std::io::Read as _;
    let file = crate::error::source_of(path);
    let io = |source| Error::Io {
        file: file.clone(),
        source,
    };
    let mut f = std::fs::File::open(path).map_err(io)?;
    if f.metadata().map_err(io)?.is_dir() {
        return Err(Error::NotText {
            file,
            reason: "it is a directory".into(),
        });
    }
    let mut buf = Vec::new();
    (&mut f)
        .take(SNIFF_BYTES as u64)
        .read_to_end(&mut buf)
        .map_err(io)?;
    let binary = if let Some(k) = buf.iter().position(|&b| b == 0) {
        Some(format!("a NUL byte at byte {k}"))
    } else {
        match std::str::from_utf8(&buf) {
            Err(e) if e.error_len().is_some() => {
                Some(format!("invalid UTF-8 at byte {}", e.valid_up_to()))
            }
            _ => None,
        }
    };
    if let Some(reason) = binary {
        return Err(Error::NotText {
            file,
            reason: format!("not a text file ({reason})"),
        });
    }
    Ok((f, buf))
}

/// Read a whole text file once (a FIFO, `/dev/stdin` or `<(...)` works: it is never reopened),
/// at most [`MAX_INPUT_BYTES`]; binary content is rejected after the first 64 KiB.
pub fn read_text(path: &Path) -> Result<String> {
    use std::io::Read as _;
    let file = crate::error::source_of(path);
    let (mut f, mut buf) = open_sniffed(path)?;
    if buf.len() == SNIFF_BYTES {
        (&mut f)
            .take(MAX_INPUT_BYTES + 1 - SNIFF_BYTES as u64)
            .read_to_end(&mut buf)
            .map_err(|source| Error::Io {
                file: file.clone(),
                source,
            })?;
        if buf.len() as u64 > MAX_INPUT_BYTES {
            return Err(Error::NotText {
                file,
                reason: format!(
                    "larger than the {} GiB this build reads",
                    MAX_INPUT_BYTES >> 30
                ),
            });
        }
    }
    if let Some(k) = buf.iter().position(|&b| b == 0) {
        return Err(Error::NotText {
            file,
            reason: format!("not a text file (a NUL byte at byte {k})"),
        });
    }
    String::from_utf8(buf).map_err(|e| Error::NotText {
        file,
        reason: format!(
            "not a text file (invalid UTF-8 at byte {})",
            e.utf8_error().valid_up_to()
        ),
    })
}

/// Open a text file to be read as a stream (a trajectory: never whole in memory). The same
/// checks as [`read_text`] on its first 64 KiB: not a directory, no NUL byte, valid UTF-8; a
/// FIFO works. Lines are limited by the reader ([`lammps::MAX_LINE_BYTES`]).
pub fn read_text_stream(path: &Path) -> Result<Box<dyn std::io::BufRead + Send>> {
    use std::io::Read as _;
    let (f, buf) = open_sniffed(path)?;
    if buf.is_empty() {
        return Err(Error::NotText {
            file: crate::error::source_of(path),
            reason: "the file is empty".into(),
        });
    }
    Ok(Box::new(std::io::BufReader::new(
        std::io::Cursor::new(buf).chain(f),
    )))
}

/// Read a packing from a file, detecting its format unless `format` is given. Returns the
/// packing and the format it was read as. The file is read once.
pub fn load(path: &Path, format: Option<Format>, opts: &ReadOptions) -> Result<(Packing, Format)> {
    // A lab folder, or a particle table whose contact table sits beside it (format `pegs`).
    if matches!(format, None | Some(Format::Pegs)) && opts.pegs.contacts.is_none() {
        if let Some((parts, contacts)) = pegs::locate(path) {
            let o = ReadOptions {
                pegs: pegs::PegsOptions {
                    contacts: Some(contacts),
                    ..opts.pegs.clone()
                },
                ..opts.clone()
            };
            return load(&parts, Some(Format::Pegs), &o);
        }
    }
    let file = crate::error::source_of(path);
    let content = read_text(path)?;
    if content.trim().is_empty() {
        return Err(Error::NotText {
            file,
            reason: "the file is empty".into(),
        });
    }
    let format = match format {
        Some(f) => f,
        None => match detect_format(path, &content) {
            Some(f @ (Format::Json | Format::Lammps)) => f,
            // A contact table beside it: an experiment's particle table.
            _ if opts.pegs.contacts.is_some() => Format::Pegs,
            Some(f) => f,
            None => {
                return Err(Error::UnknownFormat {
                    file: file.clone(),
                    reason: "not JSON, not a LAMMPS dump, not columns x y r; use --format".into(),
                })
            }
        },
    };

    Ok((parse(&file, &content, format, opts)?, format))
}

/// Parse an experiment's frame from the text of its tables (format `pegs`, see [`pegs`]),
/// validated as [`parse`] does; no file is opened.
pub fn parse_lab(
    file: &str,
    content: &str,
    contacts_file: &str,
    contacts: &str,
    opts: &ReadOptions,
) -> Result<Packing> {
    let p = pegs::parse_tables(
        file,
        content,
        contacts_file,
        contacts,
        None,
        &opts.pegs,
        opts.mu,
    )?;
    validate(&p)?;
    Ok(p)
}

/// Parse a packing from text in a known format. `file` names it in errors.
pub fn parse(file: &str, content: &str, format: Format, opts: &ReadOptions) -> Result<Packing> {
    if opts.lammps_local.is_some() && format != Format::Lammps {
        return Err(Error::BadParam {
            name: "lammps-local",
            reason: format!(
                "a `dump local` contact list goes with a LAMMPS dump, but {file} is read as {}",
                crate::names::name_of(&format)
            ),
        });
    }
    if !opts.fixed_types.is_empty() && format != Format::Lammps {
        return Err(Error::BadParam {
            name: "fixed-type",
            reason: format!(
                "atom types are a LAMMPS dump's column, but {file} is read as {} (mark fixed grains with \"fixed\": true in JSON)",
                crate::names::name_of(&format)
            ),
        });
    }
    if let Some(b) = &opts.boxed {
        validate::check_box("--box", b)?;
    }
    if format != Format::Pegs
        && (opts.pegs.contacts.is_some() || opts.pegs.frame.is_some() || opts.pegs.scale.is_some())
    {
        return Err(Error::BadParam {
            name: "contacts",
            reason: format!(
                "--contacts, --frame and --scale go with an experiment's tables (format pegs), but {file} is read as {}",
                crate::names::name_of(&format)
            ),
        });
    }
    let mut p = match format {
        Format::Json => json::parse(file, content)?,
        Format::Lammps => lammps::parse(file, content, opts)?,
        Format::Text => text::parse(file, content, opts)?,
        Format::Pegs => pegs::parse(file, content, &opts.pegs, opts.mu)?,
    };
    if let Some(b) = opts.boxed {
        p.boundary = Boundary::Box(b);
    }
    if p.mu.is_none() {
        p.mu = opts.mu;
    }
    validate(&p)?;
    // Along periodic axes every centre is moved into the cell (unwrapped coordinates, such as
    // LAMMPS' `xu`, are allowed in files).
    if let Boundary::Periodic(c) = p.boundary {
        for d in &mut p.disks {
            [d.x, d.y] = c.wrap([d.x, d.y]);
        }
    }
    Ok(p)
}
