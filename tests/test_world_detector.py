"""Camera model, effective observation region E and the simulated detector (slim_fg.sim.detector)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from world_helpers import doorway_scene, landmark, make_scene, target

from slim_fg.observation import Observation
from slim_fg.scene.model import Box, Obstacle, SensorConfig
from slim_fg.scene.voxel_map import WorldGeometry
from slim_fg.sim.detector import (
    Detector,
    EffectiveRegion,
    PinholeCamera,
    camera_pose,
    camera_poses,
    to_camera_frame,
)

SMALL = (0.09, 0.09, 0.11)  # a cup [m]
NO_NOISE = SensorConfig(p_true_positive=1.0, p_false_positive=0.0, position_noise_m=0.0)


def _detector(scene):
    return Detector(scene, WorldGeometry.from_scene(scene))


# --- camera -----------------------------------------------------------------------------
def test_camera_pose_looks_along_x_and_pitch_down():
    T = camera_pose(1.0, 2.0, np.pi / 2, 1.2, pitch_rad=0.0)
    assert_allclose(T[:3, 3], [1.0, 2.0, 1.2])
    assert_allclose(T[:3, 0], [0.0, 1.0, 0.0], atol=1e-12)  # optical axis = world +y
    assert_allclose(T[:3, 2], [0.0, 0.0, 1.0], atol=1e-12)  # camera z up
    T = camera_pose(0.0, 0.0, 0.0, 1.0, pitch_rad=0.3)
    assert_allclose(T[:3, 0], [np.cos(0.3), 0.0, -np.sin(0.3)], atol=1e-12)  # looks down
    assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)
    batch = camera_poses(np.array([[1.0, 2.0, 0.4], [0.0, 0.0, -1.0]]), 1.0, [0.1, 0.2])
    assert_allclose(batch[1], camera_pose(0.0, 0.0, -1.0, 1.0, 0.2))


def test_projection_centre_and_focal_length():
    camera = PinholeCamera.from_sensor(SensorConfig())
    T = camera_pose(0.0, 0.0, 0.0, 1.0, pitch_rad=0.3)
    # A point on the optical axis projects to the image centre.
    point = T[:3, 3] + 2.0 * T[:3, 0]
    uv, depth = camera.project(T, point[None, :])
    assert_allclose(uv, [[320.0, 240.0]], atol=1e-9)
    assert_allclose(depth, [2.0])
    # A point on the left frustum edge projects to u = 0.
    f_u, f_v = camera.focal_px
    assert_allclose((f_u, f_v), (320.0 / np.tan(1.0472 / 2), 240.0 / np.tan(0.785 / 2)))
    edge = to_camera_frame(T, T[:3, 3] + 2.0 * T[:3, 0] + 2.0 * np.tan(1.0472 / 2) * T[:3, 1])
    assert_allclose(camera.project_camera(edge)[0, 0], 0.0, atol=1e-9)


def test_bbox_of_a_cup_straight_ahead():
    scene = make_scene(objects=[target("cup", "cup", [3.0, 5.0, 1.0], SMALL)], sensor=NO_NOISE)
    detector = _detector(scene)
    dets = detector.detect(camera_pose(1.0, 5.0, 0.0, 1.0), rng=np.random.default_rng(0))
    assert len(dets) == 1
    f_u, f_v = detector.camera.focal_px
    du, dv = f_u * 0.045 / 1.955, f_v * 0.055 / 1.955  # nearest face, depth 2 - 0.045 m
    assert_allclose(dets[0].bbox_px, (320 - du, 240 - dv, 320 + du, 240 + dv), rtol=1e-9)
    assert dets[0].class_name == "cup" and dets[0].object_id == "cup"
    assert_allclose(dets[0].position_m, [3.0, 5.0, 1.0])


def test_min_box_area_option():
    """A cup 2 m ahead covers 25.5 x 32.6 px (832 px^2): kept at a 500 px^2 threshold, dropped at 1000."""
    from slim_fg.sim.detector import DetectorConfig

    scene = make_scene(objects=[target("cup", "cup", [3.0, 5.0, 1.0], SMALL)], sensor=NO_NOISE)
    geometry = WorldGeometry.from_scene(scene)
    T = camera_pose(1.0, 5.0, 0.0, 1.0)
    box = Detector(scene, geometry).image_boxes(T)[0]
    area = (box[2] - box[0]) * (box[3] - box[1])
    assert_allclose(area, 832.0, atol=1.0)
    for threshold, expected in ((500.0, True), (1000.0, False)):
        detector = Detector(scene, geometry, DetectorConfig(min_box_area_px=threshold))
        assert detector.detectable(T).tolist() == [expected]
    with pytest.raises(ValueError, match="min_box_area_px"):
        DetectorConfig(min_box_area_px=-1.0)


# --- visibility ---------------------------------------------------------------------------
def test_visible_through_doorway_hidden_behind_wall():
    scene = doorway_scene(NO_NOISE)
    detector = _detector(scene)
    T = camera_pose(3.5, 5.0, 0.0, 1.0)
    assert detector.detectable(T).tolist() == [True, False]
    points = np.array([[5.5, 5.0, 1.0], [5.5, 6.0, 1.0], [4.5, 5.4, 1.0]])
    assert detector.effective_region(T, points, "cup").tolist() == [True, False, True]
    dets = detector.detect(T, rng=np.random.default_rng(0))
    assert [d.object_id for d in dets] == ["cup_door"]
    # From the other side of the door, the hidden cup is in plain view.
    T2 = camera_pose(7.5, 5.5, np.pi, 1.0)
    assert detector.detectable(T2).tolist() == [True, True]


@pytest.mark.parametrize(
    ("class_name", "size", "seen_m", "unseen_m"),
    [
        ("cup", SMALL, 2.4, 2.6),  # small: 2.5 m
        ("table", (1.2, 0.8, 0.75), 3.9, 4.1),  # mid: 4 m
        ("sofa", (2.0, 0.9, 0.85), 4.9, 5.1),  # large: 5 m
    ],
)
def test_range_limit_per_size_class(class_name, size, seen_m, unseen_m):
    T = camera_pose(1.0, 5.0, 0.0, 1.0)
    for distance, expected in ((seen_m, True), (unseen_m, False)):
        obj = target("obj", class_name, [1.0 + distance, 5.0, 1.0], size)
        detector = _detector(make_scene(objects=[obj], sensor=NO_NOISE))
        assert detector.detectable(T).tolist() == [expected]
        found = detector.detect(T, rng=np.random.default_rng(1))
        assert len(found) == int(expected)
        point = np.array([[1.0 + distance, 5.0, 1.0]])
        assert detector.effective_region(T, point, class_name).tolist() == [expected]
    region = EffectiveRegion(WorldGeometry.from_scene(make_scene()))
    size_class = {"cup": "small", "table": "mid", "sofa": "large"}[class_name]
    points = np.array([[1.0 + seen_m, 5.0, 1.0], [1.0 + unseen_m, 5.0, 1.0]])
    assert region.contains(T, points, size_class).tolist() == [True, False]


def test_points_outside_the_bounds_are_not_in_region():
    region = EffectiveRegion(WorldGeometry.from_scene(make_scene()))
    T = camera_pose(1.0, 5.0, 0.0, 0.5, pitch_rad=0.4)  # looking down at the floor
    points = np.array([[2.0, 5.0, 0.05], [2.0, 5.0, -0.05]])
    assert region.contains(T, points, "cup").tolist() == [True, False]


def test_min_range():
    scene = make_scene(sensor=SensorConfig(min_range_m=0.5))
    region = EffectiveRegion(WorldGeometry.from_scene(scene))
    T = camera_pose(1.0, 5.0, 0.0, 1.0)
    points = np.array([[1.45, 5.0, 1.0], [1.55, 5.0, 1.0]])
    assert region.contains(T, points, "cup").tolist() == [False, True]


def test_occlusion_by_a_box():
    cup = target("cup", "cup", [3.0, 5.0, 1.0], SMALL)
    T = camera_pose(1.0, 5.0, 0.0, 1.0)
    blocker = Obstacle("crate", Box([2.0, 5.0, 1.0], [0.3, 0.3, 0.3]), "furniture")
    aside = Obstacle("crate", Box([2.0, 5.5, 1.0], [0.3, 0.3, 0.3]), "furniture")
    for box, expected in ((blocker, False), (aside, True)):
        detector = _detector(make_scene([box], [cup], sensor=NO_NOISE))
        assert detector.detectable(T).tolist() == [expected]
        assert detector.effective_region(T, np.array([[3.0, 5.0, 1.0]]), "cup").tolist() == [
            expected
        ]


def test_partial_occlusion_and_own_box():
    """A post hides the sofa's centre but not its ends: detectable, yet its centre is not in E.

    The sofa is a static landmark, so rays to its sample points end on its own box first; they
    still count as arriving.
    """
    sofa = landmark("sofa", "sofa", [4.0, 5.0, 0.5], [2.0, 0.9, 0.85], yaw=np.pi / 2)
    post = Obstacle("post", Box([2.5, 5.0, 0.8], [0.1, 0.1, 1.6]), "obstacle")
    detector = _detector(make_scene([post], [sofa], sensor=NO_NOISE))
    T = camera_pose(1.0, 5.0, 0.0, 1.0)
    assert detector.detectable(T).tolist() == [True]
    # The centre ray is blocked by the post (E for a size class keeps every occluder) ...
    assert detector.effective_region(T, sofa.box.center[None, :], "large").tolist() == [False]
    # ... and E for class sofa leaves sofas out of the occluders but still sees the post.
    assert detector.effective_region(T, sofa.box.center[None, :], "sofa").tolist() == [False]
    # Without the post, the sofa's centre (inside its own box) is in E for class sofa.
    clear = _detector(make_scene([], [sofa], sensor=NO_NOISE))
    assert clear.effective_region(T, sofa.box.center[None, :], "sofa").tolist() == [True]
    assert clear.effective_region(T, sofa.box.center[None, :], "large").tolist() == [False]


def test_frustum_edges():
    region = EffectiveRegion(WorldGeometry.from_scene(make_scene()))
    sensor = region.sensor
    yaw = 0.3
    T = camera_pose(2.0, 5.0, yaw, 1.0, pitch_rad=0.1)
    half_h, half_v = sensor.hfov_rad / 2, sensor.vfov_rad / 2
    eps = 0.01
    tan = np.tan
    # Camera-frame directions just inside / just outside each edge, at 2 m.
    directions = np.array(
        [
            [1.0, tan(half_h - eps), 0.0],
            [1.0, tan(half_h + eps), 0.0],
            [1.0, -tan(half_h - eps), 0.0],
            [1.0, -tan(half_h + eps), 0.0],
            [1.0, 0.0, tan(half_v - eps)],
            [1.0, 0.0, tan(half_v + eps)],
            [1.0, 0.0, -tan(half_v - eps)],
            [1.0, 0.0, -tan(half_v + eps)],
            [-1.0, 0.0, 0.0],
        ]
    )
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    points = T[:3, 3] + 2.0 * directions @ T[:3, :3].T
    inside = region.contains(T, points, "mid")
    assert inside.tolist() == [True, False, True, False, True, False, True, False, False]


# --- probabilities and determinism --------------------------------------------------------
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_true_positive_rate(seed):
    sensor = SensorConfig(p_true_positive=0.7, p_false_positive=0.0)
    scene = make_scene(objects=[target("cup", "cup", [3.0, 5.0, 1.0], SMALL)], sensor=sensor)
    detector = _detector(scene)
    T = camera_pose(1.0, 5.0, 0.0, 1.0)
    rng = np.random.default_rng(seed)
    n = 2000
    hits = sum(len(detector.detect(T, rng=rng)) for _ in range(n))
    sd = np.sqrt(0.7 * 0.3 / n)
    assert abs(hits / n - 0.7) < 4 * sd


@pytest.mark.parametrize("seed", [0, 1])
def test_false_positive_rate_and_placement(seed):
    """One class in the scene: a view has a false positive with probability P_FP, inside E."""
    sensor = SensorConfig(p_true_positive=1.0, p_false_positive=0.3)
    scene = make_scene(objects=[target("cup", "cup", [8.0, 8.0, 1.0], SMALL)], sensor=sensor)
    detector = _detector(scene)
    T = camera_pose(1.0, 2.0, 0.0, 1.0)  # the cup is out of view
    rng = np.random.default_rng(seed)
    n = 1000
    views = [detector.observe(T, rng=rng) for _ in range(n)]
    spurious = [d for v in views for d in v.detections]
    assert all(d.object_id is None and d.class_name == "cup" for d in spurious)
    sd = np.sqrt(0.3 * 0.7 / n)
    assert abs(len(spurious) / n - 0.3) < 4 * sd
    positions = np.array([d.position_m for d in spurious])
    assert detector.effective_region(T, positions, "cup").all()


def test_detection_noise_statistics():
    sensor = SensorConfig(p_true_positive=1.0, p_false_positive=0.0, position_noise_m=0.1)
    scene = make_scene(objects=[target("cup", "cup", [3.0, 5.0, 1.0], SMALL)], sensor=sensor)
    detector = _detector(scene)
    T = camera_pose(1.0, 5.0, 0.0, 1.0)
    rng = np.random.default_rng(3)
    positions = np.array([detector.detect(T, rng=rng)[0].position_m for _ in range(2000)])
    assert_allclose(positions.mean(axis=0), [3.0, 5.0, 1.0], atol=4 * 0.1 / np.sqrt(2000))
    assert_allclose(positions.std(axis=0), 0.1, rtol=0.08)


def test_same_seed_same_detections():
    sensor = SensorConfig(p_true_positive=0.6, p_false_positive=0.5)
    detector = _detector(doorway_scene(sensor))
    T = camera_pose(3.5, 5.0, 0.0, 1.0)

    def run(seed):
        rng = np.random.default_rng(seed)
        return [
            (d.class_name, d.object_id, tuple(d.position_m), d.bbox_px)
            for _ in range(50)
            for d in detector.detect(T, rng=rng)
        ]

    assert run(7) == run(7)
    assert run(7) != run(8)


def test_observe_binds_region_to_pose():
    detector = _detector(doorway_scene(NO_NOISE))
    T = camera_pose(3.5, 5.0, 0.0, 1.0)
    obs = detector.observe(T, rng=np.random.default_rng(0))
    assert isinstance(obs, Observation)
    assert_allclose(obs.camera_pose, T)
    points = np.random.default_rng(1).uniform([3, 3, 0], [7, 7, 2], size=(500, 3))
    assert obs.in_region is not None
    assert np.array_equal(obs.in_region(points, "cup"), detector.effective_region(T, points, "cup"))
    assert [d.object_id for d in obs.detections_of("cup")] == ["cup_door"]


def test_region_agrees_with_detector():
    """Over random poses: E(centre) implies detectable, and the two agree almost always.

    They may differ only where the centre is hidden but another sample point is not (partial
    occlusion); on this scene 5 of the 1800 (pose, object) pairs (0.3 %), with 71 detectable.
    """
    objects = [
        target("cup", "cup", [6.0, 4.8, 0.9], SMALL),
        landmark("table", "table", [6.0, 4.8, 0.4], [1.2, 0.8, 0.8]),
        landmark("sofa", "sofa", [2.0, 8.0, 0.425], [2.0, 0.9, 0.85]),
        landmark("fridge", "fridge", [8.5, 8.5, 0.9], [0.8, 0.75, 1.8]),
    ]
    scene = doorway_scene(NO_NOISE).with_objects(tuple(doorway_scene().objects) + tuple(objects))
    detector = _detector(scene)
    rng = np.random.default_rng(11)
    poses = np.column_stack([rng.uniform(0.5, 9.5, (300, 2)), rng.uniform(-np.pi, np.pi, 300)])
    agree = implied = n_detectable = 0
    total = 0
    for pose in poses:  # loop over poses, each a batched query
        T = camera_pose(pose[0], pose[1], pose[2], 1.0)
        detectable = detector.detectable(T)
        in_e = np.array(
            [
                detector.effective_region(T, o.box.center[None, :], o.class_name)[0]
                for o in scene.objects
            ]
        )
        implied += int(np.all(detectable[in_e]))
        n_detectable += int(np.count_nonzero(detectable))
        agree += int(np.count_nonzero(detectable == in_e))
        total += len(scene.objects)
    assert implied == len(poses)
    assert n_detectable >= 60  # the test sees enough positives to mean something
    assert agree / total > 0.99


def test_input_errors():
    from slim_fg.errors import SceneError, VocabularyError

    scene = doorway_scene()
    geometry = WorldGeometry.from_scene(scene)
    other = make_scene()
    with pytest.raises(SceneError, match="static boxes differ"):
        Detector(other, geometry)
    detector = Detector(scene, geometry)
    T = camera_pose(3.5, 5.0, 0.0, 1.0)
    with pytest.raises(VocabularyError):
        detector.effective_region(T, np.zeros((1, 3)), "flux capacitor")
    with pytest.raises(ValueError, match=r"T_world_camera must be a finite \(4, 4\)"):
        detector.effective_region(np.eye(3), np.zeros((1, 3)), "cup")
    with pytest.raises(ValueError, match=r"points must have shape \(n, 3\)"):
        detector.effective_region(T, np.zeros((4, 2)), "cup")
    # Moving a target keeps the static geometry: the same WorldGeometry serves the new trial.
    moved = scene.with_placements({"cup_door": 0})
    assert Detector(moved, geometry).geometry is geometry
