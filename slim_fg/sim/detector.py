"""The simulated object detector: what a camera pose reports of a scene.

Input: a :class:`slim_fg.scene.model.Scene` (its objects at the trial's placements), its
:class:`slim_fg.scene.voxel_map.WorldGeometry`, and a camera pose ``T_world_camera``. Output: a
:class:`slim_fg.observation.Observation` (detections plus the region test E of that pose, from
:mod:`slim_fg.sim.effective_region`, whose docstring gives the frames, the camera model and E).

Detector (paper, simulation setup)
----------------------------------
An object o is *detectable* from T when its box centre is in the frustum and in range (the
paper measures the range to the object's centre), and it is not fully occluded: of the
``occlusion_samples`` points of its box (centre first, then shrunk corners, face and edge centres)
at least one lies in the frustum and is reached by its ray (a first hit on o's own box counts as
reached). A detectable object is reported with probability P_TP (else a false negative,
P_FN = 1 - P_TP), at its centre plus Gaussian noise (``position_noise_m`` per axis), with the image
bounding box of its 8 projected corners clipped to the image. False positives: for each object
class present in the scene, independently with probability P_FP per view, one spurious detection
of that class at a uniformly drawn point of E (for that class) of the view (rejection sampling;
none if no candidate falls in E), with the bounding box of a box of the class's typical size.
Every random number comes from the ``rng`` passed in; the draws per view do not depend on which
objects are visible, so runs are reproducible.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import SceneError
from slim_fg.observation import Detection, Observation
from slim_fg.scene.model import Box, Scene
from slim_fg.scene.voxel_map import WorldGeometry
from slim_fg.sim.effective_region import (  # re-exported: they lived here
    DEFAULT_VISIBILITY_MARGIN_M,
    EffectiveRegion,
    PinholeCamera,
    _check_pose,
    camera_pose,
    camera_poses,
    to_camera_frame,
)
from slim_fg.vocabulary import Vocabulary

#: Box sample points in box-local units ([-1, 1] per half axis), in the order the detector uses
#: them: centre, 8 corners, 6 face centres, 12 edge midpoints (the 3 x 3 x 3 lattice).
_LATTICE = np.array(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1], indexing="ij")).reshape(3, -1).T
_ORDER_KEY = {0: 0, 3: 1, 1: 2, 2: 3}  # number of non-zero coordinates -> rank
BOX_SAMPLE_UNITS: NDArray[np.float64] = _LATTICE[
    np.argsort([_ORDER_KEY[int(np.count_nonzero(p))] for p in _LATTICE], kind="stable")
].astype(np.float64)

#: Sample points are pulled this far toward the centre (fraction of the half size), so a ray to
#: a sample crosses the object's own surface first (then counts as reaching it).
SAMPLE_SHRINK = 0.9


# --- detector -----------------------------------------------------------------------------
@dataclass(frozen=True)
class DetectorConfig:
    """Settings of the simulated detector beyond the scene's :class:`SensorConfig`.

    Attributes
    ----------
    visibility_margin_m : margin of the occlusion tests [m].
    false_positive_candidates : points drawn per false positive when sampling E (rejection
        sampling); if none falls in E the false positive is dropped.
    min_box_area_px : an object is detectable only if its clipped image bounding box covers at
        least this many pixels (the paper's commented-out criterion "the 2D projected mask of the
        object exceeds certain number of pixels", with the box as the mask). 0 (default) turns
        the test off, so that E(centre) implies detectable.
    """

    visibility_margin_m: float = DEFAULT_VISIBILITY_MARGIN_M
    false_positive_candidates: int = 256
    min_box_area_px: float = 0.0

    def __post_init__(self) -> None:
        if not self.visibility_margin_m >= 0.0:
            raise ValueError(
                f"DetectorConfig.visibility_margin_m must be >= 0, got {self.visibility_margin_m}"
            )
        if not float(self.min_box_area_px) >= 0.0:
            raise ValueError(
                f"DetectorConfig.min_box_area_px must be >= 0, got {self.min_box_area_px}"
            )
        if int(self.false_positive_candidates) < 1:
            raise ValueError(
                "DetectorConfig.false_positive_candidates must be >= 1, got "
                f"{self.false_positive_candidates}"
            )


def box_sample_units(n: int) -> NDArray[np.float64]:
    """(n, 3) sample points in box-local half-size units: lattice first, then Halton points."""
    if n <= len(BOX_SAMPLE_UNITS):
        return BOX_SAMPLE_UNITS[:n].copy()
    from scipy.stats import qmc

    extra = 2.0 * qmc.Halton(d=3, scramble=False).random(n - len(BOX_SAMPLE_UNITS)) - 1.0
    return np.vstack([BOX_SAMPLE_UNITS, extra])


class Detector:
    """The simulated object detector of the paper's experiments.

    Parameters
    ----------
    scene : the scene with its objects at this trial's placements.
    geometry : static geometry (built from ``scene`` if None; must match its static boxes).
    config : detector settings (sensor settings come from ``scene.sensor``).
    vocabulary : class vocabulary (size classes); default: the bundled one.

    Raises
    ------
    SceneError
        If ``geometry`` was built from a scene with different static boxes.
    """

    def __init__(
        self,
        scene: Scene,
        geometry: WorldGeometry | None = None,
        config: DetectorConfig | None = None,
        *,
        vocabulary: Vocabulary | None = None,
    ) -> None:
        if geometry is None:
            geometry = WorldGeometry.from_scene(scene)
        elif not geometry.same_static_geometry(scene):
            raise SceneError(
                f"Detector: the geometry was built from scene {geometry.scene.name!r} whose static "
                f"boxes differ from those of scene {scene.name!r}; rebuild it with "
                "WorldGeometry.from_scene(scene)"
            )
        self.scene = scene
        self.geometry = geometry
        self.config = config if config is not None else DetectorConfig()
        self.sensor = scene.sensor
        self.region = EffectiveRegion(
            geometry,
            self.sensor,
            visibility_margin_m=self.config.visibility_margin_m,
            vocabulary=vocabulary,
        )
        self.camera = self.region.camera
        vocab = self.region.vocabulary
        objects = scene.objects
        self.object_ids: tuple[str, ...] = tuple(o.id for o in objects)
        self.object_classes: tuple[str, ...] = tuple(vocab.canonical(o.class_name) for o in objects)
        self.max_range_m = np.array(
            [self.sensor.range_for(vocab.get(c).size_class) for c in self.object_classes]
        )  # (m,)
        self.centers = np.array([o.box.center for o in objects]).reshape(-1, 3)  # (m, 3)
        self.corners = np.array([o.box.corners() for o in objects]).reshape(-1, 8, 3)
        units = box_sample_units(int(self.sensor.occlusion_samples)) * SAMPLE_SHRINK  # (s, 3)
        self.samples = np.array(
            [o.box.center + (units * 0.5 * o.box.size) @ o.box.rotation.T for o in objects]
        ).reshape(len(objects), units.shape[0], 3)  # (m, s, 3)
        self.own_box = np.array(
            [geometry.static_index(o.id) for o in objects], dtype=np.int64
        )  # (m,)
        self.false_positive_classes: tuple[str, ...] = tuple(sorted(set(self.object_classes)))

    # --- E --------------------------------------------------------------------------------
    def effective_region(
        self, T_world_camera: NDArray[np.float64], points: NDArray[np.float64], class_name: str
    ) -> NDArray[np.bool_]:
        """E of a pose for a class: see :meth:`EffectiveRegion.contains`."""
        return self.region.contains(T_world_camera, points, class_name)

    # --- visibility -----------------------------------------------------------------------
    def detectable(self, T_world_camera: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(m,) True for the scene's objects the camera can detect (before P_TP), in object order.

        All sample rays of all candidate objects go to open3d in one batch.
        """
        T = _check_pose(T_world_camera)
        m = len(self.object_ids)
        if m == 0:
            return np.zeros(0, dtype=bool)
        origin = T[:3, 3]
        delta = self.centers - origin
        distance = np.linalg.norm(delta, axis=1)
        candidate = (
            (distance >= self.sensor.min_range_m)
            & (distance <= self.max_range_m)
            & self.camera.in_frustum_camera(delta @ T[:3, :3])
        )
        result = np.zeros(m, dtype=bool)
        index = np.flatnonzero(candidate)
        if index.size == 0:
            return result
        samples = self.samples[index]  # (k, s, 3)
        k, s, _ = samples.shape
        flat = samples.reshape(-1, 3)
        in_view = self.camera.in_frustum_camera((flat - origin) @ T[:3, :3])
        own = np.repeat(self.own_box[index], s)
        visible = self.geometry.raycaster.visible(
            origin, flat, margin_m=self.config.visibility_margin_m, own_box=own
        )
        seen = np.any((in_view & visible).reshape(k, s), axis=1)
        if self.config.min_box_area_px > 0.0:
            boxes = self.image_boxes(T, index)
            area = (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])
            seen &= area >= self.config.min_box_area_px
        result[index] = seen
        return result

    def detectable_from(
        self, T_world_cameras: NDArray[np.float64], index: int
    ) -> NDArray[np.bool_]:
        """(n,) :meth:`detectable`'s answer for object ``index`` from each of n poses (n, 4, 4).

        The same tests pose by pose, with the rays of every pose in one open3d cast (rays are
        independent, so the answers equal :meth:`detectable`'s, bit for bit).
        """
        stacked = np.asarray(T_world_cameras, dtype=np.float64).reshape(-1, 4, 4)
        poses = np.stack([_check_pose(T) for T in stacked])
        n, m = poses.shape[0], len(self.object_ids)
        samples = self.samples[index]  # (s, 3)
        s = samples.shape[0]
        origins = poses[:, :3, 3]
        # the same arithmetic as detectable, pose by pose; the elementwise tests in one call each
        deltas = self.centers[None, :, :] - origins[:, None, :]  # (n, m, 3)
        distance = np.linalg.norm(deltas, axis=2)[:, index]
        in_cam = np.stack([deltas[k] @ poses[k, :3, :3] for k in range(n)])  # (n, m, 3)
        ahead = self.camera.in_frustum_camera(in_cam.reshape(-1, 3)).reshape(n, m)[:, index]
        chosen = np.flatnonzero(
            (distance >= self.sensor.min_range_m) & (distance <= self.max_range_m[index]) & ahead
        )
        result = np.zeros(n, dtype=bool)
        if chosen.size == 0:
            return result
        rel = np.stack([(samples - origins[k]) @ poses[k, :3, :3] for k in chosen])  # (c, s, 3)
        in_view = self.camera.in_frustum_camera(rel.reshape(-1, 3)).reshape(chosen.size, s)
        visible = self.geometry.raycaster.visible(
            np.repeat(origins[chosen], s, axis=0),
            np.tile(samples, (chosen.size, 1)),
            margin_m=self.config.visibility_margin_m,
            own_box=np.full(chosen.size * s, self.own_box[index], dtype=np.int64),
        ).reshape(chosen.size, s)
        seen = np.any(in_view & visible, axis=1)
        if self.config.min_box_area_px > 0.0:
            for j in np.flatnonzero(seen):
                box = self.image_boxes(poses[chosen[j]], np.array([index]))[0]
                seen[j] = (box[2] - box[0]) * (box[3] - box[1]) >= self.config.min_box_area_px
        result[chosen] = seen
        return result

    def image_boxes(
        self, T_world_camera: NDArray[np.float64], index: NDArray[np.int64] | None = None
    ) -> NDArray[np.float64]:
        """(k, 4) clipped image boxes (u_min, v_min, u_max, v_max) [px] of objects ``index``.

        The box of the 8 projected corners of each object's box (all objects if ``index`` is
        None); meaningful for objects in front of the camera.
        """
        T = _check_pose(T_world_camera)
        corners = self.corners if index is None else self.corners[index]
        p_cam = (corners - T[:3, 3]) @ T[:3, :3]  # (k, 8, 3)
        return self.camera.bboxes_of_point_sets(p_cam)

    # --- detections -------------------------------------------------------------------------
    def detect(
        self, T_world_camera: NDArray[np.float64], *, rng: np.random.Generator
    ) -> list[Detection]:
        """Simulate one detector run from a camera pose.

        Parameters
        ----------
        T_world_camera : (4, 4) camera pose.
        rng : source of every random draw (P_TP, noise, false positives).

        Returns
        -------
        True detections in scene object order, then false positives (``object_id`` None).
        """
        T = _check_pose(T_world_camera)
        m = len(self.object_ids)
        keep = rng.random(m) < self.sensor.p_true_positive
        noise = rng.normal(0.0, 1.0, size=(m, 3)) * self.sensor.position_noise_m
        fp_draw = rng.random(len(self.false_positive_classes)) < self.sensor.p_false_positive
        detected = np.flatnonzero(self.detectable(T) & keep)
        boxes = self.image_boxes(T, detected)
        positions = self.centers[detected] + noise[detected]
        detections: list[Detection] = [
            Detection(
                class_name=self.object_classes[k],
                position_m=positions[row],
                bbox_px=(
                    float(boxes[row, 0]),
                    float(boxes[row, 1]),
                    float(boxes[row, 2]),
                    float(boxes[row, 3]),
                ),
                object_id=self.object_ids[k],
            )
            for row, k in enumerate(detected)  # result records of the (few) detected objects
        ]
        for c in np.flatnonzero(fp_draw):  # loop over classes that fire a false positive
            spurious = self._false_positive(T, self.false_positive_classes[c], rng=rng)
            if spurious is not None:
                detections.append(spurious)
        return detections

    def observe(
        self, T_world_camera: NDArray[np.float64], *, rng: np.random.Generator
    ) -> Observation:
        """One view: the detections and E bound to this pose."""
        T = _check_pose(T_world_camera).copy()
        return Observation(
            camera_pose=T,
            detections=tuple(self.detect(T, rng=rng)),
            in_region=self.region.region_test(T),
        )

    def sample_region(
        self,
        T_world_camera: NDArray[np.float64],
        class_name: str,
        n: int,
        *,
        rng: np.random.Generator,
    ) -> NDArray[np.float64]:
        """Up to ``n`` points drawn uniformly (in pixel and range) from E; (k <= n, 3) [m]."""
        T = _check_pose(T_world_camera)
        max_range = self.region.max_range_m(class_name)
        lo = self.sensor.min_range_m
        u = rng.random((n, 2)) * 2.0 - 1.0  # normalised image coordinates
        # Uniform in volume of the range shell along each ray: r^3 uniform.
        r = np.cbrt(lo**3 + rng.random(n) * (max_range**3 - lo**3))
        direction = np.stack(
            [np.ones(n), -u[:, 0] * self.camera.tan_half_h, -u[:, 1] * self.camera.tan_half_v],
            axis=1,
        )
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        points = T[:3, 3] + (direction * r[:, None]) @ T[:3, :3].T
        return points[self.region.contains(T, points, class_name)]

    def _false_positive(
        self, T: NDArray[np.float64], class_name: str, *, rng: np.random.Generator
    ) -> Detection | None:
        points = self.sample_region(T, class_name, self.config.false_positive_candidates, rng=rng)
        if points.shape[0] == 0:
            return None
        point = points[0]
        size = np.asarray(self.region.vocabulary.get(class_name).size_m, dtype=np.float64)
        corners = Box(center=point, size=size, yaw=0.0).corners()
        p_cam = (corners - T[:3, 3]) @ T[:3, :3]
        return Detection(
            class_name=class_name,
            position_m=point,
            bbox_px=self.camera.bbox_of_points(p_cam),
            object_id=None,
        )


def detections_by_object(detections: Sequence[Detection]) -> dict[str, Detection]:
    """True detections keyed by ``object_id`` (false positives left out)."""
    return {d.object_id: d for d in detections if d.object_id is not None}


__all__ = [
    "BOX_SAMPLE_UNITS",
    "DEFAULT_VISIBILITY_MARGIN_M",
    "SAMPLE_SHRINK",
    "Detector",
    "DetectorConfig",
    "EffectiveRegion",
    "PinholeCamera",
    "box_sample_units",
    "camera_pose",
    "camera_poses",
    "detections_by_object",
    "to_camera_frame",
]
