"""Stage 5: location GMMs -> view-pose candidates -> gtsam optimisation -> utility -> next view.

The search loop calls :func:`select_next_view` once per step; the other names are its stages,
usable alone (see ``docs/planner.md``).
"""

from __future__ import annotations

from slim_fg.view_planning.candidates import ViewCandidates, ViewConfig, generate_view_candidates
from slim_fg.view_planning.geometry import RegionFn, SensorGeometry, camera_poses, wrap_angle
from slim_fg.view_planning.next_view import (
    NavDistanceFn,
    NoFeasibleViewError,
    PlannerConfig,
    ViewChoice,
    landmark_visibility,
    select_next_view,
)
from slim_fg.view_planning.pose_optimization import (
    ClearanceFn,
    PoseOptimizationConfig,
    PoseOptimizationResult,
    PoseRegionFn,
    clearance_residual,
    optimize_view_poses,
    view_residual,
)
from slim_fg.view_planning.utility import (
    UtilityConfig,
    direct_search_utility,
    hybrid_search_utility,
    landmark_bonus,
)

__all__ = [
    "ClearanceFn",
    "NavDistanceFn",
    "NoFeasibleViewError",
    "PlannerConfig",
    "PoseOptimizationConfig",
    "PoseOptimizationResult",
    "PoseRegionFn",
    "RegionFn",
    "SensorGeometry",
    "UtilityConfig",
    "ViewCandidates",
    "ViewChoice",
    "ViewConfig",
    "camera_poses",
    "clearance_residual",
    "direct_search_utility",
    "generate_view_candidates",
    "hybrid_search_utility",
    "landmark_bonus",
    "landmark_visibility",
    "optimize_view_poses",
    "select_next_view",
    "view_residual",
    "wrap_angle",
]
