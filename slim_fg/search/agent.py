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
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.location_belief import (
    BeliefUpdate,
    ObjectParticles,
    ObjectSpec,
    RelationBeliefs,
    filter_step,
    initialize_beliefs,
)
from slim_fg.location_gmm import LocationGMM, fit_location_gmm
from slim_fg.observation import Detection, Observation
from slim_fg.relation_graph.placement import PlacementPrior, placement_from_marginals
from slim_fg.relation_graph.relations import Relation
from slim_fg.scene.model import Scene
from slim_fg.scene.navigation import DistanceField
from slim_fg.search.agent_config import AgentConfig  # re-export
from slim_fg.search.methods import SearchMethod
from slim_fg.search.resting import ObservableResting
from slim_fg.search.target_belief import TargetPosterior
from slim_fg.search.view_candidates import (
    approach_candidates,
    lookahead_choice,
    observer_candidates,
)
from slim_fg.search.world import TOP_SHARE, SearchWorld
from slim_fg.view_planning.geometry import (  # re-export: look_at_pitch lives there now
    MAX_PITCH_RAD,  # noqa: F401
    SensorGeometry,
    camera_poses,
    look_at_pitch,
)
from slim_fg.view_planning.next_view import (
    NoFeasibleViewError,
    ParticleCloud,
    ViewChoice,
    select_next_view,
)

logger = logging.getLogger(__name__)

class _ClassRows:
    """Class-level rows of instance marginals: ``belief(target, class)`` through one instance
    of each class (every instance of a class has its class's relations)."""

    def __init__(self, marginals: RelationBeliefs, target: str, instance_of: Mapping[str, str]) -> None:
        self.marginals = marginals
        self.target = target
        self.instance_of = dict(instance_of)

    def belief(self, subject: str, obj: str) -> NDArray[np.float64]:
        return np.asarray(self.marginals.belief(subject, self.instance_of[obj]), dtype=np.float64)


def _metres(value: float) -> str:
    return f"{value:.3f}" if abs(value) < 1e6 else f"{value:.3g}"


def check_inside_map(
    scene: Scene, point: NDArray[np.float64], what: str, margin_m: float = 0.0
) -> None:
    """SearchError unless ``point``, (x, y) or (x, y, z) [m], is finite and inside the map's
    bounds (:attr:`Scene.bounds_min` / ``bounds_max``, edges included) grown by ``margin_m``.

    The rule for a robot position (:meth:`SearchAgent.plan`); the service applies it to a
    camera's position and to detections as well: outside the map a position describes nothing
    the search can use, and far outside, products of it overflow.
    """
    from slim_fg.errors import SearchError

    p = np.asarray(point, dtype=np.float64).reshape(-1)
    if p.shape not in ((2,), (3,)) or not np.all(np.isfinite(p)):
        raise SearchError(f"{what}: expected finite (x, y) or (x, y, z), got {p}")
    dims = p.shape[0]
    lo, hi = scene.bounds_min[:dims] - margin_m, scene.bounds_max[:dims] + margin_m
    if np.any(p < lo) or np.any(p > hi):
        where = ", ".join(_metres(float(v)) for v in p)
        box = " x ".join(f"[{a:.2f}, {b:.2f}]" for a, b in zip(lo, hi))
        raise SearchError(f"{what} ({where}) is outside the map {box} m")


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
    placement : the target's placement prior (P(room class), P(support | room)) for the
        posterior belief; None: read from ``marginals`` (the paper graph's rows), or the uniform
        prior for a method without context.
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
        placement: PlacementPrior | None = None,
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
        robot = world.scene.robot
        utility = replace(
            cfg.planner.utility,
            speed_m_s=float(robot.max_speed_mps),
            look_time_s=float(robot.observation_time_s) or cfg.planner.utility.look_time_s,
        )
        self.planner_config = replace(cfg.planner, sensor=sensor, view=view, utility=utility)
        self.resting: ObservableResting | None = None
        self.posterior: TargetPosterior | None = None
        self.placement: PlacementPrior | None = None
        target_space: Any = world.sample_free
        self.environment = world.environment()
        if cfg.target_belief == "posterior" and world.observable_mask(target.class_name).any():
            if placement is None and self.marginals is not None:
                placement = getattr(self.marginals, "placement", None) or self._placement_from_marginals()
            self.placement = placement if method.use_context else None
            self.posterior = TargetPosterior(
                world,
                target,
                cfg.filter.measurement,
                self.placement,
                top_share=cfg.top_share if size_class == "small" else TOP_SHARE,
                uniform_share=cfg.prior_uniform_share,
                class_rooms=self._class_rooms() if self.placement is not None else None,
            )
        elif cfg.resting:
            top_share = cfg.top_share if size_class == "small" else TOP_SHARE
            self.resting = ObservableResting(
                world, target.class_name, cfg.filter.measurement, top_share
            )
            target_space = self.resting.sample
            self.environment = replace(self.environment, resting={target.name: self.resting})
        if self.posterior is not None:
            self.beliefs: dict[str, ObjectParticles] = {target.name: self.posterior.sample()}
        else:
            self.beliefs = initialize_beliefs(
                [target], {target.name: "unknown"}, free_space=target_space, config=cfg.init, rng=rng
            )
        self.beliefs.update(
            initialize_beliefs(
                list(self.landmarks),
                {lm.name: method.landmark_mode for lm in self.landmarks},
                priors=priors,
                free_space=world.sample_free,
                config=cfg.init,
                rng=rng,
            )
            if self.landmarks
            else {}
        )
        self.class_of = {o.name: o.class_name for o in (target, *self.landmarks)}
        self._landmark_classes = tuple(sorted({lm.class_name for lm in self.landmarks}))
        self.last_update: BeliefUpdate | None = None
        self.last_distances: DistanceField | None = None
        #: object name -> the GMM the last planning step fitted to its belief (for display).
        self.last_gmms: dict[str, LocationGMM] = {}
        self._quiet_converged_views = 0
        self._executed_views: list[NDArray[np.float64]] = []
        if self.posterior is not None and self.landmarks:
            self.posterior.refresh_prior(self._landmark_beliefs())
            self.beliefs[target.name] = self.posterior.sample()

    def _landmark_beliefs(self) -> dict[str, ObjectParticles]:
        return {lm.name: self.beliefs[lm.name] for lm in self.landmarks}

    def _class_rooms(self) -> dict[str, dict[str, float]]:
        """Landmark class -> {room class: B(R_landmark,room = In)} (empty without marginals)."""
        if self.marginals is None:
            return {}
        rooms: dict[str, str] = {}
        for room in self.world.rooms:
            rooms.setdefault(room.class_name, room.name)
        return {
            lm.class_name: {c: float(self.marginals.belief(lm.name, r)[Relation.IN]) for c, r in rooms.items()}
            for lm in self.landmarks
        }

    def _placement_from_marginals(self) -> PlacementPrior:
        """The target's placement prior read off the relation marginals, one row each."""
        assert self.marginals is not None
        supports: dict[str, str] = {}
        for lm in self.landmarks:
            supports.setdefault(lm.class_name, lm.name)
        rooms: dict[str, str] = {}
        for room in self.world.rooms:
            rooms.setdefault(room.class_name, room.name)
        by_class = _ClassRows(self.marginals, self.target.name, {**supports, **rooms})
        return placement_from_marginals(
            by_class, self.target.name, sorted(supports), sorted(rooms), origin="kb"
        )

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
        config : agent settings; default: :class:`AgentConfig` with the belief's measurement
            model set to the rates of the scene's sensor block (``world.scene.sensor``).
        seed : seed or Generator of every random step.
        """
        from slim_fg.errors import SearchError
        from slim_fg.knowledge_base import load_knowledge_base
        from slim_fg.relation_graph.marginals import InstanceMarginals
        from slim_fg.relation_graph.scene_marginals import class_entities, target_marginals
        from slim_fg.search.methods import get_method
        from slim_fg.seeding import make_rng
        from slim_fg.vocabulary import load_vocabulary

        vocab = load_vocabulary()
        spec = get_method(method)
        target_info = vocab.get(target)
        scene = world.scene
        given = landmarks if landmarks is not None else {o.id: o.class_name for o in scene.landmarks()}
        clash = sorted(n for n, c in given.items()
                       if n == target_info.name or vocab.canonical(c) == target_info.name)
        if clash:
            raise SearchError(
                f"target {target!r} (class {target_info.name!r}) is also a landmark of this map "
                f"({', '.join(clash)}): a target must be a class the agent does not already know "
                "the place of; search for another class, or pass landmarks= without it"
            )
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
            entities = class_entities(
                target_spec.class_name, (s.class_name for s in landmark_specs), (r.class_name for r in world.rooms)
            )
            class_of = {target_spec.name: target_spec.class_name}
            class_of.update({s.name: s.class_name for s in landmark_specs})
            class_of.update({r.name: r.class_name for r in world.rooms})
            # The target's relations from the placement model, the landmarks' by BP (no map
            # evidence of the landmarks' rooms: a real robot does not know them yet).
            classes, placement = target_marginals(entities, prior, relation_model="placement")
            marginals = InstanceMarginals(classes, class_of, placement=placement)
        if config is None:
            sensor = scene.sensor
            config = AgentConfig().with_detector(sensor.p_true_positive, sensor.p_false_positive)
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
        if self.posterior is not None:
            if self.landmarks and self.placement is not None:
                self.posterior.observe_landmarks(observation, self._landmark_classes)
                self.posterior.refresh_prior(self._landmark_beliefs())
            self.posterior.add_view(observation)
            self.beliefs[self.target.name] = self.posterior.sample()
        if self.resting is not None:
            self.resting.add_view(observation)
        self._executed_views.append(np.asarray(observation.camera_pose, dtype=np.float64))
        if self.config.stop_rule == "first-detection":
            detections = observation.detections_of(self.target.class_name)
            confirmed = detections[0] if detections else None
        else:
            confirmed = self._confirmed_detection(observation)
        if self.posterior is not None:  # views clear the posterior exactly: it cannot settle
            return confirmed  # where they looked, so there is no "converged" stop
        spread = self._spread(self.target.name)
        if confirmed is None and spread < self.config.converged_std_m and self._mean_was_viewed():
            self._quiet_converged_views += 1
        else:
            self._quiet_converged_views = 0
        return confirmed

    def _mean_was_viewed(self) -> bool:
        """Whether the target belief's mean lies in E of any executed view."""
        mean = self.target_belief.mean()[None, :]
        views = np.stack(self._executed_views)
        return bool(self.world.region.contains_many(views, mean, self.target.class_name).any())

    @property
    def target_belief(self) -> ObjectParticles:
        return self.beliefs[self.target.name]

    def _landmark_cloud(self, name: str) -> ParticleCloud:
        """A landmark's belief as U_HS looks at it.

        With ``hybrid_on_top`` (default): each particle lifted to where the target would stand
        on that landmark (centre + half the landmark's and half the target's height) and tested
        with the target's region E, so the term rewards a view close enough to see a target on
        the related landmark; else the landmark's centres in its own class's E (5 m for
        furniture), which rewarded far views that see no small target.
        """
        belief = self.beliefs[name]
        if not self.config.hybrid_on_top:
            return ParticleCloud(belief.positions, belief.weights)
        lift = 0.5 * (float(belief.spec.size_m[2]) + float(self.target.size_m[2]))
        return ParticleCloud(belief.positions + np.array([0.0, 0.0, lift]), belief.weights, self.target.class_name)

    def _spread(self, name: str) -> float:
        """Largest standard deviation [m] of one object's belief."""
        return float(np.sqrt(np.max(np.linalg.eigvalsh(self.beliefs[name].covariance()))))

    def unobservable_mass(self) -> float:
        """Target belief mass that no reachable camera pose can see (see ``SearchWorld``)."""
        if self.posterior is not None:
            return 0.0  # the posterior lives on the observable points only
        belief = self.target_belief
        return self.world.unobservable_mass(self.target.class_name, belief.positions, belief.weights)

    def _confirmed_detection(self, observation: Observation) -> Detection | None:
        if self.posterior is not None:
            for detection in observation.detections_of(self.target.class_name):
                mass = self.posterior.mass_within(detection.position_m, self.config.found_radius_m)
                if mass >= self.config.found_mass:
                    return detection
            return None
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
        """GMM of one object's belief (the target's: of its posterior over the lattice)."""
        if self.posterior is not None and name == self.target.name:
            positions, log_weights = self.posterior.points, self.posterior.posterior.log_weights
        else:
            positions, log_weights = self.beliefs[name].positions, self.beliefs[name].log_weights
        gmm = fit_location_gmm(positions, log_weights, self.config.gmm, rng=self.rng)
        self.last_gmms[name] = gmm
        return gmm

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

    def _region_many(
        self, T: NDArray[np.float64], points: NDArray[np.float64], name: str
    ) -> NDArray[np.bool_]:
        return self.world.region.contains_many(T, points, self.class_of.get(name, name))

    def _region_pairs(
        self, T: NDArray[np.float64], points: NDArray[np.float64], name: str
    ) -> NDArray[np.bool_]:
        return self.world.region.contains_pairs(T, points, self.class_of.get(name, name))

    def coverage_view(
        self, robot_xy: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], float] | None:
        """Fallback when no GMM view is feasible: the reachable pose that sees most target mass.

        A component mean can lie where no camera sees it (inside a bed box when the component
        mixes particles on the bed and on the floor beside it); then every candidate of eq. 5 is
        infeasible. Candidates here stand on circles (1.0, 1.6, 2.2 m) around the 8 heaviest
        particles, face them with the head tilted toward them, must be collision-free and
        reachable, and are scored by the target's belief mass inside their region E (ties: the
        nearer one); one must see at least ``AgentConfig.min_coverage_mass``.

        Returns
        -------
        ``(pose_xyyaw (3,), T_world_camera (4, 4), mass in E)`` or None if nothing feasible sees
        enough mass.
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
        looked_at = anchors[anchor[ok]]
        yaw = np.arctan2(looked_at[:, 1] - xy[ok, 1], looked_at[:, 0] - xy[ok, 0])
        poses = np.column_stack([xy[ok], yaw])
        T = camera_poses(poses, height, look_at_pitch(xy[ok], height, looked_at))
        mass = self.world.region.contains_many(T, points, self.target.class_name) @ weights
        key = np.lexsort((nav[ok], -mass))  # most mass first, then the nearer one
        best = int(key[0])
        if not mass[best] >= max(self.config.min_coverage_mass, 1e-12):
            return None
        return poses[best], T[best], float(mass[best])

    def next_view(self, robot_xy: NDArray[np.float64]) -> ViewChoice:
        """Plan the next view pose from ``robot_xy`` (2,) [m] (one planning step).

        Raises
        ------
        slim_fg.view_planning.next_view.NoFeasibleViewError
            If no candidate is feasible.
        """
        robot = np.asarray(robot_xy, dtype=np.float64).reshape(2)
        target_gmm = self.gmm(self.target.name)
        by_mass = self.planner_config.omega == "visible-mass"
        landmark_gmms: dict[str, LocationGMM] = {}
        landmark_clouds: dict[str, ParticleCloud] = {}
        cooccur: dict[str, float] = {}
        if self.method.utility == "hybrid":
            cooccur = {
                n: c for n, c in self.cooccurrence().items() if c > self.config.cooccurrence_threshold
            }
            if by_mass:
                # A landmark the belief has localised adds nothing to look for: only those whose
                # belief still spreads wider than localised_std_m enter U_HS.
                cooccur = {n: c for n, c in cooccur.items() if self._spread(n) > self.config.localised_std_m}
                landmark_clouds = {n: self._landmark_cloud(n) for n in cooccur}
            else:
                landmark_gmms = {n: self.gmm(n) for n in cooccur}
        distances = self.world.navigation.distances_from(robot)
        self.last_distances = distances
        scoring = self._scoring_cloud()
        extra = None
        if self.config.approach_candidates and by_mass:
            height = float(self.world.scene.sensor.camera_height_m)
            n = self.planner_config.particle_anchors
            extra = approach_candidates(
                scoring, distances, n, height, self.world.region.max_range_m(self.target.class_name)
            )
            if self.posterior is not None:
                extra = extra.concatenated(observer_candidates(self.posterior, self.world, n, height))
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
            target_particles=scoring,
            landmark_particles=landmark_clouds,
            region_many=self._region_many,
            region_pairs=self._region_pairs,
            extra_candidates=extra,
            # the posterior's exact seen mass for the re-scoring (the scoring cloud drops points
            # below 1e-7 of the largest mass and renormalises: the scales agree to that)
            exact_mass=self.posterior.seen_mass_many if self.posterior is not None else None,
        )
        if self.config.lookahead and by_mass and self.method.utility == "direct":
            choice = lookahead_choice(
                choice, scoring, self._region_many, self.target.name,
                float(self.config.filter.measurement.p_tp), self.planner_config.utility,
            )
        return choice

    def _scoring_cloud(self) -> ParticleCloud:
        """The target belief the planner scores views on (see ``AgentConfig.lattice_scoring``)."""
        if self.posterior is not None:
            points, weights = self.posterior.cloud(cell_m=self.config.spread_cell_m)
            return ParticleCloud(points, weights)
        target = self.target_belief
        if self.resting is None or not self.config.lattice_scoring:
            return ParticleCloud(target.positions, target.weights)
        points, weights = self.resting.spread(
            target.positions,
            target.weights,
            self.config.spread_bandwidth_m,
            self.config.spread_uniform_share,
            self.config.spread_cell_m,
        )
        return ParticleCloud(points, weights)

    def _check_position(self, pose: NDArray[np.float64]) -> None:
        """SearchError unless ``pose`` is (x, y[, yaw]), finite, inside the map's bounds."""
        from slim_fg.errors import SearchError

        if pose.shape not in ((2,), (3,)) or not np.all(np.isfinite(pose)):
            raise SearchError(f"robot position: expected finite (x, y) or (x, y, yaw), got {pose}")
        check_inside_map(self.world.scene, pose[:2], "robot position")

    def plan(self, robot_xy: NDArray[np.float64]) -> PlannedView:
        """The next view: the planner's choice, else (particle filter only) the coverage fallback,
        else a turn on the spot.

        ``robot_xy`` is the robot's (x, y, yaw) or (x, y) [m, m, rad]; the turn keeps the
        position and adds one horizontal field of view to the yaw.
        """
        pose = np.asarray(robot_xy, dtype=np.float64).reshape(-1)
        self._check_position(pose)
        self.last_distances = None
        self.last_gmms = {}
        try:
            choice = self.next_view(pose[:2])
            mass = float(choice.visible_mass[choice.index])
            return PlannedView(
                choice.pose_xyyaw, choice.T_world_camera, mass, "planner", float(choice.utility)
            )
        except NoFeasibleViewError:
            pass
        # The posterior's planner has candidates known to see its heaviest points (observer
        # candidates): no probe view needed the coverage fallback, so only the particle filter
        # keeps it. A blind turn stays the last resort (a map where nothing is reachable).
        fallback = self.coverage_view(pose[:2]) if self.posterior is None else None
        if fallback is not None:
            logger.info("no feasible GMM view; coverage fallback sees %.2f of the mass", fallback[2])
            return PlannedView(fallback[0], fallback[1], fallback[2], "coverage")
        logger.info("no feasible view; turning on the spot")
        yaw = float(pose[2]) if pose.size > 2 else 0.0
        goal = np.array([pose[0], pose[1], yaw + float(self.world.scene.sensor.hfov_rad)])
        height = float(self.world.scene.sensor.camera_height_m)
        return PlannedView(goal, camera_poses(goal, height), float("nan"), "turn")


@dataclass(frozen=True)
class PlannedView:
    """The next view pose and where it came from.

    Attributes
    ----------
    pose_xyyaw : (3,) base pose (x [m], y [m], yaw [rad]).
    T_world_camera : (4, 4) camera pose with the head tilt.
    expected_mass : target belief mass the planner expects in its E (NaN for a blind turn).
    source : ``'planner'`` (U_DS / U_HS), ``'coverage'`` (the fallback) or ``'turn'``.
    utility : the chosen candidate's U_DS / U_HS (NaN for the fallbacks, which rank by mass).
    """

    pose_xyyaw: NDArray[np.float64]
    T_world_camera: NDArray[np.float64]
    expected_mass: float
    source: str
    utility: float = float("nan")
