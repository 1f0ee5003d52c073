"""The context potential compounding (Algorithm 1 as printed) or entering once."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from slim_fg.location_belief import (
    BeliefEnvironment,
    ContextConfig,
    DictRelationBeliefs,
    MeasurementConfig,
    ObjectSpec,
    ParticleFilterConfig,
    RoomRegion,
    filter_step,
    initialize_beliefs,
)
from slim_fg.location_belief.particle_filter import bounded_log_factor
from slim_fg.observation import Detection, Observation

TABLE = np.array([3.0, 2.5, 0.375])


def _on_top(p: np.ndarray) -> np.ndarray:
    return (np.abs(p[:, 0] - 3.0) < 0.6) & (np.abs(p[:, 1] - 2.5) < 0.4) & (np.abs(p[:, 2] - 0.8) < 0.15)


def _mass_on_table_after_negative_views(compounding: bool, seed: int) -> float:
    cup = ObjectSpec("cup", "cup", np.array([0.09, 0.09, 0.11]), True)
    table = ObjectSpec("table", "table", np.array([1.2, 0.8, 0.75]), False)
    kitchen = RoomRegion.from_box("kitchen", "kitchen", (0, 0, 0), (6, 5, 2.5))

    def free(n: int, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform((0, 0, 0), (6, 5, 1.5), size=(n, 3))

    rng = np.random.default_rng(seed)
    beliefs = initialize_beliefs([table, cup], {"table": "static", "cup": "unknown"},
                                 priors={"table": TABLE}, free_space=free, rng=rng)
    marginals = DictRelationBeliefs({("cup", "table"): {"On": 0.7, "Proximity": 0.2, "Disjoint": 0.1}})
    config = replace(ParticleFilterConfig(), context=ContextConfig(compounding=compounding))
    env = BeliefEnvironment(rooms=(kitchen,), free_space=free)
    beliefs = filter_step(beliefs, None, marginals, environment=env, config=config, rng=rng).beliefs

    def in_region(points: np.ndarray, class_name: str) -> np.ndarray:
        return _on_top(points)  # every view sees the table top, and the cup is not there

    for _ in range(4):
        beliefs = filter_step(beliefs, Observation(np.eye(4), (), in_region), marginals,
                              environment=env, config=config, rng=rng).beliefs
    return beliefs["cup"].mass_in(_on_top)


def test_negative_views_empty_the_table_top_faster_without_compounding():
    once = [_mass_on_table_after_negative_views(False, s) for s in range(4)]
    every = [_mass_on_table_after_negative_views(True, s) for s in range(4)]
    assert np.mean(once) < np.mean(every)
    assert np.mean(once) < 0.1


def _laptop_mass_near_truth(context: ContextConfig, seed: int) -> list[float]:
    """Known-Static laptop: the bed's prior is 3 m from the true bed, the laptop is detected
    three times at its true place (away from the believed bed); mass within 0.5 m per update."""
    laptop = ObjectSpec("laptop", "laptop", np.array([0.35, 0.25, 0.03]), True)
    bed = ObjectSpec("bed", "bed", np.array([2.0, 1.6, 0.5]), False)
    room = RoomRegion.from_box("bedroom", "bedroom", (0, 0, 0), (8, 6, 2.5))
    truth = np.array([1.0, 1.0, 0.52])

    def free(n: int, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform((0, 0, 0), (8, 6, 1.5), size=(n, 3))

    rng = np.random.default_rng(seed)
    beliefs = initialize_beliefs([bed, laptop], {"bed": "static", "laptop": "unknown"},
                                 priors={"bed": np.array([5.0, 3.0, 0.25])}, free_space=free, rng=rng)
    marginals = DictRelationBeliefs({("laptop", "bed"): {"On": 0.7, "Proximity": 0.2, "Disjoint": 0.1}})
    config = ParticleFilterConfig(
        measurement=MeasurementConfig.for_detector(0.9, 0.01), context=context
    )
    env = BeliefEnvironment(rooms=(room,), free_space=free)

    def in_region(points: np.ndarray, class_name: str) -> np.ndarray:
        return np.linalg.norm(points[:, :2] - truth[:2], axis=1) < 2.0

    masses = []
    for _ in range(3):
        obs = Observation(np.eye(4), (Detection("laptop", truth),), in_region)
        beliefs = filter_step(beliefs, obs, marginals, environment=env, config=config, rng=rng).beliefs
        masses.append(beliefs["laptop"].mass_in(lambda p: np.linalg.norm(p - truth, axis=1) <= 0.5))
    return masses


def test_repeated_detections_win_over_a_wrong_landmark_prior():
    for seed in range(5):
        assert min(_laptop_mass_near_truth(ContextConfig(), seed)) >= 0.5


def test_bounded_log_factor_limits_the_ratio_between_particles():
    factor = np.log(np.array([[1e-6, 0.5, 2.0, 40.0], [1.0, 1.0, 1.0, 1.0]]))
    out = bounded_log_factor(factor, 10.0)
    assert np.allclose(np.exp(out[0]), [0.1, 0.1, 0.1, 1.0])
    assert np.allclose(out[1], 0.0)
    assert np.exp(out.max(axis=1) - out.min(axis=1)).max() <= 10.0 + 1e-9
    assert bounded_log_factor(factor, float("inf")) is factor
    with_inf = bounded_log_factor(np.array([[-np.inf, 0.0]]), 4.0)
    assert np.allclose(with_inf, [[-np.log(4.0), 0.0]])
