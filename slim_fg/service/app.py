"""The HTTP application: :func:`create_app` builds it from a :class:`ServiceConfig`.

Resources (one router each; bodies are the pydantic models of :mod:`slim_fg.service.models`,
the OpenAPI schema is at ``/openapi.json`` and browsable at ``/docs``):

=========================================  ===============================================
``GET /health``                            liveness, version, open sessions
``POST /sessions``                         start a search -> :class:`SessionInfo` (201)
``DELETE /sessions/{id}``                  end it (204)
``POST /sessions/{id}/observations``       one view -> :class:`ObservationResult`
``GET /sessions/{id}/next_view?x=&y=&yaw=`` the next view pose -> :class:`NextView`
``GET /sessions/{id}/belief``              particles, GMMs, relations, views -> :class:`Belief`
``GET /sessions/{id}/map``                 rooms, walls, landmarks -> :class:`MapOut`
``GET /sessions/{id}/events``              server-sent events, one per change
``GET /sessions/{id}/view``                the live page (the session's state embedded)
``GET /``                                  the open sessions, linked to their pages (HTML)
``GET /favicon.ico``                       the icon (SVG)
=========================================  ===============================================

Error answers are JSON :class:`~slim_fg.service.models.ErrorOut`: 401 (token), 404 (no such
session: never created, deleted or expired), 413 (body too large), 422 (bad input; ``field``
names it), 503 (too many sessions), 500 (a bug: logged on the server, no traceback sent).
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
from collections.abc import AsyncIterator, Callable
from typing import Annotated, Any, TypeVar
from urllib.parse import quote

from fastapi import APIRouter, FastAPI, Query, Request, Response
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse, StreamingResponse
from fastapi.staticfiles import StaticFiles

from slim_fg import __version__
from slim_fg.errors import SlimError
from slim_fg.service import pages
from slim_fg.service.config import ServiceConfig, ServiceInputError
from slim_fg.service.models import (
    Belief,
    EpisodeLimits,
    ErrorOut,
    Health,
    MapOut,
    NextView,
    ObservationIn,
    ObservationResult,
    Pose2D,
    RobotInfo,
    SessionCreate,
    SessionInfo,
)
from slim_fg.service.security import GuardMiddleware
from slim_fg.service.sessions import Session, SessionNotFound, SessionStore, TooManySessions

logger = logging.getLogger(__name__)

T = TypeVar("T")

#: Seconds between keep-alive comments on an idle event stream.
KEEPALIVE_S = 15.0
#: Most particles per object ``GET /belief`` returns unless asked for fewer.
MAX_PARTICLES = 5000

_ERRORS: dict[int | str, dict[str, Any]] = {
    code: {"model": ErrorOut} for code in (401, 404, 413, 422, 503)
}


def _field(loc: tuple[Any, ...]) -> str:
    """``("body", "detections", 0, "position")`` -> ``"detections[0].position"``."""
    parts = [p for p in loc if p not in ("body", "query", "path")]
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        elif str(p).startswith(("function-", "tuple[", "list[")):
            continue  # pydantic's names of union / tuple branches
        else:
            out += ("." if out else "") + str(p)
    return out or "body"


def _error(status: int, detail: str, field: str | None = None, errors: list[Any] | None = None) -> JSONResponse:
    return JSONResponse(
        ErrorOut(detail=detail, field=field, errors=errors or []).model_dump(), status_code=status
    )


def _session_info(session: Session, store: SessionStore) -> SessionInfo:
    from slim_fg.service import convert

    start = session.start_pose
    robot = session.scene.robot
    return SessionInfo(
        id=session.id,
        scene=session.label,
        target=session.agent.target.class_name,
        method=session.method,
        seed=session.seed,
        simulated=session.trial is not None,
        placement=session.trial.placement if session.trial is not None else None,
        start_pose=Pose2D(x=float(start[0]), y=float(start[1]), yaw=float(start[2])),
        start_camera_pose=convert.rows(session.start_camera_pose()),
        camera_height_m=session.camera_height_m,
        robot=RobotInfo(
            max_speed_mps=float(robot.max_speed_mps),
            max_turn_rate_rad_s=float(robot.max_turn_rate_radps),
            observation_time_s=float(robot.observation_time_s),
        ),
        episode=(
            EpisodeLimits(max_time_s=session.episode.max_time_s, max_views=session.episode.max_views)
            if session.episode is not None
            else None
        ),
        idle_timeout_s=store.idle_timeout_s,
        view_url=f"/sessions/{session.id}/view",
        events_url=f"/sessions/{session.id}/events",
    )


def _locked(store: SessionStore, session_id: str, field: str, call: Callable[[Session], T]) -> T:
    """Run ``call`` on a session under its lock; input the agent refuses answers 422 naming
    ``field``. The idle clock restarts when the call ends too (a long plan is not idleness)."""
    session = store.get(session_id)
    with session.lock:
        try:
            result = call(session)
        except ServiceInputError:
            raise
        except (SlimError, ValueError) as exc:
            raise ServiceInputError(field, str(exc)) from None
    store.touch(session)
    return result


def _sessions_router(config: ServiceConfig, store: SessionStore) -> APIRouter:
    from slim_fg.service.building import build_session

    router = APIRouter(prefix="/sessions", tags=["sessions"], responses=_ERRORS)

    @router.post("", status_code=201, response_model=SessionInfo)
    def create_session(request: SessionCreate) -> SessionInfo:
        """Start a search: a map, a target, a method, a seed (and a KB name)."""
        store.reserve()
        try:
            session = store.add(lambda session_id: build_session(session_id, request, config))
        except BaseException:
            store.release()
            raise
        return _session_info(session, store)

    @router.delete("/{session_id}", status_code=204)
    def delete_session(session_id: str) -> Response:
        """End a search and free its memory."""
        store.delete(session_id)
        return Response(status_code=204)

    @router.post("/{session_id}/observations", response_model=ObservationResult)
    def observe(session_id: str, request: ObservationIn) -> ObservationResult:
        """One view: the camera pose and the detections; returns whether the target is found."""
        return _locked(store, session_id, "camera_pose", lambda s: s.observe(request))

    @router.get("/{session_id}/next_view", response_model=NextView)
    def next_view(
        session_id: str,
        x: Annotated[float, Query(allow_inf_nan=False, description="robot x [m]")],
        y: Annotated[float, Query(allow_inf_nan=False, description="robot y [m]")],
        yaw: Annotated[float, Query(allow_inf_nan=False, description="robot yaw [rad]")] = 0.0,
    ) -> NextView:
        """The next view pose from the robot's pose, its utility and the mass it sees."""
        return _locked(store, session_id, "x", lambda s: s.next_view(x, y, yaw))

    @router.get("/{session_id}/belief", response_model=Belief)
    def belief(
        session_id: str,
        max_particles: Annotated[int, Query(ge=1, le=MAX_PARTICLES)] = MAX_PARTICLES,
    ) -> Belief:
        """Particles of the target and landmarks, GMMs, relation marginals, views so far."""
        session = store.get(session_id)
        with session.lock:
            return session.belief(max_particles)

    @router.get("/{session_id}/map", response_model=MapOut)
    def scene_map(session_id: str) -> MapOut:
        """Bounds, rooms, walls and landmarks of the session's map (what the page draws)."""
        from slim_fg.service import convert

        session = store.get(session_id)
        return convert.map_out(session.scene, session.simulated_target())

    @router.get("/{session_id}/events")
    async def events(session_id: str) -> StreamingResponse:
        """Server-sent events: ``state`` (data ``{"version": n}``) after every change,
        ``closed`` when the session ends."""
        session = store.get(session_id)
        queue = session.subscribe(asyncio.get_running_loop())

        async def stream() -> AsyncIterator[str]:
            try:
                while True:
                    try:
                        message = await asyncio.wait_for(queue.get(), timeout=KEEPALIVE_S)
                    except TimeoutError:
                        yield ": keep-alive\n\n"
                        continue
                    while message is not None and not queue.empty():  # coalesce a burst
                        message = queue.get_nowait()
                    if message is None:
                        yield "event: closed\ndata: {}\n\n"
                        return
                    yield f"event: state\ndata: {json.dumps({'version': message})}\n\n"
            finally:
                session.unsubscribe(queue)

        return StreamingResponse(
            stream(),
            media_type="text/event-stream",
            headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"},
        )

    @router.get("/{session_id}/view", response_class=HTMLResponse, include_in_schema=False)
    def view(session_id: str, request: Request) -> HTMLResponse:
        """The live belief page with the session's map and belief embedded: it draws on load,
        then follows the event stream."""
        from slim_fg.service import convert

        try:
            session = store.get(session_id)
        except SessionNotFound:
            page = pages.missing_session_page(session_id, store.idle_timeout_s, _token_query(request))
            return HTMLResponse(page, status_code=404, headers={"Cache-Control": "no-store"})
        scene_map = convert.map_out(session.scene, session.simulated_target())
        with session.lock:
            belief = session.belief(pages.PAGE_PARTICLES)
        state = {
            "session": session_id,
            "map": scene_map.model_dump(mode="json"),
            "belief": belief.model_dump(mode="json"),
            "max_particles": pages.PAGE_PARTICLES,
        }
        return HTMLResponse(pages.view_page(state), headers={"Cache-Control": "no-store"})

    return router


def _token_query(request: Request) -> str:
    """``?token=...`` when the request carried its token in the query (a browser), for links."""
    token = request.query_params.get("token")
    return f"?token={quote(token, safe='')}" if token else ""


class ServiceApp:
    """The guarded ASGI application, with its FastAPI instance and session store at hand."""

    def __init__(self, api: FastAPI, store: SessionStore, config: ServiceConfig) -> None:
        self.api = api
        self.store = store
        self.config = config
        self._guarded = GuardMiddleware(api, token=config.token, max_body_bytes=config.max_body_bytes)

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        await self._guarded(scope, receive, send)


def create_app(
    config: ServiceConfig | None = None, *, store: SessionStore | None = None
) -> ServiceApp:
    """The service as an ASGI application (FastAPI inside the token / body-size guard).

    Parameters
    ----------
    config : the service's settings (default: loopback, no token, no simulation).
    store : the session store (default: one with the config's timeout and limit).

    Returns
    -------
    The guarded ASGI app (``.api`` the FastAPI instance, ``.store`` the sessions).
    """
    cfg = config if config is not None else ServiceConfig()
    sessions = store if store is not None else SessionStore(cfg.idle_timeout_s, cfg.max_sessions)

    @contextlib.asynccontextmanager
    async def lifespan(_: FastAPI) -> AsyncIterator[None]:
        if cfg.simulate is not None:  # build the simulated map before the first session
            from slim_fg.search.trial import load_world

            await asyncio.to_thread(load_world, cfg.simulate)

        async def sweep() -> None:
            while True:
                await asyncio.sleep(min(30.0, sessions.idle_timeout_s / 4))
                sessions.sweep()

        task = asyncio.create_task(sweep())
        try:
            yield
        finally:
            task.cancel()
            sessions.clear()

    api = FastAPI(
        title="slim-fg search service",
        version=__version__,
        description="Commonsense-informed active object search (Semantic Linking Maps) for a "
        "robot: post views, get the next view pose, watch the belief at /sessions/{id}/view.",
        lifespan=lifespan,
    )

    @api.exception_handler(RequestValidationError)
    async def _invalid(_: Request, exc: RequestValidationError) -> JSONResponse:
        errors = [
            {"field": "body", "message": f"not valid JSON (near character {e['loc'][-1]})"}
            if e.get("type") == "json_invalid"
            else {"field": _field(tuple(e.get("loc", ()))), "message": str(e.get("msg", "invalid"))}
            for e in exc.errors()
        ]
        first = errors[0] if errors else {"field": "body", "message": "invalid"}
        return _error(422, f"{first['field']}: {first['message']}", first["field"], errors)

    @api.exception_handler(ServiceInputError)
    async def _bad_input(_: Request, exc: ServiceInputError) -> JSONResponse:
        return _error(422, str(exc), exc.field, [{"field": exc.field, "message": exc.message}])

    @api.exception_handler(SessionNotFound)
    async def _missing(_: Request, exc: SessionNotFound) -> JSONResponse:
        return _error(404, "no such session (never created, deleted, or expired after "
                      f"{sessions.idle_timeout_s:g} s idle)", "session_id")

    @api.exception_handler(TooManySessions)
    async def _full(_: Request, exc: TooManySessions) -> JSONResponse:
        return _error(503, str(exc))

    @api.exception_handler(Exception)
    async def _bug(request: Request, exc: Exception) -> JSONResponse:
        logger.error("%s %s failed", request.method, request.url.path, exc_info=exc)
        return _error(500, "internal error; the server's log has the details")

    @api.get("/health", response_model=Health, tags=["service"])
    def health() -> Health:
        """Liveness: version, open sessions, the simulated scene if any."""
        return Health(
            status="ok", version=__version__, sessions=len(sessions),
            simulate=str(cfg.simulate.name) if cfg.simulate is not None else None,
        )

    @api.get("/scenes", response_model=list[str], tags=["service"])
    def scenes() -> list[str]:
        """The scene names ``POST /sessions`` accepts (``--data-dir`` ones, then the bundled
        ones); scene files only: a ROS map becomes a scene by ``slim-fg scene import``."""
        return cfg.scene_names()

    @api.get("/", response_class=HTMLResponse, include_in_schema=False)
    def index(request: Request) -> HTMLResponse:
        """The open sessions, each linked to its live page; when none, how to start one."""
        now = sessions.clock()
        rows = [
            {
                "id": s.id, "scene": s.label, "target": s.agent.target.class_name,
                "method": s.method, "seed": s.seed, "simulated": s.trial is not None,
                "observations": len(s.history), "found": s.found, "started": s.started,
                "idle_s": max(now - s.last_used, 0.0),
            }
            for s in sessions.sessions()
        ]
        page = pages.index_page(
            rows, base_url=str(request.base_url), token_query=_token_query(request),
            simulate=str(cfg.simulate.name) if cfg.simulate is not None else None,
            scenes=cfg.scene_names(),
        )
        return HTMLResponse(page, headers={"Cache-Control": "no-store"})

    @api.get("/favicon.ico", include_in_schema=False)
    def favicon() -> Response:
        return Response(
            pages.FAVICON_SVG, media_type="image/svg+xml",
            headers={"Cache-Control": "public, max-age=86400"},
        )

    api.include_router(_sessions_router(cfg, sessions))
    api.mount("/static", StaticFiles(packages=[("slim_fg.service", "static")]), name="static")
    return ServiceApp(api, sessions, cfg)
