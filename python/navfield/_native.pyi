"""Type stubs of navfield's compiled module, ``navfield._native``.

Units: lengths (positions, radii, eta, tol) are in the world's units; k is dimensionless;
steps count steps of the discrete flow x <- x + eta g / (|g| + eps); shares are fractions in
[0, 1]; times are seconds.

The flow keywords every flow-running function takes, with their defaults (each the command
line's flag of the same name; None is the world's ``[run]`` value, else the default shown):

- ``field``: "navigation" or "corrected". Default: the world's ``[run]`` field; without
  one, ``ValueError`` ("no field: pass --field navigation|corrected"), as on the command line.
- ``k``: the navigation function's exponent (> 0). Default: the world's ``[run]`` k; without
  one, ``ValueError`` ("no k: pass --k K").
- ``outer_barrier``: include the workspace's outer barrier. Default: ``[run]``, else on for
  the navigation field and off for the corrected one.
- ``eta``: the step size. Default: ``[run]``, else 0.01.
- ``eps``: the normalization constant of the step. Default: ``[run]``, else 1e-4.
- ``max_steps``: each flow's step budget. Default: ``[run]``, else 50 000.
- ``tol``: the success radius around the target. Default: ``[run]``, else eta.
- ``stall``: stall detection; off when either this or ``[run]`` turns it off. Default on.
- ``backend``: "auto", "cpu" or "gpu". Default: ``NAVFIELD_BACKEND``, else "auto".
- ``precision``: "f32" or "f64", the GPU's arithmetic (``--precision``). Default: f32 on the
  GPU; the CPU is always f64.
- ``progress``: True for a tqdm bar, or a callable ``progress(done, total)``. Default: none.
"""

from os import PathLike
from typing import Any, Callable, Dict, List, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
"""navfield's version."""
OUTCOMES: Tuple[str, ...]
"""Outcome names by code: converged, obstacle, boundary, step-limit, stalled, invalid-start."""

FieldName = Literal["navigation", "corrected"]
BackendName = Literal["auto", "cpu", "gpu"]
PrecisionName = Literal["f32", "f64"]
Progress = Union[None, bool, Callable[[int, int], Any]]
Points = npt.ArrayLike  # an (N, dim) array of float64 positions, in the world's units

class GpuError(RuntimeError):
    """The GPU failed while working, or ``backend="gpu"`` found no usable adapter. Takes the
    message as its one argument, like any exception."""

class World:
    """A validated world: a spherical workspace, a quadratic potential and ellipsoidal
    obstacles; lengths in the world's units, dimension 2 or 3 (the length of the workspace's
    centre). Pickles as its TOML text.

    ``World(workspace, potential, obstacles=None, name=None, run=None)`` takes the tables of a
    world file as plain Python values (the same keys; numpy arrays allowed):

    - ``workspace``: ``{"center": [x, y(, z)], "radius": R}``. No default.
    - ``potential``: ``{"target": [...], "Q": [[...], ...]}`` (``Q`` optional, the identity
      by default). No default.
    - ``obstacles``: a sequence of obstacles, each ``{"center", "A", "r"}`` or ``{"center",
      "semi_axes", "rotation_deg"}`` (2-D) / ``"rotation"`` (3-D). Default None: none.
    - ``name``: the world's name. Default None: unnamed.
    - ``run``: the ``[run]`` table of defaults (``field``, ``k``, ``outer_barrier``, ``eta``,
      ``eps``, ``max_steps``, ``tol``, ``stall``, ``start``). Default None: none.

    Raises ``ValueError`` with the reason (naming the obstacle) for a bad world.
    """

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
        """Reads and validates the world file ``path`` (TOML; no default). Raises ``OSError``
        when it cannot be read and ``ValueError`` (naming the file, the line or obstacle, and
        the reason) when it is not a valid world."""
    @staticmethod
    def from_str(text: str) -> World:
        """Parses and validates ``text``, TOML as in a world file (no default); ``ValueError``
        when it is not a valid world."""
    @staticmethod
    def random(m: int, seed: int, trial: int = 0) -> World:
        """The paper's random world number ``trial`` (default 0) with ``m`` obstacles (no
        default) for ``seed`` (no default): the world ``navfield random --m M --seed SEED
        --trial TRIAL`` writes, and the one trial ``trial`` of a sweep over ``m`` runs. Its
        ``run["start"]`` is the trial's start."""
    def check(self) -> List[Dict[str, Any]]:
        """The paper's sufficient condition for the navigation function, per obstacle: dicts
        with ``obstacle`` (index), ``mu_min``, ``mu_max`` (extreme eigenvalues of A),
        ``distance`` (from the target, world units), ``lhs`` and ``rhs`` of
        (lambda_max/lambda_min)(mu_max/mu_min) < 1 + d_i/(r_i mu_max), and ``holds``. No
        parameters."""
    def to_toml(self) -> str:
        """The world as TOML text; ``World.from_str`` reads it back to the same world. No
        parameters."""
    @property
    def name(self) -> str:
        """The world's name (``"unnamed"`` when it has none)."""
    @property
    def dim(self) -> int:
        """2 or 3."""
    @property
    def center(self) -> npt.NDArray[np.float64]:
        """The workspace's centre, (dim,), world units."""
    @property
    def radius(self) -> float:
        """The workspace's radius, world units."""
    @property
    def target(self) -> npt.NDArray[np.float64]:
        """The target x*, (dim,), world units."""
    @property
    def obstacles(self) -> List[Dict[str, Any]]:
        """Each obstacle as ``center`` (dim,), ``A`` (dim, dim), ``r``, with beta_i(x) =
        1/2 (x - c)^T A (x - c) - 1/2 r^2, whatever form it was given in."""
    @property
    def run(self) -> Dict[str, Any]:
        """The ``[run]`` table's defaults (unset keys absent)."""

class BasinMap:
    """A basin-of-attraction map, made by :func:`basin`: where the flow from every pixel
    centre ends. The arrays are ``navfield basin --npy``'s, byte for byte; row 0 is the top
    of the picture (the largest v)."""

    labels: npt.NDArray[np.uint8]
    """Outcome codes, (H, W); names in OUTCOMES."""
    attractor: npt.NDArray[np.int32]
    """0 the target, 1.. spurious attractors, -1 none; (H, W)."""
    steps: npt.NDArray[np.uint32]
    """Steps each pixel's flow ran (0 where a refined map inherited it); (H, W)."""
    final: npt.NDArray[np.float32]
    """End points, world units, (H, W, dim)."""
    computed: npt.NDArray[np.uint8]
    """1 where the pixel's flow ran (0 where a refined map inherited it); (H, W)."""
    obstacle: npt.NDArray[np.uint32]
    """The obstacle entered, 4294967295 for none; (H, W)."""
    @property
    def attractors(self) -> List[Dict[str, Any]]:
        """The spurious attractors, largest basin first: ``id`` (as in ``attractor``),
        ``position`` (dim floats, world units), ``pixels`` and ``fraction`` (of the free
        pixels)."""
    @property
    def fractions(self) -> Dict[str, float]:
        """Each outcome's share of the free pixels, by name (``invalid-start`` is always 0)."""
    @property
    def extent(self) -> Tuple[float, float, float, float]:
        """(umin, umax, vmin, vmax) of the pixels' edges, world units, for
        ``imshow(map.labels, extent=map.extent)`` (origin "upper")."""
    @property
    def shape(self) -> Tuple[int, int]:
        """(H, W), pixels."""
    @property
    def backend(self) -> str:
        """The backend that ran the flows, e.g. ``"cpu, f64 lanes x4, avx2 (2 threads)"``."""
    @property
    def wall_seconds(self) -> float:
        """Seconds the map took."""
    def summary(self) -> Dict[str, Any]:
        """The JSON summary ``navfield basin --json`` writes (grid, parameters, fractions,
        attractors, timing), without the command. No parameters."""
    def save(
        self,
        path: Union[str, PathLike[str]],
        *,
        width: Optional[str] = None,
        font_pt: Optional[float] = None,
        svg_text: Literal["text", "paths"] = "text",
        scale_from: Optional[Union[str, PathLike[str]]] = None,
        steps_range: Optional[Tuple[float, float]] = None,
    ) -> None:
        """Writes the picture ``navfield basin --out`` draws to ``path`` (no default): .png,
        .svg or .pdf by the extension, with the summary as its provenance; written to a
        temporary file and renamed, so a failure leaves no half-written file. The printed
        size is ``basin``'s flags: ``width`` a length with its unit (``"3.5in"``, ``"8.9cm"``,
        ``"89mm"``, ``"252pt"``; default 3.5in, a column), ``font_pt`` the text's size at
        that width (7 to 72, default 8), ``svg_text`` ``"paths"`` for glyphs as paths.
        The target's basin is shaded over ``steps_range`` (``(lo, hi)`` in steps, both above
        0), or the ``steps_range`` another map's summary recorded (``scale_from``, a JSON
        file ``basin --json`` or :meth:`summary` wrote), else its own 1st to 99th percentile
        of computed steps; the summary saved with it records the range used. Raises
        ``ValueError`` for a size out of range or a bad range, and ``OSError`` for an
        unreadable ``scale_from``."""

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
    """The basin map ``navfield basin`` computes with the same flags, as a :class:`BasinMap`.

    - ``world``: the :class:`World`. No default.
    - ``field``, ``k``, ``outer_barrier``, ``eta``, ``eps``, ``max_steps``, ``tol``,
      ``stall``: the flow keywords (module docstring): default the world's ``[run]``, else
      no default field or k (``ValueError``), eta 0.01, eps 1e-4, 50 000 steps, tol = eta, stall
      detection on.
    - ``res``: N or (W, H) pixels, 1 to 8192 a side. Default None: 256 x 256.
    - ``box``: (umin, umax, vmin, vmax) in world units. Default None: the workspace's
      bounding square, widened about its centre to square pixels.
    - ``slice``: 3-D only, the plane "ab@x,y,z" (two axes and a point, e.g. "xz@0,0,0").
      Default None: the x-y plane through the target.
    - ``refine``: ``--refine`` with its default spacing (8) and margin (1). Default False.
    - ``stop_at_equilibria``: ``--stop-at-equilibria``: end an agent stalled once its stall
      detector's wait has begun within min(tol, 4 eta) of a stable spurious equilibrium
      located first (the same outcomes, fewer steps; True with ``stall=False`` raises
      ValueError). Default None: with ``refine`` and stall detection only.
    - ``backend``, ``precision``: default ``NAVFIELD_BACKEND`` else "auto", and f32 on the GPU.
    - ``progress``: counts pixels. Default None.

    Raises ``ValueError`` (the command line's message) for bad input, ``GpuError`` when the
    GPU fails, ``KeyboardInterrupt`` on Ctrl-C."""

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
    """The flow from each start, as ``navfield simulate`` runs it with the same flags.

    - ``world``: the :class:`World`. No default.
    - ``starts``: an (N, dim) array of start positions, world units. No default.
    - the flow keywords, ``backend`` and ``precision``: as for :func:`basin` (module
      docstring): default the world's ``[run]``, else no default field or k (``ValueError``),
      eta 0.01, eps 1e-4, 50 000 steps, tol = eta, stall detection on.
    - ``trajectories``: also return each agent's path. Default False.
    - ``every``: with ``trajectories``, keep every ``every``-th step (>= 1; the start and the
      end always). Default 10.
    - ``progress``: counts agents. Default None.

    Returns, in the order of ``starts``: ``outcome`` (uint8 codes, (N,); names in OUTCOMES),
    ``steps`` (uint32), ``obstacle`` (int32, -1 none), ``final`` (float64, (N, dim)); with
    ``trajectories``, ``paths`` (list of (T, dim) float64) and ``path_steps`` (list of (T,)
    uint32)."""

def eval(
    world: World,
    points: Points,
    *,
    field: Optional[FieldName] = None,
    k: Optional[float] = None,
    outer_barrier: Optional[bool] = None,
    jacobian: bool = False,
) -> Tuple[List[str], npt.NDArray[np.float64]]:
    """The field at each row of ``points``: the column names and the float64 (N,
    len(columns)) table ``navfield eval --points P.npy --out V.npy`` writes (f64, on the CPU).

    - ``world``: the :class:`World`. No default.
    - ``points``: an (N, dim) array of positions, world units. No default.
    - ``field``, ``k``, ``outer_barrier``: the flow keywords (module docstring): default the
      world's ``[run]``, else no default field or k (``ValueError``).
    - ``jacobian``: also the ``jg_*`` and ``jh_*`` columns (``--jacobian``). Default False.

    ``navfield.eval`` wraps the result in an ``Evaluation``."""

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
    """Every equilibrium of the field in the free space, as ``navfield equilibria --json``
    reports them, without the provenance: ``equilibria`` (each with ``position``,
    ``target``, ``type``, ``unstable``, the eigenvalues of grad g and grad h as [re, im]
    pairs, ``log_p``, ``residual_h``), ``counts``, ``poincare_hopf``, ``search``, ``grid``,
    ``basin_res``, ``basin_clusters``.

    - ``world``: the :class:`World`. No default.
    - the flow keywords (module docstring): default the world's ``[run]``, else no default
      field or k (``ValueError``), eta 0.01, eps 1e-4, 50 000 steps, tol = eta, stall on; the flow
      ones apply to the seed basin map.
    - ``grid``: seed points per side. Default None: 48 in 2-D, 16 in 3-D.
    - ``basin_res``: the resolution (pixels a side) of the basin map whose stall clusters are
      also seeds; 0 for none. Default 64.
    - ``backend``, ``precision``: for that basin map; default ``NAVFIELD_BACKEND`` else
      "auto", and f32 on the GPU."""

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
    """Follows the equilibria over increasing values of k, as ``navfield continue --json``
    reports them, without the provenance: ``ks``, ``branches`` (id, target, born, died,
    points with k, position, type, unstable, basin_fraction), ``critical_k``,
    ``spurious_windows`` (the intervals of k with a spurious stable equilibrium, as [lo, hi]
    pairs), ``spurious_rises`` (the k where their count rises) and, with ``res``, the
    boundary fractions.

    - ``world``: the :class:`World`. No default.
    - ``ks``: the values of k, increasing: a sequence, or the range "A..B:STEP" (e.g.
      "1..100:1"). No default.
    - ``field``, ``outer_barrier``: as for :func:`basin`: default the world's ``[run]``, else
      no default field (``ValueError``), with the outer barrier on for the navigation field only.
    - ``res``: a basin map of res x res pixels at each k, for the basin fractions. Default
      None: no maps.
    - ``eta``, ``eps``, ``max_steps``, ``tol``, ``stall``, ``backend``, ``precision``: for
      those maps; default the world's ``[run]``, else eta 0.01, eps 1e-4, 50 000 steps,
      tol = eta, stall on, ``NAVFIELD_BACKEND`` else "auto", f32 on the GPU.
    - ``progress``: counts values of k. Default None."""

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
) -> Dict[str, Dict[str, Any]]:
    """The raw sweep behind ``navfield.sweep`` (same keywords and defaults: ``m`` "2..7",
    ``k`` (20, 40, 60), ``trials`` 100, ``fields`` all three, ``seed`` 1, ``eta`` 0.01 (world
    units), ``eps`` 1e-4, ``max_steps`` 50 000, ``tol`` None (each eta, world units),
    ``stall`` True, ``shard`` None (the whole sweep), ``backend`` None (``NAVFIELD_BACKEND``,
    else "auto"), ``precision`` None (f32 on the GPU), ``progress`` None, counting (m, trial)
    units).

    Returns {"trials": the columns of trials.csv, "summary": the columns of summary.csv,
    "manifest": the manifest ``navfield sweep`` writes beside trials.csv, as a dict, with no
    ``command`` and ``sha256`` None}."""

def merge_sweeps(
    parts: Sequence[Tuple[Dict[str, Any], Dict[str, Any]]],
) -> Dict[str, Dict[str, Any]]:
    """Joins shards by ``navfield merge``'s rules and messages (the parts named ``part 0``,
    ``part 1``, ... where the command line names files).

    - ``parts``: ``(trials, manifest)`` pairs, each of a ``sweep`` result, every shard of one
      sweep exactly once, in any order. No default.

    Returns a dict like ``sweep``'s: the trials in canonical order (m, trial, field, k, eta),
    the summary recomputed, and the merged manifest (no shard; ``merged_from`` names the
    parts). Raises ``ValueError`` for anything but a complete, consistent set."""
