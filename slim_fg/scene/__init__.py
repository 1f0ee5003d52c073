"""The world model: scene files, rooms, furniture, targets (and, in sibling modules, geometry).

``slim_fg.scene.model`` holds the pure-numpy data model; ``slim_fg.scene.scene_file`` loads and
saves ``maps/*.yaml``. The open3d geometry lives in ``voxel_map``, ``ray_casting`` and
``navigation`` (imported on their own, so this package stays light).
"""

from __future__ import annotations

from slim_fg.scene.model import (
    OBSTACLE_KINDS,
    Box,
    Obstacle,
    Placement,
    RobotConfig,
    Room,
    Scene,
    SceneObject,
    SensorConfig,
)

__all__ = [
    "OBSTACLE_KINDS",
    "Box",
    "Obstacle",
    "Placement",
    "RobotConfig",
    "Room",
    "Scene",
    "SceneObject",
    "SensorConfig",
]
