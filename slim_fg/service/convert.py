"""Conversions between the wire models (:mod:`slim_fg.service.models`) and slim-fg's types.

Kept apart from the planning code and from the HTTP layer, so either can change alone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from slim_fg.location_belief import ObjectParticles
from slim_fg.location_gmm import LocationGMM
from slim_fg.observation import Detection
from slim_fg.relation_graph.relations import Relation
from slim_fg.scene.model import Box, Scene
from slim_fg.service.models import (
    DetectionOut,
    GMMOut,
    MapBox,
    MapOut,
    MapRoom,
    ObjectBelief,
    Pose2D,
    RelationOut,
    ViewPose,
)


def matrix(rows: Sequence[Sequence[float]]) -> NDArray[np.float64]:
    """Rows (4 x 4) -> a (4, 4) array."""
    return np.asarray(rows, dtype=np.float64).reshape(4, 4)


def rows(T: NDArray[np.float64]) -> list[list[float]]:
    """A (4, 4) array -> rows of Python floats (exact in JSON)."""
    return [[float(v) for v in row] for row in np.asarray(T, dtype=np.float64).reshape(4, 4)]


def base_pose_of_camera(T: NDArray[np.float64]) -> Pose2D:
    """The base pose under a camera: its x, y and heading (the camera's +x in the plane)."""
    return Pose2D(x=float(T[0, 3]), y=float(T[1, 3]), yaw=math.atan2(float(T[1, 0]), float(T[0, 0])))


def tilt_of_camera(T: NDArray[np.float64]) -> float:
    """Head tilt [rad] of a camera pose ``Rz(yaw) @ Ry(pitch)``, positive looking down."""
    return math.atan2(-float(T[2, 0]), float(T[2, 2]))


def view_pose(pose_xyyaw: NDArray[np.float64], T: NDArray[np.float64]) -> ViewPose:
    return ViewPose(
        x=float(pose_xyyaw[0]), y=float(pose_xyyaw[1]), yaw=float(pose_xyyaw[2]),
        tilt=tilt_of_camera(T),
    )


def detection_out(detection: Detection, score: float | None = None) -> DetectionOut:
    return DetectionOut(
        class_name=detection.class_name,
        position=(
            float(detection.position_m[0]),
            float(detection.position_m[1]),
            float(detection.position_m[2]),
        ),
        score=score,
        object_id=detection.object_id,
    )


def object_belief(
    belief: ObjectParticles, role: str, max_particles: int | None, floor_z: float | None = None
) -> ObjectBelief:
    """One object's particles; with ``max_particles``, the heaviest ones (weights renormalised);
    ``floor_z``: the height at or below which a particle rests on the floor (the target's)."""
    positions, weights = belief.positions, belief.weights
    if max_particles is not None and positions.shape[0] > max_particles:
        keep = np.sort(np.argsort(-weights, kind="stable")[:max_particles])
        positions, weights = positions[keep], weights[keep] / max(weights[keep].sum(), 1e-300)
    covariance = belief.covariance()
    mean = belief.mean()
    return ObjectBelief(
        name=belief.spec.name,
        class_name=belief.spec.class_name,
        role="target" if role == "target" else "landmark",
        positions=[(float(p[0]), float(p[1]), float(p[2])) for p in positions],
        weights=[float(w) for w in weights],
        n_particles=int(belief.positions.shape[0]),
        mean=(float(mean[0]), float(mean[1]), float(mean[2])),
        spread_m=float(np.sqrt(max(float(np.max(np.linalg.eigvalsh(covariance))), 0.0))),
        floor_z=floor_z,
    )


def gmm_out(name: str, gmm: LocationGMM) -> GMMOut:
    return GMMOut(
        object=name,
        weights=[float(w) for w in gmm.weights],
        means=[(float(m[0]), float(m[1]), float(m[2])) for m in gmm.means],
        covariances=[[[float(v) for v in row] for row in cov] for cov in gmm.covariances],
    )


def relation_out(
    name: str, class_name: str, kind: str, belief: NDArray[np.float64]
) -> RelationOut:
    probabilities = {r.label: float(belief[r]) for r in Relation}
    return RelationOut(
        object=name,
        class_name=class_name,
        kind="room" if kind == "room" else "landmark",
        probabilities=probabilities,
        cooccurrence=float(np.clip(1.0 - belief[Relation.DISJOINT], 0.0, 1.0)),
    )


def _footprint(box: Box) -> list[tuple[float, float]]:
    return [(float(x), float(y)) for x, y in box.footprint_polygon()]


def map_out(scene: Scene, simulated_target: Detection | None) -> MapOut:
    """The static map of a scene as the page draws it (targets left out: they are searched)."""
    start = scene.start_pose
    return MapOut(
        name=scene.name,
        bounds_min=(float(scene.bounds_min[0]), float(scene.bounds_min[1]), float(scene.bounds_min[2])),
        bounds_max=(float(scene.bounds_max[0]), float(scene.bounds_max[1]), float(scene.bounds_max[2])),
        rooms=[
            MapRoom(id=r.id, class_name=r.class_name, polygon=[(float(x), float(y)) for x, y in r.polygon])
            for r in scene.rooms
        ],
        obstacles=[
            MapBox(id=o.id, kind=o.kind, class_name=None, footprint=_footprint(o.box),
                   height_m=float(o.box.size[2]))
            for o in scene.obstacles
        ],
        landmarks=[
            MapBox(id=o.id, kind="landmark", class_name=o.class_name, footprint=_footprint(o.box),
                   height_m=float(o.box.size[2]))
            for o in scene.landmarks()
        ],
        start_pose=Pose2D(x=float(start[0]), y=float(start[1]), yaw=float(start[2])),
        hfov_rad=float(scene.sensor.hfov_rad),
        simulated_target=detection_out(simulated_target) if simulated_target is not None else None,
    )
