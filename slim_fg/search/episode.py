"""One simulated search episode: the passive environment, the agent, the loop and its log.

Input: a scene (file or :class:`~slim_fg.scene.model.Scene`), a target class, a method, a seed,
a placement index and a knowledge base. Output: :class:`EpisodeLog` (success, views, search
time, path length, trajectory, view poses, termination reason, optionally belief snapshots).

The loop (paper, "Search Strategy" and "Experiments"):

1. look from the start pose (one observation, not counted as a view pose);
2. update every belief with the observation; stop if the target is confirmed
   (a detection of its class that the belief confirms, :class:`~slim_fg.search.agent.AgentConfig`);
3. stop if the target belief has converged without a detection, or the time limit is spent;
4. fit GMMs, generate and optimise view poses, rank them (U_DS or U_HS), drive to the best
   along the navigation path (1 m/s, 1.7 rad/s), observe there (a view pose) and go to 2.

Search time counts driving, turning and ``RobotConfig.observation_time_s`` per observation;
planning time (computation) is not counted, as in a simulator paused while planning. A success
needs the confirmed detection to be a true object of the target class (not a false positive).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import SceneError
from slim_fg.location_belief import RelationBeliefs
from slim_fg.location_gmm import LocationGMM
from slim_fg.relation_graph.placement import PlacementPrior
from slim_fg.relation_graph.scene_marginals import (
    instance_classes,
    instance_marginals,
)
from slim_fg.scene.model import Scene
from slim_fg.scene.navigation import path_length_m, travel_time_s
from slim_fg.search.agent import PlannedView, SearchAgent
from slim_fg.search.methods import SearchMethod, get_method
from slim_fg.search.trial import (  # re-exported: the set-up lived here
    DEFAULT_MAX_TIME_S,
    KNOWN_PRIOR_VARIANCE_M2,
    START_MODES,
    EpisodeConfig,
    SearchTrial,
    episode_entities,
    load_world,
    noisy_priors,
    object_spec,
    oracle_path_length,
    prepare_search,
    random_start_pose,
    resolve_target,
    sensor_profile,
    trial_start_pose,
)
from slim_fg.search.world import SearchWorld
from slim_fg.sim.detector import camera_pose

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class BeliefSnapshot:
    """The beliefs after one update, and where the search stood (for animations).

    Attributes
    ----------
    robot_pose : the pose the observation was made from (x [m], y [m], yaw [rad]).
    positions, weights : per tracked object name, its particles (n, 3) [m] and weights (n,).
    trajectory_len : how many points of :attr:`EpisodeLog.trajectory` the robot had driven;
        the path so far ends at ``robot_pose``.
    gmms : the GMMs the planning step after this update fitted to these beliefs (object name ->
        GMM; the target's always when a step was planned), empty when the search ended here.
        Recording them reads what the agent fitted anyway and draws no random numbers.
    """

    robot_pose: tuple[float, float, float]
    positions: Mapping[str, NDArray[np.float64]]
    weights: Mapping[str, NDArray[np.float64]]
    trajectory_len: int = 1
    gmms: Mapping[str, LocationGMM] = field(default_factory=dict)


@dataclass
class EpisodeLog:
    """What happened in one episode (the fields of ``slim-fg search --json``).

    Per view pose k (lists of length ``views``): ``planning_times_s[k]`` the planning step's wall
    time [s], ``view_mass[k]`` the target belief mass the planner expected inside the chosen
    pose's E (None for a blind turn), ``view_sources[k]`` where the pose came from (``planner``,
    ``coverage`` fallback, ``turn`` on the spot). Per observation (length ``views + 1``): ``unobservable_mass`` the target belief
    mass after the update that no reachable pose can see.
    """

    scene: str
    target: str
    method: str
    seed: int
    placement: int
    success: bool
    views: int
    search_time_s: float
    path_length_m: float
    trajectory: list[list[float]]
    view_poses: list[list[float]]
    termination: str
    found_object: str | None = None
    target_position: list[float] = field(default_factory=list)
    oracle_path_length_m: float | None = None
    planning_time_s: float = 0.0
    planning_times_s: list[float] = field(default_factory=list)
    view_mass: list[float | None] = field(default_factory=list)
    view_sources: list[str] = field(default_factory=list)
    unobservable_mass: list[float] = field(default_factory=list)
    sensor_profile: str = "paper"
    relations: str = "kb"
    start_pose: list[float] = field(default_factory=list)
    wall_time_s: float = 0.0
    snapshots: list[BeliefSnapshot] = field(default_factory=list, repr=False)

    def to_json(self, *, trajectory: bool = True) -> dict[str, Any]:
        """The log as JSON-ready data (snapshots left out)."""
        data = asdict(replace(self, snapshots=[]))  # asdict would deep-copy the snapshots
        data.pop("snapshots")
        if not trajectory:
            data.pop("trajectory")
        return data



@dataclass(frozen=True)
class PlannedMove:
    """One planning step and the drive to its pose (what :func:`plan_move` returns).

    Attributes
    ----------
    planned : the agent's choice.
    goal : (3,) base pose to drive to (x [m], y [m], yaw [rad]); the current pose when the
        planner's pose cannot be reached.
    T_world_camera : (4, 4) camera pose to look from at ``goal``.
    path : (k >= 2, 2) navigation waypoints [m], the current position first, ``goal`` last.
    planning_time_s : wall time of ``agent.plan`` [s].
    """

    planned: PlannedView
    goal: NDArray[np.float64]
    T_world_camera: NDArray[np.float64]
    path: NDArray[np.float64]
    planning_time_s: float


def plan_move(
    agent: SearchAgent,
    world: SearchWorld,
    pose: NDArray[np.float64],
    T_view: NDArray[np.float64],
) -> PlannedMove:
    """Plan the next view from ``pose`` (3,) and the navigation path there.

    A goal the navigation grid cannot reach (a fallback pose cut off from the robot) becomes
    "stay": the current pose, looked at again from ``T_view`` (4, 4), the last camera pose.
    """
    t_plan = time.perf_counter()
    planned = agent.plan(pose)
    goal, T_next = planned.pose_xyyaw, planned.T_world_camera
    planning_time = time.perf_counter() - t_plan
    try:
        distances = agent.last_distances or world.navigation.distances_from(pose[:2])
        path = distances.path_to(goal[:2])
    except SceneError:  # the goal is cut off (a planner fallback pose): stay
        goal = pose.copy()
        T_next = T_view
        path = np.vstack([pose[:2], pose[:2]])
    if path.shape[0] == 0:
        path = np.vstack([pose[:2], goal[:2]])
    return PlannedMove(planned, goal, T_next, path, planning_time)


def run_search(
    scene: Scene,
    world: SearchWorld,
    target: str,
    method: str | SearchMethod,
    marginals: RelationBeliefs | None,
    *,
    seed: int,
    placement: int = 0,
    config: EpisodeConfig | None = None,
    oracle: bool = False,
    knowledge: PlacementPrior | None = None,
) -> EpisodeLog:
    """Run one search episode in simulation.

    Parameters
    ----------
    scene : the scene (target at any placement; ``placement`` chooses).
    world : its map (:class:`SearchWorld` of the same scene).
    target : target class (any phrase).
    method : a method name or :class:`SearchMethod`.
    marginals : relation marginals answering ``belief(i, j)`` for the target's, landmarks' and
        rooms' instance names, e.g. :func:`instance_marginals` (None: no context).
    seed : the episode's seed; every random draw descends from it.
    placement : target placement index (taken modulo the number of placements).
    config : episode settings.
    oracle : also compute the oracle lower bound on the path length.
    knowledge : the target's placement prior for the posterior belief (None: from
        ``marginals``; see :class:`~slim_fg.search.agent.SearchAgent`).
    """
    t_wall = time.perf_counter()
    cfg = config if config is not None else EpisodeConfig()
    trial = prepare_search(
        scene, world, target, method, marginals, seed=seed, placement=placement, config=cfg,
        knowledge=knowledge,
    )
    spec, agent, detector, rng_sensor = trial.method, trial.agent, trial.detector, trial.rng_sensor
    trial_scene, target_obj, profile, k = trial.scene, trial.target, trial.profile, trial.placement
    robot = scene.robot
    pose = np.asarray(trial_scene.start_pose, dtype=np.float64)
    height = float(scene.sensor.camera_height_m)
    trajectory: list[list[float]] = [[float(v) for v in pose]]
    view_poses: list[list[float]] = []
    planning_times: list[float] = []
    view_mass: list[float | None] = []
    view_sources: list[str] = []
    unobservable: list[float] = []
    elapsed = 0.0
    path_m = 0.0
    views = 0
    termination = "timeout"
    found: str | None = None
    success = False
    snapshots: list[BeliefSnapshot] = []
    T_view = camera_pose(float(pose[0]), float(pose[1]), float(pose[2]), height)

    while True:
        observation = detector.observe(T_view, rng=rng_sensor)
        elapsed += robot.observation_time_s
        confirmed = agent.observe(observation)
        unobservable.append(agent.unobservable_mass())
        if cfg.record_beliefs:
            snapshots.append(_snapshot(agent, pose, len(trajectory)))
        if confirmed is not None:
            found = confirmed.object_id
            success = (
                found is not None and trial_scene.object(found).class_name == target_obj.class_name
            )
            termination = "found" if success else "false-positive"
            break
        if agent.converged:
            termination = "converged"
            break
        if elapsed >= cfg.max_time_s:
            termination = "timeout"
            break
        if views >= cfg.max_views:
            termination = "max-views"
            break
        move = plan_move(agent, world, pose, T_view)
        if cfg.record_beliefs:  # the GMMs this step fitted to the snapshot's beliefs
            snapshots[-1] = replace(snapshots[-1], gmms=dict(agent.last_gmms))
        planned, goal, T_next, path = move.planned, move.goal, move.T_world_camera, move.path
        planning_times.append(move.planning_time_s)
        step_time = travel_time_s(path, float(pose[2]), float(goal[2]), robot)
        if elapsed + step_time + robot.observation_time_s > cfg.max_time_s:  # no time to look there
            termination = "timeout"
            break
        elapsed += step_time
        path_m += path_length_m(path)
        for waypoint in path[1:-1]:
            trajectory.append([float(waypoint[0]), float(waypoint[1]), float(goal[2])])
        pose = np.asarray(goal, dtype=np.float64).copy()
        T_view = T_next
        trajectory.append([float(v) for v in pose])
        view_poses.append([float(v) for v in pose])
        view_mass.append(float(planned.expected_mass) if np.isfinite(planned.expected_mass) else None)
        view_sources.append(planned.source)
        views += 1

    oracle_m = oracle_path_length(trial_scene, world, detector, target_obj) if oracle else None
    return EpisodeLog(
        scene=scene.name,
        target=target_obj.class_name,
        method=spec.name,
        seed=int(seed),
        placement=int(k),
        success=bool(success),
        views=int(views),
        search_time_s=float(elapsed),
        path_length_m=float(path_m),
        trajectory=trajectory,
        view_poses=view_poses,
        termination=termination,
        found_object=found,
        target_position=[float(v) for v in target_obj.box.center],
        oracle_path_length_m=oracle_m,
        planning_time_s=float(sum(planning_times)),
        planning_times_s=[float(t) for t in planning_times],
        view_mass=view_mass,
        view_sources=view_sources,
        unobservable_mass=[float(u) for u in unobservable],
        sensor_profile=profile.name,
        relations=cfg.relations,
        start_pose=[float(v) for v in trial_scene.start_pose],
        wall_time_s=float(time.perf_counter() - t_wall),
        snapshots=snapshots,
    )


def _snapshot(agent: SearchAgent, pose: NDArray[np.float64], trajectory_len: int) -> BeliefSnapshot:
    return BeliefSnapshot(
        robot_pose=(float(pose[0]), float(pose[1]), float(pose[2])),
        positions={n: b.positions.copy() for n, b in agent.beliefs.items()},
        weights={n: b.weights.copy() for n, b in agent.beliefs.items()},
        trajectory_len=int(trajectory_len),
    )


def run_episode(
    scene_path: str,
    target: str,
    method: str,
    seed: int,
    placement: int,
    kb_path: str | None = None,
    *,
    oracle: bool = True,
    config: EpisodeConfig | None = None,
    variant: str | None = None,
    relations: str | None = None,
) -> dict[str, Any]:
    """One episode from files, as a JSON-ready dict (the benchmark harness calls this).

    ``variant`` (a comma list of :data:`slim_fg.search.variants.ABLATIONS` tokens) is applied on
    top of ``config``, then ``relations`` (a :data:`RELATION_MODES` name) if given. Returns the fields of ``slim-fg search --json`` (with the trajectory).
    """
    cfg = config if config is not None else EpisodeConfig()
    if variant is not None:
        from slim_fg.search.variants import episode_config

        cfg = episode_config(variant, cfg)
    if relations is not None:
        cfg = replace(cfg, relations=relations)
    scene, world = load_world(scene_path, cfg.world)
    target_obj = resolve_target(scene, target)
    spec = get_method(method)
    marginals = (
        instance_marginals(scene, target_obj, kb_path, relation_model=cfg.relation_model)
        if spec.use_context else None
    )
    log = run_search(
        scene,
        world,
        target,
        spec,
        marginals,
        seed=seed,
        placement=placement,
        config=cfg,
        oracle=oracle,
    )
    return log.to_json()


__all__ = [
    "DEFAULT_MAX_TIME_S",
    "KNOWN_PRIOR_VARIANCE_M2",
    "START_MODES",
    "BeliefSnapshot",
    "EpisodeConfig",
    "EpisodeLog",
    "PlannedMove",
    "SearchTrial",
    "episode_entities",
    "instance_classes",
    "instance_marginals",
    "load_world",
    "noisy_priors",
    "object_spec",
    "oracle_path_length",
    "plan_move",
    "prepare_search",
    "random_start_pose",
    "resolve_target",
    "run_episode",
    "run_search",
    "sensor_profile",
    "trial_start_pose",
]
