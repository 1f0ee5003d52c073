"""Algorithm 1 end to end on small hand-made scenes (the issue's behavioural tests)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy.special import logsumexp

from slim_fg.location_belief import (
    BeliefEnvironment,
    ContextConfig,
    DictRelationBeliefs,
    InitConfig,
    LocationBelief,
    MeasurementConfig,
    ObjectParticles,
    ObjectSpec,
    ParticleFilterConfig,
    RoomRegion,
    filter_step,
    initialize_beliefs,
    update_beliefs,
)
from slim_fg.location_belief.potentials import context_potential
from slim_fg.observation import Detection, Observation
from slim_fg.relation_graph.predicates import relation_of
from slim_fg.relation_graph.relations import Relation

TABLE = ObjectSpec("table", "table", np.array([1.2, 0.8, 0.75]), movable=False)
CUP = ObjectSpec("cup", "cup", np.array([0.09, 0.09, 0.11]), movable=True)
TABLE_AT = np.array([3.0, 2.5, 0.375])
ROOM = RoomRegion.from_box("kitchen", "kitchen", (0, 0, 0), (6, 5, 2.5))
POSE = np.eye(4)


def free_space(n: int, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform((0.0, 0.0, 0.0), (6.0, 5.0, 2.0), size=(n, 3))


ENV = BeliefEnvironment(rooms=(ROOM,), free_space=free_space)
#: Algorithm 1 as printed (compounding, unbounded context): the tests of the context's own
#: strength use it; the default bounds the context (tests/test_belief_context_modes.py).
PAPER = ParticleFilterConfig(context=ContextConfig.paper())
CUP_ON_TABLE = DictRelationBeliefs({("cup", "table"): {"On": 1.0}})


def region(classes_seen: dict[str, float]):  # type: ignore[no-untyped-def]
    """E: points with x < limit for the listed classes, empty for the others."""

    def in_region(points: np.ndarray, class_name: str) -> np.ndarray:
        limit = classes_seen.get(class_name)
        return np.zeros(len(points), bool) if limit is None else points[:, 0] < limit

    return in_region


def _on_table_top(p: np.ndarray) -> np.ndarray:
    """Cup centres over the table's footprint (10 cm margin) at the table-top height (+-10 cm: the table's own height is uncertain)."""
    return (np.abs(p[:, 0] - 3.0) <= 0.7) & (np.abs(p[:, 1] - 2.5) <= 0.5) & (np.abs(p[:, 2] - 0.805) <= 0.1)


def _cup_and_table(seed: int) -> dict[str, ObjectParticles]:
    return initialize_beliefs(
        [TABLE, CUP], {"table": "known", "cup": "unknown"}, priors={"table": TABLE_AT}, free_space=free_space,
        rng=np.random.default_rng(seed),
    )


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_detected_table_and_cup_on_table_concentrate_cup_on_top(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    beliefs = _cup_and_table(seed)
    obs = Observation(POSE, (Detection("table", TABLE_AT),), region({"table": 10.0}))
    for _ in range(3):
        beliefs = update_beliefs(beliefs, obs, CUP_ON_TABLE, environment=ENV, config=PAPER, rng=rng)
    cup = beliefs["cup"]
    on = relation_of(cup.positions, CUP.size_m, TABLE_AT, TABLE.size_m) == Relation.ON
    assert cup.weights[on].sum() > 0.3  # On the true box; the table's own belief is spread
    assert cup.mass_in(_on_table_top) > 0.85
    table_z = beliefs["table"].mean()[2]
    assert abs(cup.mean()[2] - (table_z + 0.375 + 0.055)) < 0.03  # on the believed table's top
    assert abs(cup.mean()[2] - 0.805) < 0.06  # true top 0.75 m + half the cup
    assert np.linalg.norm(beliefs["table"].mean() - TABLE_AT) < 0.15
    # Before the update, a uniform cup was on the table with probability ~ 0.
    start = _cup_and_table(seed)["cup"]
    assert start.weights[relation_of(start.positions, CUP.size_m, TABLE_AT, TABLE.size_m) == Relation.ON].sum() < 0.05


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_negative_detection_empties_observed_region(seed: int) -> None:
    rng = np.random.default_rng(seed)
    beliefs = initialize_beliefs([CUP], "unknown", free_space=free_space, rng=np.random.default_rng(seed))
    e_test = region({"cup": 3.0})
    obs = Observation(POSE, (), e_test)
    before = beliefs["cup"].mass_in(lambda p: e_test(p, "cup"))
    assert 0.35 < before < 0.65
    beliefs = update_beliefs(beliefs, obs, None, environment=ENV, rng=rng)
    # One update scales the mass in E by P_FN / P_TN = 1/9 before normalising.
    once = beliefs["cup"].mass_in(lambda p: e_test(p, "cup"))
    assert once < 0.2
    for _ in range(2):
        beliefs = update_beliefs(beliefs, obs, None, environment=ENV, rng=rng)
    assert beliefs["cup"].mass_in(lambda p: e_test(p, "cup")) < 0.02
    # Particles outside E keep their relative weights: the belief outside is still spread.
    assert beliefs["cup"].effective_sample_size() > 30


def test_negative_detection_with_zero_false_negatives_removes_all_mass() -> None:
    beliefs = initialize_beliefs([CUP], "unknown", free_space=free_space, rng=np.random.default_rng(3))
    e_test = region({"cup": 3.0})
    cfg = ParticleFilterConfig(measurement=MeasurementConfig(p_fn=0.0))
    out = update_beliefs(beliefs, Observation(POSE, (), e_test), None, environment=ENV, config=cfg, rng=np.random.default_rng(4))
    assert out["cup"].mass_in(lambda p: e_test(p, "cup")) == 0.0


@pytest.mark.parametrize("seed", [0, 1])
def test_moved_landmark_found_by_dynamic_not_by_static(seed: int) -> None:
    prior = np.array([1.5, 1.5, 0.375])
    truth = np.array([4.5, 3.5, 0.375])
    obs = Observation(POSE, (Detection("table", truth),), region({"table": 10.0}))
    results = {}
    for mode in ("known", "static"):
        rng = np.random.default_rng(seed)
        beliefs = initialize_beliefs([TABLE], mode, priors={"table": prior}, free_space=free_space, rng=rng)
        for _ in range(3):
            beliefs = update_beliefs(beliefs, obs, None, environment=ENV, rng=rng)
        results[mode] = beliefs["table"]
    assert np.linalg.norm(results["known"].mean() - truth) < 0.3
    assert results["known"].mass_in(lambda p: np.linalg.norm(p - prior, axis=1) < 1.0) < 0.05
    assert_array_equal(results["static"].positions, np.repeat(prior[None], 100, axis=0))
    assert_allclose(results["static"].mean(), prior)


def test_static_landmark_still_guides_the_target() -> None:
    beliefs = initialize_beliefs(
        [TABLE, CUP], {"table": "static", "cup": "unknown"}, priors={"table": TABLE_AT}, free_space=free_space,
        rng=np.random.default_rng(0),
    )
    rng = np.random.default_rng(1)
    for _ in range(3):
        beliefs = update_beliefs(beliefs, Observation(POSE), CUP_ON_TABLE, environment=ENV, config=PAPER, rng=rng)
    on = relation_of(beliefs["cup"].positions, CUP.size_m, TABLE_AT, TABLE.size_m) == Relation.ON
    assert beliefs["cup"].weights[on].sum() > 0.85


def test_same_seed_same_particles_other_seed_differs() -> None:
    obs = Observation(POSE, (Detection("table", TABLE_AT),), region({"table": 10.0, "cup": 2.0}))

    def run(seed: int) -> dict[str, ObjectParticles]:
        rng = np.random.default_rng(seed)
        beliefs = _cup_and_table(seed)
        for _ in range(2):
            beliefs = update_beliefs(beliefs, obs, CUP_ON_TABLE, environment=ENV, config=PAPER, rng=rng)
        return beliefs

    a, b, c = run(5), run(5), run(6)
    for name in ("cup", "table"):
        assert_array_equal(a[name].positions, b[name].positions)
        assert_array_equal(a[name].log_weights, b[name].log_weights)
    assert not np.array_equal(a["cup"].positions, c["cup"].positions)


def _four_objects(seed: int) -> dict[str, ObjectParticles]:
    specs = [
        TABLE,
        CUP,
        ObjectSpec("cup_2", "cup", CUP.size_m, movable=True),
        ObjectSpec("laptop", "laptop", np.array([0.35, 0.25, 0.03]), movable=True),
    ]
    return initialize_beliefs(
        specs, {"table": "known", "cup": "unknown", "cup_2": "unknown", "laptop": "unknown"},
        priors={"table": TABLE_AT}, free_space=free_space, rng=np.random.default_rng(seed),
    )


MARGINALS = DictRelationBeliefs(
    {
        ("cup", "table"): {"On": 0.6, "Proximity": 0.2, "Disjoint": 0.2},
        ("cup_2", "table"): {"On": 0.5, "Disjoint": 0.5},
        ("laptop", "table"): {"On": 0.7, "Disjoint": 0.3},
        ("cup", "laptop"): {"Proximity": 0.5, "Disjoint": 0.5},
        ("cup", "kitchen"): {"In": 0.9, "Disjoint": 0.1},
    }
)


@pytest.mark.parametrize("mode", ["full", "representative"])
def test_object_order_does_not_matter(mode: str) -> None:
    cfg = ParticleFilterConfig(context=ContextConfig(mode=mode))  # type: ignore[arg-type]
    beliefs = _four_objects(0)
    reordered = {k: beliefs[k] for k in reversed(list(beliefs))}
    obs = Observation(POSE, (Detection("table", TABLE_AT), Detection("cup", TABLE_AT + np.array([0.2, 0, 0.43]))), region({"table": 10.0, "cup": 4.0}))
    a = filter_step(beliefs, obs, MARGINALS, environment=ENV, config=cfg, rng=np.random.default_rng(9))
    b = filter_step(reordered, obs, MARGINALS, environment=ENV, config=cfg, rng=np.random.default_rng(9))
    assert list(b.beliefs) == list(reordered)
    for name in beliefs:
        assert_allclose(a.beliefs[name].positions, b.beliefs[name].positions, rtol=0, atol=1e-12)
        assert_allclose(a.beliefs[name].log_weights, b.beliefs[name].log_weights, rtol=0, atol=1e-9)
    assert a.neighbours["cup"] == ("kitchen", "laptop", "table")


@pytest.mark.parametrize("seed", range(5))
def test_weights_normalised_and_finite(seed: int) -> None:
    rng = np.random.default_rng(seed)
    beliefs = _four_objects(seed)
    obs = Observation(POSE, (Detection("cup", rng.uniform(0, 5, 3)),), region({"table": 10.0, "cup": 3.0, "laptop": 2.0}))
    for _ in range(3):
        result = filter_step(beliefs, obs, MARGINALS, environment=ENV, rng=rng)
        beliefs = result.beliefs
        for b in beliefs.values():
            assert np.all(np.isfinite(b.positions))
            assert not np.any(np.isnan(b.log_weights))
            assert abs(logsumexp(b.log_weights)) < 1e-12
            assert 1.0 <= result.effective_sample_size[b.name] <= b.n_particles + 1e-9


def test_all_zero_likelihoods_reinvigorate_without_nan() -> None:
    """Every particle in E, P_FN = 0: all weights vanish; the belief is re-drawn, never NaN."""
    beliefs = _four_objects(1)
    everything = region({"cup": 100.0, "cup_2": 100.0, "laptop": 100.0, "table": 100.0})
    cfg = ParticleFilterConfig(measurement=MeasurementConfig(p_fn=0.0))
    result = filter_step(beliefs, Observation(POSE, (), everything), MARGINALS, environment=ENV, config=cfg, rng=np.random.default_rng(2))
    assert set(result.reset) == {"table", "cup", "cup_2", "laptop"}
    for b in result.beliefs.values():
        assert np.all(np.isfinite(b.log_weights))
        assert_allclose(b.weights.sum(), 1.0)
    # Nothing anywhere is possible either (P_TN = 0 too): uniform weights over re-drawn particles.
    cfg2 = ParticleFilterConfig(measurement=MeasurementConfig(p_fn=0.0, p_tn=0.0))
    half = region({"cup": 3.0, "cup_2": 3.0, "laptop": 3.0, "table": 3.0})
    out = filter_step(beliefs, Observation(POSE, (), half), MARGINALS, environment=ENV, config=cfg2, rng=np.random.default_rng(2))
    for b in out.beliefs.values():
        assert_allclose(b.weights, np.full(100, 0.01))


def test_representative_context_close_to_full() -> None:
    """O(n K M C) with C = 32 representatives approximates the full sum over M = 400 particles."""
    rng = np.random.default_rng(0)
    m = 400
    table = TABLE_AT + rng.normal(size=(m, 3)) * [0.3, 0.3, 0.0]
    w = rng.dirichlet(np.ones(m))
    cup = table + np.array([0.0, 0.0, 0.43])
    cup[m // 2 :] = rng.uniform((1, 1, 0.2), (5, 4, 1.5), size=(m // 2, 3))
    belief = np.array([[0.0, 0.6, 0.0, 0.0, 0.3, 0.1]])
    cfg = ContextConfig()
    full = context_potential(cup[None], CUP.size_m[None], table[None], w[None], TABLE.size_m[None], belief, cfg)[0]
    from slim_fg.location_belief import systematic_resample

    idx = systematic_resample(w, rng=rng, n=32)
    rep = context_potential(cup[None], CUP.size_m[None], table[idx][None], np.full((1, 32), 1 / 32), TABLE.size_m[None], belief, cfg)[0]
    assert np.corrcoef(full, rep)[0, 1] > 0.95
    assert np.mean(np.abs(full - rep)) < 0.03


def test_representative_mode_finds_cup_on_table() -> None:
    cfg = ParticleFilterConfig(context=ContextConfig.paper(mode="representative", n_representatives=16))
    rng = np.random.default_rng(11)
    beliefs = _cup_and_table(11)
    obs = Observation(POSE, (Detection("table", TABLE_AT),), region({"table": 10.0}))
    for _ in range(3):
        beliefs = update_beliefs(beliefs, obs, CUP_ON_TABLE, environment=ENV, config=cfg, rng=rng)
    assert beliefs["cup"].mass_in(_on_table_top) > 0.85


def test_room_in_relation_pulls_particles_into_room() -> None:
    bedroom = RoomRegion.from_box("bedroom", "bedroom", (3, 0, 0), (6, 5, 2.5))
    env = BeliefEnvironment(rooms=(bedroom,), free_space=free_space)
    marginals = DictRelationBeliefs({("cup", "bedroom"): {"In": 1.0}})
    beliefs = initialize_beliefs([CUP], "unknown", free_space=free_space, rng=np.random.default_rng(0))
    out = update_beliefs(beliefs, Observation(POSE), marginals, environment=env, config=PAPER, rng=np.random.default_rng(1))
    # Outside the room a particle keeps the pair floor 0.02: mass ~ 0.5 / (0.5 + 0.5 * 0.02).
    assert out["cup"].mass_in(bedroom) > 0.97


def test_class_form_equals_procedure_form() -> None:
    obs = Observation(POSE, (Detection("table", TABLE_AT),), region({"table": 10.0}))
    filt = LocationBelief(_cup_and_table(0), CUP_ON_TABLE, environment=ENV, rng=np.random.default_rng(3))
    filt.update(obs)
    filt.update_from(POSE, obs.detections, obs.in_region)
    rng = np.random.default_rng(3)
    beliefs = _cup_and_table(0)
    for _ in range(2):
        beliefs = update_beliefs(beliefs, obs, CUP_ON_TABLE, environment=ENV, rng=rng)
    for name in beliefs:
        assert_array_equal(filt[name].positions, beliefs[name].positions)
    assert_allclose(filt.mean("cup"), beliefs["cup"].mean())


def test_input_errors() -> None:
    beliefs = _cup_and_table(0)
    small = initialize_beliefs([CUP], "unknown", free_space=free_space, config=InitConfig(n_particles=10), rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="same number of particles"):
        update_beliefs({"table": beliefs["table"], "cup": small["cup"]}, None, None, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="needs priors"):
        initialize_beliefs([TABLE], "known", rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="needs free_space"):
        initialize_beliefs([CUP], "unknown", rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="must be one of"):
        initialize_beliefs([CUP], "guess", free_space=free_space, rng=np.random.default_rng(0))
    bad = DictRelationBeliefs({("cup", "table"): {"On": 1.0}})
    bad._table[("cup", "table")] = np.array([0.5, 0.5, 0.5, 0, 0, 0])
    with pytest.raises(ValueError, match="distribution over 6 relations"):
        update_beliefs(beliefs, None, bad, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="both by an object and a room"):
        update_beliefs(beliefs, None, None, environment=replace(ENV, rooms=(RoomRegion.from_box("cup", "kitchen", (0, 0, 0), (1, 1, 1)),)), rng=np.random.default_rng(0))


def test_marginals_with_entity_objects_limit_the_queried_pairs() -> None:
    """``RelationMarginals.entities`` holds Entity objects (with ``.name``); unlisted names get no edges."""

    class Entity:
        def __init__(self, name: str) -> None:
            self.name = name

    class Marginals:
        entities = (Entity("cup"), Entity("table"))

        def __init__(self) -> None:
            self.queried: list[tuple[str, str]] = []

        def belief(self, subject: str, obj: str) -> np.ndarray:
            self.queried.append((subject, obj))
            return CUP_ON_TABLE.belief(subject, obj)

    marg = Marginals()
    beliefs = _four_objects(0)
    result = filter_step(beliefs, None, marg, environment=ENV, rng=np.random.default_rng(0))
    assert sorted(marg.queried) == [("cup", "table"), ("table", "cup")]
    assert result.neighbours == {"table": ("cup",), "cup": ("table",), "cup_2": (), "laptop": ()}
