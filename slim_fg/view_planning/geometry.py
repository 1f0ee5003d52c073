"""Camera geometry shared by the planner stages: planar poses -> T_world_camera, and a frustum E.

The planner moves a camera at a fixed height ``h`` [m]; a view pose is a planar pose
``(x, y, yaw)`` [m, m, rad] of the base plus a head tilt (pitch, positive looks down) toward the
point the view is for (:func:`look_at_pitch`). Camera convention (``slim_fg.observation``): the camera looks along its own +x axis,
z up.

:class:`SensorGeometry` holds what the pose optimisation needs of the effective observation
region E for one size class: field of view and the range interval. Its :meth:`~SensorGeometry.contains`
is a frustum test without occlusion, used when the caller has no world model (tests, a quick
start); the search loop passes the world's ray-cast region test instead.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "MAX_PITCH_RAD",
    "RegionFn",
    "SensorGeometry",
    "camera_poses",
    "look_at_pitch",
    "wrap_angle",
]

#: ``(T_world_camera (4, 4), points (n, 3) [m], class name) -> bool (n,)``: the effective
#: observation region E of that camera pose for objects of that class (e.g.
#: ``slim_fg.sim.detector``'s ``effective_region``).
#: Largest head tilt [rad] (positive looks down); the Fetch head tilts further, 0.8 rad suffices
#: to see a table top from 0.6 m.
MAX_PITCH_RAD = 0.8

RegionFn = Callable[[NDArray[np.float64], NDArray[np.float64], str], NDArray[np.bool_]]


def wrap_angle(angle: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """Wrap angles [rad] to [-pi, pi)."""
    return np.asarray((np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi, dtype=np.float64)


def look_at_pitch(
    camera_xy: NDArray[np.float64], camera_height_m: float, point: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Head tilt [rad] (positive looks down) that points cameras at ``camera_xy`` toward points.

    Parameters
    ----------
    camera_xy : (2,) or (n, 2) camera positions [m].
    camera_height_m : optical-centre height [m].
    point : (3,) or (n, 3) points to look at [m].

    Returns
    -------
    () or (n,) pitch, clipped to +-:data:`MAX_PITCH_RAD`.
    """
    xy = np.asarray(camera_xy, dtype=np.float64)
    p = np.asarray(point, dtype=np.float64)
    horizontal = np.linalg.norm(p[..., :2] - xy[..., :2], axis=-1)
    pitch = np.arctan2(camera_height_m - p[..., 2], np.maximum(horizontal, 1e-6))
    return np.asarray(np.clip(pitch, -MAX_PITCH_RAD, MAX_PITCH_RAD), dtype=np.float64)


def camera_poses(
    poses_xyyaw: NDArray[np.float64],
    camera_height_m: float,
    pitch_rad: float | NDArray[np.float64] = 0.0,
) -> NDArray[np.float64]:
    """Planar view poses (and head tilts) -> camera transforms.

    Parameters
    ----------
    poses_xyyaw : (n, 3) or (3,) rows ``(x [m], y [m], yaw [rad])``, world frame.
    camera_height_m : height of the optical centre above the floor [m].
    pitch_rad : scalar or (n,) head tilt [rad], positive looks down (0: level camera).

    Returns
    -------
    (n, 4, 4) or (4, 4) ``T_world_camera``: ``Rz(yaw) @ Ry(pitch)``, translation (x, y, h); the
    same transform as :func:`slim_fg.sim.effective_region.camera_poses`.
    """
    poses = np.asarray(poses_xyyaw, dtype=np.float64)
    single = poses.ndim == 1
    poses = np.atleast_2d(poses)
    if poses.shape[1] != 3:
        raise ValueError(f"poses_xyyaw must have shape (n, 3), got {np.shape(poses_xyyaw)}")
    pitch = np.broadcast_to(np.asarray(pitch_rad, dtype=np.float64), (poses.shape[0],))
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    cp, sp = np.cos(pitch), np.sin(pitch)
    T = np.zeros((poses.shape[0], 4, 4))
    T[:, 0, 0], T[:, 0, 1], T[:, 0, 2] = c * cp, -s, c * sp
    T[:, 1, 0], T[:, 1, 1], T[:, 1, 2] = s * cp, c, s * sp
    T[:, 2, 0], T[:, 2, 2] = -sp, cp
    T[:, 0, 3], T[:, 1, 3], T[:, 2, 3] = poses[:, 0], poses[:, 1], camera_height_m
    T[:, 3, 3] = 1.0
    return T[0] if single else T


@dataclass(frozen=True)
class SensorGeometry:
    """Field of view and effective range for the target's size class (the region E, no occlusion).

    Attributes
    ----------
    hfov_rad, vfov_rad : full horizontal / vertical field of view [rad], in (0, pi).
    min_range_m, max_range_m : a point is in E if its 3-D distance from the optical centre lies
        in ``[min_range_m, max_range_m]`` [m].

    Defaults are the simulated camera (60 deg x 45 deg, 0.3 m near limit) with the small-object
    range of 2.5 m (paper: large 5 m, mid 4 m, small 2.5 m).
    """

    hfov_rad: float = 1.0472
    vfov_rad: float = 0.785
    min_range_m: float = 0.3
    max_range_m: float = 2.5

    def __post_init__(self) -> None:
        for name in ("hfov_rad", "vfov_rad"):
            value = float(getattr(self, name))
            if not 0.0 < value < np.pi:
                raise ValueError(f"SensorGeometry.{name} must be in (0, pi) [rad], got {value}")
        if not 0.0 <= float(self.min_range_m) < float(self.max_range_m):
            raise ValueError(
                "SensorGeometry needs 0 <= min_range_m < max_range_m [m], got "
                f"min_range_m={self.min_range_m}, max_range_m={self.max_range_m}"
            )

    @classmethod
    def from_sensor_config(cls, sensor: Any, size_class: str) -> SensorGeometry:
        """Build from a ``slim_fg.scene.model.SensorConfig``-like object for one size class.

        Parameters
        ----------
        sensor : anything with ``hfov_rad``, ``vfov_rad``, ``min_range_m`` and a mapping
            ``range_by_size_m`` from size class to range [m].
        size_class : ``'small'``, ``'mid'`` or ``'large'`` (a key of ``range_by_size_m``).
        """
        ranges = dict(sensor.range_by_size_m)
        if size_class not in ranges:
            raise ValueError(
                f"unknown size class {size_class!r}; sensor.range_by_size_m has {sorted(ranges)}"
            )
        return cls(
            hfov_rad=float(sensor.hfov_rad),
            vfov_rad=float(sensor.vfov_rad),
            min_range_m=float(sensor.min_range_m),
            max_range_m=float(ranges[size_class]),
        )

    def contains(
        self, T_world_camera: NDArray[np.float64], points: NDArray[np.float64]
    ) -> NDArray[np.bool_]:
        """Frustum and range test (no occlusion) of ``points`` (n, 3) [m] for one camera pose.

        Parameters
        ----------
        T_world_camera : (4, 4) camera pose; the camera looks along its +x axis.
        points : (n, 3) world points [m].

        Returns
        -------
        (n,) True where the point is within range and inside both fields of view.
        """
        T = np.asarray(T_world_camera, dtype=np.float64)
        pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
        local = (pts - T[:3, 3]) @ T[:3, :3]  # rows: R^T (p - t)
        dist = np.linalg.norm(local, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            azimuth = np.arctan2(local[:, 1], local[:, 0])
            elevation = np.arctan2(local[:, 2], np.hypot(local[:, 0], local[:, 1]))
        return (
            (local[:, 0] > 0.0)
            & (dist >= self.min_range_m)
            & (dist <= self.max_range_m)
            & (np.abs(azimuth) <= 0.5 * self.hfov_rad)
            & (np.abs(elevation) <= 0.5 * self.vfov_rad)
        )

    def region_fn(self) -> RegionFn:
        """A :data:`RegionFn` that applies :meth:`contains` to every class alike."""

        def in_region(
            T_world_camera: NDArray[np.float64], points: NDArray[np.float64], class_name: str
        ) -> NDArray[np.bool_]:
            return self.contains(T_world_camera, points)

        return in_region
