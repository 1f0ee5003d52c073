"""Search sessions: one agent per session, its requests serialised, idle ones expired.

A :class:`Session` owns a :class:`~slim_fg.search.agent.SearchAgent` (and, when simulated, the
trial's detector and its generator) and answers the service's three calls on it: observe,
plan the next view, report the belief. Every call holds the session's lock, so one session's
requests run one at a time in arrival order while other sessions run beside it.

A simulated session is built by :func:`slim_fg.search.episode.prepare_search` and plans with
:func:`slim_fg.search.episode.plan_move`, the set-up and planning step of ``slim-fg search``:
driven in the same order (observe, plan, observe, ...), it draws the same numbers and ends the
same way.

:class:`SessionStore` keeps sessions by an unguessable id (128 random bits), deletes those idle
longer than the timeout (on every access and from a periodic sweep) and tells the live page
(server-sent events) after every change.
"""

from __future__ import annotations

import asyncio
import logging
import math
import secrets
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from slim_fg.observation import Detection
from slim_fg.scene.model import Scene
from slim_fg.scene.navigation import path_length_m, travel_time_s
from slim_fg.search.agent import SearchAgent, check_inside_map
from slim_fg.search.episode import EpisodeConfig, PlannedMove, SearchTrial, plan_move
from slim_fg.search.world import SearchWorld
from slim_fg.service import convert
from slim_fg.service.models import (
    Belief,
    DetectionIn,
    DetectionOut,
    NextView,
    ObservationIn,
    ObservationResult,
    Pose2D,
    ViewRecord,
    finite_or_none,
)
from slim_fg.sim.detector import camera_pose

logger = logging.getLogger(__name__)

#: A robot pose within this distance [m] of the last planned goal has driven the planned path.
ON_PLANNED_GOAL_M = 0.05

#: A detection may lie this far outside the map's bounds [m] (noise of an object at a wall).
DETECTION_MARGIN_M = 1.0
#: A target particle within this height [m] above its centre's height on the floor rests on the
#: floor (the resting lattice puts floor points 5 cm up; the lowest furniture top is higher).
FLOOR_MARGIN_M = 0.06


@dataclass
class _Subscriber:
    loop: asyncio.AbstractEventLoop
    queue: asyncio.Queue[int | None]


@dataclass
class Session:
    """One search: the agent, its map, and what the page shows.

    Attributes
    ----------
    id : the session's id.
    scene : the scene the agent searches (a simulated session's trial scene).
    world : the agent's map.
    agent : the searching agent.
    label : the scene's name as the client gave it.
    method, seed : as created.
    trial : the simulated trial (detector and its generator), None for a real robot.
    episode : a simulated session's episode limits (those of ``slim-fg search``).
    started : when it was created (wall clock, epoch seconds; the index page shows it).
    """

    id: str
    scene: Scene
    world: SearchWorld
    agent: SearchAgent
    label: str
    method: str
    seed: int
    trial: SearchTrial | None = None
    episode: EpisodeConfig | None = None
    lock: threading.Lock = field(default_factory=threading.Lock)
    last_used: float = 0.0
    started: float = field(default_factory=time.time)
    version: int = 0
    history: list[ViewRecord] = field(default_factory=list)
    trajectory: list[tuple[float, float, float]] = field(default_factory=list)
    planned: NextView | None = None
    found: bool = False
    _last_move: PlannedMove | None = None
    _last_camera: NDArray[np.float64] | None = None
    _subscribers: list[_Subscriber] = field(default_factory=list)
    _subscribers_lock: threading.Lock = field(default_factory=threading.Lock)

    # --- what a robot needs to start ---------------------------------------------------------
    @property
    def start_pose(self) -> NDArray[np.float64]:
        return np.asarray(self.scene.start_pose, dtype=np.float64)

    @property
    def camera_height_m(self) -> float:
        return float(self.scene.sensor.camera_height_m)

    def start_camera_pose(self) -> NDArray[np.float64]:
        """The level camera over the start pose (the first look of ``slim-fg search``)."""
        x, y, yaw = (float(v) for v in self.start_pose)
        return camera_pose(x, y, yaw, self.camera_height_m)

    # --- the three calls ---------------------------------------------------------------------
    def observe(self, request: ObservationIn) -> ObservationResult:
        """Update the belief with one view (caller holds :attr:`lock`)."""
        from slim_fg.service.config import ServiceInputError

        T = convert.matrix(request.camera_pose)
        self._check_inside(request)
        ignored: list[str] = []
        if request.detections is None:
            if self.trial is None:
                raise ServiceInputError(
                    "detections", "required: this session has no simulated detector"
                )
            observation = self.trial.detector.observe(T, rng=self.trial.rng_sensor)
            scores: list[float | None] = [None] * len(observation.detections)
        else:
            detections, scores, ignored = _detections(request.detections)
            observation = self.world.observation(T, detections)
        confirmed = self.agent.observe(observation)
        unobservable = self.agent.unobservable_mass()
        robot = (
            request.robot_pose
            if request.robot_pose is not None
            else convert.base_pose_of_camera(T)
        )
        self._extend_trajectory(robot)
        self._last_camera = T
        out = [convert.detection_out(d, s) for d, s in zip(observation.detections, scores)]
        found_out = convert.detection_out(confirmed) if confirmed is not None else None
        true_positive = None
        if confirmed is not None and self.trial is not None:
            true_positive = confirmed.object_id is not None and (
                self.trial.scene.object(confirmed.object_id).class_name
                == self.trial.target.class_name
            )
        self.found = self.found or confirmed is not None
        self.history.append(
            ViewRecord(
                index=len(self.history), robot_pose=robot, camera_pose=request.camera_pose,
                detections=out, found=confirmed is not None,
            )
        )
        self._changed()
        return ObservationResult(
            found=confirmed is not None,
            detection=found_out,
            true_positive=true_positive,
            converged=self.agent.converged,
            observations=len(self.history),
            views=max(len(self.history) - 1, 0),
            unobservable_mass=float(unobservable),
            detections=out,
            ignored_classes=ignored,
        )

    def _check_inside(self, request: ObservationIn) -> None:
        """ServiceInputError naming the field unless the camera and the robot lie inside the
        map's bounds (the agent's rule for a robot position) and every detection within
        :data:`DETECTION_MARGIN_M` of them (a real detector's centre of an object at a wall may
        fall just outside the map; one metres away describes nothing the search can use)."""
        from slim_fg.errors import SearchError
        from slim_fg.service.config import ServiceInputError

        scene = self.world.scene
        points: list[tuple[str, list[float], str, float]] = [
            ("camera_pose", [request.camera_pose[i][3] for i in range(3)], "camera position", 0.0),
        ]
        if request.robot_pose is not None:
            points.append(("robot_pose", [request.robot_pose.x, request.robot_pose.y], "robot position", 0.0))
        for i, detection in enumerate(request.detections or []):
            points.append((f"detections[{i}].position", list(detection.position), "detection",
                           DETECTION_MARGIN_M))
        for field_name, point, what, margin in points:
            try:
                check_inside_map(scene, np.asarray(point, dtype=np.float64), what, margin)
            except SearchError as exc:
                raise ServiceInputError(field_name, str(exc)) from None
        try:  # and not in a wall (the rule of SearchWorld.observation, simulated sessions too)
            self.world.check_camera_position(convert.matrix(request.camera_pose))
        except SearchError as exc:
            raise ServiceInputError("camera_pose", str(exc)) from None

    def next_view(self, x: float, y: float, yaw: float) -> NextView:
        """Plan the next view from the robot's pose (caller holds :attr:`lock`)."""
        pose = np.array([x, y, yaw], dtype=np.float64)
        T_view = self._last_camera if self._last_camera is not None else self.start_camera_pose()
        move = plan_move(self.agent, self.world, pose, T_view)
        path = move.path
        result = NextView(
            pose=convert.view_pose(move.goal, move.T_world_camera),
            T_world_camera=convert.rows(move.T_world_camera),
            utility=(
                finite_or_none(move.planned.utility) if move.planned.source == "planner" else None
            ),
            visible_mass=finite_or_none(move.planned.expected_mass),
            source=move.planned.source,  # type: ignore[arg-type]
            path=[(float(p[0]), float(p[1])) for p in path],
            path_length_m=path_length_m(path),
            travel_time_s=travel_time_s(path, float(pose[2]), float(move.goal[2]), self.scene.robot),
            planning_time_s=move.planning_time_s,
        )
        self._last_move = move
        self.planned = result
        self._changed()
        return result

    def belief(self, max_particles: int | None) -> Belief:
        """What the search believes now (caller holds :attr:`lock`); reads, draws nothing."""
        agent = self.agent
        floor_z = float(self.scene.bounds_min[2]) + 0.5 * float(agent.target.size_m[2]) + FLOOR_MARGIN_M
        objects = [convert.object_belief(agent.target_belief, "target", max_particles, floor_z)]
        objects += [
            convert.object_belief(agent.beliefs[lm.name], "landmark", max_particles)
            for lm in agent.landmarks
        ]
        relations = []
        if agent.marginals is not None:
            target = agent.target.name
            relations += [
                convert.relation_out(lm.name, lm.class_name, "landmark",
                                     agent.marginals.belief(target, lm.name))
                for lm in agent.landmarks
            ]
            relations += [
                convert.relation_out(r.name, r.class_name, "room", agent.marginals.belief(target, r.name))
                for r in self.world.rooms
            ]
        return Belief(
            target=agent.target.class_name,
            version=self.version,
            observations=len(self.history),
            views=max(len(self.history) - 1, 0),
            found=self.found,
            objects=objects,
            gmms=[convert.gmm_out(name, g) for name, g in agent.last_gmms.items()],
            relations=relations,
            history=list(self.history),
            planned=self.planned,
            trajectory=list(self.trajectory),
        )

    def simulated_target(self) -> Detection | None:
        """Where a simulated session's target truly is (for the page), None for a real robot."""
        if self.trial is None:
            return None
        target = self.trial.target
        return Detection(target.class_name, target.box.center, object_id=target.id)

    # --- path so far -------------------------------------------------------------------------
    def _extend_trajectory(self, robot: Pose2D) -> None:
        here = (robot.x, robot.y, robot.yaw)
        move = self._last_move
        if (
            move is not None
            and self.trajectory
            and math.hypot(robot.x - move.goal[0], robot.y - move.goal[1]) <= ON_PLANNED_GOAL_M
        ):
            self.trajectory += [(float(p[0]), float(p[1]), robot.yaw) for p in move.path[1:-1]]
        self.trajectory.append(here)
        self._last_move = None

    # --- live page ---------------------------------------------------------------------------
    def subscribe(self, loop: asyncio.AbstractEventLoop) -> asyncio.Queue[int | None]:
        queue: asyncio.Queue[int | None] = asyncio.Queue()
        with self._subscribers_lock:
            self._subscribers.append(_Subscriber(loop, queue))
        queue.put_nowait(self.version)
        return queue

    def unsubscribe(self, queue: asyncio.Queue[int | None]) -> None:
        with self._subscribers_lock:
            self._subscribers = [s for s in self._subscribers if s.queue is not queue]

    def _publish(self, message: int | None) -> None:
        with self._subscribers_lock:
            subscribers = list(self._subscribers)
        for sub in subscribers:
            try:
                sub.loop.call_soon_threadsafe(sub.queue.put_nowait, message)
            except RuntimeError:  # the loop has closed: the page is gone
                self.unsubscribe(sub.queue)

    def _changed(self) -> None:
        self.version += 1
        self._publish(self.version)

    def close(self) -> None:
        """Tell every open page that the session is gone."""
        self._publish(None)


def _detections(
    items: list[DetectionIn],
) -> tuple[list[Detection], list[float | None], list[str]]:
    """The robot's detections as slim-fg's; classes outside the vocabulary are ignored."""
    from slim_fg.errors import VocabularyError
    from slim_fg.vocabulary import load_vocabulary

    vocab = load_vocabulary()
    detections: list[Detection] = []
    scores: list[float | None] = []
    ignored: list[str] = []
    for item in items:
        try:
            name = vocab.canonical(item.class_name)
        except VocabularyError:
            ignored.append(item.class_name)
            continue
        detections.append(Detection(name, np.asarray(item.position, dtype=np.float64)))
        scores.append(item.score)
    return detections, scores, sorted(set(ignored))


class SessionNotFound(LookupError):
    """No session has this id (never created, deleted or expired)."""


class TooManySessions(RuntimeError):
    """The store is full."""


class SessionStore:
    """Sessions by id, with an idle timeout.

    Parameters
    ----------
    idle_timeout_s : a session not used for this long is deleted [s].
    max_sessions : at most this many at once.
    clock : monotonic time [s] (tests pass a fake one).
    """

    def __init__(
        self,
        idle_timeout_s: float,
        max_sessions: int,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.idle_timeout_s = float(idle_timeout_s)
        self.max_sessions = int(max_sessions)
        self.clock = clock
        self._sessions: dict[str, Session] = {}
        self._reserved = 0
        self._lock = threading.Lock()

    def __len__(self) -> int:
        with self._lock:
            return len(self._sessions)

    def reserve(self) -> None:
        """Hold a place for a session being built (raises :class:`TooManySessions`)."""
        self.sweep()
        with self._lock:
            if len(self._sessions) + self._reserved >= self.max_sessions:
                raise TooManySessions(
                    f"{self.max_sessions} sessions are open; delete one or wait for one to expire"
                )
            self._reserved += 1

    def release(self) -> None:
        with self._lock:
            self._reserved -= 1

    def add(self, make: Callable[[str], Session]) -> Session:
        """Register the session ``make(id)`` builds, under a fresh random id (after reserve)."""
        session_id = secrets.token_urlsafe(16)
        session = make(session_id)
        session.last_used = self.clock()
        with self._lock:
            self._sessions[session_id] = session
            self._reserved -= 1
        logger.info("session %s: %s, target %s", session_id, session.label, session.agent.target.class_name)
        return session

    def get(self, session_id: str) -> Session:
        """The session (its idle clock restarts), or :class:`SessionNotFound`."""
        now = self.clock()
        with self._lock:
            session = self._sessions.get(session_id)
            if session is not None and now - session.last_used > self.idle_timeout_s:
                del self._sessions[session_id]
                expired, session = session, None
            else:
                expired = None
            if session is not None:
                session.last_used = now
        if expired is not None:
            expired.close()
        if session is None:
            raise SessionNotFound(session_id)
        return session

    def sessions(self) -> list[Session]:
        """The open sessions, oldest first (idle ones deleted first; nobody's clock restarts)."""
        self.sweep()
        with self._lock:
            return list(self._sessions.values())

    def touch(self, session: Session) -> None:
        session.last_used = self.clock()

    def delete(self, session_id: str) -> None:
        with self._lock:
            session = self._sessions.pop(session_id, None)
        if session is None:
            raise SessionNotFound(session_id)
        session.close()

    def sweep(self) -> int:
        """Delete every idle session; return how many."""
        now = self.clock()
        with self._lock:
            old = [s for s in self._sessions.values() if now - s.last_used > self.idle_timeout_s]
            for s in old:
                del self._sessions[s.id]
        for s in old:
            logger.info("session %s expired", s.id)
            s.close()
        return len(old)

    def clear(self) -> None:
        with self._lock:
            sessions = list(self._sessions.values())
            self._sessions.clear()
        for s in sessions:
            s.close()


__all__ = ["DetectionOut", "Session", "SessionNotFound", "SessionStore", "TooManySessions"]
