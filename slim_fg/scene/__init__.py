"""The world model: scene files, rooms, furniture, targets (and, in sibling modules, geometry).

``slim_fg.scene.model`` holds the pure-numpy data model; ``slim_fg.scene.scene_file`` loads and
saves ``maps/*.yaml`` (schema: ``maps/README.md``); ``virtualhome`` and ``occupancy`` import
VirtualHome graphs and ROS occupancy maps; ``render`` draws a scene. The open3d geometry lives in
``voxel_map``, ``ray_casting`` and ``navigation`` (imported on their own, so this package stays
light).
"""

from __future__ import annotations

from slim_fg.scene.model import (
    OBSTACLE_KINDS,
    PLACEMENT_ORIGINS,
    Box,
    Obstacle,
    Placement,
    RobotConfig,
    Room,
    Scene,
    SceneObject,
    SensorConfig,
    SmallObject,
)
from slim_fg.scene.occupancy import read_occupancy_map, scene_from_occupancy_map
from slim_fg.scene.render import render_scene
from slim_fg.scene.scene_file import (
    load_scene,
    save_scene,
    scene_from_dict,
    scene_to_dict,
    validate_scene,
)
from slim_fg.scene.virtualhome import scene_from_virtualhome

__all__ = [
    "OBSTACLE_KINDS",
    "PLACEMENT_ORIGINS",
    "Box",
    "Obstacle",
    "Placement",
    "RobotConfig",
    "Room",
    "Scene",
    "SceneObject",
    "SensorConfig",
    "SmallObject",
    "load_scene",
    "read_occupancy_map",
    "render_scene",
    "save_scene",
    "scene_from_dict",
    "scene_from_occupancy_map",
    "scene_from_virtualhome",
    "scene_to_dict",
    "validate_scene",
]
