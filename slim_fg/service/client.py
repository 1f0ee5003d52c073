"""The Python client of ``slim-fg serve`` (httpx), and the loops a robot runs with it.

:class:`Client` wraps the HTTP calls one to one and returns the wire models. On top of it:

* :class:`SearchController`: what a robot's node does per view (observe, then ask for the next
  goal), with the pose conversions a ROS node needs (:func:`pose_matrix`,
  :func:`yaw_quaternion`); ``examples/ros2_node.py`` only converts messages around it.
* :func:`drive_simulated_episode`: a whole simulated episode over HTTP, the loop of
  :func:`slim_fg.search.episode.run_search` (same order of calls, same time accounting and
  stopping rules), so its result equals ``slim-fg search`` with the same seed.

Light on purpose: httpx and pydantic, no numpy, so a robot's process imports it cheaply.
"""

from __future__ import annotations

import base64
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx

from slim_fg.service.models import (
    Belief,
    DetectionIn,
    Health,
    MapOut,
    NextView,
    ObservationIn,
    ObservationResult,
    OccupancyMapIn,
    Pose2D,
    SessionCreate,
    SessionInfo,
)

#: Where ``slim-fg serve`` listens by default.
DEFAULT_URL = "http://127.0.0.1:8765"

Matrix = list[list[float]]


class ServiceError(Exception):
    """An error answer of the service: HTTP status, message and the field it names."""

    def __init__(self, status_code: int, detail: str, field: str | None = None) -> None:
        super().__init__(f"{status_code}: {detail}")
        self.status_code = status_code
        self.detail = detail
        self.field = field


class Client:
    """Calls of the search service.

    Parameters
    ----------
    url : the service's base URL.
    token : the service's token, if it has one (sent as ``Authorization: Bearer``).
    timeout_s : per-request timeout [s] (a first session builds its map: allow time).
    http : an ``httpx.Client`` to use instead (e.g. FastAPI's ``TestClient``); ``url`` is
        then ignored.
    """

    def __init__(
        self,
        url: str = DEFAULT_URL,
        *,
        token: str | None = None,
        timeout_s: float = 120.0,
        http: httpx.Client | None = None,
    ) -> None:
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        self.token = token
        self._own = http is None
        self.http = http if http is not None else httpx.Client(base_url=url, timeout=timeout_s)
        self.http.headers.update(headers)
        self.url = str(self.http.base_url).rstrip("/")

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self._own:
            self.http.close()

    def _call(self, method: str, path: str, **kwargs: Any) -> Any:
        response = self.http.request(method, path, **kwargs)
        if response.status_code >= 400:
            try:
                body = response.json()
                detail, field_name = str(body.get("detail")), body.get("field")
            except ValueError:
                detail, field_name = response.text[:200], None
            raise ServiceError(response.status_code, detail, field_name)
        return response.json() if response.status_code != 204 else None

    # --- the calls ---------------------------------------------------------------------------
    def health(self) -> Health:
        return Health.model_validate(self._call("GET", "/health"))

    def create_session(
        self,
        target: str,
        *,
        scene: str | None = None,
        scene_document: Mapping[str, Any] | None = None,
        occupancy_map: OccupancyMapIn | None = None,
        simulate: bool = False,
        method: str = "ihs-unknown",
        seed: int = 0,
        placement: int = 0,
        kb: str | None = None,
    ) -> SessionInfo:
        """Start a search (give one of ``scene``, ``scene_document``, ``occupancy_map``,
        ``simulate=True``)."""
        request = SessionCreate(
            target=target, scene=scene,
            scene_document=dict(scene_document) if scene_document is not None else None,
            occupancy_map=occupancy_map, simulate=simulate, method=method, seed=seed,
            placement=placement, kb=kb,
        )
        body = request.model_dump(mode="json", exclude_none=True)
        return SessionInfo.model_validate(self._call("POST", "/sessions", json=body))

    def observe(
        self,
        session_id: str,
        camera_pose: Matrix,
        detections: Sequence[DetectionIn | Mapping[str, Any]] | None = None,
        robot_pose: Pose2D | None = None,
    ) -> ObservationResult:
        """Post one view: ``camera_pose`` (4x4 rows, world from camera) and the detections
        (None on a simulated session: its detector looks)."""
        request = ObservationIn(
            camera_pose=camera_pose,
            detections=(
                [d if isinstance(d, DetectionIn) else DetectionIn.model_validate(d) for d in detections]
                if detections is not None
                else None
            ),
            robot_pose=robot_pose,
        )
        body = request.model_dump(mode="json", exclude_none=True)
        return ObservationResult.model_validate(
            self._call("POST", f"/sessions/{session_id}/observations", json=body)
        )

    def next_view(self, session_id: str, x: float, y: float, yaw: float = 0.0) -> NextView:
        """The next view pose from the robot's pose (x [m], y [m], yaw [rad])."""
        params = {"x": repr(float(x)), "y": repr(float(y)), "yaw": repr(float(yaw))}
        return NextView.model_validate(
            self._call("GET", f"/sessions/{session_id}/next_view", params=params)
        )

    def belief(self, session_id: str, max_particles: int | None = None) -> Belief:
        params = {"max_particles": max_particles} if max_particles is not None else None
        return Belief.model_validate(self._call("GET", f"/sessions/{session_id}/belief", params=params))

    def map(self, session_id: str) -> MapOut:
        return MapOut.model_validate(self._call("GET", f"/sessions/{session_id}/map"))

    def delete_session(self, session_id: str) -> None:
        self._call("DELETE", f"/sessions/{session_id}")

    def view_url(self, session_id: str) -> str:
        """The live page of a session (with the token, if any, for the browser)."""
        query = f"?token={self.token}" if self.token else ""
        return f"{self.url}/sessions/{session_id}/view{query}"


# --- ROS-side helpers ------------------------------------------------------------------------
def pose_matrix(position: Sequence[float], quaternion_xyzw: Sequence[float]) -> Matrix:
    """A pose (position [m], unit quaternion x, y, z, w as in geometry_msgs) -> 4x4 rows."""
    x, y, z, w = (float(v) for v in quaternion_xyzw)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not norm > 0.0:
        raise ValueError(f"quaternion must be non-zero, got {list(quaternion_xyzw)}")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    px, py, pz = (float(v) for v in position)
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w), px],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w), py],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y), pz],
        [0.0, 0.0, 0.0, 1.0],
    ]


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """A rotation about +z by ``yaw`` [rad] as a quaternion (x, y, z, w)."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def yaw_of_quaternion(quaternion_xyzw: Sequence[float]) -> float:
    """The heading [rad] of a rotation given as a quaternion (x, y, z, w)."""
    x, y, z, w = (float(v) for v in quaternion_xyzw)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def occupancy_map_upload(
    map_yaml_path: str | Path,
    rooms: Sequence[Mapping[str, Any]] = (),
    landmarks: Sequence[Mapping[str, Any]] = (),
    start_pose: Pose2D | None = None,
) -> OccupancyMapIn:
    """A ROS map_server map (``.yaml`` + its image) as an upload for ``create_session``.

    ``rooms``: ``{"id", "class_name", "polygon"}``; ``landmarks``: ``{"id", "class_name",
    "center", "size", "yaw"}`` (see :class:`~slim_fg.service.models.OccupancyMapIn`).
    """
    import yaml

    path = Path(map_yaml_path)
    meta = yaml.safe_load(path.read_text(encoding="utf-8"))
    if not isinstance(meta, dict) or "image" not in meta:
        raise ValueError(f"{path}: not a map_server yaml (no 'image')")
    image = (path.parent / str(meta["image"])).read_bytes()
    origin = [float(v) for v in meta.get("origin", [0.0, 0.0, 0.0])][:3]
    return OccupancyMapIn.model_validate(
        {
            "image_base64": base64.b64encode(image).decode("ascii"),
            "resolution": float(meta["resolution"]),
            "origin": [*origin, 0.0, 0.0, 0.0][:3],
            "negate": bool(int(meta.get("negate", 0))),
            "occupied_thresh": float(meta.get("occupied_thresh", 0.65)),
            "free_thresh": float(meta.get("free_thresh", 0.196)),
            "rooms": list(rooms),
            "landmarks": list(landmarks),
            "start_pose": start_pose,
        }
    )


@dataclass
class StepResult:
    """One view's outcome: the observation's answer and, unless found, the next goal."""

    observation: ObservationResult
    goal: NextView | None


class SearchController:
    """A robot's side of one search: post each view, get the next goal.

    Parameters
    ----------
    client : the service client.
    session : the session (from :meth:`Client.create_session`).
    """

    def __init__(self, client: Client, session: SessionInfo) -> None:
        self.client = client
        self.session = session
        self.done = False

    def step(
        self,
        camera_pose: Matrix,
        detections: Sequence[DetectionIn | Mapping[str, Any]] | None,
        robot_pose: Pose2D,
    ) -> StepResult:
        """Post the view just taken; unless it ends the search, plan the next goal from
        ``robot_pose``."""
        if self.done:
            raise RuntimeError("the search has ended; create a new session")
        result = self.client.observe(self.session.id, camera_pose, detections, robot_pose)
        if result.found or result.converged:
            self.done = True
            return StepResult(result, None)
        goal = self.client.next_view(self.session.id, robot_pose.x, robot_pose.y, robot_pose.yaw)
        return StepResult(result, goal)


# --- a simulated episode over HTTP -----------------------------------------------------------
@dataclass
class DriveResult:
    """A simulated episode driven over HTTP (the fields of ``slim-fg search --json``)."""

    success: bool
    views: int
    search_time_s: float
    path_length_m: float
    termination: str
    found_object: str | None
    trajectory: list[list[float]] = field(default_factory=list)
    view_poses: list[list[float]] = field(default_factory=list)
    view_mass: list[float | None] = field(default_factory=list)


def drive_simulated_episode(
    client: Client,
    session: SessionInfo,
    *,
    max_time_s: float | None = None,
    max_views: int | None = None,
    on_step: Callable[[str, float], None] | None = None,
) -> DriveResult:
    """Run a simulated session to its end over HTTP, as ``slim-fg search`` runs it in process.

    The loop of :func:`slim_fg.search.episode.run_search`: look from the start pose; after each
    look stop on a detection, on a converged belief, when the time is spent or the views are
    used up; else ask for the next view, stop if there is no time to drive there and look,
    drive (time and path from the answer) and look again.

    Parameters
    ----------
    client, session : a client and a simulated session.
    max_time_s, max_views : limits (default: the session's, those of ``slim-fg search``).
    on_step : called with ``("observations" | "next_view", seconds)`` after every request
        (the load test times them).
    """
    if session.episode is None:
        raise ValueError("drive_simulated_episode needs a simulated session (simulate=True)")
    limit_s = session.episode.max_time_s if max_time_s is None else float(max_time_s)
    limit_views = session.episode.max_views if max_views is None else int(max_views)
    look_s = session.robot.observation_time_s
    start = session.start_pose
    pose = [start.x, start.y, start.yaw]
    T_view = session.start_camera_pose
    trajectory = [list(pose)]
    view_poses: list[list[float]] = []
    view_mass: list[float | None] = []
    elapsed = path_m = 0.0
    views = 0
    termination, found, success = "timeout", None, False
    timed = _timer(on_step)
    while True:
        here = Pose2D(x=pose[0], y=pose[1], yaw=pose[2])
        result = timed("observations", client.observe, session.id, T_view, None, here)
        elapsed += look_s
        if result.found:
            found = result.detection.object_id if result.detection is not None else None
            success = bool(result.true_positive)
            termination = "found" if success else "false-positive"
            break
        if result.converged:
            termination = "converged"
            break
        if elapsed >= limit_s:
            termination = "timeout"
            break
        if views >= limit_views:
            termination = "max-views"
            break
        goal = timed("next_view", client.next_view, session.id, pose[0], pose[1], pose[2])
        if elapsed + goal.travel_time_s + look_s > limit_s:  # no time to look there
            termination = "timeout"
            break
        elapsed += goal.travel_time_s
        path_m += goal.path_length_m
        trajectory += [[p[0], p[1], goal.pose.yaw] for p in goal.path[1:-1]]
        pose = [goal.pose.x, goal.pose.y, goal.pose.yaw]
        T_view = goal.T_world_camera
        trajectory.append(list(pose))
        view_poses.append(list(pose))
        view_mass.append(goal.visible_mass)
        views += 1
    return DriveResult(success, views, elapsed, path_m, termination, found, trajectory,
                       view_poses, view_mass)


def _timer(on_step: Callable[[str, float], None] | None) -> Callable[..., Any]:
    import time

    def timed(name: str, call: Callable[..., Any], *args: Any) -> Any:
        t0 = time.perf_counter()
        out = call(*args)
        if on_step is not None:
            on_step(name, time.perf_counter() - t0)
        return out

    return timed
