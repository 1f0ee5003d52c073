"""Why a relation marginal has its value: from the corpus counts to B(R_target,support).

Input: a knowledge base, the entities of a relation graph (the target first) and one support
class. Output: :class:`Explanation`, the steps a robotics user can follow
(``slim-fg kb marginals --target cup --explain desk`` prints them):

1. the corpus: each source's counts of the pair, its weight and its share;
2. the pair's merged distribution (the paper's F_CS unary factor, what ``kb show --pair`` says);
3. the placement model's prior P(support | target) and, per room class, P(room | target) and
   P(support | target, room) (the pairwise part and Housekeep's, with their weights);
4. the marginal the search uses: ``sum_r P(r) P(support | r)`` over the rooms where the support
   stands, next to what the paper's loopy BP on the same entities gives (the consistency factors
   and the other pairs move it there).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from slim_fg.relation_graph.placement_model import DEFAULT_PLACEMENT_CONFIG, PlacementModel
from slim_fg.relation_graph.relations import RELATIONS, Relation

__all__ = ["Explanation", "explain_support"]


@dataclass(frozen=True)
class Explanation:
    """The path from corpus to marginal for (target, support); see the module docstring.

    Attributes
    ----------
    target, support : the classes.
    sources : source -> {"weight", "counts" {relation: n}, "share"}.
    distribution : (6,) the KB's merged pair distribution (F_CS).
    support_prior : P(support | target).
    rooms : room class -> {"room": P(room | target), "pair": P_pair(support | target, room),
        "housekeep": P_hk or None, "support": the mix, "present": presence weight}.
    housekeep_weight : the mix weight of Housekeep's conditional.
    marginal : B(R_target,support = On) + B(... = In) of the placement model (the search's).
    bp_marginal : the same from one loopy BP run on the paper's graph (None if not computed).
    """

    target: str
    support: str
    sources: dict[str, dict[str, Any]]
    distribution: np.ndarray
    support_prior: float
    rooms: dict[str, dict[str, float | None]] = field(default_factory=dict)
    housekeep_weight: float = 0.0
    marginal: float = 0.0
    bp_marginal: float | None = None

    def lines(self) -> list[str]:
        """The explanation in words, one line each."""
        t, s = self.target, self.support
        out = [f"Why B({t} On/In {s}) has its value"]
        out.append("1. Corpus: how often each source saw the pair (counts by relation; weight; share of the pair's matches)")
        if not self.sources:
            out.append("   (this KB keeps no per-source counts)")
        for name, info in self.sources.items():
            counts = ", ".join(f"{r} {v:g}" for r, v in info["counts"].items() if v)
            note = " (weight 0: listed, not counted)" if info["weight"] == 0 else ""
            out.append(f"   {name:<11} weight {info['weight']:g}, share {info['share']:.2f}: {counts or 'no match'}{note}")
        dist = ", ".join(f"{r} {p:.3f}" for r, p in zip(RELATIONS, self.distribution))
        out.append(f"2. KB pair distribution (F_CS, `kb show --pair {t} {s}`): {dist}")
        out.append("   (each pair on its own: it says how a cup relates to a desk when both are present,")
        out.append("   not how likely the cup is on the desk rather than anywhere else)")
        out.append(f"3. Placement model: P({s} | {t}) = {self.support_prior:.3f} among all supports; per room class:")
        for room, info in self.rooms.items():
            hk = info["housekeep"]
            hk_text = f", Housekeep {hk:.3f} (weight {self.housekeep_weight:g})" if hk is not None else ""
            out.append(
                f"   {room:<12} P(room | {t}) {info['room']:.3f}  x  P({s} | {t}, room) {info['support']:.3f} "
                f"(from supports' rooms {info['pair']:.3f}{hk_text})  x  {s} there {info['present']:g}"
            )
        out.append(f"4. Marginal the search uses: sum over rooms = {self.marginal:.3f}")
        if self.bp_marginal is not None:
            out.append(f"   the paper's graph (loopy BP, consistency factors, no room model) gives {self.bp_marginal:.3f}:")
            out.append("   there the target's room and the support's room are two beliefs that BP multiplies,")
            out.append("   so the same evidence counts twice; the placement model counts it once")
        return out


def explain_support(
    kb: Any,
    target: str,
    support: str,
    rooms: Sequence[str],
    *,
    presence: Mapping[str, Mapping[str, float]] | None = None,
    bp_marginal: float | None = None,
    model: PlacementModel | None = None,
) -> Explanation:
    """The :class:`Explanation` of (target, support) with the room classes ``rooms``."""
    model = model if model is not None else PlacementModel(kb, DEFAULT_PLACEMENT_CONFIG)
    sources = kb.source_breakdown(target, support) if getattr(kb, "source_counts", None) else {}
    distribution = np.asarray(kb.distribution(target, support), dtype=np.float64)
    prior = model.support(target).get(support, 0.0)
    i = model._object(target)
    j = model._object(support)
    room_info: dict[str, dict[str, float | None]] = {}
    p_rooms = model.prior(target, [support], list(rooms)).room if rooms else np.ones(0)
    hk_table, covered = model.housekeep_support_given_room, model.housekeep_covered
    total = 0.0
    for k, room in enumerate(rooms):
        col = model._room_col[room]
        hk = float(hk_table[i, col, j]) if hk_table is not None and covered is not None and covered[i, col] else None
        present = 1.0 if presence is None else float(presence.get(support, {}).get(room, 0.0))
        p_support = float(model.support_given_room[i, col, j])
        room_info[room] = {
            "room": float(p_rooms[k]),
            "pair": float(model.pairwise_support_given_room[i, col, j]),
            "housekeep": hk,
            "support": p_support,
            "present": present,
        }
        total += float(p_rooms[k]) * p_support * present
    return Explanation(
        target, support, sources, distribution, float(prior), room_info,
        float(model.config.housekeep_weight), total, bp_marginal,
    )


def on_in(row: np.ndarray) -> float:
    """B(On) + B(In) of a (6,) row."""
    return float(row[Relation.ON] + row[Relation.IN])
