"""Whatever ``slim-fg scene check`` accepts, ``search`` runs.

Each mutant of a bundled scene (duplicate ids of every kind, degenerate rooms, objects touching
walls or outside the map, ...) must either be rejected by ``scene check`` with exit 2 and one
line, or be searched for one view (IHS-Unknown: relation marginals, belief, planner) without an
exception.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from slim_fg.cli.main import main

SCENE = Path(__file__).parent / "data" / "search" / "two_rooms.yaml"

Doc = dict[str, Any]


def _objects(doc: Doc, cls: str) -> list[Doc]:
    return [o for o in doc["objects"] if o["class"] == cls]


def _set(path: str, value: Any) -> Callable[[Doc], None]:
    def mutate(doc: Doc) -> None:
        node: Any = doc
        keys = path.split(".")
        for key in keys[:-1]:
            node = node[int(key)] if key.isdigit() else node[key]
        last = keys[-1]
        node[int(last) if last.isdigit() else last] = value

    return mutate


def _append(key: str, item: Doc) -> Callable[[Doc], None]:
    return lambda doc: doc.setdefault(key, []).append(copy.deepcopy(item))


MUTANTS: dict[str, Callable[[Doc], None]] = {
    "duplicate-room-id": _set("rooms.1.id", "living_room"),
    "duplicate-object-id": _set("objects.1.id", "sofa"),
    "duplicate-target-id": _set("objects.3.id", "table"),
    "landmark-id-is-wall-id": _set("objects.0.id", "wall_south"),
    "duplicate-wall-id": _set("walls.1.id", "wall_south"),
    "room-id-is-object-id": _set("rooms.1.id", "table"),
    "room-id-is-class-name": _set("rooms.1.id", "cup"),
    "same-room-class-twice": _set("rooms.1.class", "living room"),
    "zero-area-room": _set("rooms.1.max", [4.0, 4.0]),
    "inverted-room": _set("rooms.1.max", [3.0, 1.0]),
    "room-outside-map": _set("rooms.1.min", [20.0, 0.0]),
    "room-overlaps-room": _set("rooms.1.min", [0.0, 0.0]),
    "no-rooms": lambda doc: doc.__setitem__("rooms", []),
    "object-touching-wall": _set("objects.0.position", [2.0, 3.45, 0.0]),
    "object-in-wall": _set("objects.1.position", [6.0, 3.9, 0.0]),
    "object-outside-map": _set("objects.1.position", [9.0, 2.0, 0.0]),
    "object-zero-size": _set("objects.0.size", [0.0, 0.9, 0.85]),
    "object-negative-size": _set("objects.0.size", [-2.0, 0.9, 0.85]),
    "object-inside-object": _set("objects.2.position", [6.0, 2.0, 0.0]),
    "placement-outside-map": _set("objects.3.placements.1.position", [9.5, 0.45, 0.9]),
    "placement-floating": _set("objects.3.placements.0.position", [6.1, 2.1, 1.5]),
    "placement-missing-support": _set("objects.3.placements.0.support", "fridge"),
    "placement-in-wall": _set("objects.3.placements.1.position", [3.97, 2.0, 0.0]),
    "no-placements": _set("objects.3.placements", []),
    "start-in-wall": _set("start_pose", {"x": 0.05, "y": 2.0, "yaw": 0.0}),
    "start-outside-map": _set("start_pose", {"x": -3.0, "y": 2.0, "yaw": 0.0}),
    "start-in-sofa": _set("start_pose", {"x": 2.0, "y": 3.35, "yaw": 0.0}),
    "extra-cup-landmark": _append(
        "objects", {"id": "cup_2", "class": "cup", "position": [6.2, 1.9, 0.75],
                    "size": [0.1, 0.1, 0.1], "support": "table"}),
    "landmark-of-unknown-class": _set("objects.1.class", "spaceship"),
    "two-targets-same-class": _append(
        "objects", {"id": "cup_b", "class": "cup", "target": True,
                    "placements": [{"position": [6.2, 1.9, 0.75], "support": "table"}]}),
    "wall-outside-map": _append("walls", {"id": "far", "min": [20.0, 0.0], "max": [21.0, 1.0]}),
    "zero-size-wall": _append("walls", {"id": "flat", "min": [2.0, 1.0], "max": [2.0, 1.0]}),
    "huge-map": _set("bounds", {"min": [0.0, 0.0, 0.0], "max": [100000.0, 100000.0, 2.5]}),
    "wide-map": _set("bounds", {"min": [0.0, 0.0, 0.0], "max": [340.0, 340.0, 2.5]}),
    "flat-map": _set("bounds", {"min": [0.0, 0.0, 0.0], "max": [8.0, 4.0, 0.0]}),
}


def _search_one_view(path: Path) -> None:
    from slim_fg.scene.scene_file import load_scene
    from slim_fg.search.episode import (
        EpisodeConfig,
        instance_marginals,
        load_world,
        resolve_target,
        run_search,
    )

    scene = load_scene(path)
    for target in scene.targets():
        _scene, world = load_world(str(path))
        target = resolve_target(scene, target.class_name)
        marginals = instance_marginals(scene, target)
        for k in range(len(target.placements)):
            run_search(scene, world, target.class_name, "ihs-unknown", marginals, seed=0,
                       placement=k, config=EpisodeConfig(max_views=1))


def _mutant(folder: Path, name: str) -> Path:
    doc = yaml.safe_load(SCENE.read_text())
    MUTANTS[name](doc)
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


@pytest.mark.parametrize("name", sorted(MUTANTS))
def test_check_rejects_or_search_runs(tmp_path, capsys, name):
    path = _mutant(tmp_path, name)
    code = main(["scene", "check", str(path)])
    err = capsys.readouterr().err
    assert code in (0, 2), err
    if code == 2:
        assert err.count("\n") >= 1 and "Traceback" not in err
        return
    _search_one_view(path)  # accepted: must be searchable


def test_duplicate_room_ids_are_rejected(tmp_path, capsys):
    path = _mutant(tmp_path, "duplicate-room-id")
    assert main(["scene", "check", str(path)]) == 2
    assert "duplicate room ids ['living_room']" in capsys.readouterr().err


def test_huge_scene_is_refused_before_allocating(tmp_path, capsys):
    path = _mutant(tmp_path, "huge-map")
    assert main(["scene", "check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "above the limit of 5e+07" in err and "MAX_SCENE_CELLS" in err
    path = _mutant(tmp_path, "wide-map")
    assert main(["scene", "check", str(path)]) == 2
    assert "2.31e+09 voxels of 0.05 m, above the limit of 2e+08" in capsys.readouterr().err
