"""Stage 5: GMMs of the target and landmarks -> the next best view (paper, "Search Strategy").

Input: the target's :class:`~slim_fg.location_gmm.LocationGMM`, the landmarks' GMMs and their
co-occurrence with the target, the robot position, and three world callables (navigation
distances, clearance, effective region E). Output: :class:`ViewChoice`, the chosen camera pose
with every candidate's pose, feasibility and utility, and the time spent per stage.

One call = generate candidates on circles around the target components
(:func:`~slim_fg.view_planning.candidates.generate_view_candidates`), optimise them with gtsam
and drop infeasible ones (:func:`~slim_fg.view_planning.pose_optimization.optimize_view_poses`),
get all navigation distances in one call, score with U_DS or U_HS
(:mod:`~slim_fg.view_planning.utility`) and return the best. If no candidate is feasible the
circle radius is scaled by each of ``PlannerConfig.fallback_radius_scales`` in turn before
:class:`NoFeasibleViewError` is raised.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import replace
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from slim_fg.location_gmm import LocationGMM
from slim_fg.view_planning.candidates import (
    ViewCandidates,
    generate_view_candidates,
    particle_view_candidates,
)
from slim_fg.view_planning.geometry import RegionFn, camera_poses, look_at_pitch
from slim_fg.view_planning.planner_config import (  # re-exported: they lived here
    OMEGA_MODES,
    ExactMassFn,
    Method,
    NavDistanceFn,
    NoFeasibleViewError,
    ParticleCloud,
    PlannerConfig,
    RegionManyFn,
    RegionPairsFn,
    ViewChoice,
)
from slim_fg.view_planning.pose_optimization import (
    ClearanceFn,
    PosePairsRegionFn,
    optimize_view_poses,
)
from slim_fg.view_planning.utility import (
    direct_search_utility,
    hybrid_search_utility,
    landmark_bonus,
)

__all__ = [
    "OMEGA_MODES",
    "NavDistanceFn",
    "NoFeasibleViewError",
    "ParticleCloud",
    "PlannerConfig",
    "RegionManyFn",
    "RegionPairsFn",
    "ViewChoice",
    "landmark_visibility",
    "select_next_view",
]


def landmark_visibility(
    T_world_camera: NDArray[np.float64],
    landmark_gmms: Mapping[str, LocationGMM],
    cooccurrence: Mapping[str, float],
    in_region: RegionFn,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Scores ``CoOccur * omega^j_n`` and indicators ``I^j_n`` for every landmark component.

    Parameters
    ----------
    T_world_camera : (n, 4, 4) candidate camera poses.
    landmark_gmms : landmark name -> its GMM; the name is passed to ``in_region`` as the class.
    cooccurrence : landmark name -> CoOccur(o, o^j) = 1 - B(R_target,j = Disjoint), in [0, 1].
    in_region : effective region test ``(T, points (m, 3), class_name) -> bool (m,)``.

    Returns
    -------
    score : (L,) ``CoOccur(o, o^j) * omega^j_n``, landmarks in mapping order, components within.
    visible : (n, L) ``I^j_n`` per candidate (only landmarks with CoOccur > 0 are tested; the
        others stay False, as their score is 0 anyway).
    """
    names = list(landmark_gmms)
    missing = [name for name in names if name not in cooccurrence]
    if missing:
        raise ValueError(f"cooccurrence lacks landmarks {missing}; it has {sorted(cooccurrence)}")
    co = np.array([float(cooccurrence[name]) for name in names])
    if np.any(~np.isfinite(co)) or np.any(co < 0.0) or np.any(co > 1.0):
        raise ValueError(f"cooccurrence values must be in [0, 1], got {dict(zip(names, co))}")
    sizes = [landmark_gmms[name].n_components for name in names]
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    score = (
        np.concatenate([co[j] * landmark_gmms[name].weights for j, name in enumerate(names)])
        if names
        else np.zeros(0)
    )
    T = np.asarray(T_world_camera, dtype=np.float64).reshape(-1, 4, 4)
    visible = np.zeros((T.shape[0], int(offsets[-1])), dtype=bool)
    for j, name in enumerate(names):
        if co[j] <= 0.0:
            continue
        means = landmark_gmms[name].means
        for k in range(T.shape[0]):
            visible[k, offsets[j] : offsets[j + 1]] = np.asarray(
                in_region(T[k], means, name), dtype=bool
            ).reshape(-1)
    return score, visible


def _stacked(region: RegionFn) -> RegionManyFn:
    """E of many poses from a one-pose region test (a loop over poses)."""

    def many(T: NDArray[np.float64], points: NDArray[np.float64], class_name: str) -> NDArray[np.bool_]:
        rows = [np.asarray(region(T[k], points, class_name), dtype=bool).reshape(-1) for k in range(T.shape[0])]
        return np.stack(rows) if rows else np.zeros((0, points.shape[0]), dtype=bool)

    return many


def _landmark_mass_terms(
    T_world_camera: NDArray[np.float64],
    landmark_particles: Mapping[str, ParticleCloud],
    cooccurrence: Mapping[str, float],
    region_many: RegionManyFn,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """U_HS's landmark term with ``omega^j_n I^j_n`` replaced by landmark j's mass in E.

    Returns ``(score (L,), visible (n, L))`` in the form :func:`landmark_bonus` takes: with
    ``score = 1`` and ``visible`` holding ``CoOccur_j * mass_j(E_k)`` the max over landmarks is
    the bonus.
    """
    names = [n for n in landmark_particles if float(cooccurrence.get(n, 0.0)) > 0.0]
    values = np.zeros((T_world_camera.shape[0], len(names)))
    for j, name in enumerate(names):  # a loop over co-occurring landmarks (few)
        cloud = landmark_particles[name]
        seen = np.asarray(region_many(T_world_camera, cloud.positions, cloud.class_name or name), dtype=bool)
        values[:, j] = float(cooccurrence[name]) * (seen @ np.asarray(cloud.weights, dtype=np.float64))
    return np.ones(len(names)), values


def _for_class(pairs: RegionPairsFn, class_name: str) -> PosePairsRegionFn:
    """``pairs`` with its class fixed: ``(T (n, 4, 4), points (n, 3)) -> (n,)``."""

    def bound(T: NDArray[np.float64], points: NDArray[np.float64]) -> NDArray[np.bool_]:
        return pairs(T, points, class_name)

    return bound


def _check_xy(robot_xy: NDArray[np.float64]) -> NDArray[np.float64]:
    xy = np.asarray(robot_xy, dtype=np.float64).reshape(-1)
    if xy.shape != (2,) or not np.all(np.isfinite(xy)):
        raise ValueError(f"robot_xy must be 2 finite numbers [m], got {robot_xy!r}")
    return xy


def _utilities(
    method: Method,
    mass: NDArray[np.float64],
    nav: NDArray[np.float64],
    score: NDArray[np.float64],
    visible: NDArray[np.bool_],
    cfg: PlannerConfig,
) -> NDArray[np.float64]:
    """U_HS or U_DS of candidates with target mass ``mass`` and path ``nav`` (both (n,)); ``score``
    and ``visible`` (n rows) are U_HS's landmark terms."""
    if method == "hybrid":
        return hybrid_search_utility(mass, nav, score, visible, cfg.utility)
    return direct_search_utility(mass, nav, cfg.utility)


def _rerank(
    utilities: NDArray[np.float64],
    mass: NDArray[np.float64],
    T_all: NDArray[np.float64],
    nav: NDArray[np.float64],
    score: NDArray[np.float64],
    visible: NDArray[np.bool_],
    exact_mass: ExactMassFn,
    method: Method,
    cfg: PlannerConfig,
) -> None:
    """Re-score the best candidates by their exact mass, in place, until the best is exact.

    ``utilities``, ``mass``, ``nav`` and the rows of ``visible`` are per candidate (utility -inf:
    infeasible); ``score`` and ``visible`` are U_HS's landmark terms. A re-scored candidate below
    ``cfg.min_visible_mass`` becomes infeasible. Lazy: the first pass's ranking only chooses which
    to re-score, ``cfg.rerank_candidates`` at a time.
    """
    exact = np.zeros(utilities.shape[0], dtype=bool)
    floor = max(cfg.min_visible_mass, 1e-12)
    while True:  # rounds of re-scoring (a few)
        best = int(np.argmax(utilities))
        if exact[best] or not np.isfinite(utilities[best]):
            return
        open_ = np.flatnonzero(~exact & np.isfinite(utilities))
        pick = open_[np.argsort(-utilities[open_], kind="stable")[: cfg.rerank_candidates]]
        m = np.asarray(exact_mass(T_all[pick]), dtype=np.float64).reshape(-1)
        mass[pick] = m
        exact[pick] = True
        u = _utilities(method, m, nav[pick], score, visible[pick], cfg)
        utilities[pick] = np.where(m >= floor, u, -np.inf)


def select_next_view(
    target_gmm: LocationGMM,
    landmark_gmms: Mapping[str, LocationGMM],
    cooccurrence: Mapping[str, float],
    robot_xy: NDArray[np.float64],
    nav_distance: NavDistanceFn | None,
    clearance: ClearanceFn,
    in_region: RegionFn | None,
    config: PlannerConfig | None = None,
    *,
    target_class: str,
    method: Method = "hybrid",
    rng: np.random.Generator | None = None,
    target_particles: ParticleCloud | None = None,
    landmark_particles: Mapping[str, ParticleCloud] | None = None,
    region_many: RegionManyFn | None = None,
    region_pairs: RegionPairsFn | None = None,
    extra_candidates: ViewCandidates | None = None,
    exact_mass: ExactMassFn | None = None,
) -> ViewChoice:
    """Choose the next camera view pose for finding the target (one planning step).

    Parameters
    ----------
    target_gmm : GMM of the target's location.
    landmark_gmms : landmark name -> GMM (used by ``'hybrid'`` with ``omega =
        'component-weight'``; may be empty).
    cooccurrence : landmark name -> CoOccur(o, o^j) = 1 - B(R_target,j = Disjoint).
    robot_xy : (2,) robot position [m].
    nav_distance : all-goals navigation distance from the robot, ``goals (n, 2) -> (n,)`` [m];
        ``None`` uses the straight-line distance from ``robot_xy``.
    clearance : world signed distance ``xy (n, 2) -> (n,)`` [m], positive in free space.
    in_region : effective region ``(T_world_camera, points (n, 3), class_name) -> bool (n,)``;
        ``None`` uses the frustum of ``config.sensor`` for every class (no occlusion).
    config : planner settings.
    target_class : class name of the target (passed to ``in_region``).
    method : ``'hybrid'`` (U_HS, eq. 7) or ``'direct'`` (U_DS, eq. 6).
    rng : random generator, needed only when ``config.view.phase_rad`` is None.
    target_particles : the target belief (needed by ``omega = 'visible-mass'``).
    landmark_particles : landmark name -> its belief (``'hybrid'`` with ``'visible-mass'``;
        names must be keys of ``cooccurrence``).
    region_many : E of many poses at once ``(T (n, 4, 4), points (m, 3), class) -> (n, m)``;
        None stacks ``in_region`` per pose.
    region_pairs : E pair by pair ``(T (n, 4, 4), points (n, 3), class) -> (n,)``, equal to
        ``in_region`` per pose; the optimiser's "sees its mean" test then takes one call.
    extra_candidates : more candidates scored like the particle anchors' (``'visible-mass'``
        only; e.g. :func:`~slim_fg.view_planning.candidates.approach_view_candidates`).
    exact_mass : the mass the belief's update will remove for many poses (``'visible-mass'``
        only); the best candidates are re-scored with it (``config.rerank_candidates``).

    Returns
    -------
    ViewChoice

    Raises
    ------
    ValueError
        1. ``method`` is not ``'hybrid'`` or ``'direct'``.
        2. ``robot_xy`` is not two finite numbers.
        3. ``cooccurrence`` lacks a landmark of ``landmark_gmms`` or has values outside [0, 1].
        4. ``omega = 'visible-mass'`` without ``target_particles``.
    NoFeasibleViewError
        No candidate is feasible at the configured radius nor at any fallback radius.
    """
    if method not in ("hybrid", "direct"):
        raise ValueError(f"method must be 'hybrid' or 'direct', got {method!r}")
    cfg = config if config is not None else PlannerConfig()
    robot = _check_xy(robot_xy)
    by_mass = cfg.omega == "visible-mass"
    if by_mass and target_particles is None:
        raise ValueError("PlannerConfig.omega = 'visible-mass' needs target_particles")
    t_start = time.perf_counter()
    region: RegionFn = in_region if in_region is not None else cfg.sensor.region_fn()
    many: RegionManyFn = region_many if region_many is not None else _stacked(region)

    def target_region(T: NDArray[np.float64], points: NDArray[np.float64]) -> NDArray[np.bool_]:
        return region(T, points, target_class)

    target_pairs = _for_class(region_pairs, target_class) if region_pairs is not None else None

    timings = dict.fromkeys(
        ("candidates", "optimization", "navigation", "landmarks", "utility"), 0.0
    )
    scales = (1.0, *cfg.fallback_radius_scales)
    for scale in scales:
        view_cfg = replace(cfg.view, radius_m=cfg.view.radius_m * scale)
        t0 = time.perf_counter()
        initial = generate_view_candidates(target_gmm, view_cfg, rng=rng)
        t1 = time.perf_counter()
        opt = optimize_view_poses(
            initial, clearance, cfg.sensor, cfg.optimization, in_region=target_region,
            in_region_pairs=target_pairs,
        )
        candidates = opt.candidates
        clear = opt.clearance_m
        if by_mass and cfg.particle_anchors and target_particles is not None:
            extra = particle_view_candidates(
                target_particles.positions,
                target_particles.weights,
                candidates.camera_height_m,
                n_anchors=cfg.particle_anchors,
                radii_m=tuple(r * scale for r in (1.0, 1.6, 2.2)),
            )
            candidates = candidates.concatenated(extra)
            extra_clear = np.asarray(clearance(extra.poses_xyyaw[:, :2]), dtype=np.float64).reshape(-1)
            clear = np.concatenate([clear, np.where(np.isnan(extra_clear), -np.inf, extra_clear)])
        if by_mass and extra_candidates is not None and len(extra_candidates):
            candidates = candidates.concatenated(extra_candidates)
            extra_clear = np.asarray(
                clearance(extra_candidates.poses_xyyaw[:, :2]), dtype=np.float64
            ).reshape(-1)
            clear = np.concatenate([clear, np.where(np.isnan(extra_clear), -np.inf, extra_clear)])
        n = len(candidates)
        height = candidates.camera_height_m
        pitch = (
            look_at_pitch(candidates.poses_xyyaw[:, :2], height, candidates.targets)
            if cfg.tilt_camera and n
            else np.zeros(n)
        )
        T_all = camera_poses(candidates.poses_xyyaw, height, pitch) if n else np.zeros((0, 4, 4))
        feasible = clear > cfg.optimization.min_clearance_m
        t2 = time.perf_counter()
        nav = np.full(n, np.inf)
        idx = np.flatnonzero(feasible)
        if idx.size:
            goals = candidates.poses_xyyaw[idx, :2]
            if nav_distance is None:
                nav[idx] = np.linalg.norm(goals - robot, axis=1)
            else:
                d = np.asarray(nav_distance(goals), dtype=np.float64).reshape(-1)
                if d.shape != (idx.size,):
                    raise ValueError(
                        f"nav_distance returned shape {d.shape} for {idx.size} goals; expected ({idx.size},)"
                    )
                nav[idx] = np.where(np.isnan(d), np.inf, d)
        feasible &= np.isfinite(nav)
        idx = np.flatnonzero(feasible)
        t3 = time.perf_counter()
        mass = np.full(n, np.nan)
        if by_mass and idx.size:
            assert target_particles is not None
            seen = np.asarray(many(T_all[idx], target_particles.positions, target_class), dtype=bool)
            mass[idx] = seen @ np.asarray(target_particles.weights, dtype=np.float64)
            feasible[idx] &= mass[idx] >= max(cfg.min_visible_mass, 1e-12)
        elif idx.size:  # eq. 5: the (tilted) camera must see its component mean
            for k in idx:
                feasible[k] = bool(np.asarray(target_region(T_all[k], candidates.targets[k][None, :])).reshape(-1)[0])
        idx = np.flatnonzero(feasible)
        bonus = np.zeros(n)
        score, visible = np.zeros(0), np.zeros((idx.size, 0), dtype=bool)
        if method == "hybrid" and idx.size:
            if by_mass and landmark_particles:
                score, visible = _landmark_mass_terms(T_all[idx], landmark_particles, cooccurrence, many)
            elif not by_mass and landmark_gmms:
                score, visible = landmark_visibility(T_all[idx], landmark_gmms, cooccurrence, region)
            bonus[idx] = landmark_bonus(score, visible)
        t4 = time.perf_counter()
        utilities = np.full(n, -np.inf)
        if idx.size:
            w = mass[idx] if by_mass else candidates.weight[idx]
            utilities[idx] = _utilities(method, w, nav[idx], score, visible, cfg)
            if by_mass and exact_mass is not None and cfg.rerank_candidates > 0:
                visible_all = np.zeros((n, visible.shape[1]), dtype=visible.dtype)  # per candidate
                visible_all[idx] = visible
                _rerank(utilities, mass, T_all, nav, score, visible_all, exact_mass, method, cfg)
                feasible &= np.isfinite(utilities)
                idx = np.flatnonzero(feasible)
        t5 = time.perf_counter()
        for key, dt in zip(timings, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)):
            timings[key] += dt
        if idx.size:
            best = int(np.argmax(utilities))
            timings["total"] = time.perf_counter() - t_start
            pose = candidates.poses_xyyaw[best].copy()
            return ViewChoice(
                pose_xyyaw=pose,
                T_world_camera=T_all[best].copy(),
                utility=float(utilities[best]),
                index=best,
                component=int(candidates.component[best]),
                method=method,
                candidates=candidates,
                optimization=opt,
                feasible=feasible,
                nav_distance_m=nav,
                landmark_bonus=bonus,
                visible_mass=mass,
                utilities=utilities,
                radius_m=float(view_cfg.radius_m),
                timings_s=MappingProxyType(timings),
            )
    raise NoFeasibleViewError(
        f"no feasible view pose for {target_class!r} around {target_gmm.n_components} component(s) "
        f"at radii {[round(cfg.view.radius_m * s, 3) for s in scales]} m: every candidate is in "
        "collision, unreachable, or does not see its component mean; enlarge "
        "PlannerConfig.fallback_radius_scales or check the clearance and region functions"
    )
