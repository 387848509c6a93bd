"""hyperstat: exact and numerical analysis of 2D packings of rigid frictional disks.

The compiled part (``hyperstat._hyperstat``) calls the Rust library directly: numpy arrays or a
file in, the command line's JSON report and numpy arrays out, with no file round trips.

    >>> import hyperstat
    >>> rep = hyperstat.read("fixtures/dense-1681.json").analyze()
    >>> rep.to_dict()["z_mean"]          # the same keys as `hyperstat analyze --json`
    >>> rep.contacts["f_n"], rep.loops["length"]

Errors in the input raise :class:`InputError` (a ``ValueError``) with the command line's one-line
message; mathematical outcomes (an infeasible cone, a singular system) are values in the report.
Long calls release the GIL and stop on Ctrl-C between stages (``KeyboardInterrupt``).
"""

from __future__ import annotations

import json as _json
import os as _os
from typing import Any, Callable, Iterable, Optional, Sequence, Union

from . import _hyperstat
from ._hyperstat import InputError, Packing, Report, __version__, generate, read, read_trajectory

__all__ = [
    "InputError",
    "Packing",
    "Report",
    "__version__",
    "analyze_many",
    "embedded",
    "ensemble",
    "failure_table",
    "generate",
    "jam_sweep",
    "loop",
    "read",
    "read_trajectory",
    "settle",
    "sweep",
    "verify",
]


def embedded() -> Packing:
    """The embedded default scene of the command line: 1681 disks in a 10 mm box."""
    return _hyperstat.embedded()


def analyze_many(
    items: Iterable[Union[str, "_os.PathLike[str]", Packing]],
    *,
    threads: int = 1,
    errors: str = "raise",
    format: Optional[str] = None,
    **kwargs: Any,
) -> list:
    """Analyse many snapshots (paths or packings) on ``threads`` threads, the GIL released.

    Results come in input order and equal a loop of ``Packing.analyze`` with the same keywords.
    ``errors="raise"`` raises the first failure in input order; ``errors="return"`` puts the
    ``InputError`` in that snapshot's place.
    """
    return _hyperstat.analyze_many(list(items), threads=threads, errors=errors, format=format, **kwargs)


def loop(G: int, seed: int = 1) -> dict:
    """The teaching example of ``hyperstat loop G``: one ring of G touching disks.

    Returns the dict of ``hyperstat loop G --json`` (det, rank, null space, loads, tangential
    forces and loop sums as exact rationals in strings) with the readable text under ``"text"``.
    """
    return _json.loads(_hyperstat.ring_lesson(int(G), seed))


def verify(packing: Packing, *, mcb: bool = False) -> list:
    """The theorem checks of ``hyperstat verify`` on one packing.

    One dict per loop set (``set``: ``"faces"``, and ``"mcb"`` with ``mcb=True``) with the
    counts checked and ``failures``, the failed checks in the words ``verify`` prints (empty:
    every check passed).
    """
    return _json.loads(_hyperstat.verify(packing, mcb=mcb))


def failure_table(*, quick: bool = True) -> list:
    """The failure table of ``hyperstat bench``: one dict per scene and method.

    Keys ``scenario``, ``method``, ``status`` (a solve's ``Solved``/``Singular``/… or a cone's
    ``Feasible``/``Infeasible``/…), ``error`` and ``detail``, as in ``failures.csv``. ``quick``
    runs the exact solver up to 700 unknowns (``bench --quick``), else 2500. About a minute.
    """
    return _json.loads(_hyperstat.failure_table(quick=quick))


def _progress(progress: Any, total: Optional[int] = None, unit: str = "step") -> Optional[Callable]:
    """A callable as given; ``True``: a tqdm bar when tqdm is installed, else lines on stderr."""
    if progress is None or progress is False:
        return None
    if callable(progress):
        return progress
    try:
        from tqdm import tqdm  # type: ignore[import-not-found]
    except ImportError:
        import sys

        def line(p: Any) -> None:
            if not isinstance(p, str):
                p = ", ".join(f"{k} {v}" if isinstance(v, int) else f"{k} {v:.4g}" for k, v in p.items())
            print(p, file=sys.stderr)

        return line
    bar = tqdm(total=total, unit=unit)

    def update(p: Any) -> None:
        if isinstance(p, str):
            bar.set_description_str(p[:60])
        else:
            bar.update(p["step"] - bar.n)
            bar.set_postfix(e_star=f"{p['e_star']:.2e}")

    return update


def settle(
    n: int = 1681,
    *,
    test: int = 1,
    mu: float = 1e6,
    mu_roll: Optional[float] = None,
    seed: int = 12345,
    threads: int = 1,
    max_steps: Optional[int] = None,
    max_time: Optional[float] = None,
    e_tol: float = 1e-8,
    packing: Optional[Packing] = None,
    progress: Any = None,
    every: int = 20000,
    order: str = "file",
) -> Packing:
    """``hyperstat settle``: drop ``n`` disks (or settle ``packing``) with stiffness preset ``test``.

    ``order="space"`` stores ``packing``'s grains in bands from the bottom up (``--order space``).

    ``progress`` is called every ``every`` steps with a dict (``step``, ``e_star``,
    ``elapsed_s``, ``particle_steps_per_s``); ``progress=True`` shows a tqdm bar when tqdm is
    installed. The result's ``meta_json`` says whether it settled. Ctrl-C stops it.
    """
    return _hyperstat.settle(
        n,
        test=test,
        mu=mu,
        mu_roll=mu_roll,
        seed=seed,
        threads=threads,
        max_steps=max_steps,
        max_time=max_time,
        e_tol=e_tol,
        packing=packing,
        progress=_progress(progress),
        every=every,
        order=order,
    )


def sweep(
    out: Union[str, "_os.PathLike[str]"],
    *,
    test: int = 1,
    quick: bool = False,
    n: Optional[int] = None,
    seed: int = 12345,
    max_steps: Optional[int] = None,
    max_time: Optional[float] = None,
    threads: int = 1,
    stages: Optional[int] = None,
    resume: bool = False,
    progress: Any = None,
) -> list:
    """``hyperstat sweep``: the seed's μ ladder for preset ``test`` into the folder ``out``.

    Each stage's packing and ``summary.csv`` are written as they finish, with a checkpoint;
    Ctrl-C leaves the checkpoint and ``resume=True`` continues. Returns the stage records.
    ``progress`` gets each progress line (a str).
    """
    return _json.loads(
        _hyperstat.sweep(
            out,
            test=test,
            quick=quick,
            n=n,
            seed=seed,
            max_steps=max_steps,
            max_time=max_time,
            threads=threads,
            stages=stages,
            resume=resume,
            progress=_progress(progress),
        )
    )


def jam_sweep(
    out: Union[str, "_os.PathLike[str]"],
    *,
    grains: int = 500,
    pressure: Optional[float] = None,
    mus: Optional[Sequence[float]] = None,
    pressures: Optional[Sequence[float]] = None,
    mu: Optional[float] = None,
    mu_roll: float = 0.0,
    test: int = 1,
    seed: int = 1,
    bidisperse: bool = False,
    max_steps: int = 20_000_000,
    threads: int = 1,
    relax: str = "damped",
    start: str = "fresh",
    resume: bool = False,
    progress: Any = None,
) -> list:
    """``hyperstat jam-sweep``: a ladder of jammed packings in a periodic cell into ``out`` —
    a μ ladder at ``pressure`` (``mus``, default 10 … 10⁻³) or a pressure ladder
    (``pressures``) at ``mu``; ``relax`` is ``"damped"`` or ``"fire"``, ``start`` is
    ``"fresh"`` (every stage from its own random state) or ``"previous"`` (history-dependent).
    Each stage's packing, ``summary.csv`` and a checkpoint are written as it goes; Ctrl-C leaves
    the checkpoint and ``resume=True`` continues. Returns the stage records.
    """
    return _json.loads(
        _hyperstat.jam_sweep(
            out,
            grains=grains,
            pressure=pressure,
            mus=None if mus is None else list(mus),
            pressures=None if pressures is None else list(pressures),
            mu=mu,
            mu_roll=mu_roll,
            test=test,
            seed=seed,
            bidisperse=bidisperse,
            max_steps=max_steps,
            threads=threads,
            relax=relax,
            start=start,
            resume=resume,
            progress=_progress(progress),
        )
    )


def ensemble(
    packing: Union[Packing, str, "_os.PathLike[str]"],
    mu: float,
    *,
    samples: int = 1000,
    chains: int = 4,
    thin: int = 1,
    burn: int = 20,
    ess: Optional[float] = None,
    seed: int = 1,
    threads: int = 1,
    total_fn: Optional[float] = None,
    out: Optional[Union[str, "_os.PathLike[str]"]] = None,
    progress: Any = None,
    mu_roll: Optional[float] = None,
    walk: str = "billiard",
    patch_radius: int = 2,
    billiard_length: float = 3.0,
    max_reflections: float = 20.0,
    billiard_cache_mb: float = 4096.0,
    first_chain: Optional[int] = None,
) -> dict:
    """``hyperstat ensemble``: uniform samples of every force network the contact network admits.

    ``walk`` is ``"billiard"`` (the default: the sparse billiard walk in the Dikin metric;
    ``billiard_length``,
    ``max_reflections`` and ``billiard_cache_mb`` as ``--billiard-length``,
    ``--max-reflections`` and ``--billiard-cache-mb``), ``"chrr"`` (coordinate hit-and-run with rounding) or ``"local"``
    (hit-and-run along patch self-stresses of ``patch_radius``; experimental: check
    ``summary["rhat_fn_max"]``), as ``--walk`` on the command line.

    Returns ``summary`` (the dict of summary.json), ``contacts`` (the ``A-B`` column names),
    and, when sampled, ``forces`` (chains × samples × 2k: f_n then f_t; 3k with ``mu_roll``:
    then the rolling moments M, |M| ≤ μ_r R_eff f_n), ``observables`` (with
    ``observable_names``) and ``loop_sums`` (α of every loop, then β of every even loop).
    ``out`` also writes the command line's files there. ``first_chain=c`` runs chains c to
    c + chains − 1 of a run split over machines (1 chain allowed): each chain's samples are those
    of the same chain of the whole run (``hyperstat.dask.ensemble`` runs one task per chain).
    """
    if not isinstance(packing, Packing):
        packing = read(packing)
    d = _hyperstat.ensemble(
        packing,
        mu,
        samples=samples,
        chains=chains,
        thin=thin,
        burn=burn,
        ess=ess,
        seed=seed,
        threads=threads,
        total_fn=total_fn,
        out=out,
        progress=_progress(progress),
        mu_roll=mu_roll,
        walk=walk,
        patch_radius=patch_radius,
        billiard_length=billiard_length,
        max_reflections=max_reflections,
        billiard_cache_mb=billiard_cache_mb,
        first_chain=first_chain,
    )
    d["summary"] = _json.loads(d.pop("summary_json"))
    return d
