"""Type stubs of navfield's compiled module. Units: lengths are in the world's units; k is
dimensionless; steps count steps of the discrete flow; shares are fractions in [0, 1]."""

from os import PathLike
from typing import Any, Callable, Dict, List, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
OUTCOMES: Tuple[str, ...]
"""Outcome names by code: converged, obstacle, boundary, step-limit, stalled, invalid-start."""

FieldName = Literal["navigation", "corrected"]
BackendName = Literal["auto", "cpu", "gpu"]
PrecisionName = Literal["f32", "f64"]
Progress = Union[None, bool, Callable[[int, int], Any]]
Points = npt.ArrayLike  # an (N, dim) array of float64 positions

class GpuError(RuntimeError):
    """The GPU failed while working, or backend="gpu" found no usable adapter."""

class World:
    """A validated world: a spherical workspace, a quadratic potential and ellipsoidal
    obstacles. ``World(workspace=..., potential=..., obstacles=[...])`` takes the tables of a
    world file as plain Python values (same keys; numpy arrays allowed)."""

    def __init__(
        self,
        workspace: Dict[str, Any],
        potential: Dict[str, Any],
        obstacles: Optional[Sequence[Dict[str, Any]]] = None,
        name: Optional[str] = None,
        run: Optional[Dict[str, Any]] = None,
    ) -> None: ...
    @staticmethod
    def from_toml(path: Union[str, PathLike[str]]) -> World:
        """Reads and validates a world file; OSError if unreadable, ValueError if invalid."""
    @staticmethod
    def from_str(text: str) -> World:
        """Parses and validates TOML text."""
    @staticmethod
    def random(m: int, seed: int, trial: int = 0) -> World:
        """The paper's random world ``trial`` with ``m`` obstacles (``navfield random``);
        its ``run["start"]`` is the trial's start."""
    def check(self) -> List[Dict[str, Any]]:
        """The paper's condition per obstacle: obstacle, mu_min, mu_max, distance, lhs, rhs,
        holds."""
    def to_toml(self) -> str:
        """The world as TOML; ``World.from_str`` reads it back."""
    @property
    def name(self) -> str: ...
    @property
    def dim(self) -> int:
        """2 or 3."""
    @property
    def center(self) -> npt.NDArray[np.float64]:
        """The workspace's centre, (dim,)."""
    @property
    def radius(self) -> float:
        """The workspace's radius."""
    @property
    def target(self) -> npt.NDArray[np.float64]:
        """The target x*, (dim,)."""
    @property
    def obstacles(self) -> List[Dict[str, Any]]:
        """Each obstacle as center (dim,), A (dim, dim), r: beta = 1/2 (x-c)^T A (x-c) - 1/2 r^2."""
    @property
    def run(self) -> Dict[str, Any]:
        """The [run] table's defaults (unset keys absent)."""

class BasinMap:
    """A basin map; the arrays are ``navfield basin --npy``'s, row 0 at the top."""

    labels: npt.NDArray[np.uint8]
    """Outcome codes, (H, W); names in OUTCOMES."""
    attractor: npt.NDArray[np.int32]
    """0 the target, 1.. spurious attractors, -1 none; (H, W)."""
    steps: npt.NDArray[np.uint32]
    """Steps each pixel's flow ran; (H, W)."""
    final: npt.NDArray[np.float32]
    """End points, (H, W, dim)."""
    computed: npt.NDArray[np.uint8]
    """1 where the pixel's flow ran (0 where a refined map inherited it); (H, W)."""
    obstacle: npt.NDArray[np.uint32]
    """The obstacle entered, 4294967295 for none; (H, W)."""
    @property
    def attractors(self) -> List[Dict[str, Any]]:
        """id, position (dim floats), pixels, fraction (of free pixels); largest first."""
    @property
    def fractions(self) -> Dict[str, float]:
        """Each outcome's share of the free pixels, by name."""
    @property
    def extent(self) -> Tuple[float, float, float, float]:
        """(umin, umax, vmin, vmax) of the pixels' edges, for imshow(..., extent=...)."""
    @property
    def shape(self) -> Tuple[int, int]:
        """(H, W)."""
    @property
    def backend(self) -> str: ...
    @property
    def wall_seconds(self) -> float:
        """Seconds the map took."""
    def summary(self) -> Dict[str, Any]:
        """The JSON summary ``navfield basin --json`` writes (without the command)."""
    def save(self, path: Union[str, PathLike[str]]) -> None:
        """Writes the picture ``navfield basin --out`` draws (.png, .svg or .pdf)."""

def basin(
    world: World,
    *,
    field: Optional[FieldName] = None,
    k: Optional[float] = None,
    outer_barrier: Optional[bool] = None,
    eta: Optional[float] = None,
    eps: Optional[float] = None,
    max_steps: Optional[int] = None,
    tol: Optional[float] = None,
    stall: Optional[bool] = None,
    res: Union[int, Tuple[int, int], None] = None,
    box: Optional[Tuple[float, float, float, float]] = None,
    slice: Optional[str] = None,
    refine: bool = False,
    stop_at_equilibria: Optional[bool] = None,
    backend: Optional[BackendName] = None,
    precision: Optional[PrecisionName] = None,
    progress: Progress = None,
) -> BasinMap:
    """The basin map ``navfield basin`` computes with the same flags: res N or (W, H)
    (default 256), box (umin, umax, vmin, vmax), slice e.g. "xz@0,0,0" for 3-D worlds.
    Unset flow keywords come from the world's [run] table, else the defaults (corrected
    field, eta 0.01, eps 1e-4, 50 000 steps, tol = eta, stall detection on). refine is
    --refine; stop_at_equilibria is --stop-at-equilibria (default: on with refine only)."""

def simulate(
    world: World,
    starts: Points,
    *,
    field: Optional[FieldName] = None,
    k: Optional[float] = None,
    outer_barrier: Optional[bool] = None,
    eta: Optional[float] = None,
    eps: Optional[float] = None,
    max_steps: Optional[int] = None,
    tol: Optional[float] = None,
    stall: Optional[bool] = None,
    backend: Optional[BackendName] = None,
    precision: Optional[PrecisionName] = None,
    trajectories: bool = False,
    every: int = 10,
    progress: Progress = None,
) -> Dict[str, Any]:
    """The flow from each start, as ``navfield simulate``: outcome (uint8 (N,)), steps
    (uint32), obstacle (int32, -1 none), final (float64 (N, dim)); with trajectories, paths
    (list of (T, dim) float64) and path_steps (list of (T,) uint32)."""

def eval(
    world: World,
    points: Points,
    *,
    field: Optional[FieldName] = None,
    k: Optional[float] = None,
    outer_barrier: Optional[bool] = None,
    jacobian: bool = False,
) -> Tuple[List[str], npt.NDArray[np.float64]]:
    """Column names and the (N, len(columns)) table of ``navfield eval``."""

def equilibria(
    world: World,
    *,
    field: Optional[FieldName] = None,
    k: Optional[float] = None,
    outer_barrier: Optional[bool] = None,
    eta: Optional[float] = None,
    eps: Optional[float] = None,
    max_steps: Optional[int] = None,
    tol: Optional[float] = None,
    stall: Optional[bool] = None,
    grid: Optional[int] = None,
    basin_res: int = 64,
    backend: Optional[BackendName] = None,
    precision: Optional[PrecisionName] = None,
) -> Dict[str, Any]:
    """``navfield equilibria --json`` without the provenance: equilibria, counts,
    poincare_hopf, search, grid, basin_res, basin_clusters."""

def continuation(
    world: World,
    ks: Union[str, Sequence[float]],
    *,
    field: Optional[FieldName] = None,
    outer_barrier: Optional[bool] = None,
    res: Optional[int] = None,
    eta: Optional[float] = None,
    eps: Optional[float] = None,
    max_steps: Optional[int] = None,
    tol: Optional[float] = None,
    stall: Optional[bool] = None,
    backend: Optional[BackendName] = None,
    precision: Optional[PrecisionName] = None,
    progress: Progress = None,
) -> Dict[str, Any]:
    """``navfield continue --json`` without the provenance: ks, branches, critical_k, and
    with res the boundary fractions."""

def sweep(
    *,
    m: Any = None,
    k: Any = None,
    trials: int = 100,
    fields: Any = None,
    seed: int = 1,
    eta: Any = None,
    eps: float = 1e-4,
    max_steps: int = 50_000,
    tol: Optional[float] = None,
    stall: bool = True,
    shard: Union[None, str, Tuple[int, int]] = None,
    backend: Optional[BackendName] = None,
    precision: Optional[PrecisionName] = None,
    progress: Progress = None,
) -> Dict[str, Dict[str, np.ndarray]]:
    """The raw sweep: {"trials": columns of trials.csv, "summary": columns of summary.csv}."""

def merge_trials(parts: Sequence[Dict[str, np.ndarray]]) -> Dict[str, Dict[str, np.ndarray]]:
    """Shards' trials joined in canonical order, with the summary recomputed."""
