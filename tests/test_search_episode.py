"""The search loop: methods, one episode end to end, determinism, the oracle, the agent API."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from slim_fg.errors import SceneError, SlimError
from slim_fg.location_belief import DictRelationBeliefs
from slim_fg.observation import Detection
from slim_fg.scene.navigation import path_length_m
from slim_fg.search import METHOD_NAMES, SearchAgent, get_method
from slim_fg.search.agent import AgentConfig
from slim_fg.search.episode import (
    EpisodeConfig,
    load_world,
    noisy_priors,
    oracle_path_length,
    resolve_target,
    run_search,
)
from slim_fg.search.variants import episode_config
from slim_fg.sim.detector import Detector

DATA = Path(__file__).parent / "data" / "search"
TWO_ROOMS = DATA / "two_rooms.yaml"

#: Hand-made marginals for the two-room home: the cup is on the table or the counter, in the kitchen.
MARGINALS = DictRelationBeliefs(
    {
        ("cup", "table"): {"On": 0.6, "Proximity": 0.1, "Disjoint": 0.3},
        ("cup", "counter"): {"On": 0.3, "Proximity": 0.1, "Disjoint": 0.6},
        ("cup", "sofa"): {"On": 0.05, "Proximity": 0.05, "Disjoint": 0.9},
        ("cup", "kitchen"): {"In": 0.9, "Disjoint": 0.1},
        ("cup", "living_room"): {"In": 0.1, "Disjoint": 0.9},
        ("table", "kitchen"): {"In": 0.9, "Disjoint": 0.1},
        ("counter", "kitchen"): {"In": 0.9, "Disjoint": 0.1},
        ("sofa", "living_room"): {"In": 0.9, "Disjoint": 0.1},
    }
)


@pytest.fixture(scope="module")
def world():
    return load_world(TWO_ROOMS)


def test_methods_are_the_papers_five_in_table_order():
    assert METHOD_NAMES == ("uds", "ids-known-static", "ids-known-dynamic", "ids-unknown", "ihs-unknown")
    assert get_method("IHS_Unknown").utility == "hybrid"
    assert get_method("uds").use_context is False and get_method("uds").landmark_mode == "none"
    assert get_method("ids-known-static").landmark_mode == "static"
    assert get_method("ids-known-dynamic").landmark_mode == "known"
    with pytest.raises(SlimError, match="unknown method 'ihs'"):
        get_method("ihs")


def test_resolve_target_accepts_phrases_and_rejects_non_targets(world):
    scene, _ = world
    assert resolve_target(scene, "Mug").id == "cup"
    with pytest.raises(SceneError, match="no target of class 'sofa'"):
        resolve_target(scene, "sofa")


@pytest.mark.parametrize("method", ["ihs-unknown", "ids-known-dynamic"])
def test_episode_finds_the_cup_with_context(world, method):
    scene, search_world = world
    log = run_search(scene, search_world, "cup", method, MARGINALS, seed=3, placement=0)
    assert log.success and log.termination == "found" and log.found_object == "cup"
    assert 1 <= log.views <= 20
    # The trajectory starts at the start pose; its length is the reported path length.
    assert log.trajectory[0] == [1.0, 2.0, 0.0]
    traj = np.asarray(log.trajectory)[:, :2]
    assert path_length_m(traj) == pytest.approx(log.path_length_m, rel=1e-6, abs=1e-6)
    # Time: at least driving at 1 m/s plus one look per observation (views + the start).
    look = scene.robot.observation_time_s
    assert log.search_time_s >= log.path_length_m / 1.0 + look * (log.views + 1) - 1e-9
    assert log.search_time_s <= 300.0
    assert len(log.view_poses) == log.views
    # Every view pose is collision-free.
    clearance = search_world.clearance_m(np.asarray(log.view_poses)[:, :2])
    assert np.all(clearance > 0.0)


def test_same_seed_same_episode_other_seed_other_episode(world):
    """The same seed repeats an episode exactly. Another seed changes the particle filter's
    search (``particles``); the posterior belief itself draws nothing, so there only the
    landmarks' filters and the GMM fits depend on the seed."""
    scene, search_world = world
    particles = episode_config("particles")
    runs = [
        run_search(scene, search_world, "cup", "ihs-unknown", MARGINALS, seed=seed, placement=1, config=cfg)
        for seed, cfg in ((11, None), (11, None), (11, particles), (12, particles))
    ]
    ja, jb, jc, jd = (log.to_json() for log in runs)
    for data in (ja, jb, jc, jd):
        for wall_clock in ("wall_time_s", "planning_time_s", "planning_times_s"):
            data.pop(wall_clock)
    assert ja == jb
    assert jc["trajectory"] != jd["trajectory"]


def test_time_limit_ends_the_search(world):
    scene, search_world = world
    log = run_search(
        scene, search_world, "cup", "uds", None, seed=0, placement=1,
        config=EpisodeConfig(max_time_s=25.0),
    )
    assert log.search_time_s <= 25.0 + 1e-9
    assert log.termination in ("timeout", "found")


def test_oracle_path_length_against_hand_value(world):
    """The cup (centre 6.1, 2.1, 0.805) is first seen 2.5 m away: from x = 6.1 - 2.49 on y ~ 2."""
    scene, search_world = world
    trial = scene.with_placements({"cup": 0})
    target = trial.object("cup")
    detector = Detector(trial, search_world.geometry)
    oracle = oracle_path_length(trial, search_world, detector, target)
    assert oracle == pytest.approx(3.61 - 1.0, abs=0.15)


def test_noisy_priors_have_the_papers_variance(world):
    scene, _ = world
    rng = np.random.default_rng(0)
    offsets = []
    for _ in range(400):
        priors = noisy_priors(scene, 2.0, rng=rng)
        offsets.append(priors["table"][:2] - scene.object("table").box.center[:2])
    offsets = np.asarray(offsets)
    # Clipping to the 8 x 4 m bounds shrinks y a little; x keeps variance ~2.
    assert np.var(offsets[:, 0]) == pytest.approx(2.0, rel=0.2)
    assert np.all(priors["table"][2] == scene.object("table").box.center[2])


def test_agent_api_for_a_real_robot(world):
    """Own detections and poses in, next view out (the README's real-robot example)."""
    scene, search_world = world
    agent = SearchAgent.create(search_world, "coffee mug", kb=None, method="ihs-unknown", seed=5)
    T = np.eye(4)
    T[:3, 3] = [1.0, 2.0, scene.sensor.camera_height_m]
    assert agent.observe(search_world.observation(T, [])) is None
    choice = agent.next_view(np.array([1.0, 2.0]))
    assert search_world.clearance_m(choice.pose_xyyaw[None, :2])[0] > 0.0
    # The paper's rule: the first detection of the target class ends the search; E must hold it.
    T2 = np.eye(4)
    T2[:3, 3] = [4.5, 2.1, scene.sensor.camera_height_m]
    cup = np.array([6.1, 2.1, 0.805])
    assert search_world.region.contains(T2, cup[None], "cup")[0]
    found = agent.observe(search_world.observation(T2, [Detection("cup", cup)]))
    assert found is not None and np.allclose(found.position_m, cup)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_true_detection_moves_the_mass_there(world, seed):
    """Paper profile (P_TP 1, P_FP 0) in the belief: after one detection >= 0.8 of the target
    mass lies within 0.5 m of it (the issue's check), and the confirmed rule then fires."""
    scene, search_world = world
    config = AgentConfig(stop_rule="confirmed").with_detector(1.0, 0.0)
    agent = SearchAgent.create(search_world, "cup", method="uds", config=config, seed=seed)
    T = np.eye(4)
    T[:3, 3] = [4.5, 2.1, scene.sensor.camera_height_m]
    cup = np.array([6.1, 2.1, 0.805])
    confirmed = agent.observe(search_world.observation(T, [Detection("cup", cup)]))
    belief = agent.target_belief
    assert belief.weights[np.linalg.norm(belief.positions - cup, axis=1) <= 0.5].sum() >= 0.8
    assert confirmed is not None


def test_apartment_episode_finds_the_cup_with_the_bundled_kb():
    """End to end on the bundled apartment and KB: IHS-Unknown finds the cup on each of its three
    placements (fixed seeds; the benchmark reports the rate over 30 trials)."""
    from slim_fg.paths import default_scene_path
    from slim_fg.search.episode import run_episode

    # the coffee table (placement 2) stands in the living room, where the KB puts 3 % of the cup
    # (captions rarely say "cup in the living room"): the prior's uniform share finds it later
    for seed, placement, most in ((3, 0, 4), (1, 1, 4), (2, 2, 15)):
        result = run_episode(str(default_scene_path()), "cup", "ihs-unknown", seed=seed, placement=placement)
        assert result["success"] and result["termination"] == "found", (seed, placement)
        assert result["found_object"] == "cup"
        assert result["views"] <= most, (placement, result["views"])
    assert result["oracle_path_length_m"] <= result["path_length_m"] + 1e-9


@pytest.mark.parametrize(
    "field, value",
    [("top_share", 1.5), ("top_share", -0.1), ("spread_cell_m", -1.0), ("spread_bandwidth_m", 0.0),
     ("spread_uniform_share", 2.0), ("stop_rule", "never")],
)
def test_agent_config_rejects_out_of_range_settings(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=f"AgentConfig.{field}"):
        AgentConfig(**{field: value})  # type: ignore[arg-type]


def test_small_targets_prior_lies_on_furniture_tops_in_top_share() -> None:
    _, world = load_world(TWO_ROOMS)
    floor_height = world.resting_points("cup")[0, 2]
    for share in (0.5, 0.98):
        agent = SearchAgent.create(world, "cup", method="uds", config=AgentConfig(top_share=share), seed=3)
        on_top = agent.target_belief.positions[:, 2] > floor_height + 0.2
        assert abs(on_top.mean() - share) < 4 * np.sqrt(share * (1 - share) / on_top.size) + 0.02


def test_search_marginals_clamp_the_target_room_unless_bp_plain() -> None:
    """The paper graph's laptop has a room only when clamped (plain BP, apartment: none; the KB:
    bedroom 0.58, living room 0.58); the placement model's rooms sum to 1 (bedroom 0.63, living
    room 0.36 with the counted homes) and do not depend on the other classes of the scene."""
    from slim_fg.paths import default_scene_path
    from slim_fg.relation_graph.relations import Relation
    from slim_fg.search.episode import instance_marginals, resolve_target

    scene, _ = load_world(default_scene_path())
    laptop = resolve_target(scene, "laptop")
    plain = instance_marginals(scene, laptop, relation_model="plain").classes
    clamped = instance_marginals(scene, laptop, relation_model="clamped").classes
    placement = instance_marginals(scene, laptop)
    assert placement.placement is not None and placement.placement.origin == "placement-model"
    rooms_p = [placement.classes.belief("laptop", r)[Relation.IN] for r in ("bedroom", "living room", "kitchen", "bathroom")]
    # the counted homes (issue 30) put laptops in bedrooms first: 0.63 / 0.36 (release 0.2: 0.5 / 0.5)
    assert abs(sum(rooms_p) - 1.0) < 1e-9 and rooms_p[0] > 0.55 and rooms_p[1] > 0.3
    rooms = ("bedroom", "living room", "kitchen", "bathroom")
    assert sum(plain.belief("laptop", r)[Relation.IN] for r in rooms) < 1e-3  # in no room
    bedroom = clamped.belief("laptop", "bedroom")[Relation.IN]
    assert 0.002 < bedroom < 0.1  # the living room's furniture outweighs the bed and desk
    assert clamped.belief("laptop", "living room")[Relation.IN] > 0.9
    assert sum(clamped.belief("laptop", r)[Relation.IN] for r in rooms) <= 1.0 + 1e-9


def test_random_start_is_the_trials_and_reachable_and_the_default_is_the_scenes(world):
    """``start='random'``: every method of a trial (seed) starts at the same free, reachable
    pose, another seed elsewhere; the default keeps the scene file's start (recorded)."""
    from slim_fg.search.episode import random_start_pose, trial_start_pose

    scene, search_world = world
    random = EpisodeConfig(start="random")
    logs = {
        (method, seed): run_search(
            scene, search_world, "cup", method, MARGINALS if method != "uds" else None,
            seed=seed, placement=0, config=random, oracle=True,
        )
        for method in ("uds", "ihs-unknown")
        for seed in (3, 4)
    }
    starts = {key: tuple(log.start_pose) for key, log in logs.items()}
    assert starts[("uds", 3)] == starts[("ihs-unknown", 3)] == trial_start_pose(scene, search_world, 3)
    assert starts[("uds", 3)] != starts[("uds", 4)]
    for key, log in logs.items():
        assert log.trajectory[0] == list(starts[key])
        assert log.oracle_path_length_m is not None and np.isfinite(log.oracle_path_length_m)
    grid = search_world.navigation
    field_ = grid.distances_from(np.asarray(scene.start_pose[:2]))
    rng = np.random.default_rng(0)
    poses = np.array([random_start_pose(scene, search_world, rng) for _ in range(200)])
    assert grid.is_free(poses[:, :2]).all()
    assert np.isfinite(field_.at(poses[:, :2])).all()
    assert np.all((poses[:, 2] >= -np.pi) & (poses[:, 2] < np.pi))
    # spread over the home, not clustered: both rooms of the two-room home get starts
    assert len(set(scene.room_at(np.column_stack([poses[:, :2], np.zeros(200)])))) >= 2
    default = run_search(scene, search_world, "cup", "uds", None, seed=3, placement=0)
    assert tuple(default.start_pose) == scene.start_pose
    with pytest.raises(ValueError, match=r"EpisodeConfig\.start"):
        EpisodeConfig(start="anywhere")
