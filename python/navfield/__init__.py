"""navfield: navigation vector fields for many point agents, from Python.

The Rimon-Koditschek navigation field and the curvature-corrected field of Kumar, Paternain
and Ribeiro among ellipsoidal obstacles, on navfield's Rust core (the same code as the
``navfield`` command line): basin maps, flows, field values, equilibria and the paper's Monte
Carlo sweeps, returned as numpy arrays.

>>> import navfield
>>> world = navfield.World.from_toml("worlds/eight.toml")
>>> m = navfield.basin(world, field="navigation", k=15, res=256)
>>> m.labels.shape, m.fractions["converged"]

Long calls release the GIL and stop with ``KeyboardInterrupt`` on Ctrl-C. Bad input raises
``ValueError`` with the command line's message, a GPU failure ``navfield.GpuError``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _native
from ._native import (
    OUTCOMES,
    BasinMap,
    GpuError,
    World,
    __version__,
    basin,
    continuation,
    equilibria,
    simulate,
)

__all__ = [
    "OUTCOMES",
    "BasinMap",
    "Evaluation",
    "GpuError",
    "SweepResult",
    "World",
    "__version__",
    "basin",
    "continuation",
    "equilibria",
    "eval",
    "merge_sweeps",
    "simulate",
    "sweep",
]


class Evaluation:
    """The field at N points: the table ``navfield eval`` writes, with named views.

    Made by :func:`eval`; not usually constructed by hand.

    Parameters:
        columns: the column names, in the order of ``navfield eval --out V.npy.json``'s
            ``columns`` (``free``, ``g_x``, ..., ``log_phi``, and with ``jacobian=True`` the
            ``jg_*`` and ``jh_*`` columns). No default.
        table: the float64 (N, len(columns)) array of ``navfield eval --out V.npy``, one row
            per point. No default.
        dim: the world's dimension, 2 or 3. No default.

    ``ev["log_p"]`` is one column (``KeyError`` for an unknown name); ``len(ev)`` is N.
    Lengths are in the world's units; outside the free space every value but ``free`` is
    NaN.
    """

    def __init__(self, columns: List[str], table: np.ndarray, dim: int) -> None:
        self.columns = list(columns)
        self.table = table
        self.dim = dim

    def __getitem__(self, name: str) -> np.ndarray:
        """The column ``name`` (a name of ``columns``), shape (N,)."""
        try:
            return self.table[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(name) from None

    def _vector(self, prefix: str) -> np.ndarray:
        axes = "xyz"[: self.dim]
        return np.stack([self[f"{prefix}_{a}"] for a in axes], axis=1)

    def _matrix(self, prefix: str) -> np.ndarray:
        axes = "xyz"[: self.dim]
        if f"{prefix}_xx" not in self.columns:
            raise AttributeError(f"{prefix}: evaluate with jacobian=True")
        rows = [np.stack([self[f"{prefix}_{a}{b}"] for b in axes], axis=1) for a in axes]
        return np.stack(rows, axis=1)

    @property
    def free(self) -> np.ndarray:
        """True where the point lies in the free space; bool, (N,)."""
        return self["free"] == 1.0

    @property
    def g(self) -> np.ndarray:
        """The field g = P h at each point; float64, (N, dim)."""
        return self._vector("g")

    @property
    def h(self) -> np.ndarray:
        """The factored field h (g = P h); float64, (N, dim)."""
        return self._vector("h")

    @property
    def direction(self) -> np.ndarray:
        """g / |g|, the unit direction of the flow's step; float64, (N, dim)."""
        return self._vector("dir")

    @property
    def log_p(self) -> np.ndarray:
        """ln P, P the product of the obstacle functions; float64, (N,)."""
        return self["log_p"]

    @property
    def log10_norm_g(self) -> np.ndarray:
        """log10 |g|; float64, (N,)."""
        return self["log10_norm_g"]

    @property
    def log_phi(self) -> np.ndarray:
        """ln phi_k, the navigation function (NaN for the corrected field, which has no
        potential); float64, (N,)."""
        return self["log_phi"]

    @property
    def jacobian_g(self) -> np.ndarray:
        """The Jacobian of g, ``[:, a, b]`` = d g_a / d x_b; float64, (N, dim, dim). Raises
        ``AttributeError`` unless evaluated with ``jacobian=True``."""
        return self._matrix("jg")

    @property
    def jacobian_h(self) -> np.ndarray:
        """The Jacobian of h, ``[:, a, b]`` = d h_a / d x_b; float64, (N, dim, dim). Raises
        ``AttributeError`` unless evaluated with ``jacobian=True``."""
        return self._matrix("jh")

    def __len__(self) -> int:
        return self.table.shape[0]

    def __repr__(self) -> str:
        return f"Evaluation({len(self)} points, columns {', '.join(self.columns)})"


def eval(
    world: World,
    points: Any,
    *,
    field: Optional[str] = None,
    k: Optional[float] = None,
    outer_barrier: Optional[bool] = None,
    jacobian: bool = False,
) -> Evaluation:
    """The field at each row of ``points``, as ``navfield eval --points P.npy --out V.npy``
    computes it (f64, on the CPU).

    Parameters:
        world: the :class:`World`. No default.
        points: an (N, dim) array (or nested sequence) of positions, in the world's units.
            No default.
        field: "navigation" or "corrected". Default None: the world's ``[run]`` field, else
            "corrected" (the command line asks for ``--field`` then).
        k: the navigation function's exponent (dimensionless, > 0). Default None: the world's
            ``[run]`` k; without one, ``ValueError`` ("no k: pass --k K").
        outer_barrier: include the workspace's outer barrier. Default None: the world's
            ``[run]`` value, else on for the navigation field and off for the corrected one.
        jacobian: also compute the Jacobians of g and h (``--jacobian``). Default False.

    Returns an :class:`Evaluation`. Raises ``ValueError`` (the command line's message) for
    bad input, such as points of the wrong dimension, a row with NaN or an infinity (as in
    a points file), or an array of bools, complex numbers or strings; ``TypeError`` for a
    ``k`` that is not a real number (a bool, a complex).
    """
    columns, table = _native.eval(
        world, points, field=field, k=k, outer_barrier=outer_barrier, jacobian=jacobian
    )
    return Evaluation(columns, table, world.dim)


def _parameters(manifest: Dict[str, Any]) -> Dict[str, Any]:
    return dict(
        m=list(manifest["m"]),
        k=list(manifest["k"]),
        trials=manifest["trials"],
        fields=list(manifest["fields"]),
        seed=manifest["seed"],
        eta=list(manifest["eta"]),
        eps=manifest["eps"],
        max_steps=manifest["max_steps"],
        tol=manifest["tol"],
        stall=manifest["stall_detection"],
    )


@dataclass(eq=False)
class SweepResult:
    """A sweep's rows and statistics, with the manifest that says what made them.

    Made by :func:`sweep` and :func:`merge_sweeps`; pickles (to send between Dask workers).

    Parameters:
        trials: the columns of ``trials.csv`` as arrays, in its row order (m, trial, field,
            k, eta): ``m`` (uint32), ``k`` (float64), ``field`` (str), ``trial`` (uint32),
            ``outcome`` (str, a name of ``navfield.OUTCOMES``), ``steps`` (uint32),
            ``obstacle`` (int32, -1 for none), ``start_x``, ``start_y``, ``target_x``,
            ``target_y`` (float64, world units), ``lambda`` (float64), ``end`` (str: for a
            ``stalled`` or ``step-limit`` trial the equilibrium its end point is attributed
            to, "stable node", "stable focus", "saddle" (or another type that is not stable),
            "target", or "none" for near no equilibrium; "" for other outcomes), ``end_x``,
            ``end_y`` (float64, world units, that equilibrium's position; NaN without one)
            and ``eta`` (float64, world units; a column of ``trials.csv`` only when the sweep
            has several). No default.
        summary: the columns of ``summary.csv`` (m, k, eta, field, trials, converged,
            success_ratio, ci_low, ci_high (Wilson 95%), then each failure's share, as
            fractions in [0, 1], then the trapped trials (stalled and step-limit) counted by
            end: trapped_node, trapped_focus, trapped_saddle, trapped_none, trapped_target
            (uint64)), unrounded. No default.
        manifest: the manifest ``navfield sweep`` writes beside ``trials.csv`` (``OUT.json``),
            as a dict: navfield's version, the seed, the plan (``m``, ``trials``, ``fields``,
            ``k``, ``eta``), the flow parameters (``eps``, ``max_steps``, ``tol``,
            ``stall_detection``), the ``backend``, the ``shard`` (``{"index", "count"}`` or
            None), ``units`` and ``rows``; with no ``command`` and ``sha256`` None (no command
            line, no file). A merged result's lists the parts in ``merged_from``. No default.

    Derived: ``shard`` and ``parameters``; ``len(result)`` is the number of rows. Results
    compare by identity (their arrays have no single truth value).
    """

    trials: Dict[str, np.ndarray]
    summary: Dict[str, np.ndarray]
    manifest: Dict[str, Any]

    @property
    def shard(self) -> Optional[Tuple[int, int]]:
        """The ``(i, n)`` this result holds, or None for the whole sweep."""
        s = self.manifest.get("shard")
        return None if s is None else (s["index"], s["count"])

    @property
    def parameters(self) -> Dict[str, Any]:
        """The sweep's parameters, from the manifest, as :func:`sweep` takes them: ``m``,
        ``k``, ``trials``, ``fields`` (lists in the plan's order), ``seed``, ``eta``, ``eps``,
        ``max_steps``, ``tol`` (None: each eta) and ``stall``."""
        return _parameters(self.manifest)

    def __len__(self) -> int:
        return len(self.trials["m"])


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
    shard: Any = None,
    backend: Optional[str] = None,
    precision: Optional[str] = None,
    progress: Any = None,
) -> SweepResult:
    """The paper's Monte Carlo study, as ``navfield sweep`` runs it with the same flags: for
    every m and trial the paper's random world ``World.random(m, seed, trial)`` with its start,
    run with every field, k and eta. Runs with the GIL released; Ctrl-C raises
    ``KeyboardInterrupt``.

    Parameters (keyword-only; each is the flag of the same name; a sequence of values is
    read as the command line reads ``--k 20,40``: sorted, without repeats, at most 100 000):
        m: obstacle counts: a number, a sequence (numpy arrays too) or the command line's
            list or range (``"2,4"``, ``"2..7"``). Default None: ``"2..7"``.
        k: values of k (dimensionless, > 0), in the same forms (``"10..200:10"``). Default
            None: ``(20, 40, 60)``.
        trials: worlds per m: trials 0 .. trials - 1. Default 100.
        fields: names from "navigation", "corrected" and "corrected+outer" (the corrected
            field with the outer barrier), as a sequence or a comma-separated string. Default
            None: all three.
        seed: the generator's seed. Default 1.
        eta: step sizes (world units), in the forms of ``k``. Default None: 0.01.
        eps: the normalization constant of the step x <- x + eta g / (|g| + eps). Default
            1e-4.
        max_steps: each flow's step budget. Default 50 000.
        tol: the success radius around the target (world units). Default None: each eta.
        stall: stall detection (``stall=False`` is ``--no-stall``). Default True.
        shard: ``(i, n)`` or ``"i/n"``: every n-th (m, trial) from the i-th
            (``--shard i/n``); :func:`merge_sweeps` joins all n into the unsharded result.
            Default None: the whole sweep.
        backend: "auto", "cpu" or "gpu". Default None: ``NAVFIELD_BACKEND``, else "auto".
        precision: "f32" or "f64", the GPU's arithmetic (``--precision``). Default None: f32
            on the GPU (the CPU is always f64).
        progress: True for a tqdm bar, or a callable ``progress(done, total)`` counting
            (m, trial) units. Default None: no progress.

    Returns a :class:`SweepResult`. Raises ``ValueError`` with the command line's message for
    bad values, ``navfield.GpuError`` when the GPU fails.
    """
    out = _native.sweep(
        m=m, k=k, trials=trials, fields=fields, seed=seed, eta=eta, eps=eps,
        max_steps=max_steps, tol=tol, stall=stall, shard=shard, backend=backend,
        precision=precision, progress=progress,
    )
    return SweepResult(out["trials"], out["summary"], out["manifest"])


def merge_sweeps(parts: Sequence[SweepResult]) -> SweepResult:
    """Joins the shards of one sweep into the result one unsharded run gives: the same rows
    in the same order, the summary recomputed, as ``navfield merge`` joins their files.

    Parameters:
        parts: the :class:`SweepResult` of every shard ``(0, n)`` .. ``(n - 1, n)`` of one
            sweep, each exactly once, in any order (or one whole sweep alone). No default.

    Returns a :class:`SweepResult` with no shard; its manifest's ``merged_from`` names the
    parts ``part 0``, ``part 1``, ... in the order given. Raises ``ValueError`` with the
    message of ``navfield merge`` (the same rules, in the library; the parts named ``part 0``,
    ``part 1``, ... where the command line names files) for parts of different sweeps (any
    parameter, the backend or the shard count differs), a missing or repeated shard, a whole
    sweep among shards, or a part that does not hold exactly its shard's rows (or as many
    as its manifest's ``rows`` says); ``TypeError`` for parts that are not
    :class:`SweepResult` s.
    """
    if isinstance(parts, (SweepResult, str, bytes)) or not hasattr(parts, "__iter__"):
        raise TypeError(f"merge_sweeps takes a sequence of SweepResults, found {type(parts).__name__}")
    given = list(parts)
    for i, p in enumerate(given):
        if not isinstance(p, SweepResult):
            raise TypeError(f"part {i}: expected a SweepResult, found {type(p).__name__}")
    out = _native.merge_sweeps([(p.trials, p.manifest) for p in given])
    return SweepResult(out["trials"], out["summary"], out["manifest"])
