"""The service's wire format: one pydantic model per request and response body.

Frames and units as everywhere in slim-fg: world frame, metres, radians; a camera pose is
``T_world_camera`` (4, 4), rows, the camera looking along its own +x axis with z up; a head tilt
is positive looking down. The models hold plain lists, so the Python client
(:mod:`slim_fg.service.client`) and the server share them without numpy.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

#: A finite number (JSON has no NaN, but Python's json module writes and reads it).
Finite = Annotated[float, Field(allow_inf_nan=False)]
#: A 3-D point [m].
Point3 = tuple[Finite, Finite, Finite]
#: A 2-D point [m].
Point2 = tuple[Finite, Finite]
#: A name of bundled data (scene or KB): letters, digits, ``_``, ``-``, ``.`` and ``/`` between
#: parts; never ``..``, an absolute path or a backslash (checked again when resolved).
DataName = Annotated[
    str,
    Field(
        min_length=1,
        max_length=200,
        pattern=r"^[A-Za-z0-9_\-]+(\.[A-Za-z0-9_\-]+)*(/[A-Za-z0-9_\-]+(\.[A-Za-z0-9_\-]+)*)*$",
    ),
]
#: A vocabulary phrase (class name): any text, resolved against the vocabulary.
Phrase = Annotated[str, Field(min_length=1, max_length=100)]

#: Largest deviation of ``R^T R`` from the identity accepted in a camera pose.
ROTATION_TOLERANCE = 1e-3
#: Most detections one observation may carry.
MAX_DETECTIONS = 256


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


def check_pose_matrix(rows: list[list[float]]) -> list[list[float]]:
    """Check a 4x4 rigid transform given as rows: finite, last row (0, 0, 0, 1), rotation part
    orthonormal with determinant +1 (tolerance :data:`ROTATION_TOLERANCE`)."""
    if len(rows) != 4 or any(len(r) != 4 for r in rows):
        raise ValueError(f"must be a 4x4 matrix (4 rows of 4 numbers), got {len(rows)} rows")
    if any(abs(rows[3][j] - (1.0 if j == 3 else 0.0)) > 1e-9 for j in range(4)):
        raise ValueError(f"last row must be [0, 0, 0, 1], got {rows[3]}")
    R = [r[:3] for r in rows[:3]]
    for i in range(3):
        for j in range(3):
            dot = sum(R[k][i] * R[k][j] for k in range(3))
            if abs(dot - (1.0 if i == j else 0.0)) > ROTATION_TOLERANCE:
                raise ValueError("rotation part is not orthonormal (expected a rigid transform)")
    det = (
        R[0][0] * (R[1][1] * R[2][2] - R[1][2] * R[2][1])
        - R[0][1] * (R[1][0] * R[2][2] - R[1][2] * R[2][0])
        + R[0][2] * (R[1][0] * R[2][1] - R[1][1] * R[2][0])
    )
    if det < 0.0:
        raise ValueError("rotation part is a reflection (determinant -1)")
    return rows


# --- requests ------------------------------------------------------------------------------
class Pose2D(_Model):
    """A base pose: x [m], y [m], yaw [rad]."""

    x: Finite
    y: Finite
    yaw: Finite = 0.0


class RoomIn(_Model):
    """A room of an uploaded occupancy map: id, vocabulary room class, floor polygon [m]."""

    id: DataName
    class_name: Phrase
    polygon: list[Point2] = Field(min_length=3, max_length=1000)


class LandmarkIn(_Model):
    """A landmark (furniture) of an uploaded occupancy map: a box [m, rad]."""

    id: DataName
    class_name: Phrase
    center: Point3
    size: Point3
    yaw: Finite = 0.0

    @field_validator("size")
    @classmethod
    def _positive_size(cls, value: tuple[float, float, float]) -> tuple[float, float, float]:
        if min(value) <= 0.0:
            raise ValueError(f"every extent must be > 0 [m], got {list(value)}")
        return value


class OccupancyMapIn(_Model):
    """A ROS map_server map sent inline: the yaml's fields and the image's bytes.

    ``image_base64`` is the PGM or PNG file (base64); the other fields are the map yaml's
    (``origin`` yaw must be 0). ``rooms`` and ``landmarks`` are what the map does not show.
    """

    image_base64: str = Field(min_length=1)
    resolution: Annotated[float, Field(gt=0.0, le=10.0, allow_inf_nan=False)]
    origin: tuple[Finite, Finite, Finite] = (0.0, 0.0, 0.0)
    negate: bool = False
    occupied_thresh: Annotated[float, Field(ge=0.0, le=1.0)] = 0.65
    free_thresh: Annotated[float, Field(ge=0.0, le=1.0)] = 0.196
    rooms: list[RoomIn] = Field(default_factory=list, max_length=200)
    landmarks: list[LandmarkIn] = Field(default_factory=list, max_length=500)
    start_pose: Pose2D | None = None


class SessionCreate(_Model):
    """``POST /sessions``: what to search for, where, and how.

    Exactly one map source: ``scene`` (a scene name: bundled ``maps/`` or the server's
    ``--data-dir``), ``scene_document`` (an uploaded scene file, as parsed YAML/JSON),
    ``occupancy_map`` (a ROS map with rooms and landmarks) or ``simulate`` (the server's
    ``--simulate`` scene with its simulated detector).
    """

    target: Phrase
    scene: DataName | None = None
    scene_document: dict[str, Any] | None = None
    occupancy_map: OccupancyMapIn | None = None
    simulate: bool = False
    method: Phrase = "ihs-unknown"
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = 0
    placement: Annotated[int, Field(ge=0, le=10_000)] = 0
    kb: DataName | None = None

    @model_validator(mode="after")
    def _one_source(self) -> SessionCreate:
        given = [
            name
            for name, value in (
                ("scene", self.scene),
                ("scene_document", self.scene_document),
                ("occupancy_map", self.occupancy_map),
                ("simulate", self.simulate or None),
            )
            if value is not None
        ]
        if len(given) != 1:
            raise ValueError(
                "give exactly one of scene, scene_document, occupancy_map or simulate=true; got "
                + (", ".join(given) if given else "none")
            )
        return self


class DetectionIn(_Model):
    """One detection of the robot's detector: class, centre [m] in the world frame, score."""

    class_name: Phrase
    position: Point3
    score: Annotated[float, Field(ge=0.0, le=1.0)] | None = None


class ObservationIn(_Model):
    """``POST /sessions/{id}/observations``: one view.

    ``detections`` None (or left out) on a simulated session: the simulated detector looks
    from ``camera_pose``. ``robot_pose`` defaults to the camera's position and heading.
    """

    camera_pose: list[list[Finite]]
    detections: list[DetectionIn] | None = Field(default=None, max_length=MAX_DETECTIONS)
    robot_pose: Pose2D | None = None

    @field_validator("camera_pose")
    @classmethod
    def _rigid(cls, value: list[list[float]]) -> list[list[float]]:
        return check_pose_matrix(value)


# --- responses -----------------------------------------------------------------------------
class RobotInfo(_Model):
    max_speed_mps: float
    max_turn_rate_rad_s: float
    observation_time_s: float


class EpisodeLimits(_Model):
    """A simulated session's episode limits (those of ``slim-fg search``)."""

    max_time_s: float
    max_views: int


class SessionInfo(_Model):
    """``POST /sessions`` answer: the session's id and what a robot needs to start."""

    id: str
    scene: str
    target: str
    method: str
    seed: int
    simulated: bool
    placement: int | None
    start_pose: Pose2D
    start_camera_pose: list[list[float]]
    camera_height_m: float
    robot: RobotInfo
    episode: EpisodeLimits | None
    idle_timeout_s: float
    view_url: str
    events_url: str


class DetectionOut(_Model):
    class_name: str
    position: tuple[float, float, float]
    score: float | None = None
    object_id: str | None = None


class ObservationResult(_Model):
    """``POST /sessions/{id}/observations`` answer.

    ``found``: the view ended the search (a target detection the stop rule accepts).
    ``true_positive`` (simulated sessions only): that detection is the true target.
    ``converged``: the target belief has collapsed where repeated views found nothing.
    """

    found: bool
    detection: DetectionOut | None
    true_positive: bool | None
    converged: bool
    observations: int
    views: int
    unobservable_mass: float
    detections: list[DetectionOut]
    ignored_classes: list[str]


class ViewPose(_Model):
    """A view pose: base x [m], y [m], yaw [rad] and the head tilt [rad] (positive down)."""

    x: float
    y: float
    yaw: float
    tilt: float


class NextView(_Model):
    """``GET /sessions/{id}/next_view`` answer.

    ``utility`` is the chosen pose's U_DS / U_HS (None for the fallbacks), ``visible_mass`` the
    target belief mass in its region E (None for a blind turn). ``path`` runs from the
    requested position to the pose on the navigation grid; ``travel_time_s`` drives it at the
    robot's top speed and turns on the spot.
    """

    pose: ViewPose
    T_world_camera: list[list[float]]
    utility: float | None
    visible_mass: float | None
    source: Literal["planner", "coverage", "turn"]
    path: list[tuple[float, float]]
    path_length_m: float
    travel_time_s: float
    planning_time_s: float


class ObjectBelief(_Model):
    """One object's particles: positions (M, 3) [m], linear weights (M,) summing to 1."""

    name: str
    class_name: str
    role: Literal["target", "landmark"]
    positions: list[tuple[float, float, float]]
    weights: list[float]
    n_particles: int
    mean: tuple[float, float, float]
    spread_m: float
    #: The target's particles at or below this height [m] rest on the floor: the resting
    #: lattice's floor points (free floor no view has covered keeps its share); the others on
    #: furniture tops. None for a landmark.
    floor_z: float | None = None


class GMMOut(_Model):
    """A mixture the last planning step fitted (means (K, 3) [m], covariances (K, 3, 3) [m^2])."""

    object: str
    weights: list[float]
    means: list[tuple[float, float, float]]
    covariances: list[list[list[float]]]


class RelationOut(_Model):
    """B(R_target,j): the relation marginals between the target and landmark or room j."""

    object: str
    class_name: str
    kind: Literal["landmark", "room"]
    probabilities: dict[str, float]
    cooccurrence: float


class ViewRecord(_Model):
    index: int
    robot_pose: Pose2D
    camera_pose: list[list[float]]
    detections: list[DetectionOut]
    found: bool


class Belief(_Model):
    """``GET /sessions/{id}/belief`` answer: what the search believes now."""

    target: str
    version: int
    observations: int
    views: int
    found: bool
    objects: list[ObjectBelief]
    gmms: list[GMMOut]
    relations: list[RelationOut]
    history: list[ViewRecord]
    planned: NextView | None
    trajectory: list[tuple[float, float, float]]


class MapRoom(_Model):
    id: str
    class_name: str
    polygon: list[tuple[float, float]]


class MapBox(_Model):
    id: str
    kind: str
    class_name: str | None
    footprint: list[tuple[float, float]]
    height_m: float


class MapOut(_Model):
    """``GET /sessions/{id}/map``: what the page draws under the belief."""

    name: str
    bounds_min: tuple[float, float, float]
    bounds_max: tuple[float, float, float]
    rooms: list[MapRoom]
    obstacles: list[MapBox]
    landmarks: list[MapBox]
    start_pose: Pose2D
    hfov_rad: float
    simulated_target: DetectionOut | None


class Health(_Model):
    status: Literal["ok"]
    version: str
    sessions: int
    simulate: str | None


class ErrorDetail(_Model):
    field: str
    message: str


class ErrorOut(_Model):
    """Every error answer: ``detail`` a one-line message, ``field`` the input it is about."""

    detail: str
    field: str | None = None
    errors: list[ErrorDetail] = Field(default_factory=list)


def finite_or_none(value: float) -> float | None:
    """``value`` if finite, else None (JSON has no NaN)."""
    return float(value) if math.isfinite(value) else None
