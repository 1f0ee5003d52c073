"""The search's own view candidates and its two-step look-ahead, beside the planner's circles.

Input: the target belief the planner scores (a :class:`~slim_fg.view_planning.next_view.ParticleCloud`),
the navigation distances from the robot, the target's posterior and the map. Output:
:class:`~slim_fg.view_planning.candidates.ViewCandidates` that :func:`select_next_view` scores like
its particle anchors, and (look-ahead) another choice among the candidates it scored.

* approach candidates: for each anchor (deterministic systematic picks of the belief), the first
  point of the robot's path toward it from which the camera is within range of it
  (:func:`~slim_fg.view_planning.candidates.approach_view_candidates`);
* observer candidates: for the heaviest posterior points, the reachable pose the map's
  observability test found to see each (:meth:`~slim_fg.search.world.SearchWorld.observing_position`);
* look-ahead: the first view of the best pair of the best candidates (docs/planner.md).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import SceneError
from slim_fg.location_belief.resampling import systematic_picks
from slim_fg.scene.navigation import DistanceField
from slim_fg.search.target_belief import TargetPosterior
from slim_fg.search.world import SearchWorld
from slim_fg.view_planning.candidates import ViewCandidates, approach_view_candidates
from slim_fg.view_planning.geometry import camera_poses, look_at_pitch
from slim_fg.view_planning.next_view import ParticleCloud, RegionManyFn, ViewChoice
from slim_fg.view_planning.utility import UtilityConfig

__all__ = [
    "LOOKAHEAD_CANDIDATES",
    "approach_candidates",
    "lookahead_choice",
    "observer_candidates",
]

#: Candidates (the best by utility) that the two-step look-ahead pairs up.
LOOKAHEAD_CANDIDATES = 12


def observer_candidates(
    posterior: TargetPosterior, world: SearchWorld, n: int, camera_height_m: float
) -> ViewCandidates:
    """For the ``n`` heaviest posterior points (deterministic systematic picks), the reachable
    pose the map's observability test found to see each: a candidate that sees its point even
    where every circle around it is blocked (a cup in a corner beside a coffee machine)."""
    picks = np.unique(systematic_picks(posterior.weights, n))
    lattice = posterior.index[picks]
    position = world.observing_position(posterior.class_name)[lattice]
    ok = position >= 0
    points = posterior.points[picks][ok]
    xy = world.observer_positions[position[ok]]
    yaw = np.arctan2(points[:, 1] - xy[:, 1], points[:, 0] - xy[:, 0])
    m = points.shape[0]
    return ViewCandidates(np.column_stack([xy, yaw]), points, np.full(m, -1, np.intp), np.zeros(m),
                          camera_height_m)


def approach_candidates(
    cloud: ParticleCloud, distances: DistanceField, n: int, camera_height_m: float, range_m: float
) -> ViewCandidates:
    """Poses where the path toward each of ``n`` anchors of ``cloud`` first comes within range."""

    def path_to(goal: NDArray[np.float64]) -> NDArray[np.float64] | None:
        try:  # the cell path (no shortcutting): only where it enters the range matters
            return distances.path_to(goal, smooth=False)
        except SceneError:
            return None

    w = np.asarray(cloud.weights, dtype=np.float64)
    picks = systematic_picks(w, n)
    anchors = np.unique(np.asarray(cloud.positions)[picks], axis=0)
    return approach_view_candidates(anchors, path_to, camera_height_m, range_m)


def lookahead_choice(
    choice: ViewChoice,
    cloud: ParticleCloud,
    region_many: RegionManyFn,
    target_class: str,
    p_tp: float,
    utility: UtilityConfig,
) -> ViewChoice:
    """Two-step look-ahead over the best candidates: the first view of the pair that finds
    most mass per expected second, ``(m1 + m2') / (t1 + (1 - m1) t2)``, where ``m2'`` is what
    the second view sees of the mass the first leaves and ``t2`` its straight-line drive
    (times 1.3 for the detours) plus a look."""
    order = np.argsort(-choice.utilities, kind="stable")
    top = order[np.isfinite(choice.utilities[order])][:LOOKAHEAD_CANDIDATES]
    if top.size < 2:
        return choice
    cands = choice.candidates
    height = cands.camera_height_m
    pitch = look_at_pitch(cands.poses_xyyaw[top, :2], height, cands.targets[top])
    T = camera_poses(cands.poses_xyyaw[top], height, pitch)
    seen = region_many(T, cloud.positions, target_class).astype(np.float64)  # (n, q)
    w = np.asarray(cloud.weights, dtype=np.float64)
    m1 = p_tp * (seen @ w)  # (n,)
    left = w[None, :] * (1.0 - p_tp * seen)  # mass left after each first view (n, q)
    m2 = p_tp * (left @ seen.T)  # (n, n): second j after first i
    t1 = choice.nav_distance_m[top] / utility.speed_m_s + utility.look_time_s
    xy = cands.poses_xyyaw[top, :2]
    hop = 1.3 * np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=-1)
    t2 = hop / utility.speed_m_s + utility.look_time_s
    rate = (m1[:, None] + m2) / (t1[:, None] + (1.0 - m1[:, None]) * t2)
    np.fill_diagonal(rate, -np.inf)
    best = int(top[int(np.argmax(rate.max(axis=1)))])
    if best == choice.index:
        return choice
    pose = cands.poses_xyyaw[best].copy()
    T_best = camera_poses(
        pose[None, :], height, look_at_pitch(pose[None, :2], height, cands.targets[best][None, :])
    )[0]
    return replace(choice, pose_xyyaw=pose, T_world_camera=T_best, utility=float(choice.utilities[best]),
                   index=best, component=int(cands.component[best]))
