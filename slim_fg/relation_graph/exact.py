"""Exact marginals of discrete factor graphs of small treewidth, and references for testing BP.

Input: :class:`~slim_fg.relation_graph.compiled.CompiledFactorGraph`.
Output: one normalised marginal ``(card_i,)`` per variable.

:func:`exact_marginals` (what ``slim-fg fg solve --method exact`` runs) uses the junction tree of
:mod:`slim_fg.relation_graph.junction_tree`, limited by the largest clique table of its
elimination order (:data:`MAX_EXACT_STATES` entries), not by the joint state count. Three
independent references for tests:

* :func:`brute_force_marginals` enumerates the joint table (numpy, tiny graphs only).
* :func:`pgmpy_marginals` runs pgmpy ``VariableElimination`` on the pgmpy form of the graph.
* :func:`gtsam_marginals` builds a gtsam ``DiscreteFactorGraph`` and reads
  ``DiscreteMarginals.marginalProbabilities`` (slow: 30 s for the 5-entity SLiM graph).

All are exponential in the graph's treewidth: the SLiM relation graph's cliques grow as 6**k with
the number of entities (sizes in docs/exact_inference.md).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import FactorGraphError, InconsistentEvidenceError
from slim_fg.relation_graph.compiled import CompiledFactorGraph
from slim_fg.relation_graph.evidence import check_evidence, describe_factors
from slim_fg.relation_graph.junction_tree import (
    MAX_CLIQUE_STATES,
    EliminationOrder,
    elimination_order,
    junction_tree,
)

__all__ = [
    "MAX_EXACT_STATES",
    "brute_force_marginals",
    "check_exact_size",
    "exact_marginals",
    "gtsam_marginals",
    "pgmpy_marginals",
]

#: Largest joint table :func:`brute_force_marginals` will build (entries, float64 -> 8x bytes).
MAX_BRUTE_FORCE_STATES = 2**24

#: Largest clique table :func:`exact_marginals` builds (entries; the junction tree's limit).
MAX_EXACT_STATES = MAX_CLIQUE_STATES


def check_exact_size(graph: CompiledFactorGraph, max_states: float = MAX_EXACT_STATES) -> EliminationOrder:
    """The elimination order :func:`exact_marginals` will use; :class:`SizeLimitError` if its
    largest clique table has more than ``max_states`` entries (found before allocating tables)."""
    return elimination_order(graph, max_states=max_states)


def _no_mass(graph: CompiledFactorGraph) -> InconsistentEvidenceError:
    return InconsistentEvidenceError(
        "the factors cannot all hold (partition function 0): every joint state has weight 0 "
        f"under the product of {describe_factors(graph, list(range(graph.n_factors)))}"
    )


def brute_force_marginals(
    graph: CompiledFactorGraph, max_states: int = MAX_BRUTE_FORCE_STATES
) -> list[NDArray[np.float64]]:
    """Marginals by building the full joint in log space (numpy broadcasting, no loops per entry).

    Raises
    ------
    FactorGraphError
        If the joint has more than ``max_states`` entries.
    """
    cards = [int(c) for c in graph.cardinalities]
    size = int(np.prod(cards, dtype=np.float64)) if cards else 1
    if size > max_states:
        raise FactorGraphError(
            f"the joint of {graph.n_variables} variables has {size:.3g} states (> {max_states}); "
            "use pgmpy_marginals or loopy BP"
        )
    check_evidence(graph)
    log_joint = np.zeros(cards)
    for scope, table in graph.factors():
        with np.errstate(divide="ignore"):
            lt = np.log(table)
        # broadcast the factor's table to the joint's axes
        perm = np.argsort(scope)
        lt = np.transpose(lt, perm)
        shape = [1] * graph.n_variables
        for v in sorted(scope):
            shape[v] = cards[v]
        log_joint = log_joint + lt.reshape(shape)
    if not np.isfinite(log_joint.max()):
        raise _no_mass(graph)
    joint = np.exp(log_joint - log_joint.max())
    joint /= joint.sum()
    margs = []
    for i in range(graph.n_variables):
        axes = tuple(a for a in range(graph.n_variables) if a != i)
        margs.append(joint.sum(axis=axes))
    return margs


def pgmpy_marginals(graph: CompiledFactorGraph) -> list[NDArray[np.float64]]:
    """Marginals by pgmpy ``VariableElimination`` (one query per variable)."""
    from pgmpy.inference import VariableElimination

    model = graph.to_pgmpy().to_markov_model()  # pgmpy's VE queries need a MarkovNetwork
    infer = VariableElimination(model)
    out = []
    for name in graph.variable_names:  # one query per variable: pgmpy's joint=False query of
        # all variables at once was 30x slower on the 5-entity SLiM graph
        fac = infer.query([name], joint=True, show_progress=False)
        vals = np.asarray(fac.values, dtype=np.float64).reshape(-1)
        if not vals.sum() > 0:
            raise _no_mass(graph)
        out.append(vals / vals.sum())
    return out


def gtsam_marginals(graph: CompiledFactorGraph) -> list[NDArray[np.float64]]:
    """Marginals by gtsam ``DiscreteMarginals`` (multifrontal elimination; slow)."""
    import gtsam

    g = gtsam.DiscreteFactorGraph()
    cards = [int(c) for c in graph.cardinalities]
    for scope, table in graph.factors():
        keys = [(int(v), cards[v]) for v in scope]
        # gtsam's table order: C order with the first key most significant (= numpy's order)
        g.add(keys, [float(x) for x in np.asarray(table).reshape(-1)])
    marg = gtsam.DiscreteMarginals(g)
    out = []
    for v, c in enumerate(cards):
        p = np.asarray(marg.marginalProbabilities((v, c)), dtype=np.float64).reshape(-1)
        out.append(p / p.sum())
    return out


def exact_marginals(graph: CompiledFactorGraph, max_states: float = MAX_EXACT_STATES) -> list[NDArray[np.float64]]:
    """Exact marginals ``(card_i,)`` per variable by the junction tree (:func:`junction_tree`).

    Raises
    ------
    SizeLimitError
        If the elimination order's largest clique table has more than ``max_states`` entries
        (before allocating any table).
    InconsistentEvidenceError
        If the factors cannot all hold (partition function 0), naming them.
    """
    check_evidence(graph)
    result = junction_tree(graph, max_states=max_states)
    if not np.isfinite(result.log_partition):
        raise _no_mass(graph)
    return result.marginals
