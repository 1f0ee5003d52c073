"""Vectorised loopy belief propagation (sum-product) on a :class:`CompiledFactorGraph`.

Input: a compiled discrete factor graph and a :class:`BPConfig`.
Output: :class:`BPResult` with one marginal per variable, the number of iterations, the final
largest belief change and a converged flag.

Algorithm (see ``docs/bp_engine.md``)
-------------------------------------
All factor->variable messages live in one flat array ``msg`` of log-messages, one entry per
(edge, state), laid out group by group and, inside a group, position by position as ``(F, card)``
blocks. A variable's log-belief is the scatter-sum of its incoming log-messages
(``np.bincount``); the variable->factor message is that sum minus the message on the same edge
(a gather), shifted by its maximum and exponentiated. A factor->variable message contracts the
factor table with the outer product of the other positions' variable->factor messages: one
``(F, P) @ (P, card)`` matmul per position when the group shares one table, a batched matmul when
it has one table per factor. New messages are normalised to sum 1 (``log_domain=False``) or
computed by log-sum-exp from log-potentials (``log_domain=True``). (The state-major fast path
skips the normalisation: every quantity that matters is invariant to a per-message scale.)

Schedules
---------
``parallel``   flooding: every message is recomputed from the previous iteration's messages, then
               all are replaced. With ``damping=0.5, tol=1e-9`` this is libDAI's
               ``BP[updates=PARALL,damping=0.5,tol=1e-9]`` step for step (same start, same geometric
               damping, same stopping rule), so it reaches the same fixed point.
``sequential`` factor-by-factor Gauss-Seidel in a fixed order: factors are greedily coloured so
               that factors of one colour share no variable; the colours are swept in order and
               all factors of one colour are updated at once, which is exactly equivalent to
               updating them one by one. Unary factors (whose messages do not depend on anything)
               come first. Undamped; converges in few sweeps.
``seqfix``     the same, with every factor in file order: libDAI's ``BP[updates=SEQFIX]``.
``auto``       ``sequential`` undamped; if it does not converge, damped ``parallel``.

The sequential schedules run as compiled sweeps (numba, :mod:`slim_fg.relation_graph.bp_kernels`)
in the linear domain; ``sequential`` with ``log_domain=True`` uses the numpy class-by-class loop.

Damping is geometric, as in libDAI: ``msg <- old**d * new**(1 - d)``, i.e. ``d*old + (1-d)*new`` on
log-messages. Stopping rule, as in libDAI: after each iteration (one flood or one sweep) the
largest L-infinity change of any variable belief or factor belief is compared with ``tol``; the
run stops when it is ``<= tol``. Factor beliefs are only computed when the variable beliefs have
already met ``tol`` (otherwise the maximum exceeds ``tol`` anyway), so the criterion is exact but
cheap.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import ConvergenceWarning, FactorGraphError, InconsistentEvidenceError
from slim_fg.relation_graph.bp_numpy import (  # noqa: F401  (re-exported for tests and tools)
    LOG_FLOOR,
    _bethe_log_z,
    _blas_threads,
    _Engine,
    _run_generic,
    _run_parallel_uniform,
)
from slim_fg.relation_graph.bp_sequential import SweepPlan, plan_log_z, run_plan, sweep_plan
from slim_fg.relation_graph.compiled import CompiledFactorGraph
from slim_fg.relation_graph.evidence import check_evidence, describe_factors

__all__ = ["PARITY_CONFIG", "BPConfig", "BPResult", "run_loopy_bp"]

_LOG = logging.getLogger(__name__)

Schedule = Literal["parallel", "sequential", "seqfix", "auto"]
SCHEDULES: tuple[str, ...] = ("parallel", "sequential", "seqfix", "auto")


@dataclass(frozen=True)
class BPConfig:
    """Settings of :func:`run_loopy_bp`.

    Parameters
    ----------
    schedule : {'parallel', 'sequential', 'seqfix', 'auto'}
        Flooding updates; Gauss-Seidel sweeps over colour classes of factors; Gauss-Seidel
        sweeps in file order (libDAI's SEQFIX); or ``auto``: undamped ``sequential`` sweeps
        (the fastest schedule on every benchmark graph), and if they do not converge within
        ``max_iter``, the damped parallel schedule (``damping``, at least 0.5). See module doc.
    damping : float in [0, 1)
        Geometric damping weight of the old message: ``old**d * new**(1-d)``.
    tol : float > 0
        Stop when the largest change of any variable or factor belief (L-infinity, libDAI's rule)
        is ``<= tol``.
    max_iter : int >= 1
        Maximum number of iterations (floods or sweeps).
    log_domain : bool
        Contract log-potentials with log-sum-exp instead of linear tables with matmuls. Slower;
        use for tables whose entries span more than ~1e300.
    warn : bool
        Emit :class:`~slim_fg.errors.ConvergenceWarning` when ``max_iter`` is reached.
    blas_threads : int or None
        BLAS threads during the run (via threadpoolctl). The contractions are thin
        ``(6, 36) @ (36, F)`` products, for which one thread is fastest and immune to other load
        (multi-threaded OpenBLAS was 3x slower at 50 entities on a busy 2-core VM). ``None``
        keeps the library default.
    """

    schedule: Schedule = "parallel"
    damping: float = 0.5
    tol: float = 1e-9
    max_iter: int = 1000
    log_domain: bool = False
    warn: bool = True
    blas_threads: int | None = 1

    def __post_init__(self) -> None:
        if self.schedule not in SCHEDULES:
            raise ValueError(
                f"BPConfig.schedule must be one of {', '.join(SCHEDULES)}, got {self.schedule!r}"
            )
        if self.schedule == "seqfix" and self.log_domain:
            raise ValueError("BPConfig.schedule 'seqfix' has no log-domain variant; use "
                             "'sequential' with log_domain=True")
        if not (0.0 <= float(self.damping) < 1.0):
            raise ValueError(f"BPConfig.damping must be in [0, 1), got {self.damping!r}")
        if not (float(self.tol) > 0.0):
            raise ValueError(f"BPConfig.tol must be > 0, got {self.tol!r}")
        if int(self.max_iter) < 1 or int(self.max_iter) != self.max_iter:
            raise ValueError(f"BPConfig.max_iter must be an integer >= 1, got {self.max_iter!r}")
        if self.blas_threads is not None and int(self.blas_threads) < 1:
            raise ValueError(f"BPConfig.blas_threads must be None or >= 1, got {self.blas_threads!r}")


#: libDAI's ``BP[updates=PARALL,damping=0.5,tol=1e-9,maxiter=1000]``: the parity reference and
#: the default (it converges on every SLiM benchmark graph, 5 to 50 entities).
PARITY_CONFIG = BPConfig(schedule="parallel", damping=0.5, tol=1e-9, max_iter=1000)


@dataclass(frozen=True)
class BPResult:
    """Outcome of :func:`run_loopy_bp`.

    Attributes
    ----------
    marginals : tuple of ndarray
        ``marginals[i]`` has shape ``(cardinalities[i],)``, sums to 1.
    iterations : int
        Iterations (floods or sweeps) performed.
    max_change : float
        Largest belief change in the last iteration (libDAI's ``maxdiff``). When the run stopped at
        ``max_iter`` this includes factor beliefs too.
    converged : bool
        ``max_change <= tol``.
    config : BPConfig
        The settings used.
    n_colours : int
        Colour classes per sweep (sequential schedule; 1 for parallel).
    change_history : tuple of float
        The belief change after each iteration (factor beliefs included only where the variable
        beliefs had met ``tol``).
    variable_names : tuple of str
        Label of each variable, in the order of ``marginals``.
    log_z : float
        Bethe approximation of the log partition function at the final messages (libDAI's
        ``logZ``; exact on trees). See :func:`bethe_log_z`.
    schedule : str
        The schedule that produced the result (what ``auto`` picked; else ``config.schedule``).
    """

    marginals: tuple[NDArray[np.float64], ...]
    iterations: int
    max_change: float
    converged: bool
    config: BPConfig
    n_colours: int = 1
    change_history: tuple[float, ...] = field(default=(), repr=False)
    variable_names: tuple[str, ...] = field(default=(), repr=False)
    log_z: float = float("nan")
    schedule: str = ""

    def marginal(self, name: str) -> NDArray[np.float64]:
        """Marginal of the variable labelled ``name``.

        Raises
        ------
        KeyError
            If no variable has that label (the message lists a few valid ones).
        """
        try:
            return self.marginals[self.variable_names.index(name)]
        except ValueError:
            shown = ", ".join(self.variable_names[:8])
            raise KeyError(f"no variable {name!r}; variables are {shown}, ...") from None

    def as_dict(self) -> dict[str, NDArray[np.float64]]:
        """Marginals keyed by variable label."""
        return dict(zip(self.variable_names, self.marginals))

    def stacked(self) -> NDArray[np.float64]:
        """Marginals as one ``(V, k)`` array; all variables must have ``k`` states."""
        cards = {m.shape[0] for m in self.marginals}
        if len(cards) > 1:
            raise ValueError(f"variables have different cardinalities {sorted(cards)}; use .marginals")
        if not self.marginals:
            return np.zeros((0, 0))
        return np.stack(self.marginals)


def run_loopy_bp(
    graph: CompiledFactorGraph | Any, config: BPConfig | None = None, *, log_z: bool = True
) -> BPResult:
    """Sum-product loopy BP; see the module docstring for schedules and the stopping rule.

    Parameters
    ----------
    graph : CompiledFactorGraph or pgmpy FactorGraph
        The model; a pgmpy ``FactorGraph`` is compiled first with
        :meth:`CompiledFactorGraph.from_pgmpy` (compile once yourself to run BP repeatedly).
    config : BPConfig, optional
        Settings; default ``BPConfig()``: parallel, damping 0.5, tol 1e-9, 1000 iterations
        (libDAI's damped PARALL; converges on every SLiM benchmark graph).
    log_z : bool, optional
        Compute the Bethe log partition function (``BPResult.log_z``; default True). False
        leaves it NaN and saves its cost (about a tenth of a run on a home's relation graph)
        where only the marginals are used; the marginals are the same either way.

    Returns
    -------
    BPResult
        Marginals (one ``(card_i,)`` array per variable), iterations, final change, converged.

    Warns
    -----
    ConvergenceWarning
        If ``max_iter`` iterations did not bring the change to ``tol`` (and ``config.warn``).
    """
    if config is None:
        config = BPConfig()
    if not isinstance(graph, CompiledFactorGraph):
        from pgmpy.models import FactorGraph

        if not isinstance(graph, FactorGraph):
            raise FactorGraphError(
                f"run_loopy_bp needs a CompiledFactorGraph or a pgmpy FactorGraph, got "
                f"{type(graph).__name__}"
            )
        graph = CompiledFactorGraph.from_pgmpy(graph)
    return _run(graph, config, log_z)


def _run(graph: CompiledFactorGraph, config: BPConfig, log_z: bool = True) -> BPResult:
    check_evidence(graph)  # Z = 0 would give floored, made-up beliefs
    schedule = config.schedule
    if schedule == "auto":
        schedule = "sequential"
        seq = replace(config, schedule="sequential", damping=0.0, warn=False)
        out = _run(graph, seq, log_z)
        if out.converged:
            return replace(out, config=config, schedule="auto: sequential")
        _LOG.info("loopy BP auto: sequential did not converge in %d sweeps; damped parallel",
                  out.iterations)
        par = replace(config, schedule="parallel", damping=max(config.damping, 0.5), warn=False)
        out = _run(graph, par, log_z)
        if not out.converged and config.warn:
            warnings.warn(ConvergenceWarning(
                f"loopy BP auto: neither the sequential sweeps nor damped parallel BP (damping "
                f"{par.damping}) converged in {config.max_iter} iterations: largest belief "
                f"change {out.max_change:.3g} > tol {config.tol:g}"), stacklevel=3)
        return replace(out, config=replace(par, warn=config.warn), schedule="auto: parallel")
    plan, eng = None, None
    if schedule != "parallel" and not config.log_domain:  # compiled sweeps, no numpy engine
        plan = sweep_plan(graph, "colour" if schedule == "sequential" else "file")
        beliefs, it, change, history, msg = run_plan(plan, config.damping, config.tol,
                                                     config.max_iter)
        n_colours = plan.n_classes
    else:
        eng = _Engine(graph, config, classes=schedule == "sequential")
        n_colours = max(1, len(eng.classes))
        fast = eng.uniform_card and graph.n_edges and schedule == "parallel" and not (
            config.log_domain and any(b.const_log is None and not b.shared for b in eng.full_blocks)
        )
        with _blas_threads(config.blas_threads, graph):
            beliefs, it, change, history, msg = (
                _run_parallel_uniform if fast else _run_generic)(eng, config)
    converged = change <= config.tol
    if not converged and config.warn:
        warnings.warn(
            ConvergenceWarning(
                f"loopy BP ({config.schedule}, damping {config.damping}) did not converge in "
                f"{it} iterations: largest belief change {change:.3g} > tol {config.tol:g}; "
                "try schedule='sequential' or damping=0.5"
            ),
            stacklevel=3,
        )
    offsets = graph.state_offsets
    margs = tuple(np.split(beliefs.copy(), offsets[1:-1])) if graph.n_variables else ()
    for i in _variables_without_belief(beliefs, offsets)[:1]:
        ids = sorted(int(g.factor_ids[f]) for g in graph.groups
                     for f in np.flatnonzero((g.scopes == i).any(1)))
        raise InconsistentEvidenceError(
            f"loopy BP: the belief of variable {graph.variable_names[i]} has no positive "
            f"state (the evidence cannot hold); its factors: {describe_factors(graph, ids)}"
        )
    _LOG.info("loopy BP %s: %d iterations, change %.3g", schedule, it, change)
    return BPResult(margs, it, change, converged, config, n_colours, tuple(history),
                    graph.variable_names, _log_z(eng, plan, msg) if log_z else float("nan"),
                    schedule)


def _variables_without_belief(beliefs: NDArray[np.float64], offsets: NDArray[np.int64]) -> list[int]:
    """Variables whose final belief has a non-finite entry or no positive state."""
    if offsets.size < 2:
        return []
    ok = np.isfinite(beliefs)
    good = np.logical_and.reduceat(ok, offsets[:-1]) & (
        np.add.reduceat(np.where(ok, beliefs, 0.0), offsets[:-1]) > 0)
    return [int(i) for i in np.flatnonzero(~good)]


def _log_z(eng: _Engine | None, plan: SweepPlan | None, msg: NDArray[np.float64]) -> float:
    """Bethe log Z: compiled when a sweep plan exists, else numpy."""
    if plan is not None:
        return plan_log_z(plan, msg)
    assert eng is not None
    return _bethe_log_z(eng, msg)
