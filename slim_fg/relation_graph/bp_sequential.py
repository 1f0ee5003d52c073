"""Sequential loopy BP schedules on a :class:`CompiledFactorGraph`, run by compiled sweeps.

Input: a compiled factor graph, a factor order (``"colour"`` or ``"file"``) and the BP settings.
Output: the final flat log-messages (the layout of :mod:`slim_fg.relation_graph.loopy_bp`),
variable beliefs, iterations, last change and the per-sweep changes.

Orders (``docs/bp_engine.md``, "Schedules"):

``colour``  unary factors first, then the other factors greedily coloured in file order (no two
            factors of a colour share a variable) and visited colour by colour: the ``sequential``
            schedule. Updating factors one by one inside a colour equals updating them at once.
``file``    every factor in file order, all its messages at once: libDAI's ``SEQFIX`` (libDAI
            updates factor->variable messages edge by edge in that order; the messages of one
            factor do not depend on each other, so this is the same sequence of states).

:class:`SweepPlan` flattens the graph into CSR-like arrays once per call (vectorised numpy; the
colouring is a numba loop), and :func:`run_plan` runs the kernel of
:mod:`slim_fg.relation_graph.bp_kernels`. numba is imported on the first call, not at import.
"""

from __future__ import annotations

import contextlib
import functools
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from slim_fg.relation_graph.compiled import CompiledFactorGraph

__all__ = ["Order", "SweepPlan", "message_bases", "plan_log_z", "run_plan", "sweep_plan"]

Order = Literal["colour", "file"]


@functools.lru_cache(maxsize=1)
def _kernels() -> Any:
    """The numba kernel module, imported on first use (numba's import costs ~0.2 s), with every
    kernel compiled or loaded from numba's on-disk cache once, under a file lock: processes that
    start together (pytest-xdist workers) would otherwise compile and write the same cache files
    at once, which numba does not guard (numba issue 4807)."""
    with _cache_lock():
        from slim_fg.relation_graph import bp_kernels

        kernels: Any = bp_kernels
        tiny = CompiledFactorGraph.from_arrays(("a", "b"), [2, 2], [[0], [0, 1]],
                                               [np.ones(2), np.ones((2, 2))])
        plan = sweep_plan(tiny, "file")  # no kernel call for file order
        kernels.greedy_colours(plan.ptr, plan.edge_var, np.arange(2), 2, 1)
        _, _, _, _, msg = _run(kernels, plan, 0.0, 1e-9, 2)
        kernels.bethe_log_z(msg, *plan.kernel_args(), plan.tab_log_scale, *plan.scratch())
    return kernels


def _cache_lock() -> contextlib.AbstractContextManager[object]:
    """An exclusive lock on a file in the temp folder (POSIX; elsewhere no lock)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        return contextlib.nullcontext()

    @contextlib.contextmanager
    def locked() -> Iterator[None]:
        path = Path(tempfile.gettempdir()) / "slim_fg_bp_kernels.lock"
        with open(path, "a") as handle:
            fcntl.flock(handle, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(handle, fcntl.LOCK_UN)

    return locked()


def message_bases(graph: CompiledFactorGraph) -> tuple[list[list[int]], int]:
    """Flat log-message layout: per group and scope position, the offset of its ``(F, card)``
    block; and the total length. Groups in order, positions in order."""
    bases: list[list[int]] = []
    pos = 0
    for g in graph.groups:
        row = []
        for k in range(g.arity):
            row.append(pos)
            pos += g.n_factors * g.shape[k]
        bases.append(row)
    return bases, pos


@dataclass(frozen=True)
class SweepPlan:
    """A factor graph as kernel arrays, factors in update order (F factors, E edges).

    Attributes
    ----------
    var_off : (V + 1,) int64
        First state of each variable in the flat state vector.
    ptr : (F + 1,) int64
        Edges of factor ``f`` are ``ptr[f]:ptr[f + 1]``, in scope order.
    edge_var, edge_msg : (E,) int64
        Variable of each edge and offset of its message in the flat message array.
    fac_tab : (F,) int64
        Offset of each factor's C-order table in ``tab`` (shared tables are stored once).
    tab : (sum of table sizes,) float64
        Tables, each scaled to maximum 1 (messages are normalised, so the scale is free).
    constant : (F,) bool
        Unary factors, whose messages do not depend on the others.
    tab_log_scale : (F,) float64
        Log of the factor each table was divided by (for the Bethe log Z of the tables as given).
    n_classes : int
        Colour classes per sweep (unary class included) for ``colour``; factors for ``file``.
    n_msg : int
        Length of the flat message array.
    max_card, max_arity, max_size : int
        Largest cardinality, arity and table size (kernel scratch sizes).
    """

    var_off: NDArray[np.int64]
    ptr: NDArray[np.int64]
    edge_var: NDArray[np.int64]
    edge_msg: NDArray[np.int64]
    fac_tab: NDArray[np.int64]
    tab: NDArray[np.float64]
    constant: NDArray[np.bool_]
    tab_log_scale: NDArray[np.float64]
    n_classes: int
    n_msg: int
    max_card: int
    max_arity: int
    max_size: int

    def kernel_args(self) -> tuple[object, ...]:
        """The graph arrays as the kernels take them (after the messages come the settings)."""
        return (self.var_off, self.ptr, self.edge_var, self.edge_msg, self.fac_tab, self.tab)

    def scratch(self) -> tuple[int, int, int]:
        return self.max_card, self.max_arity, self.max_size


def sweep_plan(graph: CompiledFactorGraph, order: Order) -> SweepPlan:
    """Flatten ``graph`` into a :class:`SweepPlan` whose factors follow ``order``."""
    bases, n_msg = message_bases(graph)
    ar_l, ids_l, tab_l, evar_l, emsg_l, tabs, scale_l = [], [], [], [], [], [], []
    t_pos = 0
    for g, base in zip(graph.groups, bases):
        n, r = g.n_factors, g.arity
        size = int(np.prod(g.shape))
        t = g.tables.reshape(g.tables.shape[0], size).astype(np.float64)
        scale = np.maximum(t.max(1), 1e-300)
        tabs.append((t / scale[:, None]).reshape(-1))
        scale_l.append(np.broadcast_to(np.log(scale), (n,)))
        step = 0 if g.tables.shape[0] == 1 else size
        tab_l.append(t_pos + step * np.arange(n))
        t_pos += t.size
        ar_l.append(np.full(n, r))
        ids_l.append(g.factor_ids)
        evar_l.append(g.scopes.reshape(-1))
        emsg = np.array(base)[None, :] + np.arange(n)[:, None] * np.array(g.shape)[None, :]
        emsg_l.append(emsg.reshape(-1))
    if not ar_l:
        z = np.zeros(0, np.int64)
        return SweepPlan(graph.state_offsets, np.zeros(1, np.int64), z, z, z, np.zeros(0),
                         np.zeros(0, bool), np.zeros(0), 0, n_msg, 1, 1, 1)
    arity = np.concatenate(ar_l).astype(np.int64)
    ids = np.concatenate(ids_l)
    fac_tab = np.concatenate(tab_l).astype(np.int64)
    edge_var = np.concatenate(evar_l).astype(np.int64)
    edge_msg = np.concatenate(emsg_l).astype(np.int64)
    start = np.zeros(arity.size + 1, np.int64)
    np.cumsum(arity, out=start[1:])
    by_file = np.argsort(ids, kind="stable")
    if order == "file":
        perm = by_file
        n_classes = int(arity.size)
    else:
        rest = by_file[arity[by_file] > 1]
        colour = _kernels().greedy_colours(start, edge_var, rest, graph.n_variables, 1)
        colour[arity == 1] = 0
        perm = np.lexsort((ids, colour))  # colour by colour, file order inside a colour
        n_classes = int(np.unique(colour).size)
    ar = arity[perm]
    ptr = np.zeros(ar.size + 1, np.int64)
    np.cumsum(ar, out=ptr[1:])
    edges = np.repeat(start[perm] - ptr[:-1], ar) + np.arange(int(ptr[-1]))
    cards = graph.cardinalities
    sizes = [int(np.prod(g.shape)) for g in graph.groups]
    return SweepPlan(graph.state_offsets, ptr, edge_var[edges], edge_msg[edges], fac_tab[perm],
                     np.concatenate(tabs), ar == 1, np.concatenate(scale_l)[perm], n_classes,
                     n_msg, int(cards.max()) if cards.size else 1, int(ar.max()), max(sizes))


def run_plan(
    plan: SweepPlan, damping: float, tol: float, max_iter: int
) -> tuple[NDArray[np.float64], int, float, list[float], NDArray[np.float64]]:
    """Sweeps from uniform messages until libDAI's stopping rule or ``max_iter``.

    Returns flat beliefs ``(n_states,)``, iterations, last change, per-sweep changes and the flat
    log-messages ``(n_msg,)``.
    """
    return _run(_kernels(), plan, damping, tol, max_iter)


def _run(
    kernels: Any, plan: SweepPlan, damping: float, tol: float, max_iter: int
) -> tuple[NDArray[np.float64], int, float, list[float], NDArray[np.float64]]:
    msg = np.zeros(plan.n_msg)
    history = np.zeros(max_iter)
    it, change, beliefs = kernels.run_sweeps(*plan.kernel_args(), plan.constant, *plan.scratch(),
                                             msg, float(damping), float(tol), int(max_iter),
                                             history)
    return beliefs, int(it), float(change), history[:it].tolist(), msg


def plan_log_z(plan: SweepPlan, msg: NDArray[np.float64]) -> float:
    """Bethe log Z at the flat log-messages ``msg`` (compiled; see ``bethe_log_z``)."""
    return float(_kernels().bethe_log_z(msg, *plan.kernel_args(), plan.tab_log_scale, *plan.scratch()))
