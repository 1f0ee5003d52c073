"""The planner's settings, its world-callable types, its belief input and its answer.

:class:`PlannerConfig` (candidates, sensor, gtsam optimisation, utility, and our additions: the
visible-mass omega, particle anchors, re-scoring), :class:`ParticleCloud` (a weighted belief as
the planner scores it), :class:`ViewChoice` (the chosen pose with every candidate's diagnostics)
and :class:`NoFeasibleViewError`; :func:`slim_fg.view_planning.next_view.select_next_view`
takes and returns them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from slim_fg.view_planning.candidates import ViewCandidates, ViewConfig
from slim_fg.view_planning.geometry import SensorGeometry
from slim_fg.view_planning.pose_optimization import PoseOptimizationConfig, PoseOptimizationResult
from slim_fg.view_planning.utility import UtilityConfig

#: ``goals (n, 2) [m] -> (n,)`` navigation path lengths from the robot's current position [m]
#: (``inf`` where unreachable), e.g. ``grid.distances_from(robot_xy).at``.
NavDistanceFn = Callable[[NDArray[np.float64]], NDArray[np.float64]]

Method = Literal["hybrid", "direct"]

#: What stands for omega_n (see :class:`PlannerConfig`).
OMEGA_MODES: tuple[str, ...] = ("visible-mass", "component-weight")

#: ``(T_world_camera (n, 4, 4), points (m, 3) [m], class name) -> bool (n, m)``: E of many poses
#: at once (e.g. ``EffectiveRegion.contains_many``).
RegionManyFn = Callable[[NDArray[np.float64], NDArray[np.float64], str], NDArray[np.bool_]]
#: ``(T_world_camera (n, 4, 4), points (n, 3), class name) -> bool (n,)``: E pair by pair, point
#: i against pose i (e.g. ``EffectiveRegion.contains_pairs``).
RegionPairsFn = Callable[[NDArray[np.float64], NDArray[np.float64], str], NDArray[np.bool_]]
#: The target mass a belief's update will really remove for each of many camera poses:
#: ``T_world_camera (k, 4, 4) -> (k,)`` (e.g. the share of every lattice cell inside E).
ExactMassFn = Callable[[NDArray[np.float64]], NDArray[np.float64]]


@dataclass(frozen=True)
class ParticleCloud:
    """A weighted particle belief as the planner sees it: (M, 3) positions [m], (M,) weights.

    ``class_name`` is the class whose region E tests the points (None: the name the cloud is
    keyed by, e.g. a landmark's own class).
    """

    positions: NDArray[np.float64]
    weights: NDArray[np.float64]
    class_name: str | None = None


class NoFeasibleViewError(RuntimeError):
    """No candidate view pose is collision-free, reachable and sees its component mean."""


@dataclass(frozen=True)
class PlannerConfig:
    """Everything :func:`select_next_view` needs besides the beliefs and the world.

    Attributes
    ----------
    view : candidate circle (radius, candidates per component, camera height, phase).
    sensor : field of view and range of the target's size class (for the optimisation).
    optimization : noise models, margins and solver settings of the gtsam problem.
    utility : alpha, beta, sigma, d_min_m of U_DS / U_HS.
    fallback_radius_scales : radius multipliers tried in turn when no candidate is feasible.
    omega : what stands for omega_n in U_DS / U_HS. ``'visible-mass'`` (default): the target
        belief mass inside the candidate's region E (the head tilted as it will really be),
        and for U_HS the landmark mass in E in place of omega^j_n I^j_n; a candidate is
        feasible when it is collision-free, reachable and sees at least ``min_visible_mass``.
        ``'component-weight'``: the paper as printed, omega_n = the weight of the component the
        candidate looks at, feasible when the component mean is in E.
    tilt_camera : the candidate's head tilts toward its component mean (pitch clipped to
        :data:`~slim_fg.view_planning.geometry.MAX_PITCH_RAD`) for the feasibility and mass
        tests and the returned pose; False keeps a level camera.
    min_visible_mass : with ``'visible-mass'``, the least target mass a feasible candidate sees.
    particle_anchors : with ``'visible-mass'``, besides the paper's circles around the component
        means, candidates stand on circles (1.0, 1.6, 2.2 m, 8 bearings) around this many
        particles drawn by weight, facing them (0: the paper's candidates only). A broad
        component's mean often floats where no pose sees much of its mass.
    rerank_candidates : with ``'visible-mass'`` and an ``exact_mass`` function, the best
        candidates are re-scored by the mass the belief's update will really remove, this many
        at a time, until the best one has been re-scored (0: no re-scoring). The first pass
        tests one point per lattice cell; a cell that E only cuts keeps the rest of its mass
        after the view, so without this the planner keeps expecting it, and returns to a pose
        whose view it has already taken.
    """

    view: ViewConfig = field(default_factory=ViewConfig)
    sensor: SensorGeometry = field(default_factory=SensorGeometry)
    optimization: PoseOptimizationConfig = field(default_factory=PoseOptimizationConfig)
    utility: UtilityConfig = field(default_factory=UtilityConfig)
    fallback_radius_scales: tuple[float, ...] = (0.7, 1.5)
    omega: Literal["visible-mass", "component-weight"] = "visible-mass"
    tilt_camera: bool = True
    min_visible_mass: float = 0.01
    particle_anchors: int = 16
    rerank_candidates: int = 8

    def __post_init__(self) -> None:
        scales = tuple(float(s) for s in self.fallback_radius_scales)
        if any(not (np.isfinite(s) and s > 0.0) for s in scales):
            raise ValueError(f"PlannerConfig.fallback_radius_scales must be > 0, got {scales}")
        object.__setattr__(self, "fallback_radius_scales", scales)
        if self.omega not in OMEGA_MODES:
            raise ValueError(f"PlannerConfig.omega must be one of {OMEGA_MODES}, got {self.omega!r}")
        if not 0.0 <= float(self.min_visible_mass) <= 1.0:
            raise ValueError(
                f"PlannerConfig.min_visible_mass must be in [0, 1], got {self.min_visible_mass!r}"
            )
        if int(self.rerank_candidates) != self.rerank_candidates or self.rerank_candidates < 0:
            raise ValueError(
                f"PlannerConfig.rerank_candidates must be an integer >= 0, got {self.rerank_candidates!r}"
            )

    @classmethod
    def from_sensor_config(
        cls,
        sensor: Any,
        size_class: str,
        *,
        view: ViewConfig | None = None,
        optimization: PoseOptimizationConfig | None = None,
        utility: UtilityConfig | None = None,
    ) -> PlannerConfig:
        """Planner settings for a target of ``size_class`` seen by a scene's camera.

        Parameters
        ----------
        sensor : a ``slim_fg.scene.model.SensorConfig`` (or anything with ``hfov_rad``,
            ``vfov_rad``, ``min_range_m``, ``range_by_size_m`` and ``camera_height_m``).
        size_class : the target's size class (``vocab.get(target).size_class``).
        view, optimization, utility : overrides; the view's camera height is always taken from
            ``sensor.camera_height_m``.
        """
        base_view = view if view is not None else ViewConfig()
        return cls(
            view=replace(base_view, camera_height_m=float(sensor.camera_height_m)),
            sensor=SensorGeometry.from_sensor_config(sensor, size_class),
            optimization=optimization if optimization is not None else PoseOptimizationConfig(),
            utility=utility if utility is not None else UtilityConfig(),
        )


@dataclass(frozen=True)
class ViewChoice:
    """The next view and how it was chosen.

    Attributes
    ----------
    pose_xyyaw : (3,) chosen camera pose (x [m], y [m], yaw [rad]), world frame.
    T_world_camera : (4, 4) the same pose as a camera transform (camera looks along +x).
    utility : its utility.
    index : its row in ``candidates``.
    component : the target GMM component it looks at.
    method : ``'hybrid'`` (U_HS) or ``'direct'`` (U_DS).
    candidates : all candidates of the final attempt, with optimised poses.
    optimization : the optimiser's diagnostics for them (clearance, bearing error, ...).
    feasible : (n,) collision-free, target mean in E, and reachable.
    nav_distance_m : (n,) navigation distance [m] (inf where not computed or unreachable).
    landmark_bonus : (n,) ``max CoOccur * omega^j_n * I^j_n`` (0 for ``'direct'``); with
        ``omega = 'visible-mass'`` ``max_j CoOccur * (landmark j's mass in E)``.
    visible_mass : (n,) target belief mass in each candidate's E (NaN where not computed).
    utilities : (n,) utility per candidate, ``-inf`` where infeasible.
    radius_m : circle radius of the final attempt [m].
    timings_s : wall time per stage [s]: candidates, optimization, navigation, landmarks,
        utility, total.
    """

    pose_xyyaw: NDArray[np.float64]
    T_world_camera: NDArray[np.float64]
    utility: float
    index: int
    component: int
    method: str
    candidates: ViewCandidates
    optimization: PoseOptimizationResult
    feasible: NDArray[np.bool_]
    nav_distance_m: NDArray[np.float64]
    landmark_bonus: NDArray[np.float64]
    visible_mass: NDArray[np.float64]
    utilities: NDArray[np.float64]
    radius_m: float
    timings_s: Mapping[str, float]


__all__ = [
    "OMEGA_MODES",
    "ExactMassFn",
    "Method",
    "NavDistanceFn",
    "NoFeasibleViewError",
    "ParticleCloud",
    "PlannerConfig",
    "RegionManyFn",
    "RegionPairsFn",
    "ViewChoice",
]
