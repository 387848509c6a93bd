//! Plain text or CSV: one grain per line with columns x y r.
//!
//! Separators: commas, semicolons, tabs or spaces. Lines starting with `#` are comments, except
//! `# box xmin xmax ymin ymax` (`ymax` may be `open`), which sets the box, and
//! `# box xmin xmax ymin ymax periodic x|y|xy`, which makes it a periodic cell (along x: the
//! floor and the lid at ymin and ymax are separate bodies; along y: the side walls; along xy: a
//! torus, gravity zero). An optional header
//! line names the columns (`x`, `y`, `r`/`radius`/`diameter`, optional `id`, `mass`); without
//! one, three columns are `x y r` and four are `id x y r`. Without a `# box` line the box comes
//! from `--box`. Ids default to the line order, from 1.

use super::{Boundary, BoxWalls, Cell, Disk, Packing, ReadOptions};
use crate::error::{Error, Result};

fn split(line: &str) -> Vec<&str> {
    line.split([',', ';', '\t', ' '])
        .filter(|s| !s.is_empty())
        .collect()
}

fn num(file: &str, line: usize, field: &str, s: &str) -> Result<f64> {
    s.parse::<f64>().map_err(|_| Error::BadNumber {
        file: file.into(),
        line,
        field: field.into(),
        value: s.into(),
    })
}

/// Parse the text format.
pub fn parse(file: &str, content: &str, opts: &ReadOptions) -> Result<Packing> {
    let mut boxed: Option<BoxWalls> = None;
    let mut cell: Option<Cell> = None;
    let mut cols: Option<Vec<String>> = None;
    let mut disks = Vec::new();
    for (n, raw) in content.lines().enumerate() {
        let ln = n + 1;
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        if let Some(c) = line.strip_prefix('#') {
            let c = c.trim();
            // `# box ...` sets the box; `# boxed ...` or `# boxes` is an ordinary comment.
            let box_line = c
                .strip_prefix("box")
                .filter(|rest| rest.is_empty() || rest.starts_with(char::is_whitespace));
            if let Some(rest) = box_line {
                let (b, c) = parse_box(file, ln, rest)?;
                if c.is_some() {
                    cell = c;
                }
                boxed = Some(b);
            }
            continue;
        }
        let parts = split(line);
        if cols.is_none() {
            if parts.iter().all(|s| s.parse::<f64>().is_err()) {
                cols = Some(parts.iter().map(|s| s.to_ascii_lowercase()).collect());
                continue;
            }
            cols = Some(default_columns(file, ln, parts.len())?);
        }
        let c = cols.as_ref().expect("set above");
        let d = parse_disk(file, ln, c, &parts, disks.len() as i64 + 1)?;
        disks.push(d);
    }
    packing_of(file, disks, cell, boxed, opts)
}

/// A `# box xmin xmax ymin ymax [periodic AXES]` line (after `box`): the box, and the cell
/// when periodic.
fn parse_box(file: &str, ln: usize, rest: &str) -> Result<(BoxWalls, Option<Cell>)> {
    let mut cell = None;
    let p = split(rest);
    let axes = match (p.len(), p.get(4).copied(), p.get(5).copied()) {
        (4, _, _) => None,
        (6, Some("periodic"), Some(a @ ("x" | "y" | "xy"))) => Some(a),
        _ => {
            return Err(Error::BadLine {
                file: file.into(),
                line: ln,
                reason: "`# box` needs xmin xmax ymin ymax, then optionally `periodic x`, `periodic y` or `periodic xy`".into(),
            })
        }
    };
    let ymax = match p[3] {
        "open" | "none" | "inf" => None,
        v => Some(num(file, ln, "box ymax", v)?),
    };
    let b = BoxWalls {
        xmin: num(file, ln, "box xmin", p[0])?,
        xmax: num(file, ln, "box xmax", p[1])?,
        ymin: num(file, ln, "box ymin", p[2])?,
        ymax,
    };
    if let Some(a) = axes {
        let Some(ymax) = b.ymax else {
            return Err(Error::BadLine {
                file: file.into(),
                line: ln,
                reason: "`# box ... periodic`: the cell needs a numeric ymax".into(),
            });
        };
        cell = Some(Cell {
            x0: b.xmin,
            y0: b.ymin,
            lx: b.xmax - b.xmin,
            ly: ymax - b.ymin,
            periodic: [a.contains('x'), a.contains('y')],
            upper_wall: true,
        });
    }
    Ok((b, cell))
}

/// The columns of a file without a header line: `x y r` or `id x y r`.
fn default_columns(file: &str, ln: usize, n: usize) -> Result<Vec<String>> {
    Ok(match n {
        3 => vec!["x".into(), "y".into(), "r".into()],
        4 => vec!["id".into(), "x".into(), "y".into(), "r".into()],
        k => {
            return Err(Error::BadLine {
                file: file.into(),
                line: ln,
                reason: format!("{k} columns without a header: expected `x y r` or `id x y r`"),
            })
        }
    })
}

/// The disk of line `ln` under columns `c` (a diameter halved; the id `next_id` when the file
/// has no id column).
fn parse_disk(file: &str, ln: usize, c: &[String], parts: &[&str], next_id: i64) -> Result<Disk> {
    let find = |names: &[&str]| names.iter().find_map(|n| c.iter().position(|h| h == n));
    let missing = |name: &str| Error::Missing {
        file: file.into(),
        line: ln,
        what: "column",
        name: name.into(),
    };
    let cx = find(&["x"]).ok_or_else(|| missing("x"))?;
    let cy = find(&["y"]).ok_or_else(|| missing("y"))?;
    let cr = find(&["r", "radius", "diameter", "d"]).ok_or_else(|| missing("r"))?;
    if parts.len() != c.len() {
        return Err(Error::BadLine {
            file: file.into(),
            line: ln,
            reason: format!("{} values, but there are {} columns", parts.len(), c.len()),
        });
    }
    let mut r = num(file, ln, &c[cr], parts[cr])?;
    if c[cr] == "diameter" || c[cr] == "d" {
        r *= 0.5;
    }
    let id = match find(&["id"]) {
        Some(k) => parts[k].parse::<i64>().map_err(|_| Error::BadNumber {
            file: file.into(),
            line: ln,
            field: "id".into(),
            value: parts[k].into(),
        })?,
        None => next_id,
    };
    let mass = match find(&["mass", "m"]) {
        Some(k) => Some(num(file, ln, "mass", parts[k])?),
        None => None,
    };
    Ok(Disk {
        id,
        x: num(file, ln, "x", parts[cx])?,
        y: num(file, ln, "y", parts[cy])?,
        r,
        mass,
    })
}

/// The packing of the parsed disks: in the cell (wrapped into it), else in the file's or
/// `--box`'s box.
fn packing_of(
    file: &str,
    mut disks: Vec<Disk>,
    cell: Option<Cell>,
    boxed: Option<BoxWalls>,
    opts: &ReadOptions,
) -> Result<Packing> {
    if let Some(c) = cell {
        for d in &mut disks {
            [d.x, d.y] = c.wrap([d.x, d.y]);
        }
        let boundary = Boundary::Periodic(c);
        let gravity = if boundary.bodies().is_empty() {
            [0.0, 0.0]
        } else {
            [0.0, -super::STANDARD_GRAVITY]
        };
        return Ok(Packing {
            source: file.into(),
            disks,
            boundary,
            gravity,
            mu: None,
            mu_roll: None,
            density: None,
            contacts: None,
            walls_listed: false,
            rigid: Vec::new(),
            contacts_file: None,
            meta: serde_json::Value::Null,
        });
    }
    let b = boxed.or(opts.boxed).ok_or_else(|| Error::Missing {
        file: file.into(),
        line: 0,
        what: "box line (or --box xmin,xmax,ymin,ymax)",
        name: "# box xmin xmax ymin ymax".into(),
    })?;
    Ok(Packing {
        source: file.into(),
        disks,
        boundary: Boundary::Box(b),
        gravity: [0.0, -super::STANDARD_GRAVITY],
        mu: None,
        mu_roll: None,
        density: None,
        contacts: None,
        walls_listed: false,
        rigid: Vec::new(),
        contacts_file: None,
        meta: serde_json::Value::Null,
    })
}
