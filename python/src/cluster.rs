//! The compiled half of `hyperstat.dask`: what one task runs on a worker. A task gets a few
//! frames of a trajectory (where each starts in the file, from `frame_starts`) or a few
//! snapshots, analyses them one after another with the GIL released, and returns small values
//! (the series CSV row of each, its error message, its JSON report on request) that pickle
//! cheaply back to the client. The sharding logic is the library's (`hyperstat::shard`).

use crate::packing::{format_of, read_options, PyPacking};
use crate::work::analyze_params;
use crate::{input_err, InputError};
use hyperstat::analyze::{analyze, AnalyzeParams};
use hyperstat::scene::{self, Format, Packing, ReadOptions};
use hyperstat::series::SeriesRow;
use hyperstat::shard::{self, FrameStart};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// One analysed item: (index, ok, series CSV row, error message, JSON report).
type Row = (usize, bool, String, Option<String>, Option<String>);

/// The series row (and, with `full`, the JSON report) of one item.
fn row_of(
    index: usize,
    read: hyperstat::Result<(Packing, Option<Format>)>,
    params: &AnalyzeParams,
    full: bool,
    set_mu: bool,
) -> hyperstat::Result<Row> {
    let (timestep, grains, label, report) = match read {
        Err(e) => (None, 0, None, Err(e)),
        Ok((mut p, format)) => {
            let timestep = p.meta.get("timestep").and_then(|t| t.as_i64());
            let label = p
                .meta
                .get("frame_label")
                .and_then(|t| t.as_str())
                .map(str::to_string);
            let grains = p.len();
            // As `hyperstat analyze --mu M` and `analyze_many` (not `--frames`): μ is recorded
            // with a packing that has none.
            if set_mu && p.mu.is_none() {
                p.mu = params.mu;
            }
            (
                timestep,
                grains,
                label,
                analyze(p, format, params).map(|a| a.report),
            )
        }
    };
    let mut row = SeriesRow::of(index, timestep, grains, &report);
    row.source = label;
    let line = shard::series_line(&row)?;
    Ok(match report {
        Ok(r) => (index, true, line, None, full.then(|| r.to_json())),
        Err(e) => (index, false, line, Some(e.to_string()), None),
    })
}

/// Stop between items on Ctrl-C.
fn check(py_err: &mut Option<PyErr>) -> bool {
    Python::attach(|py| match py.check_signals() {
        Ok(()) => true,
        Err(e) => {
            *py_err = Some(e);
            false
        }
    })
}

/// The start of every snapshot of a LAMMPS trajectory, as (byte offset, lines before it); read
/// once without parsing the numbers.
#[pyfunction]
pub fn frame_starts(py: Python<'_>, path: PathBuf) -> PyResult<Vec<(u64, usize)>> {
    let v = py
        .detach(|| shard::frame_starts(&path))
        .map_err(input_err)?;
    Ok(v.into_iter().map(|s| (s.offset, s.line)).collect())
}

/// The header of the series CSV (the columns of `hyperstat analyze --frames --series`).
#[pyfunction]
pub fn series_header() -> PyResult<String> {
    shard::series_header().map_err(input_err)
}

/// Analyse the frames `(frame, offset, line)` of a LAMMPS trajectory, each read by seeking to
/// it; returns one `(frame, ok, csv_row, error, report_json)` per frame, in the order given.
#[pyfunction]
#[pyo3(signature = (path, frames, *, full=false, fixed_types=None, r#box=None, **kwargs))]
pub fn analyze_frames(
    py: Python<'_>,
    path: PathBuf,
    frames: Vec<(usize, u64, usize)>,
    full: bool,
    fixed_types: Option<Vec<i64>>,
    r#box: Option<Vec<Option<f64>>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<Row>> {
    let params = analyze_params(kwargs)?;
    let opts: ReadOptions = read_options(None, fixed_types, r#box)?;
    let mut interrupted = None;
    let out = py.detach(|| -> hyperstat::Result<Vec<Row>> {
        let mut out = Vec::with_capacity(frames.len());
        for &(frame, offset, line) in &frames {
            if !check(&mut interrupted) {
                break;
            }
            let read = shard::read_frame(&path, FrameStart { offset, line }, &opts)
                .map(|p| (p, Some(Format::Lammps)));
            out.push(row_of(frame, read, &params, full, false)?);
        }
        Ok(out)
    });
    if let Some(e) = interrupted {
        return Err(e);
    }
    out.map_err(input_err)
}

/// Analyse snapshots (paths or packings) numbered from `first`, one after another; returns one
/// `(index, ok, csv_row, error, report_json)` each.
#[pyfunction]
#[pyo3(signature = (items, *, first=0, full=false, format=None, **kwargs))]
pub fn analyze_rows(
    py: Python<'_>,
    items: &Bound<'_, PyAny>,
    first: usize,
    full: bool,
    format: Option<&str>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<Row>> {
    let params = analyze_params(kwargs)?;
    let fmt = format_of(format)?;
    enum Item {
        Packing(Box<Packing>, Option<Format>),
        Path(PathBuf),
    }
    let mut jobs = Vec::new();
    for (k, it) in items.try_iter()?.enumerate() {
        let it = it?;
        if let Ok(p) = it.cast::<PyPacking>() {
            let p = p.get();
            jobs.push(Item::Packing(Box::new(p.inner.clone()), p.format));
        } else if let Ok(path) = it.extract::<PathBuf>() {
            jobs.push(Item::Path(path));
        } else {
            return Err(InputError::new_err(format!(
                "items[{}]: expected a Packing or a path, got {}",
                first + k,
                it.get_type().name()?
            )));
        }
    }
    let mut interrupted = None;
    let opts = ReadOptions::default();
    let out = py.detach(|| -> hyperstat::Result<Vec<Row>> {
        let mut out = Vec::with_capacity(jobs.len());
        for (k, job) in jobs.into_iter().enumerate() {
            if !check(&mut interrupted) {
                break;
            }
            let read = match job {
                Item::Packing(p, f) => Ok((*p, f)),
                Item::Path(path) => scene::load(&path, fmt, &opts).map(|(p, f)| (p, Some(f))),
            };
            out.push(row_of(first + k, read, &params, full, true)?);
        }
        Ok(out)
    });
    if let Some(e) = interrupted {
        return Err(e);
    }
    out.map_err(input_err)
}

/// A packing back from its JSON (`Packing.__reduce__`: packings pickle to Dask workers).
#[pyfunction]
#[pyo3(signature = (text, source, format=None))]
pub fn packing_from_json(text: &str, source: &str, format: Option<&str>) -> PyResult<PyPacking> {
    let mut p = scene::json::parse(source, text).map_err(input_err)?;
    p.source = source.to_string();
    Ok(PyPacking {
        inner: p,
        format: format_of(format)?,
    })
}

/// The frames a spec (`all`, `N`, `A:B[:S]`) chooses in a file of `frames_in_file` snapshots.
#[pyfunction]
pub fn chosen_frames(spec: &str, frames_in_file: usize) -> PyResult<Vec<usize>> {
    let s = hyperstat::series::FrameSpec::parse(spec).map_err(input_err)?;
    Ok(shard::chosen(&s, frames_in_file))
}
