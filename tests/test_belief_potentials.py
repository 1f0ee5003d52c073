"""Potentials of the SLiM belief: the fast context kernel against the shared predicates, and values."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from slim_fg.location_belief.config import ContextConfig, MeasurementConfig
from slim_fg.location_belief.potentials import (
    box_relation_masks,
    context_potential,
    detection_sigma,
    log_measurement_potential,
    log_room_potential,
    proximity_sigma,
    reference_context_potential,
)
from slim_fg.relation_graph.predicates import PredicateConfig, relation_masks
from slim_fg.relation_graph.relations import Relation

SIZES = np.array([[0.09, 0.09, 0.11], [1.2, 0.8, 0.75], [0.5, 0.5, 0.5], [2.0, 1.6, 0.6], [0.35, 0.25, 0.03]])


def _random_boxes(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    """Centres and sizes with many exact boundary cases (on top, touching, nested)."""
    s_i = SIZES[rng.integers(0, len(SIZES), n)]
    s_j = SIZES[rng.integers(0, len(SIZES), n)]
    c_j = rng.uniform(-2, 2, (n, 3))
    c_i = c_j + rng.uniform(-1.5, 1.5, (n, 3))
    kind = rng.integers(0, 4, n)
    on = kind == 1  # i exactly on j
    c_i[on, 2] = c_j[on, 2] + (s_i[on, 2] + s_j[on, 2]) / 2
    c_i[on, :2] = c_j[on, :2] + rng.uniform(-0.5, 0.5, (on.sum(), 2)) * s_j[on, :2]
    under = kind == 2  # j exactly on i
    c_i[under, 2] = c_j[under, 2] - (s_i[under, 2] + s_j[under, 2]) / 2
    nested = kind == 3
    c_i[nested] = c_j[nested] + rng.uniform(-0.5, 0.5, (nested.sum(), 3)) * np.maximum(s_i[nested], s_j[nested])
    return c_i, s_i, c_j, s_j


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_box_masks_equal_shared_predicates(seed: int) -> None:
    rng = np.random.default_rng(seed)
    c_i, s_i, c_j, s_j = _random_boxes(rng, 4000)
    cfg = PredicateConfig()
    ref = relation_masks(c_i - c_j, s_i, np.zeros(3), s_j, cfg)
    d = c_i - c_j
    in_, on_, contain, support = box_relation_masks((d[:, 0], d[:, 1], d[:, 2]), s_i, s_j, cfg.on_tolerance_m)
    assert_array_equal(in_, ref[:, Relation.IN])
    assert_array_equal(on_, ref[:, Relation.ON])
    assert_array_equal(contain, ref[:, Relation.CONTAIN])
    assert_array_equal(support, ref[:, Relation.SUPPORT])
    # Every relation occurs, so the comparison is not vacuous.
    assert all(ref[:, r].sum() > 50 for r in (Relation.IN, Relation.ON, Relation.CONTAIN, Relation.SUPPORT))


@pytest.mark.parametrize(("seed", "spread_m"), [(0, 1.0), (1, 10.0), (2, 3.0)])
def test_context_potential_equals_reference(seed: int, spread_m: float) -> None:
    """The fast kernel (dense and sparse paths) equals eq. 3 written with relation_masks."""
    rng = np.random.default_rng(seed)
    n_e, m, n_l = 7, 40, 30
    s_i = SIZES[rng.integers(0, len(SIZES), n_e)]
    s_j = SIZES[rng.integers(0, len(SIZES), n_e)]
    x_j = rng.uniform(0, spread_m, (n_e, n_l, 3))
    x_i = rng.uniform(0, spread_m, (n_e, m, 3))
    # A third of i's particles exactly on one of j's particles: On must fire.
    x_i[:, : m // 3] = x_j[:, : m // 3]
    x_i[:, : m // 3, 2] += (s_i[:, None, 2] + s_j[:, None, 2]) / 2
    w_j = rng.dirichlet(np.ones(n_l), size=n_e)
    belief = rng.dirichlet(np.ones(6), size=n_e)
    cfg = ContextConfig(max_pairs_per_chunk=2 * m * n_l)  # several chunks
    fast = context_potential(x_i, s_i, x_j, w_j, s_j, belief, cfg)
    ref = reference_context_potential(x_i, s_i, x_j, w_j, s_j, belief, cfg)
    assert_allclose(fast, ref, rtol=1e-9, atol=1e-12)


def test_context_potential_on_only_is_indicator() -> None:
    """B(On) = 1 against a single table particle: 1 exactly on the top, the floor elsewhere."""
    table = np.array([[[0.0, 0.0, 0.375]]])
    s_table = np.array([[1.2, 0.8, 0.75]])
    s_cup = np.array([[0.09, 0.09, 0.11]])
    cup = np.array([[[0.1, 0.2, 0.805], [0.1, 0.2, 1.2], [0.7, 0.0, 0.805], [2.0, 2.0, 0.0]]])
    belief = np.zeros((1, 6))
    belief[0, Relation.ON] = 1.0
    cfg = ContextConfig()
    phi = context_potential(cup, s_cup, table, np.ones((1, 1)), s_table, belief, cfg)
    assert_allclose(phi, [[1.0, cfg.pair_floor, cfg.pair_floor, cfg.pair_floor]])


def test_disjoint_is_one_minus_others() -> None:
    cfg = ContextConfig(pair_floor=0.0)
    s = np.array([[0.5, 0.5, 0.5]])
    xj = np.zeros((1, 1, 3))
    xi = np.array([[[3.0, 0.0, 0.0], [0.0, 0.0, 0.0]]])  # far apart; same centre (Contain/In-free: equal sizes)
    belief = np.zeros((1, 6))
    belief[0, Relation.DISJOINT] = 1.0
    phi = context_potential(xi, s, xj, np.ones((1, 1)), s, belief, cfg)
    sigma = proximity_sigma(s[0], s[0], cfg)
    g_far = np.exp(-0.5 * 9.0 / sigma[0] ** 2)
    assert_allclose(phi[0], [1.0 - g_far, cfg.disjoint_floor], rtol=1e-12)


def test_proximity_sigma_grows_with_size() -> None:
    cfg = ContextConfig()
    small = proximity_sigma(np.full(3, 0.1), np.full(3, 0.1), cfg)
    large = proximity_sigma(np.full(3, 1.0), np.full(3, 2.0), cfg)
    assert_allclose(small, 0.25 + 0.5 * 0.1)
    assert_allclose(large, 0.25 + 0.5 * 1.5)


def test_measurement_potential_values() -> None:
    cfg = MeasurementConfig()
    pts = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0], [0.0, 5.0, 0.0]])
    inside = np.array([True, True, False])
    none = np.empty((0, 3))
    assert_allclose(np.exp(log_measurement_potential(pts, inside, none, 0.2, cfg)), [0.1, 0.1, 0.9])
    det = np.array([[0.0, 0.0, 0.0]])
    phi = np.exp(log_measurement_potential(pts, inside, det, 0.2, cfg))
    assert_allclose(phi, [0.9, 0.1 * 0.1 / 0.9, 0.1], rtol=1e-9)
    assert_allclose(detection_sigma(np.array([1.2, 0.8, 0.75]), cfg), [0.34, 0.26, 0.25])


def test_measurement_zero_probability_gives_minus_inf() -> None:
    cfg = MeasurementConfig(p_fn=0.0)
    logp = log_measurement_potential(np.zeros((2, 3)), np.array([True, False]), np.empty((0, 3)), 0.2, cfg)
    assert logp[0] == -np.inf
    assert_allclose(logp[1], np.log(0.9))


def test_room_potential() -> None:
    cfg = ContextConfig()
    belief = np.array([0.7, 0, 0, 0, 0, 0.3])
    phi = np.exp(log_room_potential(np.array([True, False]), belief, cfg))
    assert_allclose(phi, [0.7 + 0.3 * cfg.disjoint_floor, 0.3])


def test_config_errors_name_the_field() -> None:
    with pytest.raises(ValueError, match=r"MeasurementConfig\.p_tp"):
        MeasurementConfig(p_tp=1.5)
    with pytest.raises(ValueError, match=r"ContextConfig\.mode"):
        ContextConfig(mode="fast")  # type: ignore[arg-type]


def test_dense_sub_batches_equal_reference(monkeypatch: pytest.MonkeyPatch) -> None:
    """The dense path split into several sub-batches of edges gives the same potentials."""
    import slim_fg.location_belief.potentials as potentials

    monkeypatch.setattr(potentials, "_DENSE_PAIRS", 2 * 40 * 30)
    rng = np.random.default_rng(5)
    n_e, m, n_l = 7, 40, 30
    s_i = SIZES[rng.integers(0, len(SIZES), n_e)]
    s_j = SIZES[rng.integers(0, len(SIZES), n_e)]
    x_i = rng.uniform(0, 1, (n_e, m, 3))
    x_j = rng.uniform(0, 1, (n_e, n_l, 3))
    w_j = rng.dirichlet(np.ones(n_l), size=n_e)
    belief = rng.dirichlet(np.ones(6), size=n_e)
    cfg = ContextConfig()
    assert_allclose(
        context_potential(x_i, s_i, x_j, w_j, s_j, belief, cfg),
        reference_context_potential(x_i, s_i, x_j, w_j, s_j, belief, cfg),
        rtol=1e-9,
        atol=1e-12,
    )


def test_static_landmark_as_one_particle_equals_its_copies() -> None:
    """The filter passes a static landmark (M copies of its prior) as one particle of weight 1."""
    rng = np.random.default_rng(7)
    x_i = rng.uniform(0, 2, (1, 50, 3))
    x_i[0, :20] = [1.0, 1.0, 0.375 + 0.375 + 0.055]
    x_i[0, :20, :2] += rng.uniform(-0.5, 0.5, (20, 2)) * [1.2, 0.8]  # over the table top
    table = np.array([[1.0, 1.0, 0.375]])
    s_i, s_j = SIZES[0][None], SIZES[1][None]
    belief = np.array([[0.0, 0.7, 0.0, 0.0, 0.2, 0.1]])
    cfg = ContextConfig()
    copies = context_potential(x_i, s_i, np.repeat(table[None], 100, axis=1), np.full((1, 100), 0.01), s_j, belief, cfg)
    single = context_potential(x_i, s_i, table[None], np.ones((1, 1)), s_j, belief, cfg)
    assert_allclose(copies, single, rtol=1e-12)
    assert np.all(single[0, :20] > 0.7)
