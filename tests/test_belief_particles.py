"""Particle beliefs: summaries, rooms, initialisation, resamplers, reinvigoration placement."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from slim_fg.location_belief import (
    DictRelationBeliefs,
    InitConfig,
    ObjectParticles,
    ObjectSpec,
    RoomRegion,
    free_space_sampler,
    initialize_beliefs,
    multinomial_resample,
    resample,
    stratified_resample,
    systematic_resample,
)
from slim_fg.location_belief.config import ContextConfig
from slim_fg.location_belief.reinvigoration import place_by_relation
from slim_fg.relation_graph.predicates import relation_of
from slim_fg.relation_graph.relations import Relation, invert_distribution
from slim_fg.vocabulary import load_vocabulary

CUP = ObjectSpec("cup", "cup", np.array([0.09, 0.09, 0.11]), movable=True)


def _belief(rng: np.random.Generator, m: int = 50) -> ObjectParticles:
    return ObjectParticles(CUP, rng.normal(size=(m, 3)), rng.normal(size=m) * 2.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_summaries_match_numpy(seed: int) -> None:
    b = _belief(np.random.default_rng(seed))
    w = np.exp(b.log_weights)
    assert_allclose(w.sum(), 1.0)
    assert_allclose(b.mean(), np.average(b.positions, axis=0, weights=w))
    assert_allclose(b.covariance(), np.cov(b.positions.T, aweights=w, bias=True), atol=1e-12)
    assert_allclose(b.effective_sample_size(), 1.0 / np.sum(w**2))
    box = RoomRegion.from_box("r", "kitchen", (-10, -10, 0), (0, 10, 10))
    assert_allclose(b.mass_in(box), w[(b.positions[:, 0] < 0) & (b.positions[:, 2] >= 0)].sum())


def test_log_weights_are_normalised_and_checked() -> None:
    b = ObjectParticles(CUP, np.zeros((4, 3)), np.log([1.0, 1.0, 2.0, 4.0]))
    assert_allclose(b.weights, [0.125, 0.125, 0.25, 0.5])
    assert b.effective_sample_size() == pytest.approx(1 / (2 * 0.125**2 + 0.25**2 + 0.5**2))
    with pytest.raises(ValueError, match="all -inf"):
        ObjectParticles(CUP, np.zeros((2, 3)), np.full(2, -np.inf))
    with pytest.raises(ValueError, match=r"positions \(3, 3\) and log_weights"):
        ObjectParticles(CUP, np.zeros((3, 3)), np.zeros(2))


def test_room_polygon_contains_l_shape() -> None:
    # An L-shaped room: the square (0..4, 0..4) minus (2..4, 2..4).
    room = RoomRegion("hall", "hallway", np.array([[0, 0], [4, 0], [4, 2], [2, 2], [2, 4], [0, 4]]), 0.0, 2.5)
    pts = np.array([[1, 1, 1], [3, 1, 1], [1, 3, 1], [3, 3, 1], [1, 1, 3], [5, 1, 1]], dtype=float)
    assert_array_equal(room.contains(pts), [True, True, True, False, False, False])
    samples = room.sample(500, rng=np.random.default_rng(0))
    assert samples.shape == (500, 3)
    assert room.contains(samples).all()


def test_rectangle_room_fast_path_matches_polygon_test() -> None:
    rect = RoomRegion.from_box("k", "kitchen", (0, 0, 0), (4, 3, 2.5))
    # The same rectangle with a redundant vertex is tested by the general crossing rule.
    poly = RoomRegion("k", "kitchen", np.array([[0, 0], [2, 0], [4, 0], [4, 3], [0, 3]]), 0.0, 2.5)
    assert rect._is_rectangle and not poly._is_rectangle  # type: ignore[attr-defined]
    pts = np.random.default_rng(0).uniform((-1, -1, -1), (5, 4, 3), size=(2000, 3))
    assert_array_equal(rect.contains(pts), poly.contains(pts))
    assert rect.contains(rect.sample(300, rng=np.random.default_rng(1))).all()


def test_room_from_scene_like_object() -> None:
    class SceneRoom:
        id = "kitchen_1"
        class_name = "kitchen"
        polygon = np.array([[0, 0], [3, 0], [3, 3], [0, 3]])
        z_min, z_max = 0.0, 2.4

    room = RoomRegion.from_room(SceneRoom())
    assert room.name == "kitchen_1"
    assert_allclose(room.bounds[1], [3, 3, 2.4])


def test_initialization_modes() -> None:
    specs = [CUP, ObjectSpec("table", "table", [1.2, 0.8, 0.75]), ObjectSpec("sofa", "sofa", [2, 0.9, 0.85])]
    free = np.array([[1.0, 1.0, 0.5], [2.0, 2.0, 0.5]])
    prior = {"table": np.array([3.0, 2.0, 0.375]), "sofa": np.array([6.0, 1.0, 0.425])}
    beliefs = initialize_beliefs(
        specs, {"cup": "unknown", "table": "known", "sofa": "static"}, priors=prior, free_space=free,
        config=InitConfig(n_particles=200), rng=np.random.default_rng(0),
    )
    assert list(beliefs) == ["cup", "table", "sofa"]
    cup = beliefs["cup"]
    assert {tuple(p) for p in cup.positions} <= {(1.0, 1.0, 0.5), (2.0, 2.0, 0.5)}
    table = beliefs["table"]
    assert np.linalg.norm(table.mean() - prior["table"]) < 0.1
    assert_allclose(np.sqrt(np.diag(table.covariance())), [0.3, 0.3, 0.05], rtol=0.2)
    assert beliefs["sofa"].static and not table.static
    assert_array_equal(beliefs["sofa"].positions, np.repeat(prior["sofa"][None], 200, axis=0))


def test_object_spec_from_vocabulary() -> None:
    vocab = load_vocabulary()
    spec = ObjectSpec.from_vocabulary("mug_1", "coffee mugs", vocab)
    assert spec.class_name == "cup" and spec.movable
    assert_allclose(spec.size_m, [0.09, 0.09, 0.11])


def test_free_space_sampler_from_points_and_callable() -> None:
    pts = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    sampler = free_space_sampler(pts)
    assert sampler is not None
    draws = sampler(1000, np.random.default_rng(0))
    assert 400 < (draws[:, 0] == 1.0).sum() < 600
    assert free_space_sampler(None) is None
    with pytest.raises(ValueError, match=r"\(n, 3\)"):
        free_space_sampler(np.zeros((3, 2)))


@pytest.mark.parametrize("seed", range(5))
def test_systematic_and_stratified_keep_expected_counts(seed: int) -> None:
    rng = np.random.default_rng(seed)
    w = rng.dirichlet(np.ones(20))
    n = 1000
    for fn in (systematic_resample, stratified_resample):
        counts = np.bincount(fn(w, rng=rng, n=n), minlength=20)
        assert counts.sum() == n
        if fn is systematic_resample:  # each count is floor or ceil of n w
            assert np.all((counts >= np.floor(n * w) - 1e-9) & (counts <= np.ceil(n * w) + 1e-9))
        else:
            assert np.all(np.abs(counts - n * w) <= 2 * np.sqrt(n * w) + 2)


def test_multinomial_counts_and_dispatch() -> None:
    w = np.array([0.5, 0.25, 0.25])
    idx = multinomial_resample(w, rng=np.random.default_rng(0), n=40000)
    assert_allclose(np.bincount(idx) / 40000, w, atol=0.01)
    assert_array_equal(resample(w, "systematic", rng=np.random.default_rng(1)), systematic_resample(w, rng=np.random.default_rng(1)))
    with pytest.raises(ValueError, match="unknown resampler"):
        resample(w, "residual", rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="sum to 0"):
        systematic_resample(np.zeros(3), rng=np.random.default_rng(0))


@pytest.mark.parametrize("relation", [Relation.IN, Relation.ON, Relation.CONTAIN, Relation.SUPPORT])
def test_reinvigoration_placement_satisfies_relation(relation: Relation) -> None:
    """A particle placed "by relation r" against an anchor satisfies the predicate of r."""
    rng = np.random.default_rng(int(relation))
    small, big = np.array([0.09, 0.09, 0.11]), np.array([1.2, 0.8, 0.75])
    size_i, size_j = (small, big) if relation in (Relation.IN, Relation.ON) else (big, small)
    anchors = rng.uniform(0, 5, (300, 3))
    pos = place_by_relation(np.full(300, int(relation)), anchors, size_i, size_j, ContextConfig(), rng=rng)
    assert (relation_of(pos, size_i, anchors, size_j) == relation).mean() > 0.99


def test_dict_relation_beliefs_inverse_and_default() -> None:
    marg = DictRelationBeliefs({("cup", "table"): {"On": 0.7, "Disjoint": 0.3}})
    assert_allclose(marg.belief("cup", "table"), [0, 0.7, 0, 0, 0, 0.3])
    assert_allclose(marg.belief("table", "cup"), invert_distribution(marg.belief("cup", "table")))
    assert_allclose(marg.belief("cup", "sofa"), [0, 0, 0, 0, 0, 1])
    assert marg.entities == ("cup", "table")
    with pytest.raises(ValueError, match="given both ways"):
        DictRelationBeliefs({("a", "b"): {"On": 1}, ("b", "a"): {"Support": 1}})
