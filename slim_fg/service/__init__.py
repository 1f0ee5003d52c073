"""The search service: the SearchAgent behind an HTTP + JSON API, with a live belief page.

``slim-fg serve`` runs :func:`create_app` on uvicorn; robots talk to it with :class:`Client`
(or any HTTP client: the OpenAPI schema is at ``/openapi.json``). docs/service.md describes the
API, its safety rules and the page. Names load lazily: ``from slim_fg.service import Client``
needs httpx and pydantic only, not FastAPI.
"""

from __future__ import annotations

from slim_fg._lazy import lazy_exports

_EXPORTS: dict[str, str] = {
    "Client": "slim_fg.service.client",
    "ServiceError": "slim_fg.service.client",
    "SearchController": "slim_fg.service.client",
    "DriveResult": "slim_fg.service.client",
    "drive_simulated_episode": "slim_fg.service.client",
    "occupancy_map_upload": "slim_fg.service.client",
    "pose_matrix": "slim_fg.service.client",
    "yaw_quaternion": "slim_fg.service.client",
    "ServiceConfig": "slim_fg.service.config",
    "create_app": "slim_fg.service.app",
    "SessionStore": "slim_fg.service.sessions",
}

__all__ = list(_EXPORTS)


__getattr__, __dir__ = lazy_exports("slim_fg.service", _EXPORTS, globals())
