"""``POST /sessions`` bodies -> sessions: the map, the target, the method and the agent.

Four map sources (:class:`~slim_fg.service.models.SessionCreate`): a scene name (bundled or
``--data-dir``), an uploaded scene document, an uploaded ROS occupancy map with rooms and
landmarks, or the server's simulated scene. Every problem with the input raises
:class:`~slim_fg.service.config.ServiceInputError` naming the request field.
"""

from __future__ import annotations

import base64
import binascii
import io
import tempfile
import threading
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from slim_fg.errors import SlimError
from slim_fg.scene.model import Box, Room, Scene, SceneObject
from slim_fg.search.world import SearchWorld, WorldConfig
from slim_fg.service.config import ServiceConfig, ServiceInputError
from slim_fg.service.models import OccupancyMapIn, SessionCreate
from slim_fg.service.sessions import Session

#: Tallest uploaded scene [m] (the voxel map's height).
MAX_SCENE_HEIGHT_M = 10.0
#: Image formats an uploaded occupancy map may use (PIL names), and their file suffixes.
MAP_IMAGE_FORMATS = {"PNG": ".png", "PPM": ".pgm"}

# Map building and agent set-up touch the shared world's caches (observability masks, the
# ray caster's first commit): one session is built at a time.
_build_lock = threading.Lock()


def build_session(session_id: str, request: SessionCreate, config: ServiceConfig) -> Session:
    """A new session for ``request``.

    Raises
    ------
    ServiceInputError
        If a name does not resolve, the target, method or KB is unknown, an upload is malformed
        or too large, or the scene is not a valid one (the message names the field).
    """
    from slim_fg.search.methods import get_method

    try:
        method = get_method(request.method)
    except SlimError as exc:
        raise ServiceInputError("method", str(exc)) from None
    kb_path = config.resolve_kb(request.kb) if request.kb is not None else None
    with _build_lock:
        if request.simulate:
            return _simulated_session(session_id, request, config, method.name, kb_path)
        if request.scene is not None:
            path = config.resolve_scene(request.scene)
            scene, world = _load(path, "scene")
            label = request.scene
        elif request.scene_document is not None:
            scene = _scene_from_document(request.scene_document, config)
            world = SearchWorld(scene)
            label = scene.name
        else:
            assert request.occupancy_map is not None  # the model's validator: exactly one source
            scene = _scene_from_occupancy(request.occupancy_map, config)
            world = SearchWorld(scene)
            label = scene.name
        agent = _agent(world, request, method.name, kb_path)
    return Session(
        id=session_id, scene=scene, world=world, agent=agent, label=label,
        method=method.name, seed=request.seed,
    )


def _simulated_session(
    session_id: str,
    request: SessionCreate,
    config: ServiceConfig,
    method: str,
    kb_path: Path | None,
) -> Session:
    from slim_fg.search.episode import (
        EpisodeConfig,
        instance_marginals,
        prepare_search,
        resolve_target,
    )
    from slim_fg.search.methods import get_method

    if config.simulate is None:
        raise ServiceInputError(
            "simulate", "this server runs no simulation (start it with --simulate SCENE)"
        )
    scene, world = _load(config.simulate, "simulate")
    try:
        target = resolve_target(scene, request.target)
    except SlimError as exc:
        raise ServiceInputError("target", str(exc)) from None
    if request.placement >= len(target.placements):
        raise ServiceInputError(
            "placement",
            f"{target.class_name!r} has {len(target.placements)} placement(s) in "
            f"{scene.name} (0..{len(target.placements) - 1}), got {request.placement}",
        )
    spec = get_method(method)
    episode = EpisodeConfig()
    try:
        marginals = (
            instance_marginals(scene, target, kb_path, relation_model=episode.relation_model)
            if spec.use_context else None
        )
    except SlimError as exc:
        raise ServiceInputError("kb", str(exc)) from None
    trial = prepare_search(
        scene, world, target.class_name, spec, marginals,
        seed=request.seed, placement=request.placement, config=episode,
    )
    return Session(
        id=session_id, scene=trial.scene, world=world, agent=trial.agent,
        label=scene.name, method=spec.name, seed=request.seed, trial=trial, episode=episode,
    )


def _load(path: Path, field: str) -> tuple[Scene, SearchWorld]:
    from slim_fg.search.trial import load_world

    try:
        return load_world(path)
    except (SlimError, FileNotFoundError) as exc:
        raise ServiceInputError(field, str(exc)) from None


def _agent(world: SearchWorld, request: SessionCreate, method: str, kb_path: Path | None) -> Any:
    from slim_fg.errors import KnowledgeBaseError
    from slim_fg.search.agent import SearchAgent
    from slim_fg.vocabulary import load_vocabulary

    try:
        load_vocabulary().get(request.target)
    except SlimError as exc:
        raise ServiceInputError("target", str(exc)) from None
    try:
        return SearchAgent.create(
            world, request.target, method=method,
            kb=str(kb_path) if kb_path is not None else None, seed=request.seed,
        )
    except KnowledgeBaseError as exc:
        raise ServiceInputError("kb", str(exc)) from None
    except SlimError as exc:
        raise ServiceInputError("scene", str(exc)) from None


def check_extent(scene: Scene, config: ServiceConfig, field: str) -> None:
    """Refuse an uploaded scene whose floor has more navigation cells than the pixel limit."""
    size = np.asarray(scene.bounds_max) - np.asarray(scene.bounds_min)
    step = WorldConfig().navigation_resolution_m
    cells = float(np.ceil(size[0] / step) * np.ceil(size[1] / step))
    if cells > config.max_map_pixels:
        raise ServiceInputError(
            field,
            f"the map covers {size[0]:.1f} x {size[1]:.1f} m = {cells:.0f} cells of {step} m, "
            f"more than the limit of {config.max_map_pixels}",
        )
    if size[2] > MAX_SCENE_HEIGHT_M:
        raise ServiceInputError(
            field, f"the map is {size[2]:.1f} m tall, more than {MAX_SCENE_HEIGHT_M} m"
        )


def _scene_from_document(document: dict[str, Any], config: ServiceConfig) -> Scene:
    from slim_fg.scene.scene_file import scene_from_dict

    try:
        scene = scene_from_dict(document, "scene_document")
    except (SlimError, ValueError, TypeError) as exc:
        raise ServiceInputError("scene_document", str(exc).removeprefix("scene_document: ")) from None
    check_extent(scene, config, "scene_document")
    return scene


def _decode_image(upload: OccupancyMapIn, config: ServiceConfig) -> tuple[bytes, str]:
    from PIL import Image, UnidentifiedImageError

    field = "occupancy_map.image_base64"
    try:
        data = base64.b64decode(upload.image_base64, validate=True)
    except (binascii.Error, ValueError):
        raise ServiceInputError(field, "not valid base64") from None
    try:
        with Image.open(io.BytesIO(data)) as image:  # reads the header only
            width, height = image.size
            fmt = str(image.format)
    except (UnidentifiedImageError, OSError):
        raise ServiceInputError(field, "not a PNG or PGM image") from None
    if fmt not in MAP_IMAGE_FORMATS:
        raise ServiceInputError(field, f"a {fmt} image; send PNG or PGM")
    if width * height > config.max_map_pixels:
        raise ServiceInputError(
            field,
            f"{width} x {height} = {width * height} pixels, more than the limit of "
            f"{config.max_map_pixels}",
        )
    return data, MAP_IMAGE_FORMATS[fmt]


def _scene_from_occupancy(upload: OccupancyMapIn, config: ServiceConfig) -> Scene:
    from slim_fg.scene.occupancy import scene_from_occupancy_map
    from slim_fg.vocabulary import load_vocabulary

    image, suffix = _decode_image(upload, config)
    vocab = load_vocabulary()
    try:
        rooms = [
            Room(r.id, vocab.canonical(r.class_name), np.asarray(r.polygon, dtype=np.float64))
            for r in upload.rooms
        ]
    except (SlimError, ValueError) as exc:
        raise ServiceInputError("occupancy_map.rooms", str(exc)) from None
    try:
        landmarks = [
            SceneObject(
                lm.id, vocab.canonical(lm.class_name),
                Box(center=np.asarray(lm.center, dtype=np.float64),
                    size=np.asarray(lm.size, dtype=np.float64), yaw=lm.yaw),
            )
            for lm in upload.landmarks
        ]
    except (SlimError, ValueError) as exc:
        raise ServiceInputError("occupancy_map.landmarks", str(exc)) from None
    start = upload.start_pose
    with tempfile.TemporaryDirectory(prefix="slim-fg-map-") as folder:
        image_path = Path(folder) / f"map{suffix}"
        image_path.write_bytes(image)
        meta = {
            "image": image_path.name,
            "resolution": upload.resolution,
            "origin": list(upload.origin),
            "negate": int(upload.negate),
            "occupied_thresh": upload.occupied_thresh,
            "free_thresh": upload.free_thresh,
        }
        yaml_path = Path(folder) / "map.yaml"
        yaml_path.write_text(yaml.safe_dump(meta), encoding="utf-8")
        try:
            scene = scene_from_occupancy_map(
                yaml_path, rooms, landmarks, name="uploaded_map",
                start_pose=(start.x, start.y, start.yaw) if start is not None else None,
            )
        except (SlimError, ValueError) as exc:
            message = str(exc).replace(str(yaml_path), "map")
            raise ServiceInputError("occupancy_map", message) from None
    check_extent(scene, config, "occupancy_map")
    return scene
