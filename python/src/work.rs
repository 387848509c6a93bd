//! The module's functions: reading, analysing (one packing or many in parallel), the ring
//! lesson, the DEM, the force-network ensemble. Each long one releases the GIL and checks for
//! Ctrl-C between stages.

use crate::packing::{format_of, read_options, PyPacking};
use crate::report::PyReport;
use crate::{input_err, InputError};
use hyperstat::analyze::{analyze_checked, AnalyzeParams};
use hyperstat::contact::{ContactParams, ContactRule};
use hyperstat::loops::{LoopsMode, McbMethod};
use hyperstat::scene::{self, Format, Packing, ReadOptions};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// Take the GIL back for a moment: run `f` (a progress callback), then look for Ctrl-C. An
/// error of either is kept in `slot`, to be raised when the call returns, and stops the work.
fn python_step(
    slot: &Mutex<Option<PyErr>>,
    f: impl FnOnce(Python<'_>) -> PyResult<()>,
) -> ControlFlow<()> {
    Python::attach(|py| match f(py).and_then(|()| py.check_signals()) {
        Ok(()) => ControlFlow::Continue(()),
        Err(e) => {
            if let Ok(mut s) = slot.lock() {
                s.get_or_insert(e);
            }
            ControlFlow::Break(())
        }
    })
}

/// Whether Ctrl-C is pending (kept in `slot` as [`python_step`] does).
fn interrupted(slot: &Mutex<Option<PyErr>>) -> bool {
    python_step(slot, |_| Ok(())).is_break()
}

/// The keyword arguments of `analyze` (those of `hyperstat analyze`, in snake case).
pub const ANALYZE_KEYS: &[&str] = &[
    "mu",
    "mu_roll",
    "mu_min",
    "mu_roll_min",
    "loops",
    "mcb_method",
    "theorems",
    "gap_tol",
    "rattler_min",
    "contact_rule",
    "max_overlap",
    "pressure",
    "allow_disconnected",
    "method",
    "cone_time_limit",
    "threads",
    "rigidity",
    "nearest",
    "rigidity_method",
    "sliding_tol",
    "rigidity_seed",
];

fn named<T: serde::de::DeserializeOwned>(
    key: &str,
    v: &Bound<'_, PyAny>,
    names: &[&str],
) -> PyResult<T> {
    let s: String = v.extract()?;
    hyperstat::names::from_name::<T>(&s).ok_or_else(|| {
        InputError::new_err(format!("{key}: {s:?} is not one of {}", names.join(", ")))
    })
}

/// Analysis parameters from keyword arguments, with the command line's defaults.
pub fn analyze_params(kw: Option<&Bound<'_, PyDict>>) -> PyResult<AnalyzeParams> {
    let d = ContactParams::default();
    let mut p = AnalyzeParams {
        contacts: ContactParams {
            gap_tol: d.gap_tol,
            max_overlap: d.max_overlap,
            rattler_min: d.rattler_min,
            rule: ContactRule::default(),
        },
        loops: LoopsMode::Faces,
        mcb_method: McbMethod::Auto,
        theorems: true,
        ..Default::default()
    };
    if let Some(kw) = kw {
        for (k, v) in kw.iter() {
            let key: String = k.extract()?;
            if v.is_none() {
                continue;
            }
            let bad = |e: PyErr| InputError::new_err(format!("{key}: {e}"));
            match key.as_str() {
                "mu" => p.mu = Some(v.extract().map_err(bad)?),
                "mu_roll" => p.mu_roll = Some(v.extract().map_err(bad)?),
                "mu_min" => p.mu_min = v.extract().map_err(bad)?,
                "mu_roll_min" => p.mu_roll_min = v.extract().map_err(bad)?,
                "loops" => p.loops = named(&key, &v, LoopsMode::NAMES)?,
                "mcb_method" => p.mcb_method = named(&key, &v, McbMethod::NAMES)?,
                "theorems" => p.theorems = v.extract().map_err(bad)?,
                "gap_tol" => p.contacts.gap_tol = v.extract().map_err(bad)?,
                "rattler_min" => p.contacts.rattler_min = v.extract().map_err(bad)?,
                "contact_rule" => p.contacts.rule = named(&key, &v, ContactRule::NAMES)?,
                "max_overlap" => p.contacts.max_overlap = v.extract().map_err(bad)?,
                "pressure" => p.pressure = Some(v.extract().map_err(bad)?),
                "allow_disconnected" => p.allow_disconnected = v.extract().map_err(bad)?,
                "method" => {
                    p.solve.method = named(&key, &v, hyperstat::solve::Method::NAMES)?;
                }
                "cone_time_limit" => p.cone.time_limit = v.extract().map_err(bad)?,
                "nearest" => p.nearest = v.extract().map_err(bad)?,
                "rigidity" => {
                    let on: bool = v.extract().map_err(bad)?;
                    p.rigidity = on.then(|| p.rigidity.unwrap_or_default());
                }
                "rigidity_method" => {
                    p.rigidity.get_or_insert_with(Default::default).method =
                        named(&key, &v, hyperstat::rigidity::Method::NAMES)?;
                }
                "sliding_tol" => {
                    p.rigidity
                        .get_or_insert_with(Default::default)
                        .model
                        .sliding_tol = v.extract().map_err(bad)?;
                }
                "rigidity_seed" => {
                    p.rigidity.get_or_insert_with(Default::default).seed =
                        v.extract().map_err(bad)?;
                }
                "threads" => {
                    p.threads = v.extract().map_err(bad)?;
                    if p.threads == 0 {
                        return Err(InputError::new_err(format!(
                            "parameter `threads`: must be 1 to {}, got 0",
                            hyperstat::params::MAX_THREADS
                        )));
                    }
                }
                _ => {
                    return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                        "analyze() got an unexpected keyword argument '{key}' (known: {})",
                        ANALYZE_KEYS.join(", ")
                    )))
                }
            }
        }
    }
    if let Some(r) = p.rigidity.as_mut() {
        r.model.mu = p.mu;
    }
    p.validate().map_err(input_err)?;
    Ok(p)
}

/// Analyse one packing: the library's `analyze`, with a stage hook.
fn run_analyze(
    mut packing: Packing,
    format: Option<Format>,
    params: &AnalyzeParams,
    keep_going: &mut dyn FnMut(&'static str) -> bool,
) -> hyperstat::Result<PyReport> {
    // As `hyperstat analyze --mu M`: μ is recorded with a packing that has none.
    if packing.mu.is_none() {
        packing.mu = params.mu;
    }
    let t = std::time::Instant::now();
    let analysis = analyze_checked(packing, format, params, keep_going)?;
    Ok(PyReport {
        analysis,
        rust_seconds: t.elapsed().as_secs_f64(),
    })
}

/// `Packing.analyze(**kwargs)` (the GIL released; Ctrl-C between stages).
#[pyfunction]
#[pyo3(signature = (packing, **kwargs))]
pub fn analyze(
    py: Python<'_>,
    packing: &PyPacking,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyReport> {
    let params = analyze_params(kwargs)?;
    let p = packing.inner.clone();
    let format = packing.format;
    let slot = Mutex::new(None);
    let r = py.detach(|| run_analyze(p, format, &params, &mut |_| !interrupted(&slot)));
    if let Some(e) = slot.into_inner().ok().flatten() {
        return Err(e);
    }
    r.map_err(input_err)
}

/// Read a packing file in any format the CLI reads.
#[pyfunction]
#[pyo3(signature = (path, format=None, *, lammps_local=None, fixed_types=None, r#box=None, contacts=None, frame=None, scale=None))]
#[allow(clippy::too_many_arguments)]
pub fn read(
    py: Python<'_>,
    path: PathBuf,
    format: Option<&str>,
    lammps_local: Option<PathBuf>,
    fixed_types: Option<Vec<i64>>,
    r#box: Option<Vec<Option<f64>>>,
    contacts: Option<PathBuf>,
    frame: Option<i64>,
    scale: Option<f64>,
) -> PyResult<PyPacking> {
    let fmt = format_of(format)?;
    let mut opts = read_options(lammps_local, fixed_types, r#box)?;
    opts.pegs = scene::pegs::PegsOptions {
        contacts,
        frame,
        scale,
    };
    let (p, f) = py
        .detach(|| scene::load(&path, fmt, &opts))
        .map_err(input_err)?;
    Ok(PyPacking {
        inner: p,
        format: Some(f),
    })
}

/// Every snapshot of a LAMMPS atoms dump, as a list of packings (`meta_json` has the timestep).
#[pyfunction]
#[pyo3(signature = (path, *, fixed_types=None, r#box=None))]
pub fn read_trajectory(
    py: Python<'_>,
    path: PathBuf,
    fixed_types: Option<Vec<i64>>,
    r#box: Option<Vec<Option<f64>>>,
) -> PyResult<Vec<PyPacking>> {
    let opts = read_options(None, fixed_types, r#box)?;
    let file = hyperstat::error::source_of(&path);
    let out = py.detach(|| -> hyperstat::Result<Vec<Packing>> {
        let f = std::fs::File::open(&path).map_err(|source| hyperstat::Error::Io {
            file: file.clone(),
            source,
        })?;
        if !f.metadata().map(|m| m.is_file()).unwrap_or(false) {
            return Err(hyperstat::Error::NotText {
                file: file.clone(),
                reason: "not a regular file".into(),
            });
        }
        scene::lammps::Trajectory::new(&file, std::io::BufReader::new(f), &opts)?.collect()
    });
    let frames = out.map_err(input_err)?;
    if frames.is_empty() {
        return Err(InputError::new_err(format!(
            "{file}: no snapshot (no ITEM: ATOMS)"
        )));
    }
    Ok(frames
        .into_iter()
        .map(|p| PyPacking {
            inner: p,
            format: Some(Format::Lammps),
        })
        .collect())
}

/// `hyperstat generate`: a rolling-deposition packing of `n` disks (the fixtures' scene).
#[pyfunction]
#[pyo3(signature = (n=1681, *, seed=1, width=None, r_min=1e-4, r_max=1.5e-4))]
pub fn generate(
    py: Python<'_>,
    n: usize,
    seed: u64,
    width: Option<f64>,
    r_min: f64,
    r_max: f64,
) -> PyResult<PyPacking> {
    use hyperstat::scene::generate::{deposition, DepositionParams};
    let p = DepositionParams {
        n,
        width: width.unwrap_or(DepositionParams::square(n, seed).width),
        r_min,
        r_max,
        seed,
    };
    p.validate().map_err(input_err)?;
    let mut pk = py.detach(|| deposition(&p));
    pk.source = "<generate>".into();
    Ok(PyPacking {
        inner: pk,
        format: None,
    })
}

/// The embedded 1681-grain scene (the CLI's default).
#[pyfunction]
pub fn embedded() -> PyResult<PyPacking> {
    Ok(PyPacking {
        inner: scene::embedded().map_err(input_err)?,
        format: Some(Format::Json),
    })
}

enum Job {
    Packing(Box<Packing>, Option<Format>),
    Path(PathBuf),
}

/// Many analyses on `threads` threads, results in input order. `errors="raise"` raises the
/// first failure (in input order); `"return"` puts the `InputError` in its slot.
#[pyfunction]
#[pyo3(signature = (items, *, threads=1, errors="raise", format=None, **kwargs))]
pub fn analyze_many(
    py: Python<'_>,
    items: &Bound<'_, PyAny>,
    threads: usize,
    errors: &str,
    format: Option<&str>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Py<PyList>> {
    if !(1..=256).contains(&threads) {
        return Err(InputError::new_err(format!(
            "threads: 1 to 256, got {threads}"
        )));
    }
    let raise = match errors {
        "raise" => true,
        "return" => false,
        e => {
            return Err(InputError::new_err(format!(
                "errors: \"raise\" or \"return\", got {e:?}"
            )))
        }
    };
    let fmt = format_of(format)?;
    let params = analyze_params(kwargs)?;
    let mut jobs = Vec::new();
    for (k, it) in items.try_iter()?.enumerate() {
        let it = it?;
        if let Ok(p) = it.cast::<PyPacking>() {
            let p = p.get();
            jobs.push(Job::Packing(Box::new(p.inner.clone()), p.format));
        } else if let Ok(path) = it.extract::<PathBuf>() {
            jobs.push(Job::Path(path));
        } else {
            return Err(InputError::new_err(format!(
                "items[{k}]: expected a Packing or a path, got {}",
                it.get_type().name()?
            )));
        }
    }
    let n = jobs.len();
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let slot = Mutex::new(None);
    let results: Vec<Mutex<Option<hyperstat::Result<PyReport>>>> =
        (0..n).map(|_| Mutex::new(None)).collect();
    let opts = ReadOptions::default();
    py.detach(|| {
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        std::thread::scope(|s| {
            for _ in 0..threads.min(n.max(1)) {
                let tx = tx.clone();
                let (next, stop, jobs, results, params, opts) =
                    (&next, &stop, &jobs, &results, &params, &opts);
                s.spawn(move || loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= n || stop.load(Ordering::Relaxed) {
                        break;
                    }
                    let mut go = |_: &'static str| !stop.load(Ordering::Relaxed);
                    let r = match &jobs[k] {
                        Job::Packing(p, f) => run_analyze((**p).clone(), *f, params, &mut go),
                        Job::Path(path) => scene::load(path, fmt, opts)
                            .and_then(|(p, f)| run_analyze(p, Some(f), params, &mut go)),
                    };
                    if let Ok(mut slot) = results[k].lock() {
                        *slot = Some(r);
                    }
                    let _ = tx.send(());
                });
            }
            drop(tx);
            // This (calling) thread watches for Ctrl-C while the workers run, and wakes as
            // soon as the last one is done.
            let mut done = 0;
            while done < n {
                match rx.recv_timeout(std::time::Duration::from_millis(50)) {
                    Ok(()) => done += 1,
                    Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break,
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
                }
                if interrupted(&slot) {
                    stop.store(true, Ordering::Relaxed);
                    break;
                }
            }
        });
    });
    if let Some(e) = slot.into_inner().ok().flatten() {
        return Err(e);
    }
    let out = PyList::empty(py);
    for r in results {
        match r.into_inner().ok().flatten() {
            Some(Ok(rep)) => out.append(Py::new(py, rep)?)?,
            Some(Err(e)) if raise => return Err(input_err(e)),
            Some(Err(e)) => out.append(input_err(e).value(py))?,
            None => return Err(InputError::new_err("analyze_many: a worker did not finish")),
        }
    }
    Ok(out.unbind())
}

/// The ring lesson of `hyperstat loop G` as the JSON of `--json` (text under `"text"`).
#[pyfunction]
#[pyo3(signature = (g, seed=1))]
pub fn ring_lesson(g: i64, seed: u64) -> PyResult<String> {
    if g < 2 {
        return Err(InputError::new_err(format!(
            "G: a ring has 2 to {} grains, got {g}",
            hyperstat::exact::lesson::MAX_G
        )));
    }
    let l = hyperstat::exact::lesson::Lesson::new(g as usize, seed).map_err(input_err)?;
    let mut j = l.to_json();
    j["text"] = serde_json::Value::String(l.text());
    Ok(j.to_string())
}

/// Progress of a DEM stage, for the callback.
fn progress_dict<'py>(
    py: Python<'py>,
    s: &hyperstat::dem::State,
    t0: std::time::Instant,
    start: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let el = t0.elapsed().as_secs_f64();
    d.set_item("step", s.step)?;
    d.set_item("e_star", s.e_star())?;
    d.set_item("elapsed_s", el)?;
    d.set_item(
        "particle_steps_per_s",
        (s.step - start) as f64 * s.len() as f64 / el.max(1e-9),
    )?;
    Ok(d)
}

/// `hyperstat settle`: the seed's DEM, from a lattice of `n` disks or from `packing`.
#[pyfunction]
#[pyo3(signature = (n=1681, *, test=1, mu=1e6, mu_roll=None, seed=12345, threads=1, max_steps=None, max_time=None, e_tol=1e-8, packing=None, progress=None, every=20000, order="file"))]
#[allow(clippy::too_many_arguments)]
pub fn settle(
    py: Python<'_>,
    n: usize,
    test: u32,
    mu: f64,
    mu_roll: Option<f64>,
    seed: u64,
    threads: usize,
    max_steps: Option<u64>,
    max_time: Option<f64>,
    e_tol: f64,
    packing: Option<&PyPacking>,
    progress: Option<Py<PyAny>>,
    every: u64,
    order: &str,
) -> PyResult<PyPacking> {
    use hyperstat::dem::{self, params::DemParams, sweep, GrainOrder, State};
    let order = match order {
        "file" => GrainOrder::File,
        "space" => GrainOrder::Space,
        o => {
            return Err(InputError::new_err(format!(
                "order: `file` or `space`, got `{o}`"
            )))
        }
    };
    hyperstat::error::in_range("mu", mu, 0.0, 1e12).map_err(input_err)?;
    let mut p = DemParams::preset(test, mu).ok_or_else(|| {
        InputError::new_err(format!("test: stiffness presets are 1 to 15, got {test}"))
    })?;
    p.mu_roll = mu_roll.unwrap_or(mu);
    p.e_tol = e_tol;
    p.validate().map_err(input_err)?;
    dem::check_threads(threads).map_err(input_err)?;
    if !(1..=100_000_000).contains(&every) {
        return Err(InputError::new_err("every: 1 to 10⁸ steps"));
    }
    let mut state = match packing {
        Some(pk) => State::from_packing_in(&pk.inner, p, order).ok_or_else(|| {
            InputError::new_err(format!(
                "{}: only a packing in a box can be settled (not a periodic cell, an open plane, segment walls or fixed grains)",
                pk.inner.source
            ))
        })?,
        None => {
            dem::check_grains(n).map_err(input_err)?;
            dem::seed_scene(n, seed, p)
        }
    };
    state.threads = threads;
    let limit = state
        .params
        .step_limit_given(max_steps, max_time)
        .map_err(input_err)?;
    let slot: Mutex<Option<PyErr>> = Mutex::new(None);
    let t0 = std::time::Instant::now();
    let start = state.step;
    let r = py.detach(|| {
        dem::settle(&mut state, limit, every, |s| {
            python_step(&slot, |py| match &progress {
                Some(cb) => cb.call1(py, (progress_dict(py, s, t0, start)?,)).map(drop),
                None => Ok(()),
            })
        })
    });
    if let Some(e) = slot.into_inner().ok().flatten() {
        return Err(e);
    }
    let (z, g, ratt, k) = sweep::coordination(&state).map_err(input_err)?;
    let mut meta = dem::settle_meta("hyperstat settle (python)", seed, limit, &r, &state);
    for (key, v) in [
        ("z_mean", serde_json::json!(z)),
        ("grains", serde_json::json!(g)),
        ("rattlers", serde_json::json!(ratt)),
        ("contacts", serde_json::json!(k)),
    ] {
        meta[key] = v;
    }
    let mut pk = state.to_packing(meta);
    pk.source = "<settle>".into();
    Ok(PyPacking {
        inner: pk,
        format: None,
    })
}

/// `hyperstat sweep`: the seed's μ ladder for one stiffness preset, into `out` (resumable).
/// Returns the stage records as JSON text.
#[pyfunction]
#[pyo3(signature = (out, *, test=1, quick=false, n=None, seed=12345, max_steps=None, max_time=None, threads=1, stages=None, resume=false, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    py: Python<'_>,
    out: PathBuf,
    test: u32,
    quick: bool,
    n: Option<usize>,
    seed: u64,
    max_steps: Option<u64>,
    max_time: Option<f64>,
    threads: usize,
    stages: Option<usize>,
    resume: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    use hyperstat::dem::{
        params::DemParams,
        sweep::{self, SweepParams},
    };
    if DemParams::preset(test, 1.0).is_none() {
        return Err(InputError::new_err(format!(
            "test: stiffness presets are 1 to 15, got {test}"
        )));
    }
    let sp = SweepParams::with_options(
        test,
        &sweep::SweepOptions {
            quick,
            n,
            max_steps,
            max_time,
            stages,
            seed,
            threads,
        },
    );
    let slot: Mutex<Option<PyErr>> = Mutex::new(None);
    let records = py.detach(|| {
        hyperstat::dem::sweep::sweep(&out, &sp, resume, |m| {
            python_step(&slot, |py| match &progress {
                Some(cb) => cb.call1(py, (m,)).map(drop),
                None => Ok(()),
            })
        })
    });
    if let Some(e) = slot.into_inner().ok().flatten() {
        return Err(e);
    }
    let records = records.map_err(input_err)?;
    serde_json::to_string(&records).map_err(|e| InputError::new_err(e.to_string()))
}

/// `hyperstat jam-sweep`: a ladder of jammed packings in a periodic cell into `out`
/// (resumable): a μ ladder at `pressure` or a pressure ladder at `mu`. Returns the stage
/// records as JSON text.
#[pyfunction]
#[pyo3(signature = (out, *, grains=500, pressure=None, mus=None, pressures=None, mu=None, mu_roll=0.0, test=1, seed=1, bidisperse=false, max_steps=20_000_000, threads=1, relax="damped", start="fresh", resume=false, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn jam_sweep(
    py: Python<'_>,
    out: PathBuf,
    grains: usize,
    pressure: Option<f64>,
    mus: Option<Vec<f64>>,
    pressures: Option<Vec<f64>>,
    mu: Option<f64>,
    mu_roll: f64,
    test: u32,
    seed: u64,
    bidisperse: bool,
    max_steps: u64,
    threads: usize,
    relax: &str,
    start: &str,
    resume: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    use hyperstat::dem::jam::Relax;
    use hyperstat::dem::jam_sweep::{JamSweepOptions, JamSweepParams, Start};
    let named = |name: &str, v: &str, names: &[&str]| {
        InputError::new_err(format!("{name}: one of {}, got `{v}`", names.join(", ")))
    };
    let relax: Relax =
        hyperstat::names::from_name(relax).ok_or_else(|| named("relax", relax, Relax::NAMES))?;
    let start: Start =
        hyperstat::names::from_name(start).ok_or_else(|| named("start", start, Start::NAMES))?;
    let sp = JamSweepParams::from_options(&JamSweepOptions {
        grains,
        pressure,
        mus,
        pressures,
        mu,
        mu_roll,
        test,
        seed,
        bidisperse,
        max_steps,
        threads,
        relax,
        start,
    })
    .map_err(input_err)?;
    // Run in parts of `checkpoint_every` steps (each ends with its checkpoint and the next
    // resumes from it: the same bits as one run, tested in the library) so that Ctrl-C and a
    // failing callback are seen between parts.
    let slot: Mutex<Option<PyErr>> = Mutex::new(None);
    let stages = sp.stages.len();
    let mut part = sp.clone();
    part.stop_after = Some(sp.checkpoint_every);
    let records = py.detach(|| {
        let mut resume = resume;
        loop {
            let r = hyperstat::dem::jam_sweep::jam_sweep(&out, &part, resume, |m| {
                // A part's own stop is not news.
                if !m.starts_with("stopped at stage") {
                    let _ = python_step(&slot, |py| match &progress {
                        Some(cb) => cb.call1(py, (m,)).map(drop),
                        None => Ok(()),
                    });
                }
            })?;
            resume = true;
            if r.len() == stages {
                return Ok(r);
            }
            let stop = slot.lock().map(|g| g.is_some()).unwrap_or(false) || interrupted(&slot);
            if stop {
                return Err(hyperstat::Error::Interrupted {
                    what: "jam-sweep, at a checkpoint".into(),
                });
            }
        }
    });
    if let Some(e) = slot.into_inner().ok().flatten() {
        return Err(e);
    }
    let records = records.map_err(input_err)?;
    serde_json::to_string(&records).map_err(|e| InputError::new_err(e.to_string()))
}

/// The ensemble's parameters from Python's keywords (`billiard`: length, reflection cap, cache MB).
#[allow(clippy::too_many_arguments)]
fn ensemble_params(
    mu: f64,
    samples: usize,
    chains: usize,
    thin: usize,
    burn: usize,
    ess: Option<f64>,
    seed: u64,
    threads: usize,
    total_fn: Option<f64>,
    mu_roll: Option<f64>,
    walk: &str,
    patch_radius: usize,
    billiard: [f64; 3],
    first_chain: Option<u64>,
) -> PyResult<hyperstat::ensemble::EnsembleParams> {
    use hyperstat::ensemble::{EnsembleParams, Walk};
    let mut p = EnsembleParams::new(mu);
    p.walk = match walk {
        "local" => Walk::Local,
        "chrr" => Walk::Chrr,
        "billiard" => Walk::Billiard,
        other => {
            return Err(InputError::new_err(format!(
                "walk: `local`, `chrr` or `billiard`, got `{other}`"
            )))
        }
    };
    p.patch_radius = patch_radius;
    p.billiard.length = billiard[0];
    p.billiard.max_reflections = billiard[1];
    p.billiard.cache_mb = billiard[2];
    p.total_fn = total_fn;
    p.mu_roll = mu_roll;
    p.samples = samples;
    p.chains = chains;
    p.thin = thin;
    p.burn = burn;
    p.ess = ess;
    p.seed = seed;
    p.first_chain = first_chain;
    p.threads = threads;
    p.batch = EnsembleParams::batch_for(samples);
    p.validate().map_err(input_err)?;
    Ok(p)
}

/// A (chains, samples, columns) array as nested vectors.
fn cube_in(a: &numpy::PyReadonlyArray3<'_, f64>) -> Vec<Vec<Vec<f64>>> {
    a.as_array()
        .outer_iter()
        .map(|c| {
            c.outer_iter()
                .map(|s| s.iter().copied().collect())
                .collect()
        })
        .collect()
}

/// The runs of one chain each (their `summary.json` texts, chain 0 first, and their samples
/// stacked as `hyperstat.ensemble` returns them) as the one run of all of them: its summary
/// (JSON text), R̂ and ESS across the chains included (`hyperstat::ensemble::combine`). The
/// keywords are those of chain 0's run.
#[pyfunction]
#[pyo3(signature = (packing, mu, summaries, forces, observables, loop_sums, *, samples=1000, thin=1, burn=20, seed=1, total_fn=None, mu_roll=None, walk="billiard", patch_radius=2, billiard_length=3.0, max_reflections=20.0, billiard_cache_mb=4096.0))]
#[allow(clippy::too_many_arguments)]
pub fn ensemble_combine(
    py: Python<'_>,
    packing: &PyPacking,
    mu: f64,
    summaries: Vec<String>,
    forces: numpy::PyReadonlyArray3<'_, f64>,
    observables: numpy::PyReadonlyArray3<'_, f64>,
    loop_sums: numpy::PyReadonlyArray3<'_, f64>,
    samples: usize,
    thin: usize,
    burn: usize,
    seed: u64,
    total_fn: Option<f64>,
    mu_roll: Option<f64>,
    walk: &str,
    patch_radius: usize,
    billiard_length: f64,
    max_reflections: f64,
    billiard_cache_mb: f64,
) -> PyResult<String> {
    use hyperstat::ensemble as ens;
    let p = ensemble_params(
        mu,
        samples,
        1,
        thin,
        burn,
        None,
        seed,
        1,
        total_fn,
        mu_roll,
        walk,
        patch_radius,
        [billiard_length, max_reflections, billiard_cache_mb],
        Some(0),
    )?;
    let jsons = summaries
        .iter()
        .enumerate()
        .map(|(c, s)| {
            serde_json::from_str(s).map_err(|e| InputError::new_err(format!("summaries[{c}]: {e}")))
        })
        .collect::<PyResult<Vec<serde_json::Value>>>()?;
    let x = ens::Samples {
        forces: cube_in(&forces),
        observables: cube_in(&observables),
        loop_alpha: cube_in(&loop_sums),
    };
    let pk = packing.inner.clone();
    let out = py.detach(|| -> hyperstat::Result<serde_json::Value> {
        let pr = ens::prepare(pk, &p.contacts)?;
        ens::combine::combine_json(&pr, &p, &jsons, &x)
    });
    Ok(out.map_err(input_err)?.to_string())
}

/// `hyperstat ensemble`: uniform samples of the admissible force networks at μ. Returns the
/// summary (JSON text), the contact column names, and the samples as arrays (chains × samples ×
/// columns); with `out`, the CLI's files are written too (after every batch).
#[pyfunction]
#[pyo3(signature = (packing, mu, *, samples=1000, chains=4, thin=1, burn=20, ess=None, seed=1, threads=1, total_fn=None, out=None, progress=None, mu_roll=None, walk="billiard", patch_radius=2, billiard_length=3.0, max_reflections=20.0, billiard_cache_mb=4096.0, first_chain=None))]
#[allow(clippy::too_many_arguments)]
pub fn ensemble<'py>(
    py: Python<'py>,
    packing: &PyPacking,
    mu: f64,
    samples: usize,
    chains: usize,
    thin: usize,
    burn: usize,
    ess: Option<f64>,
    seed: u64,
    threads: usize,
    total_fn: Option<f64>,
    out: Option<PathBuf>,
    progress: Option<Py<PyAny>>,
    mu_roll: Option<f64>,
    walk: &str,
    patch_radius: usize,
    billiard_length: f64,
    max_reflections: f64,
    billiard_cache_mb: f64,
    first_chain: Option<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    use hyperstat::ensemble as ens;
    let p = ensemble_params(
        mu,
        samples,
        chains,
        thin,
        burn,
        ess,
        seed,
        threads,
        total_fn,
        mu_roll,
        walk,
        patch_radius,
        [billiard_length, max_reflections, billiard_cache_mb],
        first_chain,
    )?;
    let slot: Mutex<Option<PyErr>> = Mutex::new(None);
    let pk = packing.inner.clone();
    let res = py.detach(|| -> hyperstat::Result<_> {
        let pr = ens::prepare(pk, &p.contacts)?;
        // Samples per chain in the CSVs (the first batch writes them whole, the next append).
        let mut written = 0;
        // A callback error or Ctrl-C is kept and stops the run after the batch.
        let msg = |m: &str| {
            if let Some(cb) = &progress {
                let _ = python_step(&slot, |py| cb.call1(py, (m,)).map(drop));
            }
        };
        let (s, x) = ens::sample(
            &pr,
            &p,
            &msg,
            &mut |s, x, cp| {
                if let Some(dir) = &out {
                    ens::output::write(dir, &pr, s, Some(x), Some(cp), written)?;
                    written = cp.kept;
                }
                let stop = slot.lock().map(|g| g.is_some()).unwrap_or(false) || interrupted(&slot);
                if stop {
                    return Err(hyperstat::Error::Interrupted {
                        what: "ensemble, after a batch".into(),
                    });
                }
                Ok(())
            },
            None,
        )?;
        if let Some(dir) = &out {
            // The batches wrote the CSVs and the checkpoint: the summary and the figures.
            ens::output::write(dir, &pr, &s, x.as_ref(), None, written)?;
        }
        let names = ens::output::contact_names(&pr);
        Ok((s, x, names))
    });
    if let Some(e) = slot.into_inner().ok().flatten() {
        return Err(e);
    }
    let (summary, x, names) = res.map_err(input_err)?;
    let d = PyDict::new(py);
    d.set_item(
        "summary_json",
        serde_json::to_string(&summary).map_err(|e| InputError::new_err(e.to_string()))?,
    )?;
    d.set_item("contacts", names)?;
    let cube = |v: &Vec<Vec<Vec<f64>>>| -> PyResult<Bound<'py, numpy::PyArray3<f64>>> {
        let c = v.len();
        let s = v.first().map_or(0, |x| x.len());
        let w = v.first().and_then(|x| x.first()).map_or(0, |x| x.len());
        let flat: Vec<f64> = v.iter().flatten().flatten().copied().collect();
        PyArray1::from_vec(py, flat).reshape([c, s, w])
    };
    if let Some(x) = x {
        d.set_item("forces", cube(&x.forces)?)?;
        d.set_item("observables", cube(&x.observables)?)?;
        d.set_item("loop_sums", cube(&x.loop_alpha)?)?;
        d.set_item("observable_names", ens::OBSERVABLES.to_vec())?;
    }
    Ok(d)
}
