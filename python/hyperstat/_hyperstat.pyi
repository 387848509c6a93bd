"""Type stubs of the compiled module hyperstat._hyperstat (PyO3)."""

import os
from typing import Any, Callable, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, "os.PathLike[str]"]
_Bounds = Sequence[Optional[float]]

__version__: str

class InputError(ValueError):
    """Bad input or a bad parameter: the command line's one-line message."""

class Packing:
    """A validated packing of disks with its boundary (immutable).

    Exactly one of ``box`` (xmin, xmax, ymin, ymax; ymax None for an open box), ``periodic``
    (the cell's xmin, xmax, ymin, ymax: a torus; with ``lid=`` given, periodic along x only,
    with a floor at ymin and a lid at ymax when ``lid=True``) or ``open=True`` (no box, no cell:
    with ``fixed`` grains or ``segments`` as the bodies). Arrays are 1-D C-contiguous float64
    (``ids`` and ``contacts`` int64 or int32, ``fixed`` bool or integer body labels with -1
    free). ``contacts`` (m, 2) lists grain–grain pairs by position (walls from geometry);
    ``forces`` (m, 2) or (m, 3): f_n, f_t[, moment] of each, in the convention of the docs.
    Raises InputError for NaN, negative radii, mismatched lengths, wrong dtypes, strided views.
    """

    def __init__(
        self,
        x: npt.NDArray[np.float64],
        y: npt.NDArray[np.float64],
        r: npt.NDArray[np.float64],
        *,
        box: Optional[_Bounds] = None,
        periodic: Optional[Sequence[float]] = None,
        open: bool = False,
        lid: Optional[bool] = None,
        gravity: Optional[tuple[float, float]] = None,
        density: Optional[float] = None,
        mass: Optional[npt.NDArray[np.float64]] = None,
        fixed: Optional[npt.NDArray[Any]] = None,
        contacts: Optional[npt.NDArray[np.integer]] = None,
        forces: Optional[npt.NDArray[np.float64]] = None,
        ids: Optional[npt.NDArray[np.integer]] = None,
        segments: Optional[npt.NDArray[np.float64]] = None,
        mu: Optional[float] = None,
        mu_roll: Optional[float] = None,
    ) -> None: ...
    def __len__(self) -> int: ...
    @property
    def x(self) -> npt.NDArray[np.float64]: ...
    @property
    def y(self) -> npt.NDArray[np.float64]: ...
    @property
    def r(self) -> npt.NDArray[np.float64]: ...
    @property
    def ids(self) -> npt.NDArray[np.int64]: ...
    @property
    def mass(self) -> npt.NDArray[np.float64]: ...
    @property
    def source(self) -> str: ...
    @property
    def boundary(self) -> str: ...
    @property
    def gravity(self) -> tuple[float, float]: ...
    @property
    def mu(self) -> Optional[float]: ...
    @property
    def meta_json(self) -> str: ...
    def to_json(self, path: Optional[_Path] = None) -> Optional[str]:
        """The packing in hyperstat's JSON format: written to ``path``, or returned."""
    def analyze(
        self,
        *,
        mu: Optional[float] = None,
        mu_roll: Optional[float] = None,
        mu_min: bool = False,
        mu_roll_min: bool = False,
        loops: str = "faces",
        mcb_method: str = "auto",
        theorems: bool = True,
        gap_tol: float = ...,
        rattler_min: int = ...,
        contact_rule: str = "auto",
        max_overlap: float = ...,
        pressure: Optional[float] = None,
        allow_disconnected: bool = False,
        method: str = "sparse-lu",
        cone_time_limit: float = 20.0,
        threads: int = 1,
        rigidity: bool = False,
        nearest: bool = False,
        rigidity_method: str = "both",
        sliding_tol: float = 1e-3,
        rigidity_seed: int = 1,
    ) -> Report:
        """``hyperstat analyze`` with the same options (snake case); the GIL is released."""

class Report:
    """What an analysis computed."""

    def to_json(self) -> str:
        """The JSON report, byte for byte as ``hyperstat analyze --json`` writes it."""
    def to_dict(self) -> dict[str, Any]:
        """The JSON report as Python objects."""
    def summary(self) -> str:
        """The text summary ``hyperstat analyze`` prints."""
    @property
    def rust_seconds(self) -> float: ...
    @property
    def z_mean(self) -> float: ...
    @property
    def rattler_ids(self) -> npt.NDArray[np.int64]: ...
    @property
    def grain_ids(self) -> npt.NDArray[np.int64]: ...
    @property
    def contacts(self) -> dict[str, Any]:
        """Per contact: i, j, i_index, j_index (int64; -1 for a body), body (list of str),
        normal and branch ((k, 2) float64), gap, f_n, f_t, moment (float64; NaN without forces),
        forces_source ("file", "cone" or "none")."""
    @property
    def loops(self) -> dict[str, npt.NDArray[Any]]:
        """Per loop: length (int64), odd (bool), through_wall (bool), face (int64); offsets
        (λ + 1) into the flat contacts and vertices (int64)."""
    @property
    def measured(self) -> Optional[dict[str, Any]]:
        """With forces in the file: force_residual, torque_residual per grain; with
        ``nearest=True`` nearest_status, nearest_f_n, nearest_f_t."""
    @property
    def rigidity(self) -> Optional[dict[str, Any]]:
        """With ``analyze(rigidity=True)``: grain_ids, contact_kind, mobilization, and per method
        (pebble, exact) grain_cluster, contact_cluster (int64, -1: none), overconstrained (bool)
        and the counts."""
    @property
    def loop_sums(self) -> Optional[dict[str, Any]]:
        """Per loop: alpha, beta (NaN on odd loops), from the forces of ``contacts``."""

def read(
    path: _Path,
    format: Optional[str] = None,
    *,
    lammps_local: Optional[_Path] = None,
    fixed_types: Optional[Sequence[int]] = None,
    box: Optional[_Bounds] = None,
    contacts: Optional[_Path] = None,
    frame: Optional[int] = None,
    scale: Optional[float] = None,
) -> Packing:
    """Read a packing (JSON, LAMMPS dump, x y r text, or a photoelastic experiment's tables:
    a lab folder, or the particle table with ``contacts=``; ``frame=``, ``scale=`` metres per
    pixel) as the command line does."""

def read_trajectory(
    path: _Path,
    *,
    fixed_types: Optional[Sequence[int]] = None,
    box: Optional[_Bounds] = None,
) -> list[Packing]:
    """Every snapshot of a LAMMPS atoms dump (meta_json has its timestep)."""

def embedded() -> Packing: ...
def generate(
    n: int = 1681,
    *,
    seed: int = 1,
    width: Optional[float] = None,
    r_min: float = 1e-4,
    r_max: float = 1.5e-4,
) -> Packing:
    """``hyperstat generate``: a rolling-deposition packing of n disks (width ∝ √n by default)."""
def analyze(packing: Packing, **kwargs: Any) -> Report: ...
def analyze_many(
    items: list[Union[_Path, Packing]],
    *,
    threads: int = 1,
    errors: str = "raise",
    format: Optional[str] = None,
    **kwargs: Any,
) -> list[Union[Report, InputError]]: ...
def ring_lesson(g: int, seed: int = 1) -> str: ...
def verify(packing: Packing, *, mcb: bool = False) -> str: ...
def failure_table(*, quick: bool = True) -> str: ...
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
    progress: Optional[Callable[[dict[str, float]], Any]] = None,
    every: int = 20000,
) -> Packing: ...
def sweep(
    out: _Path,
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
    progress: Optional[Callable[[str], Any]] = None,
) -> str: ...
def jam_sweep(
    out: _Path,
    *,
    grains: int = 500,
    pressure: Optional[float] = None,
    mus: Optional[list[float]] = None,
    pressures: Optional[list[float]] = None,
    mu: Optional[float] = None,
    mu_roll: float = 0.0,
    test: int = 1,
    seed: int = 1,
    bidisperse: bool = False,
    max_steps: int = 20000000,
    threads: int = 1,
    relax: str = "damped",
    start: str = "fresh",
    resume: bool = False,
    progress: Optional[Callable[[str], Any]] = None,
) -> str: ...
def ensemble(
    packing: Packing,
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
    out: Optional[_Path] = None,
    progress: Optional[Callable[[str], Any]] = None,
    mu_roll: Optional[float] = None,
    walk: str = "billiard",
    patch_radius: int = 2,
    billiard_length: float = 3.0,
    max_reflections: float = 20.0,
    billiard_cache_mb: float = 4096.0,
    first_chain: Optional[int] = None,
) -> dict[str, Any]: ...
def ensemble_combine(
    packing: Packing,
    mu: float,
    summaries: list[str],
    forces: Any,
    observables: Any,
    loop_sums: Any,
    *,
    samples: int = 1000,
    thin: int = 1,
    burn: int = 20,
    seed: int = 1,
    total_fn: Optional[float] = None,
    mu_roll: Optional[float] = None,
    walk: str = "billiard",
    patch_radius: int = 2,
    billiard_length: float = 3.0,
    max_reflections: float = 20.0,
    billiard_cache_mb: float = 4096.0,
) -> str: ...

# The tasks of hyperstat.dask: (index, ok, series CSV row, error message, JSON report).
_Row = tuple[int, bool, str, Optional[str], Optional[str]]

def frame_starts(path: _Path) -> list[tuple[int, int]]: ...
def series_header() -> str: ...
def chosen_frames(spec: str, frames_in_file: int) -> list[int]: ...
def analyze_frames(
    path: _Path,
    frames: Sequence[tuple[int, int, int]],
    *,
    full: bool = False,
    fixed_types: Optional[Sequence[int]] = None,
    box: Optional[Sequence[Optional[float]]] = None,
    **kwargs: Any,
) -> list[_Row]: ...
def analyze_rows(
    items: Sequence[Union[_Path, Packing]],
    *,
    first: int = 0,
    full: bool = False,
    format: Optional[str] = None,
    **kwargs: Any,
) -> list[_Row]: ...
def packing_from_json(text: str, source: str, format: Optional[str] = None) -> Packing: ...
