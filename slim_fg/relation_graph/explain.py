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
   and the other pairs move it there);
5. the model conditioned on a home (``kb eval``'s, :mod:`.home_placement`): in a home made of the
   entities (each support class once in every room where it stands), P(the support's instance).

Step 1 gives each source's weight in the KB's pair distribution and in the placement model (the
counted homes, AI2-THOR's and BEHAVIOR-1K's placements weigh 0 in the first and enter the second);
step 3 splits P(support | target, room) into the placements counted in that room type (per
count source) and the pairwise part they are shrunk toward.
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
    sources : source -> {"weight", "counts" {relation: n}, "share", "model_weight"}.
    distribution : (6,) the KB's merged pair distribution (F_CS).
    support_prior : P(support | target).
    rooms : room class -> {"room": P(room | target), "pair": P_pair(support | target, room),
        "housekeep": P_hk or None, "support": the mix, "present": presence weight}.
    housekeep_weight : the mix weight of Housekeep's conditional.
    marginal : B(R_target,support = On) + B(... = In) of the placement model (the search's).
    bp_marginal : the same from one loopy BP run on the paper's graph (None if not computed).
    counted : room class -> {source: placements of target on support there, "_all": all placements
        of target in that room type} (weighted), for the count sources.
    pseudocount : k of the per-room counts.
    home : room class -> P(the support's instance there | target, home) in the home of step 5.
    home_config : (kappa, gamma, T) of the home model.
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
    counted: dict[str, dict[str, float]] = field(default_factory=dict)
    pseudocount: float = 0.0
    home: dict[str, float] = field(default_factory=dict)
    home_config: tuple[float, float, float] = (1.0, 0.0, 1.0)

    def lines(self) -> list[str]:
        """The explanation in words, one line each."""
        t, s = self.target, self.support
        out = [f"Why B({t} On/In {s}) has its value"]
        out.append("1. Corpus: how often each source saw the pair (counts by relation; weight; share of the pair's matches)")
        if not self.sources:
            out.append("   (this KB keeps no per-source counts)")
        for name, info in self.sources.items():
            counts = ", ".join(f"{r} {v:g}" for r, v in info["counts"].items() if v)
            model_w = info.get("model_weight", info["weight"])
            note = " (weight 0: listed, not counted)" if info["weight"] == 0 and model_w == 0 else ""
            if name == "procthor" and model_w > 0 and self.sources.get("ithor", {}).get("model_weight", 0) > 0:
                note = (" (placement model: its room scores only; its receptacle counts come from the same "
                        "iTHOR rooms as ithor's, counted once)")
            out.append(f"   {name:<11} weight {info['weight']:g} (placement model {model_w:g}), share "
                       f"{info['share']:.2f}: {counts or 'no match'}{note}")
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
            counted = self.counted.get(room, {})
            if counted.get("_all", 0.0) > 0:
                parts = ", ".join(f"{src} {n:g}" for src, n in counted.items() if src != "_all")
                out.append(f"   {'':<12}   counted in {room}s (x weight): {parts or 'none'} on {s} of {counted['_all']:g} "
                           f"placements of {t}; P = (counted + {self.pseudocount:g} x pairwise) / "
                           f"({counted['_all']:g} + {self.pseudocount:g})")
        out.append(f"4. Marginal the search uses: sum over rooms = {self.marginal:.3f}")
        if self.bp_marginal is not None:
            out.append(f"   the paper's graph (loopy BP, consistency factors, no room model) gives {self.bp_marginal:.3f}:")
            out.append("   there the target's room and the support's room are two beliefs that BP multiplies,")
            out.append("   so the same evidence counts twice; the placement model counts it once")
        if self.home:
            kappa, gamma, temp = self.home_config
            out.append(f"5. In one home (kb eval; kappa {kappa:g}, gamma {gamma:g}, T {temp:g}): each support class of "
                       "these entities once in every room where it stands;")
            out.append(f"   P(instance) = (P(room) P(class | room) n^(kappa-1) N^(kappa-1))^(1/T), normalised over "
                       f"the home's instances: the {s} there")
            for room, p in self.home.items():
                out.append(f"   {room:<12} {p:.3f}")
            out.append(f"   sum {sum(self.home.values()):.3f} (the home has only these supports, so the {t} "
                       "is on one of them: more than step 4, which keeps the rest for untracked places)")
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
    supports: Sequence[str] = (),
) -> Explanation:
    """The :class:`Explanation` of (target, support) with the room classes ``rooms``;
    ``supports``: the support classes of the home of step 5 (default: ``support`` alone)."""
    model = model if model is not None else PlacementModel(kb, DEFAULT_PLACEMENT_CONFIG)
    sources = kb.source_breakdown(target, support) if getattr(kb, "source_counts", None) else {}
    for name, info in sources.items():
        info["model_weight"] = float(model.config.source_weights.get(name, 0.0))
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
    counted = _counted(kb, model, i, j, rooms)
    home, home_config = _home_share(model, target, support, rooms, presence, supports)
    return Explanation(
        target, support, sources, distribution, float(prior), room_info,
        float(model.config.housekeep_weight), total, bp_marginal, counted,
        float(model.config.conditional_pseudocount), home, home_config,
    )


def _counted(kb: Any, model: PlacementModel, i: int, j: int, rooms: Sequence[str]) -> dict[str, dict[str, float]]:
    """Room class -> weighted placements of the target on the support (per count source) and
    of the target in that room type (``_all``)."""
    tables = getattr(kb, "room_support", {}) or {}
    obj, room_index = model.object_index, model.room_index
    out: dict[str, dict[str, float]] = {}
    for room in rooms:
        col = model._room_col[room]
        entry: dict[str, float] = {}
        total = 0.0
        for src, v in model.config.conditional_weights.items():
            if v <= 0 or src not in tables or src == "housekeep":
                continue
            n = np.asarray(tables[src].plausible)[obj[i], room_index[col]][obj]
            entry[src] = float(v * n[j])
            total += float(v * n.sum())
        entry["_all"] = total
        out[room] = entry
    return out


def _home_share(
    model: PlacementModel,
    target: str,
    support: str,
    rooms: Sequence[str],
    presence: Mapping[str, Mapping[str, float]] | None,
    supports: Sequence[str],
) -> tuple[dict[str, float], tuple[float, float, float]]:
    """Step 5: P(the support's instance in each room | target, a home of the entities)."""
    from slim_fg.relation_graph.home_placement import (
        DEFAULT_HOME_CONFIG,
        HomeSupports,
        home_placement,
    )

    classes = [c for c in dict.fromkeys([support, *supports]) if c != target and c in model._object_row]
    if not rooms or not classes:
        return {}, (1.0, 0.0, 1.0)
    cells = [(c, r) for c in classes for r in rooms
             if presence is None or c not in presence or presence[c].get(r, 0.0) > 0]
    home = HomeSupports(
        ids=tuple(f"{c}@{r}" for c, r in cells), classes=tuple(c for c, _ in cells),
        rooms=tuple(r for _, r in cells), room_classes=tuple(r for _, r in cells),
        area=np.ones(len(cells)), all_rooms=tuple((r, r) for r in rooms),
    )
    p = home_placement(model, target, home, DEFAULT_HOME_CONFIG)
    share = {r: float(p[k]) for k, (c, r) in enumerate(cells) if c == support}
    cfg = DEFAULT_HOME_CONFIG
    return share, (float(cfg.instance_exponent), float(cfg.size_exponent), float(cfg.temperature))


def on_in(row: np.ndarray) -> float:
    """B(On) + B(In) of a (6,) row."""
    return float(row[Relation.ON] + row[Relation.IN])
