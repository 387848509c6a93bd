//! Photoelastic experiments in the labs' own files (format `pegs`).
//!
//! Two layouts, as the force-solving codes of the photoelastic labs write them (PeGS, Daniels
//! lab; the layouts RigidLibrary reads):
//!
//! - **Tables.** A particle table and a contact table, comma-, tab-, semicolon- or
//!   space-separated. Without a header line the columns are known by their count: particles
//!   `frame,id,x,y,r,edge` (6; `particle_positions.txt`), `id,x,y,r,edge` (5, the fifth read as an
//!   edge code only when every value is a small integer), `id,x,y,r` (4) or `x,y,r` (3, ids
//!   1, 2, …); contacts `frame,id1,id2,ft,fn` (5 — tangential first, as PeGS writes them;
//!   `Adjacency_list.txt`), `id1,id2,ft,fn` (4) or `id1,id2` (2). A header line names the columns
//!   instead (`frame`, `id`, `x`, `y`, `r`/`radius`, `edge`; `id1`/`i`, `id2`/`j`, `fn`, `ft`, in
//!   any order), so any other table reads too.
//! - **Matrices.** `*_ParticleData.dlm` (`id,x,y,r,…`) with the N × N matrices
//!   `*_NormWeightedAdjacencyMatrix.dlm` and `*_TanWeightedAdjacencyMatrix.dlm` beside it (row i,
//!   column j: the force on the contact of grains i and j; zero: no contact).
//!
//! Each contact is usually listed from both ends: the two listings are merged into one contact
//! with the mean of their forces (`meta.pegs.listed_twice`, and the largest disagreement of
//! the two normal forces relative to their mean, `meta.pegs.max_fn_disagreement`; the pairs
//! whose two tangential forces have opposite signs, `meta.pegs.ft_sign_disagreements`: in
//! hyperstat's convention f_t keeps its sign when the ends swap, so the mean is signed). A contact
//! whose second id is 0 or negative is a contact with the boundary: the wall is named by the
//! particle's `edge` code when it is nonzero, else by that id. A negative (tensile) normal
//! force, which force solvers can return, is kept as measured and counted
//! (`meta.pegs.negative_fn_listings`); the rigidity model never judges such a contact sliding.
//!
//! **Walls.** The files say which grains touch which wall, not where the wall is. The walls are
//! one rigid body `walls` (as a box's walls are one vertex); each wall code is placed from its
//! grains: a line through their centres
//! (total least squares) when they lie on one (within a tenth of their mean radius), else a
//! circle (an annulus' ring; algebraic fit), else — one or two grains — the direction away from
//! the packing's centroid. Each wall contact is a short segment of that body tangent to the
//! grain at distance r along the wall's normal. Without wall contacts the frame has no boundary
//! body: an open patch whose three rigid-body motions are the trivial ones.
//!
//! **Units.** Lengths are pixels times `--scale` (metres per pixel; default 1), and y is
//! flipped (image rows grow downwards), so the packing is drawn upright and angles are
//! counter-clockwise. Forces are taken as given. Gravity is zero (the disks lie on a table).
//! One frame is read: `--frame N`, or the only one in the file.

use super::{Body, Boundary, ContactForce, Disk, GrainId, ListedContact, Packing, RigidBody};
use crate::error::{Error, Result};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// The contact table (or normal-force matrix) and the reading options of this layout.
#[derive(Clone, Debug, Default)]
pub struct PegsOptions {
    /// The contact table, or the normal-force matrix.
    pub contacts: Option<PathBuf>,
    /// The frame to read (the `frame` column).
    pub frame: Option<i64>,
    /// Metres per pixel.
    pub scale: Option<f64>,
}

/// The `*_ParticleData.dlm` files of a folder, sorted by name.
fn particle_data_sets(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|source| Error::Io {
            file: crate::error::source_of(dir),
            source,
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.ends_with("_ParticleData.dlm"))
        })
        .collect();
    found.sort();
    Ok(found)
}

/// Where the files of a lab folder or a particle file's siblings are: (particles, contacts).
/// A folder holds `particle_positions.txt` and `Adjacency_list.txt`, or one
/// `*_ParticleData.dlm` with its matrices.
pub fn locate(path: &Path) -> Option<(PathBuf, PathBuf)> {
    if path.is_dir() {
        let (p, c) = (
            path.join("particle_positions.txt"),
            path.join("Adjacency_list.txt"),
        );
        if p.is_file() && c.is_file() {
            return Some((p, c));
        }
        return particle_data_sets(path)
            .ok()?
            .first()
            .and_then(|p| locate(p));
    }
    let name = path.file_name()?.to_str()?;
    if let Some(prefix) = name.strip_suffix("ParticleData.dlm") {
        let c = path.with_file_name(format!("{prefix}NormWeightedAdjacencyMatrix.dlm"));
        return c.is_file().then(|| (path.to_path_buf(), c));
    }
    if name.starts_with("particle_positions") {
        let c = path.with_file_name("Adjacency_list.txt");
        return c.is_file().then(|| (path.to_path_buf(), c));
    }
    None
}

/// One frame of a lab series: where its tables are, the `frame` value to read from them (none
/// for a table of one frame), and its name in reports.
#[derive(Clone, Debug, PartialEq)]
pub struct LabFrame {
    /// The particle table.
    pub particles: PathBuf,
    /// The contact table beside it.
    pub contacts: PathBuf,
    /// The `frame` value to read (`None`: a table of one frame).
    pub frame: Option<i64>,
    /// The frame's name in reports (the file set or the `frame` value).
    pub label: String,
}

/// The frames of a lab series, in order: every `*_ParticleData.dlm` set of a folder (one frame
/// each, by file name), or every distinct `frame` value of a particle table (a folder's
/// `particle_positions.txt`, a particle file with its contact table beside it, or `path` with
/// `contacts` given), ascending. `None` when `path` is not in this layout.
pub fn series(path: &Path, contacts: Option<&Path>) -> Result<Option<Vec<LabFrame>>> {
    let table_frames = |parts: PathBuf, contacts: PathBuf| -> Result<Vec<LabFrame>> {
        let file = crate::error::source_of(&parts);
        let t = table(&file, &super::read_text(&parts)?)?;
        let cols = particle_columns(&file, &t)?;
        let mut f = frames_of(&file, &t, cols[0])?;
        f.sort_unstable();
        f.dedup();
        let stem = parts
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("frame")
            .to_string();
        if f.is_empty() {
            return Ok(vec![LabFrame {
                particles: parts,
                contacts,
                frame: None,
                label: stem,
            }]);
        }
        Ok(f.into_iter()
            .map(|k| LabFrame {
                particles: parts.clone(),
                contacts: contacts.clone(),
                frame: Some(k),
                label: format!("frame {k}"),
            })
            .collect())
    };
    if let Some(c) = contacts {
        return table_frames(path.to_path_buf(), c.to_path_buf()).map(Some);
    }
    if path.is_dir() && !path.join("particle_positions.txt").is_file() {
        let frames: Vec<LabFrame> = particle_data_sets(path)?
            .into_iter()
            .filter_map(|p| {
                let (parts, contacts) = locate(&p)?;
                let label = parts
                    .file_name()
                    .and_then(|n| n.to_str())
                    .and_then(|n| n.strip_suffix("ParticleData.dlm"))
                    .map(|n| n.trim_end_matches('_').to_string())
                    .unwrap_or_default();
                Some(LabFrame {
                    particles: parts,
                    contacts,
                    frame: None,
                    label,
                })
            })
            .collect();
        return Ok((!frames.is_empty()).then_some(frames));
    }
    match locate(path) {
        Some((parts, contacts)) => table_frames(parts, contacts).map(Some),
        None => Ok(None),
    }
}

/// Whether a path names this layout by its file names (a lab folder, `particle_positions*`,
/// `*_ParticleData.dlm`).
pub fn looks_like(path: &Path) -> bool {
    locate(path).is_some()
}

/// One parsed table: its rows of numbers with their line numbers, and its header (lower case),
/// if any.
struct Table {
    header: Option<Vec<String>>,
    rows: Vec<(usize, Vec<f64>)>,
}

fn split(line: &str) -> Vec<&str> {
    line.split([',', '\t', ';', ' '])
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect()
}

fn table(file: &str, content: &str) -> Result<Table> {
    let mut header = None;
    let mut rows = Vec::new();
    let mut width = None;
    for (k, line) in content.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') || t.starts_with('%') {
            continue;
        }
        let cells = split(t);
        let nums: Vec<Option<f64>> = cells.iter().map(|c| c.parse::<f64>().ok()).collect();
        if rows.is_empty() && header.is_none() && nums.iter().any(|n| n.is_none()) {
            header = Some(cells.iter().map(|c| c.to_ascii_lowercase()).collect());
            width = Some(cells.len());
            continue;
        }
        let w = *width.get_or_insert(cells.len());
        if cells.len() != w {
            return Err(Error::BadLine {
                file: file.into(),
                line: k + 1,
                reason: format!("{} columns, where the table has {w}", cells.len()),
            });
        }
        let mut row = Vec::with_capacity(w);
        for (c, n) in cells.iter().zip(&nums) {
            match n {
                Some(v) if v.is_finite() => row.push(*v),
                _ => {
                    return Err(Error::BadNumber {
                        file: file.into(),
                        line: k + 1,
                        field: format!("column {}", row.len() + 1),
                        value: (*c).into(),
                    })
                }
            }
        }
        rows.push((k + 1, row));
    }
    if rows.is_empty() {
        return Err(Error::Empty { file: file.into() });
    }
    Ok(Table { header, rows })
}

/// Column indices by name (from the header) or by count.
fn columns(
    file: &str,
    t: &Table,
    names: &[(&str, &[&str])],
    by_count: &dyn Fn(usize) -> Option<Vec<Option<usize>>>,
) -> Result<Vec<Option<usize>>> {
    let w = t.rows[0].1.len();
    match &t.header {
        Some(h) => Ok(names
            .iter()
            .map(|(_, aliases)| h.iter().position(|c| aliases.contains(&c.as_str())))
            .collect()),
        None => by_count(w).ok_or_else(|| Error::BadLine {
            file: file.into(),
            line: t.rows[0].0,
            reason: format!(
                "{w} columns: expected one of the layouts of the pegs format ({}), or a header line naming the columns",
                names.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
            ),
        }),
    }
}

fn integer(file: &str, line: usize, field: &str, v: f64) -> Result<i64> {
    if v.fract() != 0.0 || v.abs() > 9e15 {
        return Err(Error::BadNumber {
            file: file.into(),
            line,
            field: field.into(),
            value: v.to_string(),
        });
    }
    Ok(v as i64)
}

/// An error naming the first of `needed` (column index, name) that `cols` lacks.
fn require(file: &str, cols: &[Option<usize>], needed: &[(usize, &str)]) -> Result<()> {
    match needed.iter().find(|(k, _)| cols[*k].is_none()) {
        Some((_, name)) => Err(Error::Missing {
            file: file.into(),
            line: 1,
            what: "column",
            name: (*name).into(),
        }),
        None => Ok(()),
    }
}

/// The `frame` column's values (empty without one).
fn frames_of(file: &str, t: &Table, col: Option<usize>) -> Result<Vec<i64>> {
    match col {
        Some(c) => t
            .rows
            .iter()
            .map(|(l, r)| integer(file, *l, "frame", r[c]))
            .collect(),
        None => Ok(vec![]),
    }
}

/// The frame to read: the asked one, or the only one.
fn choose_frame(file: &str, frames: &[i64], asked: Option<i64>) -> Result<Option<i64>> {
    let mut distinct: Vec<i64> = frames.to_vec();
    distinct.sort_unstable();
    distinct.dedup();
    match asked {
        Some(f) if distinct.is_empty() || distinct.contains(&f) => Ok(Some(f)),
        Some(f) => Err(Error::BadParam {
            name: "frame",
            reason: format!(
                "{file} has no frame {f} (its frames: {})",
                list_frames(&distinct)
            ),
        }),
        None if distinct.len() > 1 => Err(Error::BadParam {
            name: "frame",
            reason: format!(
                "{file} holds {} frames ({}): choose one with --frame",
                distinct.len(),
                list_frames(&distinct)
            ),
        }),
        None => Ok(distinct.first().copied()),
    }
}

fn list_frames(f: &[i64]) -> String {
    if f.len() <= 6 {
        f.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    } else {
        format!("{} … {}", f[0], f[f.len() - 1])
    }
}

/// The particle table's columns (frame, id, x, y, r, edge), by header or by count.
fn particle_columns(file: &str, t: &Table) -> Result<Vec<Option<usize>>> {
    const NAMES: &[(&str, &[&str])] = &[
        ("frame", &["frame", "frame_number", "step"]),
        ("id", &["id", "particleid", "particle_id", "pid"]),
        ("x", &["x"]),
        ("y", &["y"]),
        ("r", &["r", "radius", "rad"]),
        ("edge", &["edge", "edge_status", "boundary"]),
    ];
    // A fifth column is an edge code only when every value is a small integer.
    let small_ints = |k: usize| {
        t.rows
            .iter()
            .all(|(_, r)| r[k].fract() == 0.0 && r[k].abs() <= 16.0)
    };
    columns(file, t, NAMES, &|w| match w {
        6 => Some(vec![Some(0), Some(1), Some(2), Some(3), Some(4), Some(5)]),
        5 => Some(vec![
            None,
            Some(0),
            Some(1),
            Some(2),
            Some(3),
            small_ints(4).then_some(4),
        ]),
        4 => Some(vec![None, Some(0), Some(1), Some(2), Some(3), None]),
        3 => Some(vec![None, None, Some(0), Some(1), Some(2), None]),
        _ => None,
    })
}

/// The grains of the particle table (`file`) for the chosen frame, and their edge codes.
fn particles(
    file: &str,
    content: &str,
    opts: &PegsOptions,
) -> Result<(Vec<Disk>, Vec<i64>, Option<i64>)> {
    let t = table(file, content)?;
    let cols = particle_columns(file, &t)?;
    require(file, &cols, &[(2, "x"), (3, "y"), (4, "r")])?;
    let frames = frames_of(file, &t, cols[0])?;
    let frame = choose_frame(file, &frames, opts.frame)?;
    let scale = opts.scale.unwrap_or(1.0);
    let mut disks = Vec::new();
    let mut edge = Vec::new();
    for (n, (line, r)) in t.rows.iter().enumerate() {
        if let (Some(f), Some(c)) = (frame, cols[0]) {
            if r[c] as i64 != f {
                continue;
            }
        }
        let id = match cols[1] {
            Some(c) => integer(file, *line, "id", r[c])?,
            None => n as i64 + 1,
        };
        let e = match cols[5] {
            Some(c) => integer(file, *line, "edge", r[c])?,
            None => 0,
        };
        disks.push(Disk {
            id,
            x: r[cols[2].unwrap()] * scale,
            y: -r[cols[3].unwrap()] * scale,
            r: r[cols[4].unwrap()] * scale,
            mass: None,
        });
        edge.push(e);
    }
    if disks.is_empty() {
        return Err(Error::Empty { file: file.into() });
    }
    Ok((disks, edge, frame))
}

/// A contact as listed: the two ids and the forces, with its line.
struct Listing {
    line: usize,
    a: i64,
    b: i64,
    f_n: Option<f64>,
    f_t: Option<f64>,
}

fn contact_table(
    file: &str,
    content: &str,
    frame: Option<i64>,
    opts: &PegsOptions,
) -> Result<Vec<Listing>> {
    let t = table(file, content)?;
    const NAMES: &[(&str, &[&str])] = &[
        ("frame", &["frame", "frame_number", "step"]),
        ("id1", &["id1", "i", "particleid1", "particle1", "p1"]),
        ("id2", &["id2", "j", "particleid2", "particle2", "p2"]),
        ("ft", &["ft", "f_t", "tangential", "tangent"]),
        ("fn", &["fn", "f_n", "normal"]),
    ];
    let cols = columns(file, &t, NAMES, &|w| match w {
        5 => Some(vec![Some(0), Some(1), Some(2), Some(3), Some(4)]),
        4 => Some(vec![None, Some(0), Some(1), Some(2), Some(3)]),
        2 => Some(vec![None, Some(0), Some(1), None, None]),
        _ => None,
    })?;
    require(file, &cols, &[(1, "id1"), (2, "id2")])?;
    let frames = frames_of(file, &t, cols[0])?;
    // The particle table's frame, else the contact table's own choice.
    let frame = match (frame, cols[0]) {
        (Some(f), Some(_)) => {
            if !frames.contains(&f) {
                return Err(Error::BadParam {
                    name: "frame",
                    reason: format!("{file} has no contacts in frame {f}"),
                });
            }
            Some(f)
        }
        (None, Some(_)) => choose_frame(file, &frames, opts.frame)?,
        _ => None,
    };
    let mut out = Vec::new();
    for (line, r) in &t.rows {
        if let (Some(f), Some(c)) = (frame, cols[0]) {
            if r[c] as i64 != f {
                continue;
            }
        }
        out.push(Listing {
            line: *line,
            a: integer(file, *line, "id1", r[cols[1].unwrap()])?,
            b: integer(file, *line, "id2", r[cols[2].unwrap()])?,
            f_t: cols[3].map(|c| r[c]),
            f_n: cols[4].map(|c| r[c]),
        });
    }
    Ok(out)
}

/// The contacts of N × N force matrices (`norm`, and `tan` when present).
fn matrices(
    file: &str,
    norm: &str,
    tan: Option<(&str, &str)>,
    ids: &[i64],
) -> Result<Vec<Listing>> {
    // Row by row, keeping the nonzero entries only (the matrix is dense on disk, sparse here).
    let read = |file: &str, content: &str| -> Result<Vec<Vec<(usize, f64)>>> {
        let n = ids.len();
        let mut rows = Vec::new();
        for (k, line) in content.lines().enumerate() {
            let t = line.trim();
            if t.is_empty() || t.starts_with('#') || t.starts_with('%') {
                continue;
            }
            let mut row = Vec::new();
            let mut width = 0usize;
            for (j, cell) in split(t).into_iter().enumerate() {
                let v: f64 = cell
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| Error::BadNumber {
                        file: file.into(),
                        line: k + 1,
                        field: format!("column {}", j + 1),
                        value: cell.into(),
                    })?;
                if v != 0.0 {
                    row.push((j, v));
                }
                width = j + 1;
            }
            if width != n || rows.len() >= n {
                return Err(Error::BadLine {
                    file: file.into(),
                    line: k + 1,
                    reason: format!(
                        "a force matrix needs {n} rows of {n} numbers (one per grain of the particle table); this row is number {} with {width}",
                        rows.len() + 1
                    ),
                });
            }
            rows.push(row);
        }
        if rows.len() != n {
            return Err(Error::BadLine {
                file: file.into(),
                line: 0,
                reason: format!(
                    "{} rows, where the particle table has {n} grains",
                    rows.len()
                ),
            });
        }
        Ok(rows)
    };
    let n = read(file, norm)?;
    let t = match tan {
        Some((f, c)) => Some(read(f, c)?),
        None => None,
    };
    let mut out = Vec::new();
    for (i, row) in n.iter().enumerate() {
        for &(j, f_n) in row {
            let f_t = t.as_ref().map(|t| {
                t[i].iter()
                    .find(|(jj, _)| *jj == j)
                    .map_or(0.0, |(_, v)| *v)
            });
            out.push(Listing {
                line: i + 1,
                a: ids[i],
                b: ids[j],
                f_n: Some(f_n),
                f_t,
            });
        }
    }
    Ok(out)
}

/// Parse a frame: `file` (the particle table, its `content`) with `opts.contacts`.
pub fn parse(file: &str, content: &str, opts: &PegsOptions, mu: Option<f64>) -> Result<Packing> {
    let cpath = opts.contacts.clone().ok_or_else(|| Error::BadParam {
        name: "contacts",
        reason: format!(
            "{file} is read as the pegs format, which needs its contact table: give --contacts FILE (or the lab folder holding particle_positions.txt and Adjacency_list.txt)"
        ),
    })?;
    let cfile = crate::error::source_of(&cpath);
    let ccontent = super::read_text(&cpath)?;
    let tan = if cfile.ends_with("NormWeightedAdjacencyMatrix.dlm") {
        let tpath = PathBuf::from(cfile.replace("NormWeighted", "TanWeighted"));
        if tpath.is_file() {
            Some((crate::error::source_of(&tpath), super::read_text(&tpath)?))
        } else {
            None
        }
    } else {
        None
    };
    parse_tables(
        file,
        content,
        &cfile,
        &ccontent,
        tan.as_ref().map(|(f, c)| (f.as_str(), c.as_str())),
        opts,
        mu,
    )
}

/// Parse a frame from text: the particle table `content` (`file`), the contact table or normal
/// matrix `ccontent` (`cfile`; a matrix when its name ends in `NormWeightedAdjacencyMatrix.dlm`),
/// and the tangential matrix `tan`. No file is opened (the fuzz target's entry point).
pub fn parse_tables(
    file: &str,
    content: &str,
    cfile: &str,
    ccontent: &str,
    tan: Option<(&str, &str)>,
    opts: &PegsOptions,
    mu: Option<f64>,
) -> Result<Packing> {
    check_scale(opts)?;
    let cfile = cfile.to_string();
    let (mut disks, edge, frame) = particles(file, content, opts)?;
    let listings = if cfile.ends_with("NormWeightedAdjacencyMatrix.dlm") {
        let ids: Vec<i64> = disks.iter().map(|d| d.id).collect();
        matrices(&cfile, ccontent, tan, &ids)?
    } else {
        contact_table(&cfile, ccontent, frame, opts)?
    };
    let index = index_of(file, &disks)?;
    let (pairs, negative) = merge_listings(&cfile, &listings, &index, &edge)?;
    let (rigid, segment_of, placement) = wall_body(&disks, &pairs);
    let (contacts, twice, disagree, ft_signs) = listed_contacts(&pairs, &segment_of);
    // Grains of no contact stay (they are rattlers); ids are the file's.
    disks.shrink_to_fit();
    let meta = serde_json::json!({
        "pegs": {
            "contacts_file": cfile,
            "frame": frame,
            "scale_m_per_px": opts.scale.unwrap_or(1.0),
            "y_flipped": true,
            "listed": listings.len(),
            "listed_twice": twice,
            "max_fn_disagreement": disagree,
            "negative_fn_listings": negative,
            "ft_sign_disagreements": ft_signs,
            "walls": placement,
        }
    });
    Ok(Packing {
        source: file.into(),
        disks,
        boundary: Boundary::Open,
        gravity: [0.0, 0.0],
        mu,
        mu_roll: None,
        density: None,
        contacts: Some(contacts),
        walls_listed: true,
        contacts_file: Some(cfile),
        meta,
        rigid,
    })
}

/// `--scale` checked: a positive metres-per-pixel factor of 1e-30 to 1e30.
fn check_scale(opts: &PegsOptions) -> Result<()> {
    if let Some(s) = opts.scale {
        if !(s.is_finite() && s > 0.0 && (1e-30..=1e30).contains(&s)) {
            return Err(Error::BadParam {
                name: "scale",
                reason: format!(
                    "must be a positive metres-per-pixel factor (1e-30 to 1e30), got {s}"
                ),
            });
        }
    }
    Ok(())
}

/// The index of every particle id; an error naming the first id listed twice.
fn index_of(file: &str, disks: &[Disk]) -> Result<HashMap<i64, usize>> {
    let index: HashMap<i64, usize> = disks.iter().enumerate().map(|(k, d)| (d.id, k)).collect();
    if index.len() != disks.len() {
        let mut seen = std::collections::HashSet::new();
        let id = disks.iter().find(|d| !seen.insert(d.id)).unwrap().id;
        return Err(Error::DuplicateId {
            file: file.into(),
            id,
        });
    }
    Ok(index)
}

/// The two listings of a contact merged: key (lower, higher) for grain pairs, (grain, wall).
#[derive(Default)]
struct Merged {
    n: usize,
    f_n: f64,
    f_t: f64,
    forces: bool,
    first_fn: f64,
    first_ft: f64,
    disagree: f64,
    ft_signs_differ: bool,
}

/// The merged listings by contact: (grain, other grain) or (grain, wall key).
type Pairs = BTreeMap<(usize, i64), Merged>;

/// The wall segment of each wall contact, by its key.
type SegmentOf = HashMap<(usize, i64), u32>;

/// The listings merged by contact (a wall keyed by the particle's edge code, else the listed
/// id), with how many list a tensile normal force (kept as measured, counted).
fn merge_listings(
    cfile: &str,
    listings: &[Listing],
    index: &HashMap<i64, usize>,
    edge: &[i64],
) -> Result<(Pairs, usize)> {
    let mut pairs: BTreeMap<(usize, i64), Merged> = BTreeMap::new();
    // Force solvers can return a tensile normal force: kept as measured, counted.
    let mut negative = 0usize;
    for (k, l) in listings.iter().enumerate() {
        let ga = *index.get(&l.a).ok_or(Error::UnknownGrain {
            file: cfile.to_string(),
            index: k,
            field: "id1",
            id: l.a,
        })?;
        let key = if l.b <= 0 {
            // A wall: the particle's edge code, else the listed id.
            let code = if edge[ga] != 0 { edge[ga] } else { l.b };
            (ga, -1 - code.unsigned_abs() as i64 * 2 - (code > 0) as i64)
        } else {
            let gb = *index.get(&l.b).ok_or(Error::UnknownGrain {
                file: cfile.to_string(),
                index: k,
                field: "id2",
                id: l.b,
            })?;
            if gb == ga {
                return Err(Error::BadContact {
                    file: cfile.to_string(),
                    index: k,
                    reason: format!("line {}: grain {} touches itself", l.line, l.a),
                });
            }
            // f_t keeps its value when the ends swap (n and t flip together).
            (ga.min(gb), gb.max(ga) as i64)
        };
        let m = pairs.entry(key).or_default();
        m.n += 1;
        if let Some(f_n) = l.f_n {
            if f_n < 0.0 {
                negative += 1;
            }
            m.forces = true;
            let f_t = l.f_t.unwrap_or(0.0);
            if m.n == 1 {
                m.first_fn = f_n;
                m.first_ft = f_t;
            } else {
                m.ft_signs_differ |= m.first_ft * f_t < 0.0;
                let mean = 0.5 * (m.first_fn + f_n);
                if mean > 0.0 {
                    m.disagree = m.disagree.max((m.first_fn - f_n).abs() / mean);
                }
            }
            m.f_n += f_n;
            m.f_t += l.f_t.unwrap_or(0.0);
        }
    }
    Ok((pairs, negative))
}

/// The walls: one body for all (as the walls of a box are one vertex), its segments wall by
/// wall, one per wall contact, placed from the wall's grains; with each contact's segment and
/// the placement of every wall (for the metadata).
fn wall_body(
    disks: &[Disk],
    pairs: &Pairs,
) -> (
    Vec<RigidBody>,
    SegmentOf,
    serde_json::Map<String, serde_json::Value>,
) {
    // The walls: one body per code, placed from its grains.
    let mut wall_grains: BTreeMap<i64, Vec<usize>> = BTreeMap::new();
    for &(g, other) in pairs.keys() {
        if other < 0 {
            wall_grains.entry(other).or_default().push(g);
        }
    }
    let centroid = {
        let n = disks.len() as f64;
        let s = disks
            .iter()
            .fold([0.0, 0.0], |s, d| [s[0] + d.x, s[1] + d.y]);
        [s[0] / n, s[1] / n]
    };
    // One body for all walls (as the walls of a box are one vertex): its segments wall by
    // wall, one per wall contact.
    let mut segments = Vec::new();
    let mut segment_of: HashMap<(usize, i64), u32> = HashMap::new();
    let mut placement = serde_json::Map::new();
    for (key, grains) in &wall_grains {
        let code = {
            let a = -(key + 1);
            let c = a / 2;
            if a % 2 == 1 {
                c
            } else {
                -c
            }
        };
        let (normals, how) = wall_normals(disks, grains, centroid);
        for (&g, n) in grains.iter().zip(&normals) {
            let d = &disks[g];
            let p = [d.x + d.r * n[0], d.y + d.r * n[1]];
            let t = [-n[1] * 0.5 * d.r, n[0] * 0.5 * d.r];
            segment_of.insert((g, *key), segments.len() as u32);
            segments.push([[p[0] - t[0], p[1] - t[1]], [p[0] + t[0], p[1] + t[1]]]);
        }
        placement.insert(
            code.to_string(),
            serde_json::json!({"placed_as": how, "contacts": grains.len()}),
        );
    }
    let rigid = if segments.is_empty() {
        vec![]
    } else {
        vec![RigidBody {
            name: "walls".into(),
            segments,
            grains: vec![],
        }]
    };
    (rigid, segment_of, placement)
}

/// The merged contacts as listed contacts (forces: the mean of their listings), with how many
/// are listed twice, their largest f_n disagreement and how many disagree on f_t's sign.
fn listed_contacts(
    pairs: &Pairs,
    segment_of: &SegmentOf,
) -> (Vec<ListedContact>, usize, f64, usize) {
    let mut contacts = Vec::with_capacity(pairs.len());
    let mut twice = 0usize;
    let mut disagree = 0.0f64;
    let mut ft_signs = 0usize;
    for (&(a, other), m) in pairs {
        if m.n > 1 {
            twice += 1;
            disagree = disagree.max(m.disagree);
            ft_signs += m.ft_signs_differ as usize;
        }
        let j = if other < 0 {
            Body::Segment {
                body: 0,
                seg: segment_of[&(a, other)],
            }
        } else {
            Body::Grain(GrainId::from(other as usize))
        };
        contacts.push(ListedContact {
            i: GrainId::from(a),
            j,
            force: m.forces.then(|| ContactForce {
                f_n: m.f_n / m.n as f64,
                f_t: m.f_t / m.n as f64,
                moment: 0.0,
            }),
        });
    }
    (contacts, twice, disagree, ft_signs)
}

/// Outward normals (from the grain to the wall) for the grains touching one wall, and how the
/// wall was placed (`line`, `circle`, `centroid`).
fn wall_normals(
    disks: &[Disk],
    grains: &[usize],
    centroid: [f64; 2],
) -> (Vec<[f64; 2]>, &'static str) {
    let away = |d: &Disk| unit([d.x - centroid[0], d.y - centroid[1]]).unwrap_or([0.0, -1.0]);
    let n = grains.len();
    let rmean = grains.iter().map(|&g| disks[g].r).sum::<f64>() / n as f64;
    if n >= 3 {
        let c = grains
            .iter()
            .fold([0.0, 0.0], |s, &g| [s[0] + disks[g].x, s[1] + disks[g].y]);
        let c = [c[0] / n as f64, c[1] / n as f64];
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for &g in grains {
            let (dx, dy) = (disks[g].x - c[0], disks[g].y - c[1]);
            sxx += dx * dx;
            sxy += dx * dy;
            syy += dy * dy;
        }
        // The smaller eigenvalue of the scatter matrix and its eigenvector: the line's normal.
        let tr = sxx + syy;
        let det = sxx * syy - sxy * sxy;
        let lmin = 0.5 * (tr - (tr * tr - 4.0 * det).max(0.0).sqrt());
        let rms = (lmin.max(0.0) / n as f64).sqrt();
        if rms <= 0.1 * rmean {
            let normal = unit(if sxy.abs() > 0.0 {
                [sxy, lmin - sxx]
            } else if sxx <= syy {
                [1.0, 0.0]
            } else {
                [0.0, 1.0]
            })
            .unwrap_or([0.0, 1.0]);
            // Away from the packing.
            let side = (c[0] - centroid[0]) * normal[0] + (c[1] - centroid[1]) * normal[1];
            let normal = if side < 0.0 {
                [-normal[0], -normal[1]]
            } else {
                normal
            };
            return (vec![normal; n], "line");
        }
        if let Some((o, _)) = circle_fit(disks, grains) {
            // The ring is outside its grains (outer wall) when they lie farther from its centre
            // than the packing's grains on average.
            let dist = |d: &Disk| (d.x - o[0]).hypot(d.y - o[1]);
            let mean_all = disks.iter().map(dist).sum::<f64>() / disks.len() as f64;
            let mean_wall = grains.iter().map(|&g| dist(&disks[g])).sum::<f64>() / n as f64;
            let outer = mean_wall >= mean_all;
            let normals = grains
                .iter()
                .map(|&g| {
                    let d = &disks[g];
                    let u = unit([d.x - o[0], d.y - o[1]]).unwrap_or_else(|| away(d));
                    if outer {
                        u
                    } else {
                        [-u[0], -u[1]]
                    }
                })
                .collect();
            return (normals, "circle");
        }
    }
    (
        grains.iter().map(|&g| away(&disks[g])).collect(),
        "centroid",
    )
}

fn unit(v: [f64; 2]) -> Option<[f64; 2]> {
    let l = v[0].hypot(v[1]);
    (l > 0.0 && l.is_finite()).then(|| [v[0] / l, v[1] / l])
}

/// Kåsa's algebraic circle fit through the centres: (centre, radius), when well posed.
fn circle_fit(disks: &[Disk], grains: &[usize]) -> Option<([f64; 2], f64)> {
    // Solve min Σ (x² + y² + D x + E y + F)² by the normal equations (3 × 3), in coordinates
    // centred on the mean for conditioning.
    let n = grains.len() as f64;
    let m = grains
        .iter()
        .fold([0.0, 0.0], |s, &g| [s[0] + disks[g].x, s[1] + disks[g].y]);
    let m = [m[0] / n, m[1] / n];
    let mut a = [[0.0f64; 3]; 3];
    let mut b = [0.0f64; 3];
    for &g in grains {
        let (x, y) = (disks[g].x - m[0], disks[g].y - m[1]);
        let row = [x, y, 1.0];
        let z = -(x * x + y * y);
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += row[i] * row[j];
            }
            b[i] += row[i] * z;
        }
    }
    let s = solve3(a, b)?;
    let (cx, cy) = (-s[0] / 2.0, -s[1] / 2.0);
    let r2 = cx * cx + cy * cy - s[2];
    (r2 > 0.0 && r2.is_finite()).then(|| ([cx + m[0], cy + m[1]], r2.sqrt()))
}

#[allow(clippy::needless_range_loop)] // Gaussian elimination reads clearest by index.
fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for c in 0..3 {
        let p = (c..3).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..3 {
            let f = a[r][c] / a[c][c];
            for k in c..3 {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; 3];
    for c in (0..3).rev() {
        let s: f64 = (c + 1..3).map(|k| a[c][k] * x[k]).sum();
        x[c] = (b[c] - s) / a[c][c];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(contacts: &str) -> PegsOptions {
        PegsOptions {
            contacts: Some(PathBuf::from(contacts)),
            ..Default::default()
        }
    }

    /// Both listings of a contact become one contact with their mean forces, a wall contact's
    /// wall is the particle's edge code, and y is flipped.
    #[test]
    fn both_listings_of_a_contact_merge_into_one_with_the_mean_force() {
        let dir = std::env::temp_dir().join(format!("hyperstat-pegs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let c = dir.join("Adjacency_list.txt");
        std::fs::write(
            &c,
            "7,1,2,0.1,1.0\n7,2,1,0.1,3.0\n7,1,-1,0.0,2.0\n7,2,-1,0.0,2.0\n7,3,-1,0.0,1.0\n8,1,2,0,1\n",
        )
        .unwrap();
        let parts = "7,1,0,0,1,1\n7,2,2,0,1,1\n7,3,4,0,1,1\n8,1,0,0,1,0\n8,2,2,0,1,0\n";
        let p = parse(
            "particle_positions.txt",
            parts,
            &opts(c.to_str().unwrap()),
            None,
        );
        assert!(matches!(p, Err(Error::BadParam { name: "frame", .. })));
        let o = PegsOptions {
            frame: Some(7),
            ..opts(c.to_str().unwrap())
        };
        let p = parse("particle_positions.txt", parts, &o, None).unwrap();
        assert_eq!(p.disks.len(), 3);
        assert_eq!(p.disks[1].y, -0.0);
        let cs = p.contacts.as_ref().unwrap();
        assert_eq!(cs.len(), 4, "one grain pair and three wall contacts");
        let pair = cs.iter().find(|c| matches!(c.j, Body::Grain(_))).unwrap();
        assert_eq!(pair.force.unwrap().f_n, 2.0);
        assert_eq!(p.rigid.len(), 1);
        assert_eq!(p.rigid[0].name, "walls");
        assert_eq!(p.meta["pegs"]["walls"]["1"]["placed_as"], "line");
        assert_eq!(p.meta["pegs"]["max_fn_disagreement"], 1.0);
        // The three grains lie on y = 0 with the centroid on the line: the normal is ±y and
        // each wall segment is tangent to its grain.
        for (s, d) in p.rigid[0].segments.iter().zip(&p.disks) {
            let mid = [(s[0][0] + s[1][0]) / 2.0, (s[0][1] + s[1][1]) / 2.0];
            assert!(((mid[0] - d.x).hypot(mid[1] - d.y) - d.r).abs() < 1e-12);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Grains on a ring: the wall is placed as a circle, normals radial.
    #[test]
    fn grains_on_a_ring_place_a_circular_wall() {
        let disks: Vec<Disk> = (0..12)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 12.0;
                Disk {
                    id: k + 1,
                    x: 10.0 * a.cos(),
                    y: 10.0 * a.sin(),
                    r: 1.0,
                    mass: None,
                }
            })
            .collect();
        let grains: Vec<usize> = (0..12).collect();
        let (n, how) = wall_normals(&disks, &grains, [0.0, 0.0]);
        assert_eq!(how, "circle");
        for (d, n) in disks.iter().zip(&n) {
            let u = [d.x / 10.0, d.y / 10.0];
            assert!((n[0] - u[0]).abs() < 1e-9 && (n[1] - u[1]).abs() < 1e-9);
        }
    }

    /// Column counts outside the layouts, without a header, are refused naming the file.
    #[test]
    fn an_unknown_column_count_is_refused_with_the_layouts() {
        let e = particles("p.txt", "1,2\n3,4\n", &PegsOptions::default()).unwrap_err();
        assert!(e.to_string().contains("p.txt"), "{e}");
        assert!(e.to_string().contains("header"), "{e}");
    }

    /// A series lists a folder's `*_ParticleData.dlm` sets by name (their matrices beside
    /// them) and a table's distinct `frame` values in ascending order; a folder of neither is
    /// not a series.
    #[test]
    fn a_series_lists_file_sets_by_name_and_table_frames_ascending() {
        let dir = std::env::temp_dir().join(format!("hyperstat-series-{}", std::process::id()));
        let (sets, table, none) = (dir.join("sets"), dir.join("table"), dir.join("none"));
        for d in [&sets, &table, &none] {
            std::fs::create_dir_all(d).unwrap();
        }
        for name in ["B", "A"] {
            for (suffix, text) in [
                ("ParticleData.dlm", "1,0,0,1\n2,2,0,1\n"),
                ("NormWeightedAdjacencyMatrix.dlm", "0,1\n1,0\n"),
                ("TanWeightedAdjacencyMatrix.dlm", "0,0\n0,0\n"),
            ] {
                std::fs::write(sets.join(format!("{name}_{suffix}")), text).unwrap();
            }
        }
        let f = series(&sets, None).unwrap().unwrap();
        assert_eq!(
            f.iter().map(|f| f.label.as_str()).collect::<Vec<_>>(),
            ["A", "B"]
        );
        assert_eq!(f[0].frame, None);
        assert!(f[1].contacts.ends_with("B_NormWeightedAdjacencyMatrix.dlm"));
        std::fs::write(
            table.join("particle_positions.txt"),
            "9,1,0,0,1,0\n3,1,0,0,1,0\n9,2,2,0,1,0\n",
        )
        .unwrap();
        std::fs::write(table.join("Adjacency_list.txt"), "3,1,2,0,1\n").unwrap();
        let f = series(&table, None).unwrap().unwrap();
        assert_eq!(
            f.iter().map(|f| f.frame).collect::<Vec<_>>(),
            [Some(3), Some(9)]
        );
        assert_eq!(f[1].label, "frame 9");
        assert_eq!(series(&none, None).unwrap(), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
