"""Set-up of one simulated search trial: its settings, world, target, priors, start and agent.

Input: a scene and its :class:`~slim_fg.search.world.SearchWorld`, a target class, a method, the
relation marginals, a seed and a placement index. Output: :class:`SearchTrial` (the trial's
scene with the target at its placement and the robot at its start, the agent with its priors,
the detector and the sensor's random stream), which :func:`slim_fg.search.episode.run_search`
and the service's simulated sessions drive; and the oracle path the benchmark's SPL divides by.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import SceneError
from slim_fg.location_belief import MeasurementConfig, ObjectSpec, RelationBeliefs
from slim_fg.relation_graph.marginals import InstanceMarginals
from slim_fg.relation_graph.placement import PlacementPrior
from slim_fg.relation_graph.scene_marginals import (
    RELATION_MODELS,
    scene_entities,
)
from slim_fg.scene.model import Scene, SceneObject
from slim_fg.search.agent import AgentConfig, SearchAgent
from slim_fg.search.methods import SearchMethod, get_method
from slim_fg.search.relation_modes import RELATION_MODES, apply_relation_mode
from slim_fg.search.world import SearchWorld, WorldConfig
from slim_fg.seeding import make_rng
from slim_fg.sim.detector import Detector
from slim_fg.sim.profiles import SensorProfile, get_profile
from slim_fg.sim.sanity import nearest_detecting_path_m
from slim_fg.vocabulary import load_vocabulary

#: Paper: the robot's time budget per search [s].
DEFAULT_MAX_TIME_S = 300.0
#: Paper: noisy landmark prior, variance 2 m^2 in x and y.
KNOWN_PRIOR_VARIANCE_M2 = 2.0


#: Where a trial's robot starts (:attr:`EpisodeConfig.start`).
START_MODES: tuple[str, ...] = ("scene", "random")


@dataclass(frozen=True)
class EpisodeConfig:
    """Settings of one episode.

    Attributes
    ----------
    max_time_s : search time limit [s] (paper: 5 minutes).
    max_views : hard cap on view poses (a guard; the time limit normally ends a search first).
    known_prior_variance_m2 : variance of the Known methods' landmark prior in x and y [m^2].
    sensor_profile : the detector's error rates, a name of :data:`slim_fg.sim.profiles.PROFILES`
        (default ``'paper'``: P_TP 1, P_FP 0) or None for the scene file's own sensor block. The
        simulated detector and the belief's measurement model both take it.
    fixed_measurement : for ablations only: the belief's measurement model regardless of the
        sensor (None, the default: the profile's rates).
    record_beliefs : keep particle snapshots per step (for ``--gif``).
    relation_model : how the relation stage makes the target's relations
        (:mod:`slim_fg.relation_graph.scene_marginals`): ``'placement'`` (default: the generative
        placement model, P(room) x P(support | room), and one BP run for the landmarks and rooms),
        ``'clamped'`` (the paper's graph, the target's room clamped case by case and the BP runs
        mixed by their Bethe partition functions) or ``'plain'`` (the paper's graph, one loopy BP
        run, which settles the target in one room).
    relations : where the target's relations come from (:mod:`slim_fg.search.relation_modes`):
        ``'kb'`` (the knowledge base), ``'oracle'`` (the scene's truth), ``'misleading'`` (a
        wrong truth) or ``'uniform'`` (none).
    start : where the robot starts: ``'scene'`` (default, the paper: the scene file's start
        pose in every trial) or ``'random'`` (per trial a pose drawn by
        :func:`random_start_pose` from the episode's seed, so every method of a trial starts
        at the same pose; beyond the paper: with one placement per target the paper's fixed
        start makes an uninformed searcher repeat one trajectory in every trial).
    world : map resolutions.
    agent : the agent's settings.
    """

    max_time_s: float = DEFAULT_MAX_TIME_S
    max_views: int = 80
    known_prior_variance_m2: float = KNOWN_PRIOR_VARIANCE_M2
    sensor_profile: str | None = "paper"
    fixed_measurement: MeasurementConfig | None = None
    record_beliefs: bool = False
    relation_model: str = "placement"
    relations: str = "kb"
    start: str = "scene"
    world: WorldConfig = field(default_factory=WorldConfig)
    agent: AgentConfig = field(default_factory=AgentConfig)

    def __post_init__(self) -> None:
        if not self.max_time_s > 0.0:
            raise ValueError(f"EpisodeConfig.max_time_s must be > 0 [s], got {self.max_time_s}")
        if self.max_views < 1:
            raise ValueError(f"EpisodeConfig.max_views must be >= 1, got {self.max_views}")
        if not self.known_prior_variance_m2 >= 0.0:
            raise ValueError(
                "EpisodeConfig.known_prior_variance_m2 must be >= 0, got "
                f"{self.known_prior_variance_m2}"
            )
        if self.sensor_profile is not None:
            get_profile(self.sensor_profile)
        if self.relation_model not in RELATION_MODELS:
            raise ValueError(
                f"EpisodeConfig.relation_model must be one of {', '.join(RELATION_MODELS)}, "
                f"got {self.relation_model!r}"
            )
        if self.relations not in RELATION_MODES:
            raise ValueError(
                f"EpisodeConfig.relations must be one of {', '.join(RELATION_MODES)}, got {self.relations!r}"
            )
        if self.start not in START_MODES:
            raise ValueError(f"EpisodeConfig.start must be one of {', '.join(START_MODES)}, got {self.start!r}")



# --- set-up --------------------------------------------------------------------------------
def resolve_target(scene: Scene, target: str) -> SceneObject:
    """The scene's target object of class ``target`` (any phrase; spaces or underscores)."""
    vocab = load_vocabulary()
    name = vocab.canonical(target)
    candidates = [o for o in scene.targets() if o.class_name == name]
    if not candidates:
        available = sorted({o.class_name for o in scene.targets()})
        raise SceneError(
            f"{scene.source}: no target of class {name!r}; the scene's targets are "
            f"{', '.join(available) or 'none'}"
        )
    return candidates[0]


#: Relation-graph entities of a scene (moved to the relation stage; kept under the old name).
episode_entities = scene_entities


def object_spec(obj: SceneObject) -> ObjectSpec:
    """The belief's view of a scene object: id, class, box size, movable flag."""
    info = load_vocabulary().get(obj.class_name)
    return ObjectSpec(obj.id, info.name, np.asarray(obj.box.size, dtype=np.float64), info.movable)


@lru_cache(maxsize=8)
def _cached_world(scene_path: str, mtime: float, config: WorldConfig) -> tuple[Scene, SearchWorld]:
    from slim_fg.scene.scene_file import load_scene

    scene = load_scene(scene_path)
    return scene, SearchWorld(scene, config)


def load_world(
    scene_path: str | Path, config: WorldConfig | None = None
) -> tuple[Scene, SearchWorld]:
    """Load a scene (a file, or a bundled name such as ``apartment``: see
    :func:`slim_fg.scene.catalog.resolve_scene`) and build its map, cached per process (the
    benchmark reuses it)."""
    from slim_fg.scene.catalog import resolve_scene

    path = resolve_scene(scene_path)
    return _cached_world(str(path.resolve()), path.stat().st_mtime, config or WorldConfig())


def noisy_priors(
    scene: Scene, variance_m2: float, *, rng: np.random.Generator
) -> dict[str, NDArray[np.float64]]:
    """Landmark priors: true centre + N(0, variance) in x and y, kept inside the bounds [m]."""
    priors: dict[str, NDArray[np.float64]] = {}
    sigma = float(np.sqrt(variance_m2))
    lo, hi = scene.bounds_min, scene.bounds_max
    for obj in scene.landmarks():
        centre = np.asarray(obj.box.center, dtype=np.float64).copy()
        centre[:2] += rng.normal(0.0, sigma, size=2)
        priors[obj.id] = np.clip(centre, lo, hi)
    return priors


def sensor_profile(scene: Scene, name: str | None) -> SensorProfile:
    """The episode's detector rates: the named profile, or the scene's own (None)."""
    return SensorProfile.of_sensor(scene.sensor) if name is None else get_profile(name)


# --- oracle --------------------------------------------------------------------------------
def oracle_path_length(
    scene: Scene, world: SearchWorld, detector: Detector, target: SceneObject
) -> float:
    """Shortest path [m] from the start to the nearest pose that can detect the target, or any
    other instance of its class in ``scene`` (all are present at once).

    :func:`slim_fg.sim.sanity.nearest_detecting_path_m` on the world's navigation grid: free
    cells within the target's effective range, tried in order of path length, the camera facing
    the target with the head tilted toward it, until one sees it (detectable before P_TP).
    ``inf`` if none does (the same test ``slim-fg scene check`` applies to every placement).
    """
    field_ = world.navigation.distances_from(np.asarray(scene.start_pose[:2], dtype=np.float64))
    return min(
        nearest_detecting_path_m(detector, instance.id, world.navigation, field_)
        for instance in target_instances(scene, target)
    )


def target_instances(scene: Scene, target: SceneObject) -> tuple[SceneObject, ...]:
    """Every target object of ``target``'s class in ``scene``: the instances present together
    in every trial (maps/README.md, "Several instances"); ``(target,)`` when it is the only one."""
    return tuple(o for o in scene.targets() if o.class_name == target.class_name) or (target,)


# --- the loop ------------------------------------------------------------------------------
@dataclass(frozen=True)
class SearchTrial:
    """One simulated search set up and not yet run (what :func:`prepare_search` builds).

    Attributes
    ----------
    scene : the trial's scene: the target at its placement, the sensor at the profile's rates.
    target : the target object in that scene.
    placement : the placement index used (``placement`` modulo the number of placements).
    method : the search method.
    profile : the detector's error rates.
    agent : the searching agent (its own generator).
    detector : the simulated detector of the trial scene.
    rng_sensor : the detector's generator (pass it to every ``detector.observe``).
    start_pose : (3,) the robot's start (x [m], y [m], yaw [rad]).
    """

    scene: Scene
    target: SceneObject
    placement: int
    method: SearchMethod
    profile: SensorProfile
    agent: SearchAgent
    detector: Detector
    rng_sensor: np.random.Generator
    start_pose: NDArray[np.float64]


def random_start_pose(scene: Scene, world: SearchWorld, rng: np.random.Generator) -> tuple[float, float, float]:
    """A start pose drawn uniformly over the free navigation cells reachable from the scene's
    start (the cell's centre [m]), the yaw uniform in [-pi, pi) [rad]."""
    field_ = (
        world.start_distances  # the map's own start: its field is kept
        if tuple(scene.start_pose[:2]) == tuple(world.scene.start_pose[:2])
        else world.navigation.distances_from(np.asarray(scene.start_pose[:2], dtype=np.float64))
    )
    cells = np.argwhere(np.isfinite(field_.cell_distance_m))  # row-major: a fixed order
    cell = cells[int(rng.integers(cells.shape[0]))]
    xy = world.navigation.cell_center(cell[None, :])[0]
    return float(xy[0]), float(xy[1]), float(rng.uniform(-np.pi, np.pi))


def trial_start_pose(scene: Scene, world: SearchWorld, seed: int) -> tuple[float, float, float]:
    """The random start of the trial with this seed: :func:`random_start_pose` with the seed's
    fourth stream (the first three are the priors', the agent's and the detector's, so that
    the rest of a trial draws what it draws from the scene's start)."""
    rng = make_rng(seed)
    rng.spawn(3)
    return random_start_pose(scene, world, rng.spawn(1)[0])


def prepare_search(
    scene: Scene,
    world: SearchWorld,
    target: str,
    method: str | SearchMethod,
    marginals: RelationBeliefs | None,
    *,
    seed: int,
    placement: int = 0,
    config: EpisodeConfig | None = None,
    knowledge: PlacementPrior | None = None,
) -> SearchTrial:
    """Set up one simulated search: trial scene, generators, detector, priors and agent.

    The seed's generator is spawned into three streams, in this order: the Known methods'
    noisy landmark priors, the agent, the detector. :func:`run_search` and the service's
    simulated sessions (:mod:`slim_fg.service`) both start here, so a search driven over HTTP
    draws exactly the numbers ``slim-fg search`` draws. Parameters as for :func:`run_search`.
    """
    cfg = config if config is not None else EpisodeConfig()
    spec = method if isinstance(method, SearchMethod) else get_method(method)
    target_obj = resolve_target(scene, target)
    k = placement % len(target_obj.placements)
    trial_scene = scene.with_placements({target_obj.id: k})
    profile = sensor_profile(scene, cfg.sensor_profile)
    trial_scene = replace(trial_scene, sensor=profile.apply(trial_scene.sensor))
    target_obj = trial_scene.object(target_obj.id)
    rng = make_rng(seed)
    rng_prior, rng_agent, rng_sensor = rng.spawn(3)
    if cfg.start == "random":
        trial_scene = replace(trial_scene, start_pose=trial_start_pose(trial_scene, world, seed))
    detector = Detector(trial_scene, world.geometry)
    priors = noisy_priors(trial_scene, cfg.known_prior_variance_m2, rng=rng_prior)
    if cfg.relations != "kb" and isinstance(marginals, InstanceMarginals):
        marginals, knowledge = apply_relation_mode(cfg.relations, trial_scene, target_obj, marginals)
    agent = SearchAgent(
        world,
        object_spec(target_obj),
        [object_spec(o) for o in trial_scene.landmarks()],
        marginals,
        spec,
        priors=priors,
        config=(
            cfg.agent.with_detector(profile.p_true_positive, profile.p_false_positive)
            if cfg.fixed_measurement is None
            else replace(cfg.agent, filter=replace(cfg.agent.filter, measurement=cfg.fixed_measurement))
        ),
        rng=rng_agent,
        placement=knowledge,
    )
    start = np.asarray(trial_scene.start_pose, dtype=np.float64)
    return SearchTrial(
        trial_scene, target_obj, k, spec, profile, agent, detector, rng_sensor, start
    )


__all__ = [
    "DEFAULT_MAX_TIME_S",
    "KNOWN_PRIOR_VARIANCE_M2",
    "START_MODES",
    "EpisodeConfig",
    "SearchTrial",
    "episode_entities",
    "load_world",
    "noisy_priors",
    "object_spec",
    "oracle_path_length",
    "prepare_search",
    "random_start_pose",
    "resolve_target",
    "sensor_profile",
    "target_instances",
    "trial_start_pose",
]
