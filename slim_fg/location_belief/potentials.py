"""The three CRF potentials of SLiM (paper eq. 1-3), vectorised over particles.

Input: particle positions (M, 3) [m], object sizes, the view's region test and detections, the
relation marginals B(R_ij). Output: log potentials per particle, ready to add to log weights.

* prediction phi_p: a Gaussian step (see :func:`predict_positions`);
* measurement phi_m: :func:`log_measurement_potential`;
* context phi_c (eq. 3): :func:`context_potential` for object pairs (batched over edges, the
  sum over j's weighted particles done in one ``einsum``), :func:`log_room_potential` for rooms.

In/On/Contain/Support come from :func:`slim_fg.relation_graph.predicates.relation_masks`, the same
predicates the relation algebra uses.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from slim_fg.location_belief.config import ContextConfig, MeasurementConfig
from slim_fg.relation_graph.predicates import relation_masks
from slim_fg.relation_graph.relations import Relation

__all__ = [
    "box_relation_masks",
    "context_potential",
    "detection_sigma",
    "log_measurement_potential",
    "log_room_potential",
    "predict_positions",
    "proximity_sigma",
    "reference_context_potential",
]

_BOX = slice(0, 4)  # In, On, Contain, Support in RELATIONS order


def predict_positions(
    positions: NDArray[np.float64], sigma_m: NDArray[np.float64], *, rng: np.random.Generator
) -> NDArray[np.float64]:
    """Sample o_t ~ phi_p(o_t, o_{t-1}): add N(0, diag(sigma_m^2)) to each particle.

    Parameters
    ----------
    positions : (M, 3) resampled particles o_{t-1} [m].
    sigma_m : (3,) per-axis step std [m].
    rng : the object's generator.

    Returns
    -------
    (M, 3) predicted particles [m].
    """
    result: NDArray[np.float64] = positions + rng.normal(size=positions.shape) * sigma_m
    return result


def detection_sigma(size_m: NDArray[np.float64], config: MeasurementConfig) -> NDArray[np.float64]:
    """(3,) per-axis std [m] of the detection neighbourhood: ``detection_sigma_m + factor * size``."""
    result: NDArray[np.float64] = config.detection_sigma_m + config.detection_size_factor * np.asarray(size_m, dtype=np.float64)
    return result


def log_measurement_potential(
    positions: NDArray[np.float64],
    in_region: NDArray[np.bool_] | None,
    detected_positions: NDArray[np.float64],
    sigma_m: NDArray[np.float64] | float,
    config: MeasurementConfig,
) -> NDArray[np.float64]:
    """log phi_m for each particle (paper eq. 2 with a Gaussian match).

    Parameters
    ----------
    positions : (M, 3) particles [m].
    in_region : (M,) bool, particle in the effective region E of the view for this class; None
        when the view has no region (every particle counts as outside E).
    detected_positions : (D, 3) detected centres of this object's class [m] (D may be 0).
    sigma_m : (3,) per-axis std [m] of the match Gaussian (or one number for all axes).
    config : P_TP, P_FP, P_TN, P_FN.

    Returns
    -------
    (M,) log potentials; ``-inf`` where a probability of 0 makes a particle impossible.

    Notes
    -----
    No detection: ``P_FN`` in E, ``P_TN`` outside. With detections:
    ``m P_TP + (1 - m) P_FP q`` with ``m = max_d exp(-|x - p_d|^2 / (2 sigma^2))`` and
    ``q = P_FN / P_TN`` in E (1 outside; q = 1 if P_TN = 0).
    """
    m = positions.shape[0]
    inside = np.zeros(m, dtype=bool) if in_region is None else np.asarray(in_region, dtype=bool)
    with np.errstate(divide="ignore"):
        if detected_positions.shape[0] == 0:
            phi = np.where(inside, config.p_fn, config.p_tn)
            return np.log(phi)
        diff = (positions[:, None, :] - detected_positions[None, :, :]) / np.asarray(sigma_m, dtype=np.float64)
        sq = np.einsum("mdk,mdk->md", diff, diff)
        match = np.exp(-0.5 * np.min(sq, axis=1))
        q_in = config.p_fn / config.p_tn if config.p_tn > 0 else 1.0
        unmatched = config.p_fp * np.where(inside, q_in, 1.0)
        phi = match * config.p_tp + (1.0 - match) * unmatched
        return np.log(phi)


def proximity_sigma(size_i: NDArray[np.float64], size_j: NDArray[np.float64], config: ContextConfig) -> NDArray[np.float64]:
    """Per-axis std [m] of the Proximity Gaussian, ``base + factor * (s_i + s_j) / 2`` (..., 3)."""
    result: NDArray[np.float64] = config.proximity_base_m + config.proximity_size_factor * (size_i + size_j) / 2.0
    return result


def box_relation_masks(
    offsets: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    size_i: NDArray[np.float64],
    size_j: NDArray[np.float64],
    on_tolerance_m: float,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_]]:
    """In, On, Contain, Support masks of box i against box j, from the centre offsets.

    The same predicates and precedence as
    :func:`slim_fg.relation_graph.predicates.relation_masks` (In, Contain, On, Support, so at most
    one mask is True per pair), evaluated from ``d = c_i - c_j`` with one array per axis;
    ``tests/test_belief_potentials.py`` checks it equals ``relation_masks`` on random and
    boundary boxes. It is the hot path of the context potential.

    Parameters
    ----------
    offsets : (dx, dy, dz), each of shape S: c_i - c_j per axis [m].
    size_i, size_j : full sizes [m], shape S + (3,) or broadcastable to it.
    on_tolerance_m : the predicates' On tolerance [m].

    Returns
    -------
    in_, on_, contain, support : bool arrays of shape S, one-hot across the four.
    """
    fits_ij = np.all(size_i <= size_j, axis=-1) & np.any(size_i < size_j, axis=-1)
    fits_ji = np.all(size_j <= size_i, axis=-1) & np.any(size_j < size_i, axis=-1)
    h_i, h_j = size_i / 2.0, size_j / 2.0
    s_iz, s_jz = size_i[..., 2], size_j[..., 2]
    ax, ay, az = (np.abs(d) for d in offsets)
    dz = offsets[2]
    shape = np.broadcast_shapes(ax.shape, fits_ij.shape)
    none = np.zeros(shape, dtype=bool)
    in_xy_j = (ax <= h_j[..., 0]) & (ay <= h_j[..., 1])
    in_xy_i = (ax <= h_i[..., 0]) & (ay <= h_i[..., 1])
    # Fitting is a property of the two sizes: In (Contain) is skipped when no pair fits. In and
    # Contain exclude each other, as their fit conditions do.
    in_ = fits_ij & in_xy_j & (az <= h_j[..., 2]) if fits_ij.any() else none
    contain = fits_ji & in_xy_i & (az <= h_i[..., 2]) if fits_ji.any() else np.zeros(shape, dtype=bool)
    on_ = in_xy_j & (np.abs((dz - s_iz / 2.0) - s_jz / 2.0) <= on_tolerance_m) & (dz > 0.0)
    support = in_xy_i & (np.abs((0.0 - s_jz / 2.0) - (dz + s_iz / 2.0)) <= on_tolerance_m) & (dz < 0.0)
    # Precedence In > Contain > On > Support. On/Support (|d_z| >= h_iz + h_jz - tol) can meet In
    # (|d_z| <= h_jz) only if h_iz <= tol, and Contain (|d_z| <= h_iz) only if h_jz <= tol; On
    # (d_z > 0) and Support (d_z < 0) never meet. The masking is done only where it can matter.
    margin = on_tolerance_m * (1.0 + 1e-9) + 1e-12
    if fits_ij.any() and np.any(s_iz / 2.0 <= margin):
        on_ &= ~in_
        support &= ~in_
    if fits_ji.any() and np.any(s_jz / 2.0 <= margin):
        on_ &= ~contain
        support &= ~contain
    return in_, on_, contain, support


def _quadratic_distance(
    x_i: NDArray[np.float64], x_j: NDArray[np.float64], coef: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(E, M, L) ``sum_a coef_a (x_i,a - x_j,a)^2`` by the expansion a^2 + b^2 - 2ab (one matmul).

    Round-off can leave values a few 1e-15 below 0; callers only compare or exponentiate them.
    """
    c = coef[:, None, :]
    n_e, m, n_l = x_i.shape[0], x_i.shape[1], x_j.shape[1]
    # [-2 c x_i, |x_i|_c^2, 1] . [x_j, 1, |x_j|_c^2]: the whole expansion in one matmul.
    left = np.empty((n_e, m, 5))
    left[..., :3] = -2.0 * c * x_i
    left[..., 3] = (x_i * x_i * c).sum(axis=-1)
    left[..., 4] = 1.0
    right = np.empty((n_e, 5, n_l))
    right[:, :3, :] = x_j.transpose(0, 2, 1)
    right[:, 3, :] = 1.0
    right[:, 4, :] = (x_j * x_j * c).sum(axis=-1)
    q: NDArray[np.float64] = np.matmul(left, right)
    return q


#: Share of candidate pairs in a chunk above which the exact terms are computed densely.
_DENSE_SHARE = 0.2
#: Particle pairs per batch of the dense path (its many temporaries stay in the CPU cache).
_DENSE_PAIRS = 2**15


def _mixture(
    b: NDArray[np.float64],
    in_: NDArray[np.bool_],
    on_: NDArray[np.bool_],
    contain: NDArray[np.bool_],
    support: NDArray[np.bool_],
    gauss: NDArray[np.float64],
    disjoint_floor: float,
) -> NDArray[np.float64]:
    """Eq. 3's mixture sum_r B_r phi_r for particle pairs (any shape broadcasting with ``b``'s
    relation axis 1 removed): 0/1 box predicates, the Proximity Gaussian, and
    phi_Disjoint = max(1 - the others, disjoint_floor)."""
    any_box = in_ | on_ | contain | support
    result: NDArray[np.float64] = (
        b[:, Relation.IN] * in_
        + b[:, Relation.ON] * on_
        + b[:, Relation.CONTAIN] * contain
        + b[:, Relation.SUPPORT] * support
        + b[:, Relation.PROXIMITY] * gauss
        + b[:, Relation.DISJOINT] * np.maximum(1.0 - any_box - gauss, disjoint_floor)
    )
    return result


def _dense_pair_potential(
    x_i: NDArray[np.float64],
    size_i: NDArray[np.float64],
    x_j: NDArray[np.float64],
    w_j: NDArray[np.float64],
    size_j: NDArray[np.float64],
    belief: NDArray[np.float64],
    gauss: NDArray[np.float64],
    config: ContextConfig,
) -> NDArray[np.float64]:
    """Eq. 3 for every pair of a batch of edges, given the Proximity Gaussian (E, M, L)."""
    d = tuple(x_i[:, :, None, a] - x_j[:, None, :, a] for a in range(3))  # 3 x (E, M, L)
    in_, on_, contain, support = box_relation_masks(
        d,  # type: ignore[arg-type]
        size_i[:, None, None, :],
        size_j[:, None, None, :],
        config.predicates.on_tolerance_m,
    )
    pot = _mixture(belief[:, :, None, None], in_, on_, contain, support, gauss, config.disjoint_floor)
    result: NDArray[np.float64] = np.einsum("eml,el->em", pot, w_j)
    return result


def _pair_potential_chunk(
    x_i: NDArray[np.float64],
    size_i: NDArray[np.float64],
    x_j: NDArray[np.float64],
    w_j: NDArray[np.float64],
    size_j: NDArray[np.float64],
    belief: NDArray[np.float64],
    config: ContextConfig,
) -> NDArray[np.float64]:
    """phi_c for a batch of edges: (E, M) = sum_l w_j^l sum_r B_r phi_r(x_i^k, x_j^l).

    The Proximity Gaussian g comes from a quadratic form (one matmul per edge). Where no box
    predicate can hold and g < 1 - disjoint_floor, the pair potential is
    ``B_D (1 - g) + B_P g = B_D + (B_P - B_D) g``, linear in g, so its sum over l is one
    matrix-vector product. The candidate pairs where a box predicate may hold (inside the
    Gaussian's ellipsoid through the corners of the box that bounds all four predicates) or where
    the floor is active are recomputed exactly with :func:`box_relation_masks`: on their own
    when they are few, or for the whole chunk when they are many (clustered scenes).
    """
    m = x_i.shape[1]
    centre = x_j.mean(axis=1, keepdims=True)  # conditioning of the expansion
    xi, xj = x_i - centre, x_j - centre
    inv2 = 0.5 / proximity_sigma(size_i, size_j, config) ** 2  # (E, 3)
    q = _quadratic_distance(xi, xj, inv2)  # g = exp(-q)
    b_p, b_d = belief[:, Relation.PROXIMITY], belief[:, Relation.DISJOINT]
    tol = config.predicates.on_tolerance_m
    # Every box predicate needs |d_x| <= H_x, |d_y| <= H_y, |d_z| <= H_z with H the larger half
    # size in x/y and h_i,z + h_j,z + tol in z; on that box q <= sum_a inv2_a H_a^2 (its corner).
    # The Disjoint floor is active where g >= 1 - floor, i.e. q <= -log(1 - floor).
    big = np.maximum(size_i, size_j) / 2.0
    big[:, 2] = (size_i[:, 2] + size_j[:, 2]) / 2.0 + tol
    q_floor = -np.log1p(-min(config.disjoint_floor, 1.0 - 1e-12)) if config.disjoint_floor > 0 else -1.0
    limit = (np.maximum(np.sum(inv2 * big * big, axis=1), q_floor) * (1.0 + 1e-9) + 1e-12)[:, None, None]
    stride = max(1, m // 16)  # estimate the share of candidate pairs on a subsample first
    share = float(np.mean(q[:, ::stride, ::stride] <= limit))
    gauss = np.exp(np.negative(q, out=q), out=q)
    if share > _DENSE_SHARE:
        dense: NDArray[np.float64] = np.empty(x_i.shape[:2])
        step = max(1, _DENSE_PAIRS // max(1, m * x_j.shape[1]))
        for start in range(0, x_i.shape[0], step):  # sub-batches of edges, not a particle loop
            sl = slice(start, start + step)
            dense[sl] = _dense_pair_potential(
                x_i[sl], size_i[sl], x_j[sl], w_j[sl], size_j[sl], belief[sl], gauss[sl], config
            )
        return dense
    near = gauss >= np.exp(-limit)  # q <= limit
    out = b_d[:, None] * w_j.sum(axis=1)[:, None] + (b_p - b_d)[:, None] * np.einsum("eml,el->em", gauss, w_j)
    candidates = np.flatnonzero(near)
    if candidates.size:
        edge, k, lj = np.unravel_index(candidates, near.shape)
        dd = x_i[edge, k] - x_j[edge, lj]  # exact offsets (n, 3)
        g = np.exp(-np.sum(dd * dd * inv2[edge], axis=1))
        in_, on_, contain, support = box_relation_masks(
            (dd[:, 0], dd[:, 1], dd[:, 2]), size_i[edge], size_j[edge], tol
        )
        exact = _mixture(belief[edge], in_, on_, contain, support, g, config.disjoint_floor)
        linear = b_d[edge] + (b_p[edge] - b_d[edge]) * gauss[edge, k, lj]
        correction = np.bincount(edge * m + k, weights=w_j[edge, lj] * (exact - linear), minlength=out.size)
        out += correction.reshape(out.shape)
    return out


def reference_context_potential(
    x_i: NDArray[np.float64],
    size_i: NDArray[np.float64],
    x_j: NDArray[np.float64],
    w_j: NDArray[np.float64],
    size_j: NDArray[np.float64],
    belief: NDArray[np.float64],
    config: ContextConfig,
) -> NDArray[np.float64]:
    """Slow, obvious eq. 3 with ``relation_masks`` itself (the tests' reference). Same as
    :func:`context_potential`."""
    offsets = x_i[:, :, None, :] - x_j[:, None, :, :]
    masks = relation_masks(x_i[:, :, None, :], size_i[:, None, None, :], x_j[:, None, :, :], size_j[:, None, None, :], config.predicates)
    box = masks[..., _BOX].astype(np.float64)
    var = proximity_sigma(size_i, size_j, config)[:, None, None, :] ** 2
    gauss = np.exp(-0.5 * np.sum(offsets**2 / var, axis=-1))
    disjoint = np.maximum(1.0 - box.sum(axis=-1) - gauss, config.disjoint_floor)
    pot = (
        np.einsum("emlr,er->eml", box, belief[:, _BOX])
        + belief[:, None, None, Relation.PROXIMITY] * gauss
        + belief[:, None, None, Relation.DISJOINT] * disjoint
    )
    result: NDArray[np.float64] = np.maximum(np.einsum("eml,el->em", pot, w_j), config.pair_floor)
    return result


def context_potential(
    x_i: NDArray[np.float64],
    size_i: NDArray[np.float64],
    x_j: NDArray[np.float64],
    w_j: NDArray[np.float64],
    size_j: NDArray[np.float64],
    belief: NDArray[np.float64],
    config: ContextConfig,
) -> NDArray[np.float64]:
    """Context potential of eq. 3 for E edges (i, j), summed over j's weighted particles.

    ``phi(x_i^k) = max(sum_l w_j^l sum_r B(R_ij = r) phi_r(x_i^k, x_j^l), pair_floor)``, with
    phi_r in {In, On, Contain, Support} the 0/1 predicates on the two boxes, phi_Proximity the
    Gaussian ``exp(-1/2 sum_a d_a^2 / sigma_a^2)`` (``sigma`` from :func:`proximity_sigma``, d the
    offset of the two centres) and ``phi_Disjoint = max(1 - sum of the other five, disjoint_floor)``.

    Parameters
    ----------
    x_i : (E, M, 3) particles of each edge's subject i [m].
    size_i : (E, 3) full size of i [m].
    x_j : (E, L, 3) particles of the neighbour j at t-1 [m] (L = M, or C representatives).
    w_j : (E, L) their normalised weights.
    size_j : (E, 3) full size of j [m].
    belief : (E, 6) B(R_ij) in RELATIONS order.
    config : context settings (floors, proximity spread, predicate thresholds, chunk size).

    Returns
    -------
    (E, M) potentials in [pair_floor, 1].
    """
    n_edges, m = x_i.shape[:2]
    n_l = x_j.shape[1]
    out = np.empty((n_edges, m))
    step = max(1, config.max_pairs_per_chunk // max(1, m * n_l))
    for start in range(0, n_edges, step):  # chunks of edges bound the memory, not a particle loop
        sl = slice(start, start + step)
        out[sl] = _pair_potential_chunk(x_i[sl], size_i[sl], x_j[sl], w_j[sl], size_j[sl], belief[sl], config)
    result: NDArray[np.float64] = np.maximum(out, config.pair_floor)
    return result


def log_room_potential(
    inside: NDArray[np.bool_], belief: NDArray[np.float64], config: ContextConfig
) -> NDArray[np.float64]:
    """log phi_c of an object against a room (a fixed region).

    A room is an object with one fixed "particle" (weight 1): ``phi_In = 1`` inside the room,
    On/Contain/Support/Proximity are 0 (an object is never on, containing or supporting a room
    and the room is the region itself), ``phi_Disjoint = max(1 - phi_In, disjoint_floor)``;
    the sum is clipped at ``pair_floor`` like an object pair.

    Parameters
    ----------
    inside : (M,) bool, particle inside the room.
    belief : (6,) B(R_i,room).
    config : floors.

    Returns
    -------
    (M,) log potentials.
    """
    phi_in = inside.astype(np.float64)
    disjoint = np.maximum(1.0 - phi_in, config.disjoint_floor)
    phi = belief[Relation.IN] * phi_in + belief[Relation.DISJOINT] * disjoint
    result: NDArray[np.float64] = np.log(np.maximum(phi, config.pair_floor))
    return result
