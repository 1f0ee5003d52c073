"""The target's placement model: P(room class | object) x P(support class | object, room class).

Input: a :class:`~slim_fg.knowledge_base.store.KnowledgeBase` (its per-source relation counts and
the conditional votes of Housekeep) and :class:`PlacementModelConfig`. Output:
:class:`PlacementModel`, which answers, for every object class of the vocabulary,

* ``P(s | o)``: which support class an object stands on or in,
  ``(n_On(o, s) + n_In(o, s) + a / S) / (sum_s' ... + a)`` over the object classes s != o
  (``a`` = :attr:`PlacementModelConfig.support_pseudocount`, spread evenly);
* ``P(r | x)``: which room class an object or support is in, ``(n_In(x, r) + b / R) / (... + b)``;
* ``P(s | o, r)``: the support given the room, without counting the room twice: from the
  pairwise counts ``P_pair(s | o, r) = P(s | o) P(r | s) / sum_s' P(s' | o) P(r | s')`` (Bayes,
  with the support's room independent of the object given the support), mixed with Housekeep's
  human judgements where they cover (o, r): ``P_hk(s | o, r) = p(o, r, s) / sum_s' p(o, r, s')``,
  ``p`` = plausible votes / judged votes, weighted ``w`` (:attr:`housekeep_weight`);
* ``P(r | o)``: ``l P_direct(r | o) + (1 - l) sum_s P(s | o) P(r | s)``, the object's own room
  counts mixed with the rooms of its supports (``l`` = :attr:`room_direct_weight`).
* Placements counted per room (AI2-THOR's scenes, BEHAVIOR-1K, homes: the count sources'
  conditional tables, ``n_src(o, r, s)``) sharpen ``P(s | o, r)``:
  ``(sum_src v_src n_src(o, r, s) + k P_pair(s | o, r)) / (sum_src v_src n_src(o, r) + k)``
  (``v`` = :attr:`conditional_weights`, ``k`` = :attr:`conditional_pseudocount`).

No source is counted twice: ProcTHOR's ``receptacles.json`` was counted from the same iTHOR rooms
as AI2-THOR's placements, so when both weigh > 0 ProcTHOR's object-on-receptacle counts are left
out (its room scores, another table, stay); a file given twice to ``kb build`` is mined once.

The counts are the KB's per-source counts weighted by :attr:`PlacementModelConfig.source_weights`
(Housekeep's pairwise counts, e.g. "receptacle In room", are one of them). Constants are chosen
on held-out data, never on an evaluated scene (``tools/choose_placement_model.py``; the count
sources' weights and ``k`` on the ProcTHOR probe homes by halves, ``tools/choose_home_model.py``;
docs/knowledge_base.md).

:meth:`PlacementModel.prior` turns this into a scene's
:class:`~slim_fg.relation_graph.placement.PlacementPrior`: P(r) renormalised over the room classes
the scene has (the target is in this home), P(c | r) for its landmark classes as they are (the rest,
classes the room lacks, is "on no tracked support"), so the prior of the target on one landmark
instance never depends on which other classes the scene holds.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.relation_graph.placement import NO_ROOM, PlacementPrior
from slim_fg.relation_graph.relations import Relation

__all__ = ["DEFAULT_PLACEMENT_CONFIG", "PlacementModel", "PlacementModelConfig"]


@dataclass(frozen=True)
class PlacementModelConfig:
    """Constants of the placement model (chosen on held-out data, see the module docstring).

    Attributes
    ----------
    source_weights : source name -> weight of its pairwise counts (unlisted: 0). Sources the KB
        file lacks count 0; a KB without per-source counts uses its merged counts.
    support_pseudocount : ``a``, counts spread evenly over the support classes.
    room_pseudocount : ``b``, counts spread evenly over the room classes.
    housekeep_weight : ``w``, the weight of Housekeep's P(s | o, r) where it judged (o, r).
    room_direct_weight : ``l``, the weight of the object's own room counts in P(r | o).
    conditional_weights : ``v``, source -> weight of its per-room placement counts in
        P(s | o, r) (count sources only: ithor, bddl, homes; unlisted: 0).
    conditional_pseudocount : ``k``, how many placements the pairwise P_pair(s | o, r) weighs.
    """

    source_weights: Mapping[str, float] = field(
        default_factory=lambda: {"bddl": 0.0, "captions": 1.0, "homes": 4.0, "housekeep": 0.0, "ithor": 1.0,
                                 "procthor": 1.0}
    )
    support_pseudocount: float = 100.0
    room_pseudocount: float = 10.0
    housekeep_weight: float = 0.0
    room_direct_weight: float = 1.0
    conditional_weights: Mapping[str, float] = field(
        default_factory=lambda: {"bddl": 0.0, "homes": 4.0, "ithor": 1.0}
    )
    conditional_pseudocount: float = 10.0

    def without(self, sources: Sequence[str]) -> PlacementModelConfig:
        """The same constants with ``sources`` weighing 0 everywhere (``kb eval --exclude-sources``)."""
        from dataclasses import replace

        drop = set(sources)
        return replace(
            self,
            source_weights={s: (0.0 if s in drop else w) for s, w in self.source_weights.items()},
            conditional_weights={s: (0.0 if s in drop else w) for s, w in self.conditional_weights.items()},
            housekeep_weight=0.0 if "housekeep" in drop else self.housekeep_weight,
        )

    def __post_init__(self) -> None:
        object.__setattr__(self, "source_weights", dict(sorted(self.source_weights.items())))
        object.__setattr__(self, "conditional_weights", dict(sorted(self.conditional_weights.items())))
        if not float(self.conditional_pseudocount) > 0.0:
            raise ValueError(f"PlacementModelConfig.conditional_pseudocount must be > 0, got {self.conditional_pseudocount}")
        if any(not (np.isfinite(w) and w >= 0) for w in self.conditional_weights.values()):
            raise ValueError("PlacementModelConfig.conditional_weights must be finite and >= 0")
        for name in ("support_pseudocount", "room_pseudocount"):
            if not float(getattr(self, name)) > 0.0:
                raise ValueError(f"PlacementModelConfig.{name} must be > 0, got {getattr(self, name)}")
        for name in ("housekeep_weight", "room_direct_weight"):
            if not 0.0 <= float(getattr(self, name)) <= 1.0:
                raise ValueError(f"PlacementModelConfig.{name} must be in [0, 1], got {getattr(self, name)}")
        if any(not (np.isfinite(w) and w >= 0) for w in self.source_weights.values()):
            raise ValueError("PlacementModelConfig.source_weights must be finite and >= 0")


#: The bundled model's constants (chosen on held-out data: docs/knowledge_base.md; AI2-THOR's,
#: BEHAVIOR-1K's and the homes' weights and k on the ProcTHOR probe homes held out by halves,
#: tools/choose_home_model.py; BEHAVIOR-1K's task-biased counts made every setting worse: 0).
DEFAULT_PLACEMENT_CONFIG = PlacementModelConfig()


class PlacementModel:
    """P(room | object) and P(support | object, room) for every object class of a KB.

    Parameters
    ----------
    kb : the knowledge base.
    config : the model's constants.
    """

    def __init__(self, kb: Any, config: PlacementModelConfig = DEFAULT_PLACEMENT_CONFIG) -> None:
        self.kb = kb
        self.config = config
        classes = kb.vocabulary.classes
        self.classes: tuple[str, ...] = tuple(kb.classes)
        self._index = {c: k for k, c in enumerate(self.classes)}
        is_room = np.array([c.is_room for c in classes])
        self.room_index = np.flatnonzero(is_room)
        self.object_index = np.flatnonzero(~is_room)
        self.rooms = tuple(self.classes[k] for k in self.room_index)
        counts = self._weighted_counts()
        obj, room = self.object_index, self.room_index
        # P(s | o) over object classes s != o: (O, O)
        on = counts[np.ix_(obj, obj)][:, :, Relation.ON] + counts[np.ix_(obj, obj)][:, :, Relation.IN]
        np.fill_diagonal(on, 0.0)
        n_support = max(obj.size - 1, 1)
        a = float(config.support_pseudocount)
        prior = np.full_like(on, a / n_support)
        np.fill_diagonal(prior, 0.0)
        self.support_given_object = (on + prior) / (on + prior).sum(axis=1, keepdims=True)
        # P(r | x) over room classes, for every object class x: (O, R)
        inside = counts[np.ix_(obj, room)][:, :, Relation.IN]
        b = float(config.room_pseudocount)
        self.direct_room = (inside + b / max(room.size, 1)) / (inside.sum(1, keepdims=True) + b)
        # P_pair(s | o, r) = P(s | o) P(r | s) / sum_s' ...: (O, R, O)
        joint = self.support_given_object[:, None, :] * self.direct_room.T[None, :, :]
        #: (O, R, O) P_pair(s | o, r), the pairwise part before Housekeep's mix
        self.pairwise_support_given_room = joint / np.maximum(joint.sum(axis=2, keepdims=True), 1e-300)
        #: (O, R, O) Housekeep's P_hk(s | o, r) and (O, R) where it judged (o, r); None without it
        self.housekeep_support_given_room, self.housekeep_covered = self._housekeep_table()
        #: (O, R, O) the count sources' weighted per-room placements n(o, r, s)
        self.room_placements = self._room_placements()
        self.support_given_room = self._with_counts(self._with_housekeep(self.pairwise_support_given_room))
        via_support = self.support_given_object @ self.direct_room  # (O, R)
        lam = float(config.room_direct_weight)
        self.room_given_object = lam * self.direct_room + (1.0 - lam) * via_support
        self._object_row = {self.classes[k]: i for i, k in enumerate(obj)}
        self._room_col = {self.classes[k]: i for i, k in enumerate(room)}

    def _weighted_counts(self) -> NDArray[np.float64]:
        """(K, K, 6) the pairwise counts, weighted by source."""
        per_source: Mapping[str, NDArray[np.float64]] = getattr(self.kb, "source_counts", {}) or {}
        if not per_source:
            result: NDArray[np.float64] = np.asarray(self.kb.counts_array, dtype=np.float64)
            return result
        total = np.zeros_like(np.asarray(self.kb.counts_array, dtype=np.float64))
        weight = {s: float(self.config.source_weights.get(s, 0.0)) for s in per_source}
        for source, array in per_source.items():
            if source == "procthor" and weight.get("ithor", 0.0) > 0 and weight[source] > 0:
                array = _without_object_pairs(array, self.object_index)  # the same iTHOR rooms
            total += weight[source] * array
        return total

    def _room_placements(self) -> NDArray[np.float64]:
        """(O, R, O) sum over count sources of v_src x placements of o on s in rooms of class r."""
        obj, room = self.object_index, self.room_index
        total = np.zeros((obj.size, room.size, obj.size))
        tables = getattr(self.kb, "room_support", {}) or {}
        for source, v in self.config.conditional_weights.items():
            if v > 0 and source in tables and source != "housekeep":
                total += float(v) * np.asarray(tables[source].plausible)[np.ix_(obj, room, obj)]
        return total

    def _with_counts(self, base: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(n(o, r, s) + k base) / (n(o, r) + k)`` (O, R, O): the counted placements given the room."""
        n = self.room_placements
        if not n.any():
            return base
        k = float(self.config.conditional_pseudocount)
        result: NDArray[np.float64] = (n + k * base) / (n.sum(axis=2, keepdims=True) + k)
        return result

    def _housekeep_table(self) -> tuple[NDArray[np.float64] | None, NDArray[np.bool_] | None]:
        """Housekeep's P_hk(s | o, r) = p(o, r, s) / sum_s' p(o, r, s') (O, R, O), p = plausible
        / judged votes, and (O, R) where it judged (o, r) and found some support plausible."""
        votes = getattr(self.kb, "room_support", {}).get("housekeep")
        if votes is None:
            return None, None
        obj, room = self.object_index, self.room_index
        cells = np.ix_(obj, room, obj)
        judged = np.asarray(votes.judged)[cells]
        plausible = np.asarray(votes.plausible)[cells]
        p = np.where(judged > 0, plausible / np.maximum(judged, 1e-300), 0.0)
        total = p.sum(axis=2, keepdims=True)
        return p / np.maximum(total, 1e-300), total[..., 0] > 0

    def _with_housekeep(self, pair: NDArray[np.float64]) -> NDArray[np.float64]:
        """Mix Housekeep's P(s | o, r) into ``pair`` (O, R, O) where it judged (o, r)."""
        w = float(self.config.housekeep_weight)
        hk, covered = self.housekeep_support_given_room, self.housekeep_covered
        if hk is None or covered is None or w == 0.0:
            return pair
        mixed: NDArray[np.float64] = np.where(covered[..., None], (1.0 - w) * pair + w * hk, pair)
        return mixed

    # --- answers ----------------------------------------------------------------------------
    def _object(self, name: str) -> int:
        try:
            return self._object_row[name]
        except KeyError:
            raise KeyError(f"{name!r} is not an object class of the knowledge base") from None

    def room(self, obj: str) -> dict[str, float]:
        """Room class -> P(room | obj), over every room class of the vocabulary."""
        row = self.room_given_object[self._object(obj)]
        return {r: float(row[k]) for k, r in enumerate(self.rooms)}

    def support(self, obj: str, room: str | None = None) -> dict[str, float]:
        """Support class -> P(support | obj) or, with ``room``, P(support | obj, room)."""
        i = self._object(obj)
        row = self.support_given_object[i] if room is None else self.support_given_room[i, self._room_col[room]]
        return {self.classes[k]: float(row[j]) for j, k in enumerate(self.object_index) if row[j] > 0}

    def prior(
        self, obj: str, supports: Sequence[str], rooms: Sequence[str], *, origin: str = "placement-model"
    ) -> PlacementPrior:
        """The scene's :class:`PlacementPrior` of ``obj``: P(room) renormalised over the scene's
        room classes ``rooms`` (empty: no rooms), P(support | room) for its landmark classes."""
        i = self._object(obj)
        support_list, room_list = tuple(supports), tuple(rooms)
        cols = [self._object_row[c] for c in support_list]
        if not room_list:
            table = self.support_given_object[i, cols][None, :]
            return PlacementPrior((NO_ROOM,), support_list, np.ones(1), table, origin=origin)
        r = [self._room_col[c] for c in room_list]
        table = self.support_given_room[i][np.ix_(r, cols)]
        return PlacementPrior(room_list, support_list, self.room_given_object[i, r], table, origin=origin)

    def target_rows(
        self,
        obj: str,
        supports: Sequence[str],
        rooms: Sequence[str],
        presence: Mapping[str, Mapping[str, float]] | None = None,
    ) -> dict[str, NDArray[np.float64]]:
        """The target's relation rows (6,) to each landmark class and room class of a scene.

        To a room class r: In = P(r) (renormalised over the scene's rooms), Disjoint the rest.
        To a landmark class c: On + In = sum_r P(r) P(c | r) x presence(c, r), split between On
        and In as the KB's pair distribution splits them; the rest keeps the KB's proportions of
        the other relations. ``presence[c][r]`` (in [0, 1]) says whether c stands in a room of
        class r: the map's evidence when it knows the landmarks' rooms; a class it does not list
        (or no ``presence``) may stand in any room (weight 1).
        """
        prior = self.prior(obj, supports, rooms)
        rows: dict[str, NDArray[np.float64]] = {}
        for k, r in enumerate(prior.rooms):
            if r == NO_ROOM:
                continue
            row = np.zeros(6)
            row[Relation.IN] = prior.room[k]
            row[Relation.DISJOINT] = 1.0 - prior.room[k]
            rows[r] = row
        for j, c in enumerate(prior.supports):
            if presence is not None and c in presence:
                weights = np.array([float(presence[c].get(r, 0.0)) for r in prior.rooms])
            else:  # no map evidence for this class: it may stand in any room
                weights = np.ones(len(prior.rooms))
            on_in = float(np.sum(prior.room * prior.support_given_room[:, j] * weights))
            base = np.asarray(self.kb.distribution(obj, c), dtype=np.float64)
            split = base[[Relation.IN, Relation.ON]]
            split = split / split.sum() if split.sum() > 0 else np.array([0.0, 1.0])
            rest = base.copy()
            rest[[Relation.IN, Relation.ON]] = 0.0
            rest = rest / rest.sum() if rest.sum() > 0 else np.eye(6)[Relation.DISJOINT]
            row = (1.0 - on_in) * rest
            row[Relation.IN] += on_in * split[0]
            row[Relation.ON] += on_in * split[1]
            rows[c] = row
        return rows


def _without_object_pairs(array: NDArray[np.float64], objects: NDArray[np.intp]) -> NDArray[np.float64]:
    """``array`` (K, K, 6) with the object-object counts set to 0 (room pairs kept)."""
    out = np.array(array, dtype=np.float64)
    out[np.ix_(objects, objects)] = 0.0
    return out
