"""Stage 5b: initial view candidates -> optimised, feasible view poses (paper, eq. 5), with gtsam.

Input: :class:`~slim_fg.view_planning.candidates.ViewCandidates`, the world's clearance (signed
distance) function and the target's sensor geometry. Output: :class:`PoseOptimizationResult`
with the optimised poses and, per candidate, whether it is feasible.

Formulation
-----------
The paper minimises ``1 - v . (x - c) / |x - c|`` over the camera pose tau subject to
``x in E_tau`` and ``c(tau) > 0``. Our camera has a fixed height h and a horizontal optical axis,
so tau is a planar pose and each candidate gets its own small factor graph over one
``gtsam.Pose2`` variable (x [m], y [m], yaw [rad]); its tangent is gtsam's body-frame
``(v_x, v_y, omega)``. The constraints become hinge residuals (zero when satisfied), the cost a
smooth residual, all solved with Levenberg-Marquardt:

``view`` factor (one ``gtsam.CustomFactor``, 4 residuals), with q = R(yaw)^T (x_xy - c_xy) the
target in the camera's horizontal frame, rho = |q|, dz = x_z - h, d = sqrt(rho^2 + dz^2):

* r_0 = b = atan2(q_y, q_x), the bearing of the target (look-at; 1 - v . u = 1 - cos b cos e
  is minimal exactly where b = 0 for a camera whose pitch is fixed; b is its smooth square root).
* r_1 = max(0, d_lo - d) + max(0, d - d_hi), d_lo = min_range + margin, d_hi = max_range - margin.
* r_2 = max(0, |b| - (hfov/2 - margin_fov)).
* r_3 = max(0, |e| - (vfov/2 - margin_fov)), e = atan2(dz, rho) the elevation.

``clearance`` factor (one ``gtsam.CustomFactor``, 1 residual): r = max(0, margin - c(t)) with
c the signed distance field at the camera position t and its gradient by central differences
(step ``sdf_step_m``).

``prior`` factor (``gtsam.PriorFactorPose2``): a weak pull to the initial candidate
(sigma ``prior_sigma_m`` in x, y; ``prior_sigma_rad`` in yaw), which keeps the 3x3 system
well-posed when every hinge is inactive and keeps the candidate near its circle.

Jacobians (body-frame tangent): dq/dxi = [[-1, 0, q_y], [0, -1, -q_x]] (gtsam's
``Pose2.transformTo``), db/dq = (-q_y, q_x) / rho^2, dd/dq = q^T / d, de/dq = -dz q^T / (rho d^2),
and dt/dxi = [R(yaw), 0] for the clearance. They are checked against
``gtsam.utils.numerical_derivative`` in ``tests/test_planner_pose_optimization.py``.

Feasibility (after optimisation): clearance(t) > ``min_clearance_m`` and the component mean in E
of the optimised pose (the caller's region test, e.g. the ray-cast detector; the frustum of
:class:`~slim_fg.view_planning.geometry.SensorGeometry` if none is given).

Python custom factors hold the GIL and cost a Python call per linearisation, so candidates are
few (components x ``n_candidates``), iterations capped (``max_iterations``, tolerances 1e-2
relative / 1e-3 absolute), and candidates whose residuals are all zero at the start (free, in
range and view, looking at the mean) skip the solver.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from slim_fg.view_planning.candidates import ViewCandidates
from slim_fg.view_planning.geometry import SensorGeometry, camera_poses

__all__ = [
    "ClearanceFn",
    "PoseOptimizationConfig",
    "PoseOptimizationResult",
    "PosePairsRegionFn",
    "PoseRegionFn",
    "clearance_residual",
    "optimize_view_poses",
    "view_residual",
]

#: ``xy (n, 2) [m] -> (n,)`` signed distance to the (inflated) obstacles [m], positive = free.
ClearanceFn = Callable[[NDArray[np.float64]], NDArray[np.float64]]
#: ``(T_world_camera (4, 4), points (n, 3) [m]) -> bool (n,)``: the target's effective region E.
PoseRegionFn = Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.bool_]]
#: ``(T_world_camera (n, 4, 4), points (n, 3) [m]) -> bool (n,)``: E tested pair by pair, point i
#: against pose i (e.g. ``EffectiveRegion.contains_pairs`` for the target's class).
PosePairsRegionFn = Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.bool_]]

#: Below this horizontal distance [m] the bearing of the target is undefined; residual and
#: Jacobian are set to 0 there (the range hinge then pushes the camera away).
_MIN_RHO_M = 1e-9


@dataclass(frozen=True)
class PoseOptimizationConfig:
    """Noise models, margins and solver settings of the view-pose optimisation.

    Attributes
    ----------
    lookat_sigma_rad : sigma of the bearing residual [rad] (the objective).
    range_sigma_m : sigma of the range hinge [m] (a near-hard constraint).
    fov_sigma_rad : sigma of the two field-of-view hinges [rad].
    clearance_sigma_m : sigma of the clearance hinge [m].
    prior_sigma_m, prior_sigma_rad : weak prior on the initial pose [m], [rad].
    clearance_margin_m : the hinge pushes the clearance above this [m] (the world's grid is
        already inflated by the robot radius; this is slack for the grid's discretisation).
    range_margin_m : the hinge keeps the range this far inside [min_range, max_range] [m].
    fov_margin_rad : the hinges keep the target this far inside the half fields of view [rad].
    min_clearance_m : a pose is feasible only if its clearance is above this [m] (paper: > 0).
    sdf_step_m : central-difference step for the clearance gradient [m] (about the grid cell).
    max_iterations : Levenberg-Marquardt iterations per candidate.
    relative_error_tol, absolute_error_tol : Levenberg-Marquardt stopping tolerances.
    """

    lookat_sigma_rad: float = 0.05
    range_sigma_m: float = 0.01
    fov_sigma_rad: float = 0.01
    clearance_sigma_m: float = 0.01
    prior_sigma_m: float = 1.0
    prior_sigma_rad: float = 10.0
    clearance_margin_m: float = 0.1
    range_margin_m: float = 0.1
    fov_margin_rad: float = 0.05
    min_clearance_m: float = 0.0
    sdf_step_m: float = 0.05
    max_iterations: int = 10
    relative_error_tol: float = 1e-2
    absolute_error_tol: float = 1e-3

    def __post_init__(self) -> None:
        for name in (
            "lookat_sigma_rad",
            "range_sigma_m",
            "fov_sigma_rad",
            "clearance_sigma_m",
            "prior_sigma_m",
            "prior_sigma_rad",
            "sdf_step_m",
            "relative_error_tol",
            "absolute_error_tol",
        ):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise ValueError(f"PoseOptimizationConfig.{name} must be > 0, got {value!r}")
        for name in ("clearance_margin_m", "range_margin_m", "fov_margin_rad"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and value >= 0):
                raise ValueError(f"PoseOptimizationConfig.{name} must be >= 0, got {value!r}")
        if not isinstance(self.max_iterations, int | np.integer) or self.max_iterations < 1:
            raise ValueError(
                f"PoseOptimizationConfig.max_iterations must be an int >= 1, got {self.max_iterations!r}"
            )


@dataclass(frozen=True)
class PoseOptimizationResult:
    """Optimised view poses and their feasibility.

    Attributes
    ----------
    candidates : the candidates with optimised poses.
    initial_poses_xyyaw : (n, 3) the poses before optimisation.
    clearance_m : (n,) signed distance at the optimised positions [m] (NaN from the world counts
        as -inf).
    bearing_error_rad : (n,) |bearing of the component mean| in the optimised pose [rad].
    target_in_region : (n,) the component mean is in E of the optimised pose (tested only where
        the clearance check passed; False elsewhere).
    feasible : (n,) ``clearance_m > min_clearance_m`` and ``target_in_region``.
    final_error : (n,) factor-graph error 0.5 * sum of squared whitened residuals at the end.
    iterations : (n,) Levenberg-Marquardt iterations used.
    elapsed_s : wall time of the optimisation and the feasibility checks [s].
    """

    candidates: ViewCandidates
    initial_poses_xyyaw: NDArray[np.float64]
    clearance_m: NDArray[np.float64]
    bearing_error_rad: NDArray[np.float64]
    target_in_region: NDArray[np.bool_]
    feasible: NDArray[np.bool_]
    final_error: NDArray[np.float64]
    iterations: NDArray[np.intp]
    elapsed_s: float


def view_residual(
    pose_xyyaw: NDArray[np.float64],
    target: NDArray[np.float64],
    camera_height_m: float,
    sensor: SensorGeometry,
    config: PoseOptimizationConfig,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Look-at, range and field-of-view residuals of one planar camera pose and their Jacobian.

    Parameters
    ----------
    pose_xyyaw : (3,) camera pose (x [m], y [m], yaw [rad]).
    target : (3,) point to look at [m] (the component mean).
    camera_height_m : camera height h [m].
    sensor : field of view and range interval of the target's size class.
    config : margins.

    Returns
    -------
    r : (4,) ``(bearing [rad], range hinge [m], hfov hinge [rad], vfov hinge [rad])``.
    J : (4, 3) dr/dxi for the Pose2 body-frame tangent ``(v_x, v_y, omega)``.
    """
    x, y, yaw = float(pose_xyyaw[0]), float(pose_xyyaw[1]), float(pose_xyyaw[2])
    c, s = np.cos(yaw), np.sin(yaw)
    dx, dy = float(target[0]) - x, float(target[1]) - y
    qx, qy = c * dx + s * dy, -s * dx + c * dy
    dz = float(target[2]) - camera_height_m
    rho2 = qx * qx + qy * qy
    rho = np.sqrt(rho2)
    d = np.sqrt(rho2 + dz * dz)
    Hq = np.array([[-1.0, 0.0, qy], [0.0, -1.0, -qx]])  # dq/dxi, as Pose2.transformTo
    r = np.zeros(4)
    J = np.zeros((4, 3))
    if rho < _MIN_RHO_M:
        bearing, db = 0.0, np.zeros(2)
        elevation, de = np.sign(dz) * 0.5 * np.pi, np.zeros(2)
    else:
        bearing = float(np.arctan2(qy, qx))
        db = np.array([-qy, qx]) / rho2
        elevation = float(np.arctan2(dz, rho))
        de = -dz * np.array([qx, qy]) / (rho * d * d)
    r[0], J[0] = bearing, db @ Hq
    d_lo = sensor.min_range_m + config.range_margin_m
    d_hi = sensor.max_range_m - config.range_margin_m
    dd = np.array([qx, qy]) / d if d > 0.0 else np.zeros(2)
    if d < d_lo:
        r[1], J[1] = d_lo - d, -dd @ Hq
    elif d > d_hi:
        r[1], J[1] = d - d_hi, dd @ Hq
    h_lim = 0.5 * sensor.hfov_rad - config.fov_margin_rad
    if abs(bearing) > h_lim:
        r[2], J[2] = abs(bearing) - h_lim, np.sign(bearing) * (db @ Hq)
    v_lim = 0.5 * sensor.vfov_rad - config.fov_margin_rad
    if abs(elevation) > v_lim:
        r[3], J[3] = abs(elevation) - v_lim, np.sign(elevation) * (de @ Hq)
    return r, J


def clearance_residual(
    pose_xyyaw: NDArray[np.float64],
    clearance: ClearanceFn,
    config: PoseOptimizationConfig,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Clearance hinge ``max(0, margin - c(t))`` of one planar pose and its Jacobian.

    The gradient of c is a central difference with step ``config.sdf_step_m``, probed only
    where the hinge is active (this runs inside gtsam's Python callbacks).

    Parameters
    ----------
    pose_xyyaw : (3,) camera pose (x [m], y [m], yaw [rad]).
    clearance : signed distance function of the world (see :data:`ClearanceFn`).
    config : margin and finite-difference step.

    Returns
    -------
    r : (1,) hinge value [m] (a large finite value where the world returns NaN or -inf).
    J : (1, 3) dr/dxi for the Pose2 body-frame tangent.
    """
    x, y = float(pose_xyyaw[0]), float(pose_xyyaw[1])
    r = np.zeros(1)
    J = np.zeros((1, 3))
    c = float(np.asarray(clearance(np.array([[x, y]])), dtype=np.float64).reshape(-1)[0])
    if np.isnan(c):
        c = -np.inf
    if c >= config.clearance_margin_m:
        return r, J
    step = config.sdf_step_m
    probes = np.array([[x + step, y], [x - step, y], [x, y + step], [x, y - step]])
    v = np.asarray(clearance(probes), dtype=np.float64).reshape(4)
    v = np.where(np.isnan(v), -np.inf, v)
    with np.errstate(invalid="ignore"):
        grad = np.array([v[0] - v[1], v[2] - v[3]]) / (2.0 * step)
    grad = np.where(np.isfinite(grad), grad, 0.0)
    r[0] = config.clearance_margin_m - c if np.isfinite(c) else 1e3
    yaw = float(pose_xyyaw[2])
    R = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    J[0, :2] = -grad @ R  # dt/dxi = [R, 0]
    return r, J


def _all_residuals_zero(
    candidates: ViewCandidates,
    clearance: ClearanceFn,
    sensor: SensorGeometry,
    config: PoseOptimizationConfig,
) -> NDArray[np.bool_]:
    """(n,) True where every residual of :func:`view_residual` and the clearance hinge is 0.

    Vectorised over candidates (one clearance call), the same tests as the factors use.
    """
    poses = candidates.poses_xyyaw
    if poses.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    delta = candidates.targets[:, :2] - poses[:, :2]
    rho = np.linalg.norm(delta, axis=1)
    dz = candidates.targets[:, 2] - candidates.camera_height_m
    d = np.hypot(rho, dz)
    bearing = np.arctan2(delta[:, 1], delta[:, 0]) - poses[:, 2]
    bearing = (bearing + np.pi) % (2.0 * np.pi) - np.pi
    elevation = np.arctan2(dz, rho)
    c = np.asarray(clearance(poses[:, :2]), dtype=np.float64).reshape(-1)
    return (
        (rho >= _MIN_RHO_M)
        & (np.abs(bearing) < 1e-9)
        & (d >= sensor.min_range_m + config.range_margin_m)
        & (d <= sensor.max_range_m - config.range_margin_m)
        & (np.abs(elevation) <= 0.5 * sensor.vfov_rad - config.fov_margin_rad)
        & (c >= config.clearance_margin_m)  # NaN compares False: optimise (and fail) those
    )


def optimize_view_poses(
    candidates: ViewCandidates,
    clearance: ClearanceFn,
    sensor: SensorGeometry,
    config: PoseOptimizationConfig | None = None,
    *,
    in_region: PoseRegionFn | None = None,
    in_region_pairs: PosePairsRegionFn | None = None,
) -> PoseOptimizationResult:
    """Optimise every candidate with its own small gtsam factor graph and check feasibility.

    Parameters
    ----------
    candidates : initial poses, each with the component mean it looks at.
    clearance : world signed distance ``xy (n, 2) -> (n,)`` [m], positive in free space.
    sensor : field of view and range of the target's size class.
    config : noise models, margins, solver settings.
    in_region : the target's effective region E, ``(T_world_camera, points (n, 3)) -> bool (n,)``;
        defaults to ``sensor.contains`` (frustum and range, no occlusion).
    in_region_pairs : the same E for all candidates in one call (pose i, mean i), equal to
        ``in_region`` pose by pose; used instead of ``in_region`` when given (one call, not one
        per candidate).

    Returns
    -------
    PoseOptimizationResult
    """
    import gtsam

    cfg = config if config is not None else PoseOptimizationConfig()
    start = time.perf_counter()
    n = len(candidates)
    height = candidates.camera_height_m
    initial = np.array(candidates.poses_xyyaw)
    optimised = initial.copy()
    final_error = np.zeros(n)
    iterations = np.zeros(n, dtype=np.intp)

    view_noise = gtsam.noiseModel.Diagonal.Sigmas(
        np.array([cfg.lookat_sigma_rad, cfg.range_sigma_m, cfg.fov_sigma_rad, cfg.fov_sigma_rad])
    )
    clearance_noise = gtsam.noiseModel.Isotropic.Sigma(1, cfg.clearance_sigma_m)
    prior_noise = gtsam.noiseModel.Diagonal.Sigmas(
        np.array([cfg.prior_sigma_m, cfg.prior_sigma_m, cfg.prior_sigma_rad])
    )
    params = gtsam.LevenbergMarquardtParams()
    params.setMaxIterations(int(cfg.max_iterations))
    params.setRelativeErrorTol(cfg.relative_error_tol)
    params.setAbsoluteErrorTol(cfg.absolute_error_tol)
    key = 0

    def clearance_error(
        this: gtsam.CustomFactor,
        values: gtsam.Values,
        jacobians: list[NDArray[np.float64]] | None,
    ) -> NDArray[np.float64]:
        pose = values.atPose2(this.keys()[0])
        r, J = clearance_residual(np.array([pose.x(), pose.y(), pose.theta()]), clearance, cfg)
        if jacobians is not None:
            jacobians[0] = J
        return r

    # Candidates that already satisfy every constraint and look at their mean have all residuals
    # zero: the optimum. They skip the graph (0 iterations), which saves the Python callbacks.
    settled = _all_residuals_zero(candidates, clearance, sensor, cfg)
    for i in np.flatnonzero(~settled):
        target = candidates.targets[i]

        def view_error(
            this: gtsam.CustomFactor,
            values: gtsam.Values,
            jacobians: list[NDArray[np.float64]] | None,
            target: NDArray[np.float64] = target,
        ) -> NDArray[np.float64]:
            pose = values.atPose2(this.keys()[0])
            r, J = view_residual(
                np.array([pose.x(), pose.y(), pose.theta()]), target, height, sensor, cfg
            )
            if jacobians is not None:
                jacobians[0] = J
            return r

        x0 = gtsam.Pose2(*initial[i])
        graph = gtsam.NonlinearFactorGraph()
        graph.add(gtsam.PriorFactorPose2(key, x0, prior_noise))
        graph.add(gtsam.CustomFactor(view_noise, [key], view_error))
        graph.add(gtsam.CustomFactor(clearance_noise, [key], clearance_error))
        values = gtsam.Values()
        values.insert(key, x0)
        optimizer = gtsam.LevenbergMarquardtOptimizer(graph, values, params)
        result = optimizer.optimize()
        pose = result.atPose2(key)
        optimised[i] = (pose.x(), pose.y(), pose.theta())
        final_error[i] = graph.error(result)
        iterations[i] = optimizer.iterations()

    optimised[:, 2] = (optimised[:, 2] + np.pi) % (2.0 * np.pi) - np.pi
    out = candidates.with_poses(optimised)
    clear = (
        np.asarray(clearance(optimised[:, :2]), dtype=np.float64).reshape(n) if n else np.zeros(0)
    )
    clear = np.where(np.isnan(clear), -np.inf, clear)
    delta = candidates.targets[:, :2] - optimised[:, :2]
    bearing = np.arctan2(delta[:, 1], delta[:, 0]) - optimised[:, 2]
    bearing_error = np.abs((bearing + np.pi) % (2.0 * np.pi) - np.pi)
    T = camera_poses(optimised, height) if n else np.zeros((0, 4, 4))
    in_view = np.zeros(n, dtype=bool)
    ok_clear = clear > cfg.min_clearance_m
    tested = np.flatnonzero(ok_clear)
    if in_region_pairs is not None:
        if tested.size:
            in_view[tested] = np.asarray(
                in_region_pairs(T[tested], candidates.targets[tested]), dtype=bool
            ).reshape(-1)
    else:
        region = in_region if in_region is not None else sensor.contains
        for k in tested:  # one call per candidate
            in_view[k] = bool(np.asarray(region(T[k], candidates.targets[k][None, :])).reshape(-1)[0])
    return PoseOptimizationResult(
        candidates=out,
        initial_poses_xyyaw=initial,
        clearance_m=clear,
        bearing_error_rad=bearing_error,
        target_in_region=in_view,
        feasible=ok_clear & in_view,
        final_error=final_error,
        iterations=iterations,
        elapsed_s=time.perf_counter() - start,
    )
