"""Small hand-made scenes for the world-geometry tests (tests/test_world_*.py).

Every scene is built in Python from the data-model dataclasses, so the expected values in the
tests can be worked out by hand. Sensor defaults: hfov 60 deg, vfov 45 deg, camera height 1 m,
640 x 480 px, ranges small 2.5 m / mid 4 m / large 5 m, min range 0.3 m.
"""

from __future__ import annotations

from collections.abc import Sequence

from slim_fg.scene.model import (
    Box,
    Obstacle,
    Placement,
    RobotConfig,
    Scene,
    SceneObject,
    SensorConfig,
)


def wall(
    obstacle_id: str, x0: float, y0: float, x1: float, y1: float, height: float = 2.5
) -> Obstacle:
    """An axis-aligned wall box over the footprint [x0, x1] x [y0, y1] [m]."""
    return Obstacle(
        obstacle_id,
        Box([(x0 + x1) / 2, (y0 + y1) / 2, height / 2], [x1 - x0, y1 - y0, height]),
        "wall",
    )


def target(
    object_id: str, class_name: str, center: Sequence[float], size: Sequence[float]
) -> SceneObject:
    """A target object with one placement at ``center``."""
    return SceneObject(
        object_id,
        class_name,
        Box(center, size),
        is_target=True,
        placements=(Placement(center),),
    )


def landmark(
    object_id: str,
    class_name: str,
    center: Sequence[float],
    size: Sequence[float],
    yaw: float = 0.0,
) -> SceneObject:
    """A non-target (static) object."""
    return SceneObject(object_id, class_name, Box(center, size, yaw))


def make_scene(
    obstacles: Sequence[Obstacle] = (),
    objects: Sequence[SceneObject] = (),
    *,
    bounds_max: Sequence[float] = (10.0, 10.0, 3.0),
    start_pose: tuple[float, float, float] = (1.0, 1.0, 0.0),
    sensor: SensorConfig | None = None,
    robot: RobotConfig | None = None,
) -> Scene:
    return Scene(
        name="test",
        source="tests/world_helpers.py",
        bounds_min=[0.0, 0.0, 0.0],
        bounds_max=list(bounds_max),
        obstacles=tuple(obstacles),
        objects=tuple(objects),
        start_pose=start_pose,
        sensor=sensor if sensor is not None else SensorConfig(),
        robot=robot if robot is not None else RobotConfig(),
    )


def doorway_scene(sensor: SensorConfig | None = None) -> Scene:
    """A 10 m x 10 m room split by a wall at x in [4.95, 5.05] with a 1 m doorway y in [4.5, 5.5].

    A target cup stands in the doorway's line of sight at (5.5, 5.0, 1.0); a second (distractor)
    cup hides behind the wall at (5.5, 6.0, 1.0).
    """
    obstacles = [
        wall("wall_south", 4.95, 0.0, 5.05, 4.5),
        wall("wall_north", 4.95, 5.5, 5.05, 10.0),
        wall("lintel", 4.95, 4.5, 5.05, 5.5, height=2.5),
    ]
    # The lintel spans z in [2.0, 2.5] only.
    obstacles[2] = Obstacle("lintel", Box([5.0, 5.0, 2.25], [0.1, 1.0, 0.5]), "door_frame")
    objects = [
        target("cup_door", "cup", [5.5, 5.0, 1.0], [0.09, 0.09, 0.11]),
        landmark("cup_hidden", "cup", [5.5, 6.0, 1.0], [0.09, 0.09, 0.11]),
    ]
    return make_scene(obstacles, objects, sensor=sensor)
