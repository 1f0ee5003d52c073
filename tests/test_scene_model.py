"""The pure-numpy scene data model (slim_fg.scene.model) and the validation geometry helpers."""

from __future__ import annotations

import numpy as np
import pytest

from slim_fg.scene.model import (
    Box,
    Placement,
    Room,
    Scene,
    SceneObject,
    SensorConfig,
    points_in_polygon,
)
from slim_fg.scene.validation import _sat_penetration, segments_hit_boxes


def test_box_corners_and_contains_rotated():
    box = Box(center=[1.0, 2.0, 0.5], size=[2.0, 1.0, 1.0], yaw=np.pi / 2)
    corners = box.corners()
    assert corners.shape == (8, 3)
    # a quarter turn swaps the extents: x in [0.5, 1.5], y in [1, 3]
    np.testing.assert_allclose(corners.min(axis=0), [0.5, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(corners.max(axis=0), [1.5, 3.0, 1.0], atol=1e-12)
    inside = box.contains(np.array([[1.0, 2.9, 0.5], [1.9, 2.0, 0.5], [1.0, 2.0, 1.01]]))
    assert inside.tolist() == [True, False, False]
    footprint = box.footprint_polygon()
    assert footprint.shape == (4, 2)
    # counter-clockwise: positive signed area equal to 2 m^2
    x, y = footprint[:, 0], footprint[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert area == pytest.approx(2.0)


def test_box_rejects_bad_size():
    with pytest.raises(ValueError, match="positive"):
        Box(center=[0, 0, 0], size=[1.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="3 finite numbers"):
        Box(center=[0, 0], size=[1.0, 1.0, 1.0])


def test_room_contains_l_shape_and_centroid():
    polygon = np.array([[0, 0], [4, 0], [4, 2], [2, 2], [2, 4], [0, 4]], dtype=float)
    room = Room("r", "kitchen", polygon, 0.0, 2.5)
    pts = np.array([[1, 1, 1], [3, 3, 1], [1, 3, 1], [3, 1, 1], [1, 1, 3.0]])
    assert room.contains(pts).tolist() == [True, False, True, True, False]
    assert room.area_m2 == pytest.approx(12.0)
    # the L is three 2 m x 2 m squares centred at (1, 1), (3, 1) and (1, 3)
    np.testing.assert_allclose(room.centroid, [5 / 3, 5 / 3])
    assert points_in_polygon(polygon, np.array([[2.5, 2.5]])).tolist() == [False]


def _scene() -> Scene:
    cup = SceneObject(
        "cup",
        "cup",
        Box([0.5, 0.5, 0.8], [0.1, 0.1, 0.1]),
        is_target=True,
        placements=(Placement([0.5, 0.5, 0.8], 0.0, "table"), Placement([3.0, 1.0, 0.05], 0.4)),
    )
    table = SceneObject("table", "table", Box([0.5, 0.5, 0.375], [1.0, 0.6, 0.75]))
    rooms = (
        Room("kitchen", "kitchen", [[0, 0], [2, 0], [2, 2], [0, 2]]),
        Room("living", "living room", [[2, 0], [4, 0], [4, 2], [2, 2]]),
    )
    return Scene("t", "test", [0, 0, 0], [4, 2, 2.5], rooms=rooms, objects=(table, cup))


def test_scene_helpers_and_placements():
    scene = _scene()
    assert [o.id for o in scene.targets()] == ["cup"]
    assert [o.id for o in scene.landmarks()] == ["table"]
    assert [o.id for o in scene.objects_of("table")] == ["table"]
    assert scene.room_at(np.array([[1, 1, 1], [3, 1, 1], [5, 1, 1]])).tolist() == [0, 1, -1]
    moved = scene.with_placements({"cup": 1})
    cup = moved.object("cup")
    np.testing.assert_allclose(cup.box.center, [3.0, 1.0, 0.05])
    assert cup.box.yaw == pytest.approx(0.4)
    assert cup.placement_index == 1 and cup.current_support is None
    assert scene.object("cup").placement_index == 0  # the original is unchanged
    # targets are not static geometry
    assert scene.static_box_ids() == ("table",)
    with pytest.raises(KeyError):
        scene.with_placements({"sofa": 0})
    with pytest.raises(ValueError, match="out of range"):
        scene.object("cup").with_placement(2)


def test_scene_rejects_duplicate_ids():
    table = SceneObject("x", "table", Box([0.5, 0.5, 0.375], [1.0, 0.6, 0.75]))
    with pytest.raises(ValueError, match="duplicate"):
        Scene("t", "test", [0, 0, 0], [4, 2, 2.5], objects=(table, table))


def test_sensor_config_defaults_and_checks():
    sensor = SensorConfig()
    assert sensor.range_for("small") == 2.5
    assert sensor.range_for("mid") == 4.0
    assert sensor.range_for("large") == 5.0
    assert sensor.p_false_negative == pytest.approx(0.1)
    with pytest.raises(ValueError, match="lacks size class"):
        SensorConfig(range_by_size_m={"small": 1.0})
    with pytest.raises(ValueError, match="p_true_positive"):
        SensorConfig(p_true_positive=1.5)


def test_sat_penetration_rotated_boxes():
    a = Box([0, 0, 0.5], [2, 2, 1])
    # touching side by side: zero overlap; 0.3 m into it: 0.3
    assert _sat_penetration(a, Box([2, 0, 0.5], [2, 2, 1])) == pytest.approx(0.0)
    assert _sat_penetration(a, Box([1.7, 0, 0.5], [2, 2, 1])) == pytest.approx(0.3)
    # a diamond whose corner reaches 1 + sqrt(2) - 2.3 = 0.1142 m past a's right face
    diamond = Box([2.3, 0, 0.5], [2, 2, 1], yaw=np.pi / 4)
    assert _sat_penetration(a, diamond) == pytest.approx(np.sqrt(2) - 1.3)
    # stacked: separated in z
    assert _sat_penetration(a, Box([0, 0, 1.5], [2, 2, 1])) == pytest.approx(0.0)


def test_segments_hit_boxes():
    wall = Box([2.0, 0.0, 1.0], [0.1, 4.0, 2.0])
    starts = np.array([[0, 0, 1.0], [0, 0, 1.0], [0, 0, 3.0], [0, 0, 1.0]])
    ends = np.array([[4, 0, 1.0], [1.9, 0, 1.0], [4, 0, 3.0], [4, 3, 1.0]])
    # through the wall; stops short; passes above; passes around its end (y=3 at x=4 -> y=1.5 at x=2: hits)
    assert segments_hit_boxes(starts, ends, [wall]).tolist() == [True, False, False, True]
    ends2 = np.array([[4, 8.5, 1.0]])  # at x = 2, y = 4.25 > 2: misses
    assert segments_hit_boxes(starts[:1], ends2, [wall]).tolist() == [False]
