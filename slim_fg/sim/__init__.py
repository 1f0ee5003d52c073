"""The passive simulated world: camera, object detector and the effective observation region E.

``slim_fg.sim.detector`` turns a camera pose into an :class:`slim_fg.observation.Observation`
(detections plus the region test E), ray-casting against the static geometry of
:class:`slim_fg.scene.voxel_map.WorldGeometry`.
"""

from __future__ import annotations

from slim_fg.sim.detector import (
    Detector,
    DetectorConfig,
    EffectiveRegion,
    PinholeCamera,
    camera_pose,
    camera_poses,
    to_camera_frame,
)

__all__ = [
    "Detector",
    "DetectorConfig",
    "EffectiveRegion",
    "PinholeCamera",
    "camera_pose",
    "camera_poses",
    "to_camera_frame",
]
