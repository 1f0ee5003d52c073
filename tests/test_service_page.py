"""The live page's naming and its explanation of the resting lattice, against the pictures'."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from importlib import resources

import pytest

from slim_fg.scene.catalog import resolve_scene
from slim_fg.scene.render import object_label
from slim_fg.scene.scene_file import load_scene

NODE = shutil.which("node")


def _static(name: str) -> str:
    return resources.files("slim_fg.service").joinpath(f"static/{name}").read_text("utf-8")


@pytest.mark.skipif(NODE is None, reason="needs node to run the page's naming function")
def test_the_page_names_objects_as_the_pictures_do():
    source = re.search(r"function nameOf\(id, className\) \{.*?\n\}", _static("view.js"), re.S)
    assert source is not None
    scene = load_scene(resolve_scene("apartment"))
    pairs = [(o.id, o.class_name) for o in scene.landmarks()] + [(r.id, r.class_name) for r in scene.rooms]
    script = source.group(0) + f"\nconsole.log(JSON.stringify({json.dumps(pairs)}.map(([i, c]) => nameOf(i, c))));"
    done = subprocess.run([NODE, "-e", script], capture_output=True, text=True, check=True, timeout=30)
    names = json.loads(done.stdout)
    assert names == [object_label(i, c) for i, c in pairs]
    assert "tv stand (tv_bench)" in names and "sofa" in names


def test_the_page_explains_the_resting_lattice_and_its_floor_rings():
    page = _static("view.html")
    assert "resting lattice" in page and "target particles on the floor" in page
    assert "nameOf(r.object, r.class_name)" in _static("view.js")  # the table's rows too


@pytest.mark.skipif(NODE is None, reason="needs node to run the page's ray cast")
def test_the_page_view_cone_stops_at_walls():
    source = re.search(r"function reachAlong\(.*?\n\}", _static("view.js"), re.S)
    assert source is not None
    wall = {"kind": "wall", "footprint": [[3, -5], [3.2, -5], [3.2, 5], [3, 5]]}
    shelf = {"kind": "obstacle", "footprint": [[1, -1], [1.5, -1], [1.5, 1], [1, 1]]}
    rays = [[1, 0], [0.8, 0.6], [0, 1], [-1, 0]]
    script = (f"const map = {{obstacles: {json.dumps([wall, shelf])}}};\n" + source.group(0)
              + f"\nconsole.log(JSON.stringify({json.dumps(rays)}.map(([dx, dy]) => "
              "reachAlong(0, 0, dx, dy, 4.0))));")
    done = subprocess.run([NODE, "-e", script], capture_output=True, text=True, check=True, timeout=30)
    # the wall at x = 3 stops +x at 3 m and (0.8, 0.6) at 3 / 0.8 m; the
    # obstacle is not a wall (the camera sees over it); nothing stops +y or -x before 4 m
    assert json.loads(done.stdout) == pytest.approx([3.0, 3.75, 4.0, 4.0])
