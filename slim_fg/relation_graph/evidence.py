"""Evidence that cannot hold: factors whose product is zero for every joint state (Z = 0).

Loopy BP floors its messages, so a graph whose factors contradict each other would still give
smooth, made-up marginals; exact inference would divide 0 by 0. :func:`check_evidence` finds the
common cases before either runs, by generalised arc consistency on the supports of the tables:
a state of a variable is kept while every factor over it has a positive entry with that state
and only kept states of its other variables. When some variable keeps no state, no joint state
has positive weight, and :class:`~slim_fg.errors.InconsistentEvidenceError` names the variable
and the factors that ruled its states out. (Arc consistency is sound, not complete: the exact
methods also check their own normaliser.)

Cost: one vectorised pass per group and round; graphs with strictly positive tables return at
once.
"""

from __future__ import annotations

import numpy as np

from slim_fg.errors import InconsistentEvidenceError
from slim_fg.relation_graph.compiled import CompiledFactorGraph

__all__ = ["check_evidence", "describe_factors"]

#: Factors named in a message at most.
MAX_NAMED = 6


def describe_factors(graph: CompiledFactorGraph, ids: list[int]) -> str:
    """``factor 3 over [a, b], factor 7 over [b]`` (the first :data:`MAX_NAMED`)."""
    parts = []
    for index in ids[:MAX_NAMED]:
        scope, _table = graph.factor(index)
        parts.append(f"factor {index} over [{', '.join(graph.variable_names[v] for v in scope)}]")
    more = f" and {len(ids) - MAX_NAMED} more" if len(ids) > MAX_NAMED else ""
    return ", ".join(parts) + more


def check_evidence(graph: CompiledFactorGraph) -> None:
    """Raise :class:`InconsistentEvidenceError` if arc consistency empties a variable's states."""
    if all(bool((g.tables > 0).all()) for g in graph.groups):
        return
    offsets = graph.state_offsets
    n_states = int(offsets[-1])
    allowed = np.ones(n_states, dtype=bool)
    removed_by = np.full(n_states, -1, dtype=np.int64)
    positive = [g.tables > 0 for g in graph.groups]
    changed = True
    while changed:
        changed = False
        for g, pos in zip(graph.groups, positive):
            r = g.arity
            if r == 0 or g.n_factors == 0:
                continue
            idx = [offsets[g.scopes[:, k]][:, None] + np.arange(g.shape[k]) for k in range(r)]
            masks = [allowed[i] for i in idx]  # (F, c_k)
            joint = np.broadcast_to(pos, (g.n_factors, *g.shape)).copy()
            for k, m in enumerate(masks):
                joint &= m.reshape((g.n_factors,) + (1,) * k + (g.shape[k],) + (1,) * (r - k - 1))
            for k in range(r):
                axes = tuple(a + 1 for a in range(r) if a != k)
                support = joint.any(axis=axes) if axes else joint
                kill = masks[k] & ~support
                if kill.any():
                    f_idx, _s = np.nonzero(kill)
                    states = idx[k][kill]
                    fresh = allowed[states]
                    removed_by[states[fresh]] = g.factor_ids[f_idx[fresh]]
                    allowed[states] = False
                    changed = True
        kept = np.add.reduceat(allowed.astype(np.int64), offsets[:-1]) if n_states else None
        if kept is not None and (kept == 0).any():
            v = int(np.flatnonzero(kept == 0)[0])
            ids = sorted({int(f) for f in removed_by[offsets[v]:offsets[v + 1]] if f >= 0})
            raise InconsistentEvidenceError(
                f"the factors cannot all hold (partition function 0): variable "
                f"{graph.variable_names[v]} has no state with positive weight under "
                f"{describe_factors(graph, ids)}"
            )
