"""Reinvigoration against particle decay: fresh particles from rooms, neighbours, detections, free space.

Input: an object's size, its relational sources (rooms with B(R_i,room = In), neighbours j with
their particles and B(R_ij)), the view's detections of its class and a free-space sampler.
Output: new particle positions (n, 3) [m] that the filter writes over randomly chosen resampled
particles before weighting (they are then weighted like every other particle; no importance
correction, as in the paper).

Placement for a neighbour j, relation r drawn with probability proportional to B(R_ij = r) over
In/On/Contain/Support/Proximity, anchor x_j drawn from j's particles by weight, h = half size:

* In (i in j):        x = x_j + U(-h_j, h_j)
* Contain (j in i):   x = x_j + U(-h_i, h_i)
* On (i on j):        x_xy = x_j,xy + U(-h_j,xy, h_j,xy),  x_z = x_j,z + h_j,z + h_i,z
* Support (j on i):   x_xy = x_j,xy + U(-h_i,xy, h_i,xy),  x_z = x_j,z - h_j,z - h_i,z
* Proximity:          x = x_j + N(0, diag(sigma_ij^2)), the Proximity Gaussian of the context

so that the predicate of r holds for the drawn position (In/Contain also need the sizes to fit,
a property of the two classes).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from slim_fg.location_belief.config import ContextConfig
from slim_fg.location_belief.particles import FreeSpaceSampler, RoomRegion
from slim_fg.location_belief.potentials import proximity_sigma
from slim_fg.relation_graph.relations import Relation

__all__ = ["NeighbourSource", "RoomSource", "draw_reinvigoration", "place_by_relation"]

_PLACEABLE = np.array([Relation.IN, Relation.ON, Relation.CONTAIN, Relation.SUPPORT, Relation.PROXIMITY])


@dataclass(frozen=True)
class NeighbourSource:
    """A related object j as a source: its particles (L, 3) [m], weights (L,), size (3,), B(R_ij) (6,)."""

    positions: NDArray[np.float64]
    weights: NDArray[np.float64]
    size_m: NDArray[np.float64]
    belief: NDArray[np.float64]

    @property
    def strength(self) -> float:
        """Source weight 1 - B(R_ij = Disjoint)."""
        return float(1.0 - self.belief[Relation.DISJOINT])




@dataclass(frozen=True)
class RoomSource:
    """A room as a source, with weight B(R_i,room = In)."""

    room: RoomRegion
    belief_in: float


def place_by_relation(
    relations: NDArray[np.intp],
    anchors: NDArray[np.float64],
    size_i: NDArray[np.float64],
    size_j: NDArray[np.float64],
    config: ContextConfig,
    *,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """Positions of i that satisfy relation ``relations[k]`` against j at ``anchors[k]``.

    Parameters
    ----------
    relations : (n,) relation state indices (In, On, Contain, Support or Proximity).
    anchors : (n, 3) positions of j [m].
    size_i : (3,) full size of i [m].
    size_j : (3,) or (n, 3) full size of j (per row when the anchors belong to several objects).
    config : for the Proximity Gaussian's spread.
    rng : generator.

    Returns
    -------
    (n, 3) positions [m] (module docstring gives the placement rules).
    """
    n = relations.shape[0]
    s_i = np.broadcast_to(np.asarray(size_i, dtype=np.float64), (n, 3))
    s_j = np.broadcast_to(np.asarray(size_j, dtype=np.float64), (n, 3))
    h_i, h_j = s_i / 2.0, s_j / 2.0
    xy = np.array([1.0, 1.0, 0.0])
    # Per relation (rows In, On, Contain, Support, Proximity = state indices 0..4): the uniform
    # half-width, the Gaussian std and the fixed offset of the placement, per axis.
    width = np.stack([h_j, h_j * xy, h_i, h_i * xy, np.zeros_like(h_i)], axis=1)  # (n, 5, 3)
    std = np.zeros((n, 5, 3))
    std[:, Relation.PROXIMITY] = proximity_sigma(s_i, s_j, config)
    shift = np.zeros((n, 5, 3))
    shift[:, Relation.ON, 2] = h_j[:, 2] + h_i[:, 2]
    shift[:, Relation.SUPPORT, 2] = -(h_j[:, 2] + h_i[:, 2])
    rows = np.arange(n)
    u = rng.uniform(-1.0, 1.0, size=(n, 3))
    g = rng.normal(size=(n, 3))
    result: NDArray[np.float64] = (
        anchors + u * width[rows, relations] + g * std[rows, relations] + shift[rows, relations]
    )
    return result


def _draw_by_cumulative(cumulative: NDArray[np.float64], rng: np.random.Generator) -> NDArray[np.intp]:
    """One index per row of ``cumulative`` (n, K) (rows: cumulative weights, last entry the total)."""
    u = rng.random(cumulative.shape[0]) * cumulative[:, -1]
    idx: NDArray[np.intp] = np.minimum((u[:, None] >= cumulative).sum(axis=1), cumulative.shape[1] - 1)
    return idx


def _draw_relational(
    n: int,
    size_i: NDArray[np.float64],
    rooms: Sequence[RoomSource],
    neighbours: Sequence[NeighbourSource],
    config: ContextConfig,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    strengths = np.array([r.belief_in for r in rooms] + [nb.strength for nb in neighbours], dtype=np.float64)
    if n == 0 or strengths.size == 0 or strengths.sum() <= 0:
        return np.empty((0, 3))
    counts = rng.multinomial(n, strengths / strengths.sum())
    parts: list[NDArray[np.float64]] = []
    for room, count in zip(rooms, counts[: len(rooms)], strict=True):  # a loop over room sources
        if count:
            parts.append(room.room.sample(int(count), rng=rng))
    nb_counts = counts[len(rooms) :]
    if nb_counts.sum():
        used = [neighbours[int(k)] for k in np.flatnonzero(nb_counts)]
        src = np.repeat(np.arange(len(used)), nb_counts[nb_counts > 0])  # source of each new particle
        rel_cum = np.cumsum(np.stack([nb.belief[_PLACEABLE] for nb in used]), axis=1)
        relations = _PLACEABLE[_draw_by_cumulative(rel_cum[src], rng)]
        if len({nb.weights.size for nb in used}) == 1:  # the usual case: every belief has M
            weight_cum = np.cumsum(np.stack([nb.weights for nb in used]), axis=1)
            anchors = np.stack([nb.positions for nb in used])[src, _draw_by_cumulative(weight_cum[src], rng)]
        else:
            anchors = np.vstack(
                [used[s].positions[_draw_by_cumulative(np.cumsum(used[s].weights)[None, :], rng)] for s in src]
            )
        sizes_j = np.stack([nb.size_m for nb in used])[src]
        parts.append(place_by_relation(relations, anchors, size_i, sizes_j, config, rng=rng))
    return np.vstack(parts)


def draw_reinvigoration(
    n_relational: int,
    n_uniform: int,
    n_detection: int,
    *,
    size_i: NDArray[np.float64],
    rooms: Sequence[RoomSource],
    neighbours: Sequence[NeighbourSource],
    free_space: FreeSpaceSampler | None,
    detected_positions: NDArray[np.float64],
    detection_sigma_m: NDArray[np.float64] | float,
    config: ContextConfig,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """Draw fresh particles for one object.

    Parameters
    ----------
    n_relational : particles from rooms (by B(In)) and neighbours (by 1 - B(Disjoint)).
    n_uniform : particles uniform in free space.
    n_detection : particles around the detections of the object's class, N(p_d, sigma^2 I),
        detection d chosen uniformly.
    size_i : (3,) the object's full size [m].
    rooms, neighbours : the relational sources.
    free_space : the free-space sampler or None.
    detected_positions : (D, 3) detected centres [m].
    detection_sigma_m : (3,) per-axis std [m] around a detection.
    config : context settings (Proximity spread).
    rng : the object's generator.

    Returns
    -------
    (k, 3) positions [m], k <= n_relational + n_uniform + n_detection. When a kind of source is
    missing its share moves to the other kind (relational <-> uniform); detections are drawn only
    when there are detections.
    """
    has_relational = any(r.belief_in > 0 for r in rooms) or any(nb.strength > 0 for nb in neighbours)
    if not has_relational:
        n_uniform, n_relational = n_uniform + n_relational, 0
    if free_space is None:
        n_relational, n_uniform = (n_relational + n_uniform, 0) if has_relational else (0, 0)
    parts = [_draw_relational(n_relational, size_i, rooms, neighbours, config, rng)]
    if n_uniform and free_space is not None:
        parts.append(np.asarray(free_space(n_uniform, rng), dtype=np.float64).reshape(-1, 3))
    if n_detection and detected_positions.shape[0]:
        which = rng.integers(0, detected_positions.shape[0], size=n_detection)
        parts.append(detected_positions[which] + rng.normal(size=(n_detection, 3)) * detection_sigma_m)
    return np.vstack(parts)
