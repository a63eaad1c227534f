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

from dataclasses import dataclass, field as _field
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

    ``table`` is the float64 (N, len(columns)) array of ``navfield eval --out V.npy`` and
    ``columns`` its column names; ``ev["log_p"]`` is one column. Views: ``free`` (bool, (N,)),
    ``g``, ``h`` and ``direction`` ((N, dim): the field g = P h, the factored field h, g/|g|),
    ``log_p`` (ln P), ``log10_norm_g``, ``log_phi`` (ln phi_k; NaN for the corrected field) and,
    when evaluated with ``jacobian=True``, ``jacobian_g`` and ``jacobian_h`` ((N, dim, dim),
    ``[:, a, b]`` = d g_a / d x_b). Outside the free space every value but ``free`` is NaN.
    """

    def __init__(self, columns: List[str], table: np.ndarray, dim: int) -> None:
        self.columns = list(columns)
        self.table = table
        self.dim = dim

    def __getitem__(self, name: str) -> np.ndarray:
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
        return self["free"] == 1.0

    @property
    def g(self) -> np.ndarray:
        return self._vector("g")

    @property
    def h(self) -> np.ndarray:
        return self._vector("h")

    @property
    def direction(self) -> np.ndarray:
        return self._vector("dir")

    @property
    def log_p(self) -> np.ndarray:
        return self["log_p"]

    @property
    def log10_norm_g(self) -> np.ndarray:
        return self["log10_norm_g"]

    @property
    def log_phi(self) -> np.ndarray:
        return self["log_phi"]

    @property
    def jacobian_g(self) -> np.ndarray:
        return self._matrix("jg")

    @property
    def jacobian_h(self) -> np.ndarray:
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
    """The field at each row of ``points`` (an (N, dim) array) as ``navfield eval`` computes
    it: an :class:`Evaluation`. ``field``, ``k`` and ``outer_barrier`` default to the world's
    ``[run]`` table (else the corrected field; its outer barrier off, the navigation field's on).
    """
    columns, table = _native.eval(
        world, points, field=field, k=k, outer_barrier=outer_barrier, jacobian=jacobian
    )
    return Evaluation(columns, table, world.dim)


@dataclass
class SweepResult:
    """A sweep's rows and statistics.

    ``trials``: the columns of ``trials.csv`` as arrays, in its row order (m, trial, field, k,
    eta): ``m`` (uint32), ``k`` (float64), ``field`` (str), ``trial`` (uint32), ``outcome``
    (str, a name of ``navfield.OUTCOMES``), ``steps`` (uint32), ``obstacle`` (int32, -1 for
    none), ``start_x``, ``start_y``, ``target_x``, ``target_y``, ``lambda`` (float64) and
    ``eta`` (float64; a column of ``trials.csv`` only when the sweep has several).
    ``summary``: the columns of ``summary.csv`` (m, k, eta, field, trials, converged,
    success_ratio, ci_low, ci_high (Wilson 95%), then each failure's share), unrounded.
    ``shard``: the ``(i, n)`` this result holds, or None for the whole sweep.
    """

    trials: Dict[str, np.ndarray]
    summary: Dict[str, np.ndarray]
    shard: Optional[Tuple[int, int]] = None
    parameters: Dict[str, Any] = _field(default_factory=dict)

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
    """The paper's Monte Carlo study, as ``navfield sweep`` runs it with the same flags.

    ``m`` (default ``"2..7"``), ``k`` (default ``(20, 40, 60)``) and ``eta`` (default 0.01)
    each take a number, a sequence or the command line's form (``"2..7"``, ``"10..200:10"``);
    ``fields`` (default all three) names from "navigation", "corrected" and
    "corrected+outer"; ``trials`` worlds per m, each the paper's random world
    ``World.random(m, seed, trial)`` with its start. ``shard=(i, n)`` runs every n-th
    (m, trial) from the i-th (``--shard i/n``); :func:`merge_sweeps` joins all n into the
    unsharded result. ``backend``: "auto", "cpu" or "gpu"; ``precision``: "f32" or "f64" for
    the GPU's flows (``--precision``); ``progress``: True for a tqdm bar,
    or ``progress(done, total)`` in worlds.
    """
    parameters = dict(
        m=m, k=k, trials=trials, fields=fields, seed=seed, eta=eta, eps=eps,
        max_steps=max_steps, tol=tol, stall=stall,
    )
    out = _native.sweep(
        backend=backend, precision=precision, progress=progress, shard=shard, **parameters
    )
    if isinstance(shard, str):
        i, n = (int(v) for v in shard.split("/"))
        shard = (i, n)
    return SweepResult(
        out["trials"], out["summary"], tuple(shard) if shard is not None else None, parameters
    )


def merge_sweeps(parts: Sequence[SweepResult]) -> SweepResult:
    """Joins the shards ``(0, n)`` .. ``(n - 1, n)`` of one sweep (in any order) into the
    result one unsharded run gives: the same rows in the same order, the summary recomputed.
    Raises ``ValueError`` for shards of different sweeps, a missing or repeated shard.
    """
    parts = list(parts)
    if not parts:
        raise ValueError("merge_sweeps needs at least one part")
    first = parts[0].parameters
    for p in parts[1:]:
        if p.parameters != first:
            raise ValueError(
                f"the parts are of different sweeps: {p.parameters} and {first}"
            )
    shards = sorted(p.shard for p in parts if p.shard is not None)
    if shards:
        n = shards[0][1]
        if len(shards) != len(parts) or shards != [(i, n) for i in range(n)]:
            raise ValueError(
                f"merge_sweeps needs each of the shards 0/{n} .. {n - 1}/{n} once, found {shards}"
            )
    elif len(parts) > 1:
        raise ValueError("merge_sweeps joins shards: these parts are whole sweeps")
    out = _native.merge_trials([p.trials for p in parts])
    return SweepResult(out["trials"], out["summary"], None, dict(first))
