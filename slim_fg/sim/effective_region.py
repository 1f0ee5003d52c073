"""The simulated camera and the effective observation region E of a camera pose.

Input: a scene's :class:`slim_fg.scene.voxel_map.WorldGeometry` and sensor, and camera poses
``T_world_camera``. Output: which points lie in E of each pose (:class:`EffectiveRegion`), the
camera's pinhole projection (:class:`PinholeCamera`) and the pose helpers. The simulated
detector that reports objects in E is :mod:`slim_fg.sim.detector`.

Frames and camera model
-----------------------
World: right-handed, z up, metres. Camera: origin at the optical centre, looking along its own
+x axis, +y to the left, +z up (ROS body frame); :func:`camera_pose` builds ``T_world_camera``
from the base pose (x, y, yaw), the camera height and a pitch (positive pitch looks DOWN, the
right-hand rotation about the camera's +y axis). The pinhole projection of a point
``(x_c, y_c, z_c)`` in the camera frame is ``u = c_u - f_u y_c / x_c``, ``v = c_v - f_v z_c / x_c``
with ``f_u = (W / 2) / tan(hfov / 2)``, ``f_v = (H / 2) / tan(vfov / 2)``, ``c = (W / 2, H / 2)``;
u grows to the right, v downwards, the image spans ``[0, W] x [0, H]``.

Effective observation region E (paper, measurement potential)
------------------------------------------------------------
A point p is in E of pose T for class c when

1. it is in the view frustum (``x_c > 0`` and its projection lies in the image),
2. its distance to the optical centre lies in ``[min_range_m, range_by_size_m[size class of c]]``
   (paper: large 5 m, mid 4 m, small 2.5 m),
3. it is not occluded: the first static surface on the ray camera -> p is no nearer than
   ``|p - camera| - visibility_margin_m``. The occluders are the static boxes
   (:meth:`slim_fg.scene.model.Scene.static_boxes`) minus the objects of class c themselves (a
   sofa's particles at the true sofa position must not be hidden by the sofa's own box);
4. it lies inside the scene bounds (nothing is seen under the floor or outside the map).

Note: E(centre) implies "detectable", but an object whose centre is occluded may still be
detectable through another sample point (partial occlusion), and E for class c ignores other
objects of class c as occluders.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np
from numpy.typing import NDArray

from slim_fg.observation import RegionTest
from slim_fg.scene.model import SensorConfig
from slim_fg.scene.voxel_map import WorldGeometry
from slim_fg.view_planning.geometry import camera_poses as planar_camera_poses
from slim_fg.vocabulary import SIZE_CLASSES, Vocabulary, load_vocabulary

#: Default margin of the occlusion test [m]: surfaces this close before a point do not hide it.
DEFAULT_VISIBILITY_MARGIN_M = 0.05


# --- camera pose and projection ----------------------------------------------------------
def camera_pose(
    x_m: float, y_m: float, yaw_rad: float, height_m: float, pitch_rad: float = 0.0
) -> NDArray[np.float64]:
    """T_world_camera (4, 4) of a camera at (x, y, height) with heading yaw and pitch.

    Parameters
    ----------
    x_m, y_m : position of the base / optical centre in the floor plane [m].
    yaw_rad : heading about +z [rad], 0 looks along world +x.
    height_m : height of the optical centre above the floor [m].
    pitch_rad : tilt [rad]; positive looks down.

    Returns
    -------
    (4, 4) homogeneous transform from camera to world coordinates.
    """
    return camera_poses(np.array([[x_m, y_m, yaw_rad]]), height_m, pitch_rad)[0]


def camera_poses(
    poses_xy_yaw: NDArray[np.float64], height_m: float, pitch_rad: float | NDArray[np.float64] = 0.0
) -> NDArray[np.float64]:
    """Vectorised :func:`camera_pose` (:func:`slim_fg.view_planning.geometry.camera_poses`, always
    (n, 4, 4)).

    Parameters
    ----------
    poses_xy_yaw : (n, 3) rows ``(x [m], y [m], yaw [rad])``.
    height_m : optical-centre height [m].
    pitch_rad : scalar or (n,) pitch [rad], positive looks down.

    Returns
    -------
    (n, 4, 4) T_world_camera.
    """
    poses = np.asarray(poses_xy_yaw, dtype=np.float64).reshape(-1, 3)
    T: NDArray[np.float64] = planar_camera_poses(poses, height_m, pitch_rad)
    return T


def _check_pose(T_world_camera: NDArray[np.float64]) -> NDArray[np.float64]:
    T = np.asarray(T_world_camera, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"T_world_camera must be a finite (4, 4) matrix, got shape {T.shape}")
    return T


def _check_points(points: NDArray[np.float64]) -> NDArray[np.float64]:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim == 1 and pts.shape[0] == 3:
        pts = pts.reshape(1, 3)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {pts.shape}")
    return pts


def to_camera_frame(
    T_world_camera: NDArray[np.float64], points: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(n, 3) world points [m] expressed in the camera frame [m]."""
    T = _check_pose(T_world_camera)
    return np.asarray((_check_points(points) - T[:3, 3]) @ T[:3, :3])


@dataclass(frozen=True)
class PinholeCamera:
    """Pinhole projection with the sensor's field of view and image size.

    Attributes
    ----------
    hfov_rad, vfov_rad : full horizontal / vertical field of view [rad].
    width_px, height_px : image size [pixels].
    """

    hfov_rad: float
    vfov_rad: float
    width_px: int
    height_px: int

    @classmethod
    def from_sensor(cls, sensor: SensorConfig) -> PinholeCamera:
        return cls(
            float(sensor.hfov_rad),
            float(sensor.vfov_rad),
            int(sensor.image_width_px),
            int(sensor.image_height_px),
        )

    @property
    def tan_half_h(self) -> float:
        return float(np.tan(0.5 * self.hfov_rad))

    @property
    def tan_half_v(self) -> float:
        return float(np.tan(0.5 * self.vfov_rad))

    @property
    def focal_px(self) -> tuple[float, float]:
        """(f_u, f_v) [pixels]."""
        return 0.5 * self.width_px / self.tan_half_h, 0.5 * self.height_px / self.tan_half_v

    def in_frustum_camera(self, p_cam: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(n,) True for camera-frame points (n, 3) in front of the camera and inside the image."""
        x = p_cam[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            ok = (
                (x > 0.0)
                & (np.abs(p_cam[:, 1]) <= x * self.tan_half_h)
                & (np.abs(p_cam[:, 2]) <= x * self.tan_half_v)
            )
        return np.asarray(ok)

    def project_camera(
        self, p_cam: NDArray[np.float64], min_depth_m: float = 1e-3
    ) -> NDArray[np.float64]:
        """(n, 2) pixel coordinates (u, v) of camera-frame points; depth clamped to ``min_depth_m``."""
        f_u, f_v = self.focal_px
        depth = np.maximum(p_cam[:, 0], min_depth_m)
        u = 0.5 * self.width_px - f_u * p_cam[:, 1] / depth
        v = 0.5 * self.height_px - f_v * p_cam[:, 2] / depth
        return np.stack([u, v], axis=1)

    def project(
        self, T_world_camera: NDArray[np.float64], points: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Project world points.

        Returns
        -------
        ``(uv (n, 2) [pixels], depth (n,) [m])``; depth is the camera-frame x (<= 0: behind).
        """
        p_cam = to_camera_frame(T_world_camera, points)
        return self.project_camera(p_cam), p_cam[:, 0].copy()

    def bbox_of_points(self, p_cam: NDArray[np.float64]) -> tuple[float, float, float, float]:
        """Image bounding box (u_min, v_min, u_max, v_max) of camera-frame points, clipped."""
        box = self.bboxes_of_point_sets(p_cam[None, :, :])[0]
        return float(box[0]), float(box[1]), float(box[2]), float(box[3])

    def bboxes_of_point_sets(self, p_cam: NDArray[np.float64]) -> NDArray[np.float64]:
        """Clipped image boxes of many point sets.

        Parameters
        ----------
        p_cam : (k, c, 3) camera-frame points (e.g. the 8 corners of k boxes) [m]; points behind
            the camera are clamped to 1 mm depth (their side of the box reaches the border).

        Returns
        -------
        (k, 4) rows ``(u_min, v_min, u_max, v_max)`` [pixels], inside ``[0, W] x [0, H]``.
        """
        k, c, _ = p_cam.shape
        uv = self.project_camera(p_cam.reshape(-1, 3)).reshape(k, c, 2)
        u = np.clip(uv[..., 0], 0.0, self.width_px)
        v = np.clip(uv[..., 1], 0.0, self.height_px)
        return np.stack([u.min(axis=1), v.min(axis=1), u.max(axis=1), v.max(axis=1)], axis=1)


# --- effective region -----------------------------------------------------------------------
class EffectiveRegion:
    """The effective observation region E of camera poses (vectorised over points).

    Parameters
    ----------
    geometry : static geometry of the scene (occluders).
    sensor : sensor settings (default: the scene's).
    visibility_margin_m : margin of the occlusion test [m].
    vocabulary : vocabulary giving each class's size class (default: the bundled one).
    """

    def __init__(
        self,
        geometry: WorldGeometry,
        sensor: SensorConfig | None = None,
        *,
        visibility_margin_m: float = DEFAULT_VISIBILITY_MARGIN_M,
        vocabulary: Vocabulary | None = None,
    ) -> None:
        self.geometry = geometry
        self.sensor = sensor if sensor is not None else geometry.scene.sensor
        if not visibility_margin_m >= 0.0:
            raise ValueError(f"visibility_margin_m must be >= 0, got {visibility_margin_m}")
        self.visibility_margin_m = float(visibility_margin_m)
        self.vocabulary = vocabulary if vocabulary is not None else load_vocabulary()
        self.camera = PinholeCamera.from_sensor(self.sensor)
        self._bounds_min = np.asarray(geometry.scene.bounds_min, dtype=np.float64)
        self._bounds_max = np.asarray(geometry.scene.bounds_max, dtype=np.float64)
        self._resolved: dict[str, tuple[str | None, str]] = {}

    def resolve(self, class_name: str) -> tuple[str | None, str]:
        """``(canonical class or None, size class)`` of a class name or a size-class name."""
        cached = self._resolved.get(class_name)
        if cached is not None:
            return cached
        if class_name in SIZE_CLASSES:
            resolved: tuple[str | None, str] = (None, class_name)
        else:
            info = self.vocabulary.get(class_name)
            resolved = (info.name, info.size_class)
        self._resolved[class_name] = resolved
        return resolved

    def max_range_m(self, class_name: str) -> float:
        """Effective range [m] of a class (or of a size class)."""
        return self.sensor.range_for(self.resolve(class_name)[1])

    def __call__(
        self, T_world_camera: NDArray[np.float64], points: NDArray[np.float64], class_name: str
    ) -> NDArray[np.bool_]:
        """Same as :meth:`contains`."""
        return self.contains(T_world_camera, points, class_name)

    def contains(
        self, T_world_camera: NDArray[np.float64], points: NDArray[np.float64], class_name: str
    ) -> NDArray[np.bool_]:
        """Test many points for membership of E (one batched ray cast).

        Parameters
        ----------
        T_world_camera : (4, 4) camera pose.
        points : (n, 3) world points [m].
        class_name : a vocabulary class (any phrase) or a size class ``small``/``mid``/``large``
            (then no object is left out of the occluders).

        Returns
        -------
        (n,) bool, True inside E.
        """
        T = _check_pose(T_world_camera)
        pts = _check_points(points)
        canonical, size_class = self.resolve(class_name)
        inside = np.zeros(pts.shape[0], dtype=bool)
        index = np.flatnonzero(np.all((pts >= self._bounds_min) & (pts <= self._bounds_max), axis=1))
        if index.size == 0:
            return inside
        origin = T[None, :3, 3]
        inside[index] = self._pairs_in_region(
            origin, T[None, :3, :3], np.zeros(index.size, dtype=np.int64), pts[index] - origin,
            canonical, size_class,
        )
        return inside

    # --- batched forms ------------------------------------------------------------------------
    #: Pose x point pairs handled per chunk by :meth:`contains_many` / :meth:`contains_pairs`
    #: (temporaries of roughly 100 bytes per pair, about 12 MB; on a planning step's calls
    #: 2^17 was 1.25x faster than 2^16 and 2^18 no faster than 2^17).
    max_pairs_per_chunk: int = 2**17
    #: Relative slack of the range and frustum prefilter of :meth:`contains_many` (rounding is
    #: ~1e-15 relative); the exact tests follow on the survivors.
    _SLACK = 1e-9

    @staticmethod
    def _check_poses(T_world_camera: NDArray[np.float64], name: str) -> NDArray[np.float64]:
        """``T_world_camera`` as a finite (n, 4, 4) float array, else ValueError naming it."""
        T = np.asarray(T_world_camera, dtype=np.float64)
        if T.ndim != 3 or T.shape[1:] != (4, 4):
            raise ValueError(f"{name} must have shape (n, 4, 4), got {T.shape}")
        if not np.all(np.isfinite(T)):
            raise ValueError(f"{name} must be finite, got NaN or inf entries")
        return T

    def contains_many(
        self, T_world_camera: NDArray[np.float64], points: NDArray[np.float64], class_name: str
    ) -> NDArray[np.bool_]:
        """E of many camera poses for the same points: all pose x point pairs at once.

        Row k equals ``self.contains(T_world_camera[k], points, class_name)`` exactly (the same
        floating-point steps). The cheap filters (bounds, range, frustum) run in numpy over all
        pairs; the surviving segments of a chunk go to ONE any-hit ray cast (one origin per
        segment). Pairs are processed in chunks of at most :attr:`max_pairs_per_chunk`.

        Parameters
        ----------
        T_world_camera : (n, 4, 4) finite camera poses.
        points : (m, 3) world points [m].
        class_name : a vocabulary class or a size class (as in :meth:`contains`).

        Returns
        -------
        (n, m) bool, True where point j is in E of pose k.

        Raises
        ------
        ValueError
            If ``T_world_camera`` is not a finite (n, 4, 4) array or ``points`` not (m, 3).
        """
        T = self._check_poses(T_world_camera, "T_world_camera")
        pts = _check_points(points)
        n, m = T.shape[0], pts.shape[0]
        inside = np.zeros((n, m), dtype=bool)
        if n == 0 or m == 0:
            return inside
        canonical, size_class = self.resolve(class_name)
        # Filter 4 (scene bounds) depends on the point only: once for all poses.
        columns = np.flatnonzero(
            np.all((pts >= self._bounds_min) & (pts <= self._bounds_max), axis=1)
        )
        if columns.size == 0:
            return inside
        # Range and frustum prefilter on the (poses, points) grid, coordinate by coordinate (no
        # (k, m, 3) array), with a slack far above rounding (1e-9 relative): the exact tests of
        # contains() repeat on the survivors, so the answer does not depend on the prefilter.
        max_range = self.sensor.range_for(size_class)
        lo2 = self.sensor.min_range_m**2 * (1.0 - self._SLACK)
        hi2 = max_range**2 * (1.0 + self._SLACK)
        tol = self._SLACK * max_range  # [m]
        tan_h, tan_v = self.camera.tan_half_h, self.camera.tan_half_v
        chunk_points = min(columns.size, self.max_pairs_per_chunk)
        chunk_poses = max(1, self.max_pairs_per_chunk // chunk_points)
        origins, rotations = T[:, :3, 3], T[:, :3, :3]
        for p0 in range(0, columns.size, chunk_points):  # chunks, not points
            cols = columns[p0 : p0 + chunk_points]
            sub = pts[cols]
            sx, sy, sz = (np.ascontiguousarray(sub[:, i]) for i in range(3))
            for k0 in range(0, n, chunk_poses):  # chunks, not poses
                o, R = origins[k0 : k0 + chunk_poses], rotations[k0 : k0 + chunk_poses]
                # Horizontal range first (two coordinates, a lower bound of the 3-D distance):
                # a pose's range disc holds a few per cent of a home's points, so the 3-D
                # range and frustum tests below run on those pairs only.
                dx = sx[None, :] - o[:, 0, None]  # (k, mc) [m]
                dy = sy[None, :] - o[:, 1, None]
                h2 = dx * dx
                h2 += dy * dy
                flat = np.flatnonzero(h2 <= hi2)  # pose-major: per-pose values by np.repeat
                pose = flat // sx.size
                col = flat - pose * sx.size
                counts = np.bincount(pose, minlength=o.shape[0])  # pairs per pose, for np.repeat
                ex, ey = dx.ravel()[flat], dy.ravel()[flat]  # (s,) [m]
                ez = sz[col] - np.repeat(o[:, 2], counts)
                squared = h2.ravel()[flat] + ez * ez
                near = (squared >= lo2) & (squared <= hi2)
                cam = [  # camera-frame coordinates (s,) [m], column by column of R
                    ex * np.repeat(R[:, 0, j], counts)
                    + ey * np.repeat(R[:, 1, j], counts)
                    + ez * np.repeat(R[:, 2, j], counts)
                    for j in range(3)
                ]
                near &= np.abs(cam[1]) <= cam[0] * tan_h + tol
                near &= np.abs(cam[2]) <= cam[0] * tan_v + tol
                pose, col = pose[near] + k0, col[near]
                delta = sub[col] - origins[pose]
                seen = self._pairs_in_region(origins, rotations, pose, delta, canonical, size_class)
                inside[pose[seen], cols[col[seen]]] = True
        return inside

    def contains_pairs(
        self, T_world_camera: NDArray[np.float64], points: NDArray[np.float64], class_name: str
    ) -> NDArray[np.bool_]:
        """E tested pair by pair: point i against pose i (each pair its own pose).

        Element i equals ``self.contains(T_world_camera[i], points[i:i + 1], class_name)[0]``
        exactly; the survivors of the cheap filters of a chunk of pairs go to one ray cast.

        Parameters
        ----------
        T_world_camera : (n, 4, 4) finite camera poses.
        points : (n, 3) world points [m], one per pose.
        class_name : a vocabulary class or a size class (as in :meth:`contains`).

        Returns
        -------
        (n,) bool.

        Raises
        ------
        ValueError
            On shapes other than (n, 4, 4) and (n, 3) with the same n.
        """
        T = self._check_poses(T_world_camera, "T_world_camera")
        pts = _check_points(points)
        if pts.shape[0] != T.shape[0]:
            raise ValueError(
                f"points must have one row per pose: {T.shape[0]} poses, got {pts.shape[0]} points"
            )
        inside = np.zeros(pts.shape[0], dtype=bool)
        if pts.shape[0] == 0:
            return inside
        canonical, size_class = self.resolve(class_name)
        rows = np.flatnonzero(np.all((pts >= self._bounds_min) & (pts <= self._bounds_max), axis=1))
        for r0 in range(0, rows.size, self.max_pairs_per_chunk):  # chunks, not pairs
            index = rows[r0 : r0 + self.max_pairs_per_chunk]
            origins = T[index, :3, 3]
            pose = np.arange(index.size)
            inside[index] = self._pairs_in_region(
                origins, T[index, :3, :3], pose, pts[index] - origins, canonical, size_class
            )
        return inside

    def _pairs_in_region(
        self,
        origins: NDArray[np.float64],
        rotations: NDArray[np.float64],
        pose: NDArray[np.int64],
        delta: NDArray[np.float64],
        canonical: str | None,
        size_class: str,
    ) -> NDArray[np.bool_]:
        """Filters 1-3 of E for pairs already inside the scene bounds.

        Parameters
        ----------
        origins : (n, 3) optical centres [m]; rotations : (n, 3, 3) camera-to-world rotations.
        pose : (s,) pose index of each pair; delta : (s, 3) its point minus its origin [m].

        Returns
        -------
        (s,) bool; :meth:`contains` is this with one pose, so all forms agree exactly.
        """
        squared = np.einsum("ij,ij->i", delta, delta)
        min_range = self.sensor.min_range_m
        max_range = self.sensor.range_for(size_class)
        index = np.flatnonzero((squared >= min_range * min_range) & (squared <= max_range**2))
        rays = delta[index]
        p_cam = np.einsum("sj,sjk->sk", rays, rotations[pose[index]])
        in_view = self.camera.in_frustum_camera(p_cam)
        index, rays = index[in_view], rays[in_view]
        inside = np.zeros(delta.shape[0], dtype=bool)
        if index.size == 0:
            return inside
        distance = np.sqrt(squared[index])
        reach = distance - self.visibility_margin_m
        test = reach > 0.0
        segments = rays[test] * (reach[test] / distance[test])[:, None]
        caster = self.geometry.raycaster_without(canonical)
        blocked = caster.any_hit(origins[pose[index[test]]], segments)
        inside[index] = True
        inside[index[test][blocked]] = False
        return inside

    def region_test(self, T_world_camera: NDArray[np.float64]) -> RegionTest:
        """E of one pose as a :data:`slim_fg.observation.RegionTest` callable."""
        return partial(self.contains, _check_pose(T_world_camera).copy())


__all__ = [
    "DEFAULT_VISIBILITY_MARGIN_M",
    "EffectiveRegion",
    "PinholeCamera",
    "camera_pose",
    "camera_poses",
    "to_camera_frame",
]
