"""The context potential compounding (Algorithm 1 as printed) or entering once."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from slim_fg.location_belief import (
    BeliefEnvironment,
    ContextConfig,
    DictRelationBeliefs,
    ObjectSpec,
    ParticleFilterConfig,
    RoomRegion,
    filter_step,
    initialize_beliefs,
)
from slim_fg.observation import Observation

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
