"""hyperstat.dask: trajectories, snapshots, ensembles and DEM ladders over a Dask cluster.

Each function takes a ``dask.distributed.Client`` (a ``LocalCluster``, dask-jobqueue's
``SLURMCluster``, ...) or ``client=None`` to run the same tasks in this process. Work is cut into
independent tasks, each computed exactly as on one machine, so the result is the one-machine
result bit for bit, in input order, for any number of workers::

    >>> from dask.distributed import Client, LocalCluster
    >>> import hyperstat.dask as hd
    >>> client = Client(LocalCluster(n_workers=2, threads_per_worker=1))
    >>> table = hd.frames("run.dump", client, frames="0:200", errors="return")
    >>> table[["frame", "z_mean", "odd_loops"]]

- :func:`frames`: the chosen frames of a LAMMPS trajectory. A worker indexes the file (where
  each snapshot starts, read without parsing the numbers) and each task reads only its own
  frames by seeking, so the client never reads the dump. The result is a pandas DataFrame with
  the columns of ``hyperstat analyze DUMP --frames SPEC --series CSV`` (the same values, read
  back as that CSV would be).
- :func:`analyze_many`: paths (visible to the workers) or packings (pickled to them).
- :func:`ensemble`: one task per chain of the force-network ensemble.
- :func:`sweeps`: one task per stiffness preset's μ ladder (``hyperstat sweep``), each in its
  own folder and resumed from its checkpoint when retried.

Failures follow ``analyze_many``: ``errors="raise"`` raises the first failure in input order
(an :class:`hyperstat.InputError`); ``errors="return"`` keeps it as a value (the row's
``status`` is its message, and with ``full=True`` the item's report is the ``InputError``).

Fault tolerance: a worker that dies loses no result; Dask runs its tasks again elsewhere
(``retries`` more times for a task that raised). With ``resume=DIR`` each task of
:func:`frames` and :func:`analyze_many` writes its result to ``DIR`` (atomically) and a task
run again reads it back instead of recomputing: the retried work is idempotent.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import sys
from typing import Any, Callable, Iterable, List, Optional, Sequence, Tuple, Union

from . import _hyperstat
from ._hyperstat import InputError, Packing

__all__ = ["analyze_many", "ensemble", "frames", "sweeps"]

PathLike = Union[str, "os.PathLike[str]"]


def _pandas():
    try:
        import pandas  # type: ignore[import-not-found]
    except ImportError as e:  # pragma: no cover - a missing optional dependency
        raise ImportError("hyperstat.dask needs pandas: pip install pandas 'dask[distributed]'") from e
    return pandas


def _table(rows: Sequence[tuple]):
    """The series rows (CSV lines of the library's writer) as a DataFrame, read as the CLI's CSV is."""
    pd = _pandas()
    text = _hyperstat.series_header() + "".join(r[2] for r in rows)
    return pd.read_csv(io.StringIO(text))


def _check_errors(errors: str) -> bool:
    if errors not in ("raise", "return"):
        raise InputError(f'errors: "raise" or "return", got {errors!r}')
    return errors == "raise"


def _cached(resume: Optional[PathLike], name: str, key: str, compute: Callable[[], list]) -> list:
    """``compute()``, or its result from an earlier run of the same task in ``resume``."""
    if resume is None:
        return compute()
    path = os.path.join(os.fspath(resume), name)
    try:
        with open(path, encoding="utf-8") as f:
            d = json.load(f)
        if d.get("key") == key:
            return [tuple(r) for r in d["rows"]]
    except (OSError, ValueError, KeyError, TypeError):
        pass
    rows = compute()
    os.makedirs(os.fspath(resume), exist_ok=True)
    tmp = f"{path}.{os.getpid()}.tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump({"key": key, "rows": [list(r) for r in rows]}, f)
    os.replace(tmp, path)
    return rows


def _key(*parts: Any) -> str:
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()


def _frames_task(path: str, chunk: list, full: bool, read: dict, opts: dict, resume: Optional[str]) -> list:
    """One task: the frames of ``chunk`` (frame, offset, line), analysed one after another."""
    name = f"frames-{chunk[0][0]:08d}-{chunk[-1][0]:08d}.json"
    key = _key("frames", os.path.abspath(path), chunk, full, read, opts)
    return _cached(resume, name, key, lambda: _hyperstat.analyze_frames(path, chunk, full=full, **read, **opts))


def _items_task(items: list, first: int, full: bool, fmt: Optional[str], opts: dict, resume: Optional[str]) -> list:
    """One task: the snapshots ``items`` (numbered from ``first``), analysed one after another."""
    name = f"items-{first:08d}-{first + len(items) - 1:08d}.json"
    ids = [os.path.abspath(os.fspath(i)) if not isinstance(i, Packing) else i.to_json() for i in items]
    key = _key("items", ids, first, full, fmt, opts)
    return _cached(resume, name, key, lambda: _hyperstat.analyze_rows(items, first=first, full=full, format=fmt, **opts))


def _workers(client: Any) -> int:
    if client is None:
        return 1
    try:
        return max(1, len(client.scheduler_info()["workers"]))
    except Exception:  # noqa: BLE001 - a client that cannot say: one worker's chunks
        return 1


def _run(client: Any, fn: Callable, jobs: List[tuple], retries: int, progress: Any) -> list:
    """``fn(*job)`` for every job, on the client's workers (or here), results in job order."""
    report = _progress(progress, len(jobs))
    if client is None:
        out = []
        for k, job in enumerate(jobs):
            out.append(fn(*job))
            if report:
                report(k + 1, len(jobs))
        return out
    from dask.distributed import as_completed  # type: ignore[import-not-found]

    futures = [client.submit(fn, *job, retries=retries, pure=False) for job in jobs]
    if report:
        for k, _ in enumerate(as_completed(futures)):
            report(k + 1, len(jobs))
    return client.gather(futures)


def _progress(progress: Any, total: int) -> Optional[Callable[[int, int], None]]:
    """A callable ``(done, total)`` as given; ``True``: a tqdm bar when installed, else lines on stderr."""
    if progress is None or progress is False:
        return None
    if callable(progress):
        return progress
    try:
        from tqdm import tqdm  # type: ignore[import-not-found]
    except ImportError:
        return lambda done, n: print(f"hyperstat.dask: {done}/{n} tasks", file=sys.stderr)
    bar = tqdm(total=total, unit="task")

    def update(done: int, n: int) -> None:
        bar.update(done - bar.n)
        if done == n:
            bar.close()

    return update


def _finish(rows: list, raise_first: bool, full: bool, series: Optional[PathLike] = None):
    if raise_first:
        bad = next((r for r in rows if not r[1]), None)
        if bad is not None:
            raise InputError(bad[3])
    if series is not None:
        # The command line's CSV, byte for byte (written whole, then renamed).
        tmp = f"{os.fspath(series)}.tmp"
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            f.write(_hyperstat.series_header() + "".join(r[2] for r in rows))
        os.replace(tmp, os.fspath(series))
    table = _table(rows)
    if not full:
        return table
    reports = [json.loads(r[4]) if r[1] else InputError(r[3]) for r in rows]
    return table, reports


def _chunks(items: list, chunk: Optional[int], workers: int) -> List[list]:
    if chunk is None:
        chunk = max(1, -(-len(items) // (4 * workers)))
    if chunk < 1:
        raise InputError(f"chunk: at least 1 item a task, got {chunk}")
    return [items[i : i + chunk] for i in range(0, len(items), chunk)]


def frames(
    path: PathLike,
    client: Any = None,
    *,
    frames: str = "all",
    chunk: Optional[int] = None,
    errors: str = "raise",
    full: bool = False,
    progress: Any = None,
    resume: Optional[PathLike] = None,
    retries: int = 2,
    series: Optional[PathLike] = None,
    fixed_types: Optional[Sequence[int]] = None,
    box: Optional[Sequence[Optional[float]]] = None,
    **analyze_options: Any,
):
    """The chosen frames of a LAMMPS trajectory, analysed on the client's workers.

    ``frames`` is the command line's spec (``all``, ``N``, ``A:B[:S]``); ``chunk`` frames make
    one task (default: about four tasks a worker). Returns the DataFrame of
    ``analyze --frames SPEC --series``'s columns, one row a frame in frame order; with
    ``full=True``, ``(table, reports)`` with each frame's JSON report as a dict. ``series=PATH``
    also writes the table as the command line's ``--series`` CSV, byte for byte. The path must
    be readable by the workers (a shared file system on a cluster).
    """
    raise_first = _check_errors(errors)
    path = os.fspath(path)
    read = {"fixed_types": list(fixed_types) if fixed_types is not None else None, "box": list(box) if box is not None else None}
    _hyperstat.analyze_frames(path, [], **read, **analyze_options)  # checks the options here, once
    if client is None:
        starts = _hyperstat.frame_starts(path)
    else:
        starts = client.submit(_hyperstat.frame_starts, path, pure=False).result()
    chosen = _hyperstat.chosen_frames(frames, len(starts))
    work = [(k, starts[k][0], starts[k][1]) for k in chosen]
    res = None if resume is None else os.fspath(resume)
    jobs = [(path, c, full, read, analyze_options, res) for c in _chunks(work, chunk, _workers(client))]
    rows = [r for part in _run(client, _frames_task, jobs, retries, progress) for r in part]
    return _finish(rows, raise_first, full, series)


def analyze_many(
    items: Iterable[Union[PathLike, Packing]],
    client: Any = None,
    *,
    chunk: Optional[int] = None,
    errors: str = "raise",
    full: bool = False,
    format: Optional[str] = None,
    progress: Any = None,
    resume: Optional[PathLike] = None,
    retries: int = 2,
    **analyze_options: Any,
):
    """Snapshots (paths the workers can read, or packings) analysed on the client's workers.

    As :func:`hyperstat.analyze_many` (the same keywords, the same ``errors`` rule), but the
    result is the DataFrame of the series columns (``frame`` is the item's index); with
    ``full=True``, ``(table, reports)``.
    """
    raise_first = _check_errors(errors)
    items = [i if isinstance(i, Packing) else os.fspath(i) for i in items]
    _hyperstat.analyze_rows([], format=format, **analyze_options)  # checks the options here
    res = None if resume is None else os.fspath(resume)
    chunks = _chunks(items, chunk, _workers(client))
    jobs, first = [], 0
    for c in chunks:
        jobs.append((c, first, full, format, analyze_options, res))
        first += len(c)
    rows = [r for part in _run(client, _items_task, jobs, retries, progress) for r in part]
    return _finish(rows, raise_first, full)


def _chain_task(packing: Packing, mu: float, chain: int, options: dict) -> dict:
    from . import ensemble as run

    return run(packing, mu, chains=1, first_chain=chain, **options)


def ensemble(
    packing: Union[Packing, PathLike],
    mu: float,
    client: Any = None,
    *,
    chains: int = 4,
    retries: int = 2,
    progress: Any = None,
    **options: Any,
) -> dict:
    """The force-network ensemble with one task per chain: the samples of chain c are those of
    ``hyperstat.ensemble(packing, mu, chains=chains, ...)``'s chain c, bit for bit.

    Returns ``summary``, the one-machine run's summary (R̂, bulk and tail ESS, the contacts'
    convergence and the counters across all chains, computed from the gathered samples by the
    library, equal to ``hyperstat.ensemble(..., chains=chains)``'s but for the clocks: ``time_s``
    is the longest chain's), ``forces``, ``observables`` and ``loop_sums`` stacked as (chains,
    samples, columns) arrays, ``contacts``, ``observable_names``, and ``summaries`` (each
    chain's own). ``ess`` (a stop that looks at every chain) and ``out`` (one folder for all
    chains) are refused; the other keywords are those of :func:`hyperstat.ensemble`.
    """
    import numpy as np

    from . import read

    for bad in ("ess", "out", "first_chain", "threads"):
        if options.get(bad) is not None:
            raise InputError(f"{bad}: not for an ensemble split into one task per chain")
    if not isinstance(packing, Packing):
        packing = read(packing)
    if not 2 <= chains <= 64:
        raise InputError(f"parameter `chains`: 2 to 64 chains (R̂ needs two), got {chains}")
    parts = _run(client, _chain_task, [(packing, mu, c, options) for c in range(chains)], retries, progress)
    out: dict = {"summaries": [p["summary"] for p in parts], "contacts": parts[0]["contacts"]}
    for key in ("forces", "observables", "loop_sums"):
        if all(key in p for p in parts):
            out[key] = np.concatenate([p[key] for p in parts], axis=0)
    if "observable_names" in parts[0]:
        out["observable_names"] = parts[0]["observable_names"]
    if all(p["summary"].get("status") == "sampled" for p in parts):
        keep = ("samples", "thin", "burn", "seed", "total_fn", "mu_roll", "walk", "patch_radius",
                "billiard_length", "max_reflections", "billiard_cache_mb")
        out["summary"] = json.loads(
            _hyperstat.ensemble_combine(
                packing,
                mu,
                [json.dumps(p["summary"]) for p in parts],
                out["forces"],
                out["observables"],
                out["loop_sums"],
                **{k: v for k, v in options.items() if k in keep},
            )
        )
    return out


def _sweep_task(out: str, test: int, options: dict) -> list:
    from . import sweep

    return sweep(os.path.join(out, f"test-{test:02d}"), test=test, resume=True, **options)


def sweeps(
    out: PathLike,
    tests: Iterable[int],
    client: Any = None,
    *,
    retries: int = 2,
    progress: Any = None,
    **options: Any,
) -> dict:
    """The μ ladders of several stiffness presets (``hyperstat sweep``), one task per preset,
    each in ``out/test-NN`` and resumed from its checkpoint when run again (a retried task, a
    killed worker): the same bits as one run. Returns ``{test: stage records}``. The keywords
    are those of :func:`hyperstat.sweep` (``quick``, ``n``, ``stages``, ``max_steps``, ...)."""
    for bad in ("resume", "test", "out"):
        if bad in options:
            raise InputError(f"{bad}: set by hyperstat.dask.sweeps")
    tests = [int(t) for t in tests]
    out = os.fspath(out)
    parts = _run(client, _sweep_task, [(out, t, options) for t in tests], retries, progress)
    return dict(zip(tests, parts))


def _jam_task(out: str, seed: int, options: dict) -> list:
    from . import jam_sweep

    return jam_sweep(os.path.join(out, f"seed-{seed:03d}"), seed=seed, resume=True, **options)


def jam_sweeps(
    out: PathLike,
    seeds: Iterable[int],
    client: Any = None,
    *,
    retries: int = 2,
    progress: Any = None,
    **options: Any,
) -> dict:
    """One jamming ladder (``hyperstat jam-sweep``) per seed, one task per seed, each in
    ``out/seed-NNN`` and resumed from its checkpoint when run again (a retried task, a killed
    worker): the same bits as one run per seed. Returns ``{seed: stage records}``. The keywords
    are those of :func:`hyperstat.jam_sweep` (``grains``, ``pressure`` or ``pressures`` and
    ``mu``, ``relax``, ``start``, ...): the jamming literature's several seeds per point."""
    for bad in ("resume", "seed", "out"):
        if bad in options:
            raise InputError(f"{bad}: set by hyperstat.dask.jam_sweeps")
    seeds = [int(s) for s in seeds]
    if len(set(seeds)) != len(seeds):
        raise InputError("seeds: each seed once (one folder a seed)")
    out = os.fspath(out)
    parts = _run(client, _jam_task, [(out, s, options) for s in seeds], retries, progress)
    return dict(zip(seeds, parts))
