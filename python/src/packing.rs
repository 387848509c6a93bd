//! `hyperstat.Packing`: a validated packing, from numpy arrays or a file.

use crate::arrays::{bool_vec, f64_rows, f64_vec, i64_pairs, i64_vec, out1};
use crate::{input_err, InputError};
use hyperstat::ids::GrainId;
use hyperstat::scene::{
    self, Body, Boundary, BoxWalls, Cell, ContactForce, Disk, Format, ListedContact, Packing,
    ReadOptions, RigidBody,
};
use numpy::PyArray1;
use pyo3::prelude::*;
use std::path::PathBuf;

/// What `Packing.__reduce__` returns: the function that rebuilds it and its arguments.
type Reduced<'py> = (Bound<'py, PyAny>, (String, String, Option<String>));

/// Where arrays come from, in messages and reports.
pub const ARRAYS: &str = "<arrays>";

/// A packing of disks with its boundary (immutable; validated when made).
#[pyclass(name = "Packing", module = "hyperstat", frozen)]
#[derive(Clone)]
pub struct PyPacking {
    pub inner: Packing,
    /// The format it was read as (`None`: made from arrays).
    pub format: Option<Format>,
}

fn four(name: &str, v: &[Option<f64>]) -> PyResult<()> {
    if v.len() != 4 {
        return Err(InputError::new_err(format!(
            "{name}: expected 4 numbers (xmin, xmax, ymin, ymax), got {}",
            v.len()
        )));
    }
    Ok(())
}

#[pymethods]
impl PyPacking {
    #[new]
    #[pyo3(signature = (x, y, r, *, r#box=None, periodic=None, open=false, lid=None, gravity=None, density=None, mass=None, fixed=None, contacts=None, forces=None, ids=None, segments=None, mu=None, mu_roll=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        x: &Bound<'_, PyAny>,
        y: &Bound<'_, PyAny>,
        r: &Bound<'_, PyAny>,
        r#box: Option<Vec<Option<f64>>>,
        periodic: Option<Vec<f64>>,
        open: bool,
        lid: Option<bool>,
        gravity: Option<(f64, f64)>,
        density: Option<f64>,
        mass: Option<&Bound<'_, PyAny>>,
        fixed: Option<&Bound<'_, PyAny>>,
        contacts: Option<&Bound<'_, PyAny>>,
        forces: Option<&Bound<'_, PyAny>>,
        ids: Option<&Bound<'_, PyAny>>,
        segments: Option<&Bound<'_, PyAny>>,
        mu: Option<f64>,
        mu_roll: Option<f64>,
    ) -> PyResult<Self> {
        let xs = f64_vec("x", x)?;
        let ys = f64_vec("y", y)?;
        let rs = f64_vec("r", r)?;
        let n = xs.len();
        let same = |name: &str, len: usize| -> PyResult<()> {
            if len != n {
                return Err(InputError::new_err(format!(
                    "{name}: length {len}, but x has {n}"
                )));
            }
            Ok(())
        };
        same("y", ys.len())?;
        same("r", rs.len())?;
        if n == 0 {
            return Err(InputError::new_err("x: no grains (the arrays are empty)"));
        }
        let masses = match mass {
            Some(m) => {
                let m = f64_vec("mass", m)?;
                same("mass", m.len())?;
                Some(m)
            }
            None => None,
        };
        let idv = match ids {
            Some(i) => {
                let v = i64_vec("ids", i)?;
                same("ids", v.len())?;
                v
            }
            None => (1..=n as i64).collect(),
        };
        let disks: Vec<Disk> = (0..n)
            .map(|k| Disk {
                id: idv[k],
                x: xs[k],
                y: ys[k],
                r: rs[k],
                mass: masses.as_ref().map(|m| m[k]),
            })
            .collect();
        let chosen = [r#box.is_some(), periodic.is_some(), open]
            .iter()
            .filter(|&&b| b)
            .count();
        if chosen != 1 {
            return Err(InputError::new_err(
                "box: give exactly one of box=(xmin, xmax, ymin, ymax), periodic=(xmin, xmax, ymin, ymax) or open=True",
            ));
        }
        let boundary = if let Some(b) = r#box {
            four("box", &b)?;
            let need = |k: usize, what: &str| {
                b[k].ok_or_else(|| InputError::new_err(format!("box: {what} must be a number")))
            };
            if lid.is_some() {
                return Err(InputError::new_err(
                    "lid: a box's lid is its ymax (None for an open box); lid= is for periodic cells",
                ));
            }
            Boundary::Box(BoxWalls {
                xmin: need(0, "xmin")?,
                xmax: need(1, "xmax")?,
                ymin: need(2, "ymin")?,
                ymax: b[3],
            })
        } else if let Some(c) = periodic {
            let v: Vec<Option<f64>> = c.iter().map(|&v| Some(v)).collect();
            four("periodic", &v)?;
            Boundary::Periodic(Cell {
                x0: c[0],
                y0: c[2],
                lx: c[1] - c[0],
                ly: c[3] - c[2],
                periodic: [true, lid.is_none()],
                // As the JSON reader: a torus records `lid: true` (it has no bounded axis).
                upper_wall: lid.unwrap_or(true),
            })
        } else {
            Boundary::Open
        };
        let mut rigid = Vec::new();
        if let Some(f) = fixed {
            let labels: Vec<i64> = match bool_vec("fixed", f) {
                Ok(b) => b.iter().map(|&v| if v { 0 } else { -1 }).collect(),
                Err(_) => i64_vec("fixed", f).map_err(|_| {
                    InputError::new_err(
                        "fixed: expected a bool array (one body) or an integer array of body labels (-1: free)",
                    )
                })?,
            };
            same("fixed", labels.len())?;
            let mut names: Vec<i64> = labels.iter().copied().filter(|&l| l >= 0).collect();
            names.sort_unstable();
            names.dedup();
            let one = names.len() == 1 && bool_vec("fixed", f).is_ok();
            for l in names {
                rigid.push(RigidBody {
                    name: if one {
                        "fixed".into()
                    } else {
                        format!("body {l}")
                    },
                    segments: vec![],
                    grains: (0..n)
                        .filter(|&k| labels[k] == l)
                        .map(GrainId::from)
                        .collect(),
                });
            }
        }
        if let Some(s) = segments {
            let rows = f64_rows("segments", s, &[4])?;
            if !rows.is_empty() {
                rigid.push(RigidBody {
                    name: "segments".into(),
                    segments: rows.iter().map(|r| [[r[0], r[1]], [r[2], r[3]]]).collect(),
                    grains: vec![],
                });
            }
        }
        let listed = match contacts {
            None => {
                if forces.is_some() {
                    return Err(InputError::new_err(
                        "forces: give contacts= too (forces are per listed contact)",
                    ));
                }
                None
            }
            Some(c) => {
                let pairs = i64_pairs("contacts", c)?;
                let f = match forces {
                    Some(f) => {
                        let rows = f64_rows("forces", f, &[2, 3])?;
                        if rows.len() != pairs.len() {
                            return Err(InputError::new_err(format!(
                                "forces: {} rows, but contacts has {}",
                                rows.len(),
                                pairs.len()
                            )));
                        }
                        Some(rows)
                    }
                    None => None,
                };
                let mut seen = std::collections::HashSet::new();
                let mut out = Vec::with_capacity(pairs.len());
                for (k, &[i, j]) in pairs.iter().enumerate() {
                    for v in [i, j] {
                        if v < 0 || v >= n as i64 {
                            return Err(InputError::new_err(format!(
                                "contacts[{k}]: grain index {v} is outside 0..{n} (indices are positions in x, not ids)"
                            )));
                        }
                    }
                    if i == j {
                        return Err(InputError::new_err(format!(
                            "contacts[{k}]: a grain ({i}) cannot touch itself"
                        )));
                    }
                    if !seen.insert((i.min(j), i.max(j))) {
                        return Err(InputError::new_err(format!(
                            "contacts[{k}]: the pair ({i}, {j}) is listed twice"
                        )));
                    }
                    let force = match &f {
                        Some(rows) => {
                            let row = &rows[k];
                            if row.iter().any(|v| !v.is_finite()) {
                                return Err(InputError::new_err(format!(
                                    "forces[{k}]: every force must be finite, got {row:?}"
                                )));
                            }
                            Some(ContactForce {
                                f_n: row[0],
                                f_t: row[1],
                                moment: row.get(2).copied().unwrap_or(0.0),
                            })
                        }
                        None => None,
                    };
                    out.push(ListedContact {
                        i: GrainId::from(i as usize),
                        j: Body::Grain(GrainId::from(j as usize)),
                        force,
                    });
                }
                Some(out)
            }
        };
        let gravity = match gravity {
            Some((gx, gy)) => [gx, gy],
            None if boundary.bodies().is_empty() && rigid.is_empty() => [0.0, 0.0],
            None => [0.0, -scene::STANDARD_GRAVITY],
        };
        let p = Packing {
            source: ARRAYS.into(),
            disks,
            boundary,
            gravity,
            mu,
            mu_roll,
            density,
            contacts: listed,
            walls_listed: false,
            contacts_file: None,
            meta: serde_json::Value::Null,
            rigid,
        };
        scene::validate(&p).map_err(input_err)?;
        let mut p = p;
        if let Boundary::Periodic(c) = p.boundary {
            for d in &mut p.disks {
                [d.x, d.y] = c.wrap([d.x, d.y]);
            }
        }
        Ok(PyPacking {
            inner: p,
            format: None,
        })
    }

    /// Analyse the packing: contacts, loops, Euler, the exact theorems, forces and the friction
    /// cone when μ is given or the packing has forces. The keywords are `hyperstat analyze`'s
    /// options in snake case (see the stub). The GIL is released; Ctrl-C stops it between stages.
    #[pyo3(signature = (**kwargs))]
    fn analyze(
        &self,
        py: Python<'_>,
        kwargs: Option<&Bound<'_, pyo3::types::PyDict>>,
    ) -> PyResult<crate::report::PyReport> {
        crate::work::analyze(py, self, kwargs)
    }

    /// Number of grains.
    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Packing({} grains, {}, from {})",
            self.inner.len(),
            self.boundary(),
            self.inner.source
        )
    }

    /// Centre x (m).
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, self.inner.disks.iter().map(|d| d.x).collect())
    }

    /// Centre y (m).
    #[getter]
    fn y<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, self.inner.disks.iter().map(|d| d.y).collect())
    }

    /// Radius (m).
    #[getter]
    fn r<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, self.inner.disks.iter().map(|d| d.r).collect())
    }

    /// Grain ids (the file's, or 1..n).
    #[getter]
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        out1(py, self.inner.disks.iter().map(|d| d.id).collect())
    }

    /// Mass of each grain (kg): its own, or ρ π r² from the density.
    #[getter]
    fn mass<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(
            py,
            (0..self.inner.len())
                .map(|k| self.inner.mass(GrainId::from(k)))
                .collect(),
        )
    }

    /// Where it came from (a path, or `<arrays>`).
    #[getter]
    fn source(&self) -> String {
        self.inner.source.clone()
    }

    /// `box`, `periodic` or `open`.
    #[getter]
    fn boundary(&self) -> &'static str {
        match self.inner.boundary {
            Boundary::Box(_) => "box",
            Boundary::Periodic(_) => "periodic",
            Boundary::Open => "open",
        }
    }

    /// Gravity (m/s²).
    #[getter]
    fn gravity(&self) -> (f64, f64) {
        (self.inner.gravity[0], self.inner.gravity[1])
    }

    /// μ recorded with the packing.
    #[getter]
    fn mu(&self) -> Option<f64> {
        self.inner.mu
    }

    /// The file's metadata (generator, seed, DEM parameters, LAMMPS timestep) as JSON text.
    #[getter]
    fn meta_json(&self) -> String {
        self.inner.meta.to_string()
    }

    /// Pickling (to Dask workers, to processes): the packing's JSON, its source and format.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        let f = py
            .import("hyperstat._hyperstat")?
            .getattr("packing_from_json")?;
        Ok((
            f,
            (
                scene::json::to_string(&self.inner),
                self.inner.source.clone(),
                self.format.map(|f| hyperstat::names::name_of(&f)),
            ),
        ))
    }

    /// The packing in hyperstat's JSON format: written to `path`, or returned when `path` is None.
    #[pyo3(signature = (path=None))]
    fn to_json(&self, path: Option<PathBuf>) -> PyResult<Option<String>> {
        let text = scene::json::to_string(&self.inner);
        match path {
            None => Ok(Some(text)),
            Some(p) => {
                std::fs::write(&p, text).map_err(|source| {
                    input_err(hyperstat::Error::Write {
                        file: p.display().to_string(),
                        source,
                    })
                })?;
                Ok(None)
            }
        }
    }
}

/// Read options from the Python arguments.
pub fn read_options(
    lammps_local: Option<PathBuf>,
    fixed_types: Option<Vec<i64>>,
    r#box: Option<Vec<Option<f64>>>,
) -> PyResult<ReadOptions> {
    let boxed = match r#box {
        None => None,
        Some(b) => {
            four("box", &b)?;
            let need = |k: usize| {
                b[k].ok_or_else(|| InputError::new_err("box: xmin, xmax, ymin must be numbers"))
            };
            Some(BoxWalls {
                xmin: need(0)?,
                xmax: need(1)?,
                ymin: need(2)?,
                ymax: b[3],
            })
        }
    };
    Ok(ReadOptions {
        boxed,
        lammps_local,
        mu: None,
        fixed_types: fixed_types.unwrap_or_default(),
        ..Default::default()
    })
}

/// A format name as the CLI spells it.
pub fn format_of(name: Option<&str>) -> PyResult<Option<Format>> {
    match name {
        None => Ok(None),
        Some(s) => hyperstat::names::from_name::<Format>(s)
            .map(Some)
            .ok_or_else(|| {
                InputError::new_err(format!(
                    "format: {s:?} is not one of {}",
                    Format::NAMES.join(", ")
                ))
            }),
    }
}
