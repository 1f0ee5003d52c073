"""The searching agent: its beliefs and its planner, and nothing of the true state.

Input per step: an :class:`~slim_fg.observation.Observation` (camera pose, detections, E) and the
robot position. Output: updated particle beliefs, whether the target is found, and the next view
pose (:class:`~slim_fg.view_planning.next_view.ViewChoice`).

The same class drives a simulated episode (:mod:`slim_fg.search.episode`) and a real robot: build
a :class:`~slim_fg.search.world.SearchWorld` from your map, feed it your detections and poses,
and ask :meth:`SearchAgent.next_view`.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.location_belief import (
    BeliefUpdate,
    InitConfig,
    ObjectParticles,
    ObjectSpec,
    ParticleFilterConfig,
    RelationBeliefs,
    filter_step,
    initialize_beliefs,
)
from slim_fg.location_gmm import GMMConfig, LocationGMM, fit_location_gmm
from slim_fg.observation import Detection, Observation
from slim_fg.relation_graph.relations import Relation
from slim_fg.scene.navigation import DistanceField
from slim_fg.search.methods import SearchMethod
from slim_fg.search.world import SearchWorld
from slim_fg.sim.detector import camera_pose
from slim_fg.view_planning.geometry import (  # re-export: look_at_pitch lives there now
    MAX_PITCH_RAD,  # noqa: F401
    SensorGeometry,
    look_at_pitch,
)
from slim_fg.view_planning.next_view import PlannerConfig, ViewChoice, select_next_view

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class AgentConfig:
    """Settings of the agent beyond the method.

    Attributes
    ----------
    filter : the particle filter's model.
    init : M particles per object and the Known spread.
    gmm : GMM fitting. Default: scikit-learn's ``BayesianGaussianMixture`` with a Dirichlet-process
        prior and up to 6 components, pruned by weight (closest to the paper's Figueiredo-Jain
        fit, which annihilates components); BIC picks a single Gaussian for a spread-out cloud
        and then every view looks at the cloud's centre.
    cooccurrence_threshold : landmarks enter U_HS when CoOccur(target, j) exceeds this (the
        paper's neighbour rule for the context potential, 1 - B(Disjoint) > 0.2): the others
        add at most beta * threshold and their GMMs are not worth fitting.
    planner : candidate circle, gtsam optimisation and utility weights (alpha, beta, sigma); its
        sensor geometry is replaced by the scene's for the target's size class.
    tilt_camera : tilt the head toward the chosen component's mean (else a level camera).
    found_radius_m : a target detection is confirmed when at least ``found_mass`` of the target
        belief lies within this distance of it after the update [m].
    found_mass : see ``found_radius_m``.
    converged_std_m : the target belief has converged (search ends, unsuccessfully) when the
        largest standard deviation of its particles stays below this [m] ...
    converged_patience : ... for this many views in a row without a target detection.
    """

    filter: ParticleFilterConfig = field(default_factory=ParticleFilterConfig)
    init: InitConfig = field(default_factory=InitConfig)
    gmm: GMMConfig = field(
        default_factory=lambda: GMMConfig(criterion="bayesian", max_components=6)
    )
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    cooccurrence_threshold: float = 0.2
    tilt_camera: bool = True
    found_radius_m: float = 0.5
    found_mass: float = 0.5
    converged_std_m: float = 0.15
    converged_patience: int = 4

    def __post_init__(self) -> None:
        if not self.found_radius_m > 0.0:
            raise ValueError(f"AgentConfig.found_radius_m must be > 0, got {self.found_radius_m}")
        if not 0.0 < self.found_mass <= 1.0:
            raise ValueError(f"AgentConfig.found_mass must be in (0, 1], got {self.found_mass}")
        if not self.converged_std_m >= 0.0:
            raise ValueError(
                f"AgentConfig.converged_std_m must be >= 0, got {self.converged_std_m}"
            )
        if self.converged_patience < 1:
            raise ValueError(
                f"AgentConfig.converged_patience must be >= 1, got {self.converged_patience}"
            )


class SearchAgent:
    """Beliefs over the target and the landmarks, and the view planner of one method.

    Parameters
    ----------
    world : the agent's map.
    target : the object to find.
    landmarks : the landmarks to track (ignored by methods that track none).
    marginals : relation marginals over target, landmarks and rooms (``belief(i, j) -> (6,)``).
    method : one of :data:`slim_fg.search.methods.METHODS`.
    priors : landmark name -> (3,) prior centre [m], needed by the Known methods.
    config : agent settings.
    rng : the agent's generator (initialisation, filter, GMMs, planner).
    """

    def __init__(
        self,
        world: SearchWorld,
        target: ObjectSpec,
        landmarks: Sequence[ObjectSpec],
        marginals: RelationBeliefs | None,
        method: SearchMethod,
        *,
        priors: Mapping[str, NDArray[np.float64]] | None = None,
        config: AgentConfig | None = None,
        rng: np.random.Generator,
    ) -> None:
        self.world = world
        self.target = target
        self.method = method
        self.config = cfg = config if config is not None else AgentConfig()
        self.marginals = marginals if method.use_context else None
        self.landmarks = tuple(landmarks) if method.landmark_mode != "none" else ()
        self.rng = rng
        size_class = world.region.resolve(target.class_name)[1]
        sensor = SensorGeometry.from_sensor_config(world.scene.sensor, size_class)
        view = replace(cfg.planner.view, camera_height_m=float(world.scene.sensor.camera_height_m))
        self.planner_config = replace(cfg.planner, sensor=sensor, view=view)
        modes = {target.name: "unknown"}
        modes.update({lm.name: method.landmark_mode for lm in self.landmarks})
        self.beliefs: dict[str, ObjectParticles] = initialize_beliefs(
            [target, *self.landmarks],
            modes,
            priors=priors,
            free_space=world.sample_free,
            config=cfg.init,
            rng=rng,
        )
        self.environment = world.environment()
        self.class_of = {o.name: o.class_name for o in (target, *self.landmarks)}
        self.last_update: BeliefUpdate | None = None
        self.last_distances: DistanceField | None = None
        self._quiet_converged_views = 0

    @classmethod
    def create(
        cls,
        world: SearchWorld,
        target: str,
        *,
        method: str = "ihs-unknown",
        landmarks: Mapping[str, str] | None = None,
        kb: Any = None,
        priors: Mapping[str, NDArray[np.float64]] | None = None,
        config: AgentConfig | None = None,
        seed: int | np.random.Generator | None = 0,
    ) -> SearchAgent:
        """An agent for ``target`` (a class phrase) with everything built from defaults.

        Parameters
        ----------
        world : the map.
        target : target class (any phrase; spaces or underscores).
        method : a method name (:data:`slim_fg.search.methods.METHOD_NAMES`).
        landmarks : landmark name -> class; default: the scene's landmarks.
        kb : a knowledge base, a path to one, or None for the bundled one.
        priors : landmark name -> (3,) prior centre [m] (Known methods; default: the scene's
            landmark positions).
        config : agent settings.
        seed : seed or Generator of every random step.
        """
        from slim_fg.knowledge_base import load_knowledge_base
        from slim_fg.relation_graph.build import Entity
        from slim_fg.relation_graph.marginals import InstanceMarginals, infer_relation_marginals
        from slim_fg.search.methods import get_method
        from slim_fg.seeding import make_rng
        from slim_fg.vocabulary import load_vocabulary

        vocab = load_vocabulary()
        spec = get_method(method)
        target_info = vocab.get(target)
        scene = world.scene
        if landmarks is None:
            landmarks = {o.id: o.class_name for o in scene.landmarks()}
            sizes = {o.id: np.asarray(o.box.size, dtype=np.float64) for o in scene.landmarks()}
            if priors is None:
                priors = {o.id: np.asarray(o.box.center, dtype=np.float64) for o in scene.landmarks()}
        else:
            sizes = {n: np.asarray(vocab.get(c).size_m, dtype=np.float64) for n, c in landmarks.items()}
        target_spec = ObjectSpec(target_info.name, target_info.name,
                                 np.asarray(target_info.size_m, dtype=np.float64), target_info.movable)
        landmark_specs = [
            ObjectSpec(n, vocab.canonical(c), sizes[n], vocab.get(c).movable) for n, c in landmarks.items()
        ]
        marginals = None
        if spec.use_context:
            prior = kb if hasattr(kb, "distribution") else load_knowledge_base(kb)
            # Class-level graph, answered per instance (InstanceMarginals).
            object_classes = sorted({s.class_name for s in landmark_specs} - {target_spec.class_name})
            room_classes = sorted({r.class_name for r in world.rooms})
            entities = [Entity(target_spec.class_name, target_spec.class_name, "object")]
            entities += [Entity(c, c, "object") for c in object_classes]
            entities += [Entity(c, c, "room") for c in room_classes]
            class_of = {target_spec.name: target_spec.class_name}
            class_of.update({s.name: s.class_name for s in landmark_specs})
            class_of.update({r.name: r.class_name for r in world.rooms})
            marginals = InstanceMarginals(infer_relation_marginals(entities, prior), class_of)
        return cls(world, target_spec, landmark_specs, marginals, spec, priors=priors,
                   config=config, rng=make_rng(seed))

    # --- belief ----------------------------------------------------------------------------
    def observe(self, observation: Observation) -> Detection | None:
        """Update every belief with one view; return the confirmed target detection, if any."""
        self.last_update = filter_step(
            self.beliefs,
            observation,
            self.marginals,
            environment=self.environment,
            config=self.config.filter,
            rng=self.rng,
        )
        self.beliefs = self.last_update.beliefs
        confirmed = self._confirmed_detection(observation)
        spread = float(np.sqrt(np.max(np.linalg.eigvalsh(self.target_belief.covariance()))))
        if confirmed is None and spread < self.config.converged_std_m:
            self._quiet_converged_views += 1
        else:
            self._quiet_converged_views = 0
        return confirmed

    @property
    def target_belief(self) -> ObjectParticles:
        return self.beliefs[self.target.name]

    def _confirmed_detection(self, observation: Observation) -> Detection | None:
        belief = self.target_belief
        weights = belief.weights
        for detection in observation.detections_of(self.target.class_name):
            near = np.linalg.norm(belief.positions - detection.position_m, axis=1)
            if float(weights[near <= self.config.found_radius_m].sum()) >= self.config.found_mass:
                return detection
        return None

    @property
    def converged(self) -> bool:
        """True when the target belief has collapsed and repeated views there found nothing."""
        return self._quiet_converged_views >= self.config.converged_patience

    # --- planning ----------------------------------------------------------------------------
    def gmm(self, name: str) -> LocationGMM:
        """GMM of one object's belief."""
        belief = self.beliefs[name]
        return fit_location_gmm(belief.positions, belief.log_weights, self.config.gmm, rng=self.rng)

    def cooccurrence(self) -> dict[str, float]:
        """CoOccur(target, j) = 1 - B(R_target,j = Disjoint) for every tracked landmark."""
        if self.marginals is None:
            return {lm.name: 0.0 for lm in self.landmarks}
        return {
            lm.name: float(
                np.clip(
                    1.0 - self.marginals.belief(self.target.name, lm.name)[Relation.DISJOINT], 0, 1
                )
            )
            for lm in self.landmarks
        }

    def _region(
        self, T: NDArray[np.float64], points: NDArray[np.float64], name: str
    ) -> NDArray[np.bool_]:
        return self.world.region.contains(T, points, self.class_of.get(name, name))

    def coverage_view(
        self, robot_xy: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], float] | None:
        """Fallback when no GMM view is feasible: the reachable pose that sees most target mass.

        A component mean can lie where no camera sees it (inside a bed box when the component
        mixes particles on the bed and on the floor beside it); then every candidate of eq. 5 is
        infeasible. Candidates here stand on circles (1.0, 1.6, 2.2 m) around the 8 heaviest
        particles, face them with the head tilted toward them, must be collision-free and
        reachable, and are scored by the target's belief mass inside their region E (ties: the
        nearer one).

        Returns
        -------
        ``(pose_xyyaw (3,), T_world_camera (4, 4), mass in E)`` or None if nothing is feasible or
        no pose sees any mass.
        """
        robot = np.asarray(robot_xy, dtype=np.float64).reshape(2)
        belief = self.target_belief
        weights, points = belief.weights, belief.positions
        anchors = points[np.argsort(-weights, kind="stable")[:8]]
        angles = np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False)
        rings = np.array([1.0, 1.6, 2.2])[:, None, None] * np.stack([np.cos(angles), np.sin(angles)], -1)
        offsets = rings.reshape(-1, 2)  # (24, 2)
        xy = (anchors[:, None, :2] + offsets[None]).reshape(-1, 2)
        anchor = np.repeat(np.arange(anchors.shape[0]), offsets.shape[0])
        distances = self.last_distances or self.world.navigation.distances_from(robot)
        nav = distances.at(xy)
        ok = np.flatnonzero((self.world.clearance_m(xy) > 0.0) & np.isfinite(nav))
        if ok.size == 0:
            return None
        ok = ok[np.argsort(nav[ok], kind="stable")[:48]]  # the 48 nearest feasible ones
        height = float(self.world.scene.sensor.camera_height_m)
        best: tuple[float, float, NDArray[np.float64], NDArray[np.float64]] | None = None
        for k in ok:  # <= 48 candidate poses, one batched ray cast each
            target_point = anchors[anchor[k]]
            yaw = float(np.arctan2(target_point[1] - xy[k, 1], target_point[0] - xy[k, 0]))
            T = camera_pose(float(xy[k, 0]), float(xy[k, 1]), yaw, height,
                            look_at_pitch(xy[k], height, target_point))
            mass = float(weights[self.world.region.contains(T, points, self.target.class_name)].sum())
            key = (mass, -float(nav[k]))
            if mass > 0.0 and (best is None or key > (best[0], best[1])):
                best = (mass, -float(nav[k]), np.array([xy[k, 0], xy[k, 1], yaw]), T)
        if best is None:
            return None
        return best[2], best[3], best[0]

    def next_view(self, robot_xy: NDArray[np.float64]) -> ViewChoice:
        """Plan the next view pose from ``robot_xy`` (2,) [m] (one planning step).

        Raises
        ------
        slim_fg.view_planning.next_view.NoFeasibleViewError
            If no candidate is feasible.
        """
        robot = np.asarray(robot_xy, dtype=np.float64).reshape(2)
        target_gmm = self.gmm(self.target.name)
        landmark_gmms: dict[str, LocationGMM] = {}
        cooccur: dict[str, float] = {}
        if self.method.utility == "hybrid":
            cooccur = self.cooccurrence()
            landmark_gmms = {
                n: self.gmm(n) for n, c in cooccur.items() if c > self.config.cooccurrence_threshold
            }
            cooccur = {n: cooccur[n] for n in landmark_gmms}
        distances = self.world.navigation.distances_from(robot)
        self.last_distances = distances
        choice = select_next_view(
            target_gmm,
            landmark_gmms,
            cooccur,
            robot,
            distances.at,
            self.world.clearance_m,
            self._region,
            self.planner_config,
            target_class=self.target.name,
            method=self.method.utility,
            rng=self.rng,
        )
        # The planner optimises (x, y, yaw) with a level camera; the head then tilts toward the
        # chosen component's mean (eq. 5's view direction v points at x_n in 3-D).
        height = float(self.world.scene.sensor.camera_height_m)
        x, y, yaw = (float(v) for v in choice.pose_xyyaw)
        pitch = 0.0
        if self.config.tilt_camera:
            pitch = look_at_pitch(choice.pose_xyyaw[:2], height, target_gmm.means[choice.component])
        return replace(choice, T_world_camera=camera_pose(x, y, yaw, height, pitch))
