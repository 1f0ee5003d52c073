"""Structurally broken input: valid JSON / YAML whose fields have the wrong type or size.

Seeded mutations of the bundled files (a field deleted, or replaced by null, a string, a
negative number, 1e308, an empty list or mapping, ...), each run through the CLI in-process. A
mutant may still be a valid file (exit 0); otherwise it must exit 2 with one line on stderr (the
placement report of ``scene check`` may have several), no traceback, and nothing in the output
folder.
"""

from __future__ import annotations

import copy
import json
import random
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from slim_fg.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).parent / "data"

WEIRD: list[Any] = [None, "x", -1, 0, 1e308, -1e-9, [], {}, [1, 2], True, "nan", 10**30]

Argv = Callable[[str, str], list[str]]

SOURCES: dict[str, tuple[Path, Argv]] = {
    "kb": (ROOT / "knowledge/kb/captions.json",
           lambda f, o: ["kb", "show", f, "--pair", "cup", "table"]),
    "kb-marginals": (ROOT / "knowledge/kb/captions.json",
                     lambda f, o: ["kb", "marginals", f, "--entities", "cup,table,kitchen",
                                   "--json", f"{o}/m.json"]),
    "scene": (DATA / "search/two_rooms.yaml", lambda f, o: ["scene", "check", f]),
    "scene-render": (DATA / "search/two_rooms.yaml",
                     lambda f, o: ["scene", "render", f, "--out", f"{o}/s.png", "--dpi", "20"]),
    "virtualhome": (DATA / "virtualhome/tiny_graph.json",
                    lambda f, o: ["scene", "import", f, "--out", f"{o}/s.yaml"]),
    "ros-map": (ROOT / "maps/ros/sample_map.yaml",
                lambda f, o: ["scene", "import", f, "--format", "occupancy",
                              "--out", f"{o}/s.yaml"]),
    "vocabulary": (ROOT / "knowledge/vocabulary.yaml",
                   lambda f, o: ["kb", "build", str(DATA / "kb/sentences.txt"),
                                 "--vocabulary", f, "--out", f"{o}/k.json"]),
    "procthor": (DATA / "kb/procthor_receptacles_tiny.json",
                 lambda f, o: ["kb", "build", f, "--format", "procthor", "--out", f"{o}/k.json"]),
}
PER_SOURCE = 10


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node[:6]):
            out += _paths(v, (*prefix, i))
    return out


def _mutate(doc: Any, rng: random.Random) -> None:
    path = rng.choice([p for p in _paths(doc) if p])
    node = doc
    for key in path[:-1]:
        node = node[key]
    if isinstance(node, dict) and rng.random() < 0.3:
        del node[path[-1]]
    else:
        node[path[-1]] = copy.deepcopy(rng.choice(WEIRD))


def _cases() -> list[tuple[str, int]]:
    return [(name, k) for name in SOURCES for k in range(PER_SOURCE)]


@pytest.mark.parametrize(("name", "k"), _cases())
def test_structurally_broken_input_is_exit_0_or_a_clean_2(tmp_path, capsys, name, k):
    source, argv_of = SOURCES[name]
    rng = random.Random(f"{name}:{k}")
    is_json = source.suffix == ".json"
    doc = json.loads(source.read_text()) if is_json else yaml.safe_load(source.read_text())
    for _ in range(rng.randint(1, 2)):
        _mutate(doc, rng)
    folder = tmp_path / "in"
    folder.mkdir()
    path = folder / source.name
    path.write_text(json.dumps(doc) if is_json else yaml.safe_dump(doc))
    if name == "ros-map":
        shutil.copy(source.with_suffix(".pgm"), folder)
    out = tmp_path / "out"
    out.mkdir()
    code = main(argv_of(str(path), str(out)))
    err = capsys.readouterr().err
    assert code in (0, 2), err
    assert "Traceback" not in err, err
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 or name == "scene", err
        assert all(line.startswith("slim-fg ") for line in lines), err
        assert list(out.iterdir()) == []
