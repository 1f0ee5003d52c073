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

    def detections_of(self, class_name: str) -> list[Detection]:
        return [d for d in self.detections if d.class_name == class_name]
