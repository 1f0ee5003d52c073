"""What one look of the camera tells the belief: the detections and the effective region E.

The world model (``slim_fg.scene`` / ``slim_fg.sim``) produces these; the particle filter
(``slim_fg.location_belief``) consumes them. Keeping the types here lets both sides be built and
tested apart.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

#: ``(points (n, 3) [m] world frame, class name) -> bool (n,)``: True where a point lies in the
#: effective observation region E of the current camera pose for objects of that class (in the
#: view frustum, not occluded, within the class's effective range).
RegionTest = Callable[[NDArray[np.float64], str], NDArray[np.bool_]]


@dataclass(frozen=True)
class Detection:
    """One detection reported by the object detector.

    Attributes
    ----------
    class_name : canonical vocabulary name of the detected class.
    position_m : (3,) estimated 3-D position of the object's centre, world frame [m].
    bbox_px : (u_min, v_min, u_max, v_max) image bounding box [pixels].
    object_id : id of the true object in simulation (None for a false positive or a real robot).
    """

    class_name: str
    position_m: NDArray[np.float64]
    bbox_px: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    object_id: str | None = None

    def __post_init__(self) -> None:
        position = np.asarray(self.position_m, dtype=np.float64).reshape(-1)
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            raise ValueError(f"Detection.position_m must be 3 finite numbers, got {self.position_m!r}")
        object.__setattr__(self, "position_m", position)


@dataclass(frozen=True)
class Observation:
    """The outcome of one view: camera pose, detections and the region test E.

    Attributes
    ----------
    camera_pose : (4, 4) T_world_camera (camera looks along its +x axis, z up).
    detections : every detection of this view, all classes.
    in_region : the effective-region test E of this view (see :data:`RegionTest`).
    """

    camera_pose: NDArray[np.float64]
    detections: Sequence[Detection] = field(default_factory=tuple)
    in_region: RegionTest | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "camera_pose", check_rigid_pose(self.camera_pose))

    def detections_of(self, class_name: str) -> list[Detection]:
        return [d for d in self.detections if d.class_name == class_name]


#: Tolerance of :func:`check_rigid_pose` on R^T R = I and det R = 1.
RIGID_TOLERANCE = 1e-6


def check_rigid_pose(T: NDArray[np.float64], name: str = "camera pose") -> NDArray[np.float64]:
    """``T`` as a (4, 4) float array; :class:`~slim_fg.errors.SearchError` unless it is rigid.

    Rigid: finite, last row ``[0, 0, 0, 1]``, rotation block orthonormal with determinant +1
    (within :data:`RIGID_TOLERANCE`) — no scale, shear or reflection.
    """
    from slim_fg.errors import SearchError

    M = np.asarray(T, dtype=np.float64)
    if M.shape != (4, 4) or not np.all(np.isfinite(M)):
        raise SearchError(f"{name}: expected a finite 4x4 matrix, got shape {M.shape}")
    if not np.allclose(M[3], [0.0, 0.0, 0.0, 1.0], atol=RIGID_TOLERANCE):
        raise SearchError(f"{name}: last row must be [0, 0, 0, 1], got {M[3].tolist()}")
    R = M[:3, :3]
    error = float(np.abs(R.T @ R - np.eye(3)).max())
    if error > RIGID_TOLERANCE or abs(float(np.linalg.det(R)) - 1.0) > RIGID_TOLERANCE:
        raise SearchError(
            f"{name}: not a rigid transform (rotation block off orthonormal by {error:.3g}, "
            f"det {float(np.linalg.det(R)):.6g}); pass T_world_camera with a pure rotation"
        )
    return M
