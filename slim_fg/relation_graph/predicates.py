"""Geometric predicates that define the six SLiM relations on axis-aligned boxes.

Input: boxes given by centre ``(x, y, z)`` [m] and full size ``(sx, sy, sz)`` [m] in the world
frame (z up), any leading shape that numpy can broadcast. Output: the relation of box ``a`` (the
subject) to box ``b`` (the object), one-hot over ``RELATIONS`` order (In, On, Contain, Support,
Proximity, Disjoint), or as a state index.

The relation algebra (``slim_fg.relation_graph.relations``), the consistency factor F_LC
(``consistency_factor``) and the particle filter's context potential all use these predicates, so
"``a`` is on ``b``" means the same thing in every stage.

Definitions (``h = size / 2`` is the half size, ``cfg`` the :class:`PredicateConfig`):

* ``inside(a, b)``: ``|c_a - c_b| <= h_b`` on all three axes (a's centre lies in b's closed box),
  ``s_a <= s_b`` on every axis and ``s_a < s_b`` on at least one (a fits in b and is strictly
  smaller). The strictness makes ``inside(a, b)`` and ``inside(b, a)`` exclusive.
* ``resting_on(a, b)``: ``|c_a,xy - c_b,xy| <= h_b,xy`` (a's footprint centre over b's top face),
  ``|(c_a,z - h_a,z) - (c_b,z + h_b,z)| <= cfg.on_tolerance_m`` (a's bottom at b's top) and
  ``c_a,z > c_b,z`` (a is the upper box, which makes ``resting_on(a, b)`` and
  ``resting_on(b, a)`` exclusive).
* ``gap(a, b)``: the Euclidean distance between the two closed boxes (0 when they touch or overlap).

The relation is the first of these that holds (the precedence):

1. In        = ``inside(a, b)``
2. Contain   = ``inside(b, a)``
3. On        = ``resting_on(a, b)``
4. Support   = ``resting_on(b, a)``
5. Proximity = ``gap(a, b) < cfg.proximity_distance_m``
6. Disjoint  = otherwise

Because each inverse pair is exclusive and the precedence lists a relation and its inverse next
to each other, ``relation_of(b, a) == INVERSE_INDEX[relation_of(a, b)]`` holds exactly for every
pair of boxes.

All comparisons allow :data:`GEOMETRY_TOLERANCE_M` (1 nm) of floating-point rounding, so that
boxes with flush faces (a book flush with a shelf's side, sizes like 0.7999999999) get the
relation that exact arithmetic gives.

Rooms are boxes too: a room is the region box from its floor to its ceiling over its footprint, so
"object In room" is "the object's centre lies inside the room's footprint and height" (the object
always fits). Which relations are *allowed* between entity kinds (a room is never In or On an
object, two rooms are never In/On each other) is decided by the kind masks in
``consistency_factor``, not here: these predicates are purely geometric.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from slim_fg.relation_graph.relations import N_RELATIONS, Relation

__all__ = [
    "DEFAULT_PREDICATES",
    "GEOMETRY_TOLERANCE_M",
    "PredicateConfig",
    "box_from_bounds",
    "box_gap",
    "inside",
    "relation_masks",
    "relation_of",
    "resting_on",
]

#: Slack [m] for floating-point rounding in every comparison (far below any physical scale).
GEOMETRY_TOLERANCE_M = 1e-9


@dataclass(frozen=True)
class PredicateConfig:
    """Thresholds of the geometric relation predicates.

    Parameters
    ----------
    on_tolerance_m : float
        Largest distance [m] between the subject's bottom face and the object's top face for
        "subject On object". Default 0.05 m: a few centimetres of detection or map noise.
    proximity_distance_m : float
        Boxes whose gap (closest distance between the two boxes) is below this [m] and that are in
        no stronger relation are in Proximity. Default 0.5 m: roughly "within arm's reach" of the
        other object's surface, which is the scale of the paper's proximity Gaussian.
    """

    on_tolerance_m: float = 0.05
    proximity_distance_m: float = 0.5

    def __post_init__(self) -> None:
        for name in ("on_tolerance_m", "proximity_distance_m"):
            value = getattr(self, name)
            if not isinstance(value, int | float) or not np.isfinite(value) or value < 0:
                raise ValueError(f"PredicateConfig.{name} must be a finite number >= 0, got {value!r}")


#: The default thresholds (a module-level instance, usable as a default argument).
DEFAULT_PREDICATES = PredicateConfig()


def _as_boxes(
    center_a: ArrayLike, size_a: ArrayLike, center_b: ArrayLike, size_b: ArrayLike
) -> tuple[NDArray[np.float64], ...]:
    """Check and broadcast the four box arrays to one shape (..., 3)."""
    arrays = []
    for name, value in (
        ("center_a", center_a),
        ("size_a", size_a),
        ("center_b", center_b),
        ("size_b", size_b),
    ):
        arr = np.asarray(value, dtype=np.float64)
        if arr.ndim == 0 or arr.shape[-1] != 3:
            raise ValueError(f"{name} must have a last axis of size 3 (x, y, z) [m], got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} contains NaN or infinite values")
        if name.startswith("size") and np.any(arr < 0):
            raise ValueError(f"{name} must be >= 0 (full box sizes in metres), got min {arr.min()}")
        arrays.append(arr)
    try:
        return tuple(np.broadcast_arrays(*arrays))
    except ValueError:
        shapes = ", ".join(str(a.shape) for a in arrays)
        raise ValueError(f"box arrays do not broadcast together: shapes {shapes}") from None


def box_from_bounds(lower: ArrayLike, upper: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Centre and full size of the box with corners ``lower`` and ``upper``.

    Parameters
    ----------
    lower, upper : array_like, shape (..., 3)
        Minimum and maximum corners [m], e.g. a room's ``(x_min, y_min, floor_z)`` and
        ``(x_max, y_max, ceiling_z)``.

    Returns
    -------
    center, size : ndarray, shape (..., 3)
        Box centre [m] and full size [m].

    Raises
    ------
    ValueError
        If a shape is not (..., 3) or ``upper < lower`` somewhere.
    """
    lo = np.asarray(lower, dtype=np.float64)
    hi = np.asarray(upper, dtype=np.float64)
    if lo.ndim == 0 or lo.shape[-1] != 3 or hi.ndim == 0 or hi.shape[-1] != 3:
        raise ValueError(f"bounds must have a last axis of size 3, got shapes {lo.shape} and {hi.shape}")
    if np.any(hi < lo):
        raise ValueError("upper bound is below the lower bound on some axis; pass (min corner, max corner)")
    return (lo + hi) / 2.0, hi - lo


def inside(
    center_a: ArrayLike, size_a: ArrayLike, center_b: ArrayLike, size_b: ArrayLike
) -> NDArray[np.bool_]:
    """Whether box a lies In box b: a's centre in b's closed box and a strictly smaller.

    Parameters
    ----------
    center_a, size_a, center_b, size_b : array_like, shape (..., 3)
        Box centres and full sizes [m]; leading axes broadcast.

    Returns
    -------
    ndarray of bool, shape (...)
    """
    ca, sa, cb, sb = _as_boxes(center_a, size_a, center_b, size_b)
    return _inside(ca, sa, cb, sb)


def _inside(
    ca: NDArray[np.float64], sa: NDArray[np.float64], cb: NDArray[np.float64], sb: NDArray[np.float64]
) -> NDArray[np.bool_]:
    e = GEOMETRY_TOLERANCE_M
    centre_in = np.all(np.abs(ca - cb) <= sb / 2.0 + e, axis=-1)
    fits = np.all(sa <= sb + e, axis=-1) & np.any(sa < sb - e, axis=-1)
    return centre_in & fits


def resting_on(
    center_a: ArrayLike,
    size_a: ArrayLike,
    center_b: ArrayLike,
    size_b: ArrayLike,
    config: PredicateConfig = DEFAULT_PREDICATES,
) -> NDArray[np.bool_]:
    """Whether box a rests On box b (footprint centre over b's top, bottom at b's top).

    Parameters
    ----------
    center_a, size_a, center_b, size_b : array_like, shape (..., 3)
        Box centres and full sizes [m]; leading axes broadcast.
    config : PredicateConfig
        ``on_tolerance_m`` is the allowed bottom-to-top distance [m].

    Returns
    -------
    ndarray of bool, shape (...)
    """
    ca, sa, cb, sb = _as_boxes(center_a, size_a, center_b, size_b)
    return _resting_on(ca, sa, cb, sb, config.on_tolerance_m)


def _resting_on(
    ca: NDArray[np.float64],
    sa: NDArray[np.float64],
    cb: NDArray[np.float64],
    sb: NDArray[np.float64],
    tol_m: float,
) -> NDArray[np.bool_]:
    e = GEOMETRY_TOLERANCE_M
    over_top = np.all(np.abs(ca[..., :2] - cb[..., :2]) <= sb[..., :2] / 2.0 + e, axis=-1)
    bottom_a = ca[..., 2] - sa[..., 2] / 2.0
    top_b = cb[..., 2] + sb[..., 2] / 2.0
    touching = np.abs(bottom_a - top_b) <= tol_m + e
    above = ca[..., 2] > cb[..., 2] + e
    return over_top & touching & above


def box_gap(
    center_a: ArrayLike, size_a: ArrayLike, center_b: ArrayLike, size_b: ArrayLike
) -> NDArray[np.float64]:
    """Euclidean distance [m] between two closed axis-aligned boxes (0 if they touch or overlap).

    Parameters
    ----------
    center_a, size_a, center_b, size_b : array_like, shape (..., 3)
        Box centres and full sizes [m]; leading axes broadcast.

    Returns
    -------
    ndarray of float, shape (...)
    """
    ca, sa, cb, sb = _as_boxes(center_a, size_a, center_b, size_b)
    return _gap(ca, sa, cb, sb)


def _gap(
    ca: NDArray[np.float64], sa: NDArray[np.float64], cb: NDArray[np.float64], sb: NDArray[np.float64]
) -> NDArray[np.float64]:
    separation = np.maximum(np.abs(ca - cb) - (sa + sb) / 2.0, 0.0)
    return np.sqrt(np.sum(separation * separation, axis=-1))


def relation_masks(
    center_a: ArrayLike,
    size_a: ArrayLike,
    center_b: ArrayLike,
    size_b: ArrayLike,
    config: PredicateConfig = DEFAULT_PREDICATES,
) -> NDArray[np.bool_]:
    """One-hot relation of box a (subject) to box b (object), in ``RELATIONS`` order.

    Exactly one entry per box pair is True; the precedence is In, Contain, On, Support,
    Proximity, Disjoint (see the module docstring for the definitions). Swapping a and b gives
    the inverse relation.

    Parameters
    ----------
    center_a, size_a : array_like, shape (..., 3)
        Subject box centre and full size [m].
    center_b, size_b : array_like, shape (..., 3)
        Object box centre and full size [m]. All four broadcast together, e.g. particles
        ``(M, 1, 3)`` against landmarks ``(1, L, 3)`` give ``(M, L, 6)``.
    config : PredicateConfig
        Thresholds (On tolerance, proximity distance).

    Returns
    -------
    ndarray of bool, shape (..., 6)
        ``masks[..., r]`` is True where the relation is ``Relation(r)``.

    Raises
    ------
    ValueError
        If a last axis is not 3, sizes are negative, values are not finite, or shapes do not
        broadcast.
    """
    ca, sa, cb, sb = _as_boxes(center_a, size_a, center_b, size_b)
    raw = np.empty((*ca.shape[:-1], N_RELATIONS), dtype=bool)
    raw[..., Relation.IN] = _inside(ca, sa, cb, sb)
    raw[..., Relation.CONTAIN] = _inside(cb, sb, ca, sa)
    raw[..., Relation.ON] = _resting_on(ca, sa, cb, sb, config.on_tolerance_m)
    raw[..., Relation.SUPPORT] = _resting_on(cb, sb, ca, sa, config.on_tolerance_m)
    raw[..., Relation.PROXIMITY] = _gap(ca, sa, cb, sb) < config.proximity_distance_m - GEOMETRY_TOLERANCE_M
    raw[..., Relation.DISJOINT] = True
    # Precedence order as state indices: In, Contain, On, Support, Proximity, Disjoint.
    order = np.array(
        [Relation.IN, Relation.CONTAIN, Relation.ON, Relation.SUPPORT, Relation.PROXIMITY, Relation.DISJOINT]
    )
    first = order[np.argmax(raw[..., order], axis=-1)]
    masks: NDArray[np.bool_] = first[..., None] == np.arange(N_RELATIONS)
    return masks


def relation_of(
    center_a: ArrayLike,
    size_a: ArrayLike,
    center_b: ArrayLike,
    size_b: ArrayLike,
    config: PredicateConfig = DEFAULT_PREDICATES,
) -> NDArray[np.intp]:
    """State index (``Relation`` value) of the relation of box a to box b.

    Same arguments as :func:`relation_masks`; returns an int array of shape ``(...)``.
    """
    return np.argmax(relation_masks(center_a, size_a, center_b, size_b, config), axis=-1).astype(np.intp)
