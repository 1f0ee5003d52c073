"""Issue 31's small wrongs: a camera in a wall, an interrupted command."""

from __future__ import annotations

import numpy as np
import pytest

from slim_fg.errors import SearchError
from slim_fg.scene import Box, Room, SceneObject
from slim_fg.search import SearchWorld


@pytest.fixture(scope="module")
def sample_world() -> SearchWorld:
    """The README's "On a real robot" map: a 4 m x 3 m room, walls 10 cm, a table."""
    from slim_fg.paths import maps_dir

    rooms = [Room("kitchen", "kitchen", np.array([[0, 0], [4, 0], [4, 3], [0, 3]]))]
    table = SceneObject("table", "table", Box(center=np.array([2.0, 1.5, 0.375]),
                                              size=np.array([1.2, 0.8, 0.75])))
    return SearchWorld.from_occupancy_map(str(maps_dir() / "ros" / "sample_map.yaml"), rooms, [table])


def _at(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


@pytest.mark.parametrize(
    ("T", "message"),
    [
        (np.eye(4), "camera position (0.000, 0.000, 0.000) is inside a wall or obstacle"),
        (_at(-0.05, 1.5, 1.2), "is inside a wall or obstacle"),  # in the west wall
        (_at(2.0, 1.5, 1.2), "is inside a wall or obstacle"),  # over the table
        (_at(9.0, 1.5, 1.2), "is outside the map"),
        (_at(1.0, 1.0, np.nan), "expected a finite 4x4 matrix"),
    ],
)
def test_a_camera_in_a_wall_or_off_the_map_raises(sample_world, T, message):
    with pytest.raises(SearchError, match=message.replace("(", r"\(").replace(")", r"\)")):
        sample_world.observation(T, [])


def test_a_camera_over_free_floor_is_accepted(sample_world):
    observation = sample_world.observation(_at(0.6, 0.6, 1.2), [])
    assert np.allclose(observation.camera_pose[:3, 3], [0.6, 0.6, 1.2])


# --- an interrupt is one line and exit 130, wherever it lands --------------------------------
SWALLOWED = r"""
import signal, sys, time
import slim_fg.cli.search as search

def command(args):
    class Figure:  # as matplotlib's objects do: work in a finaliser
        def __del__(self):
            signal.raise_signal(signal.SIGINT)  # Ctrl-C lands here, where Python cannot raise
            sum(range(1000))
    Figure()
    time.sleep(20)  # without the re-sent interrupt the command would run on (and exit 0)
    return 0

search._cmd_search = command
sys.argv = ["slim-fg", "search"]
from slim_fg.cli.main import main
sys.exit(main())
"""

EARLY = r"""
import signal, sys
import slim_fg.cli.main as cli

real = cli.build_parser
def build():
    signal.raise_signal(signal.SIGINT)  # Ctrl-C while the parser is built
    return real()
cli.build_parser = build
sys.argv = ["slim-fg", "search"]
sys.exit(cli.main())
"""


@pytest.mark.parametrize(("script", "line"), [(SWALLOWED, "slim-fg search: interrupted"),
                                              (EARLY, "slim-fg: interrupted")])
def test_an_interrupt_prints_one_line_and_exits_130(script, line):
    import subprocess
    import sys
    import time

    t0 = time.monotonic()
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=60, check=False)
    assert done.returncode == 130, done.stderr
    assert done.stderr == line + "\n"  # no "Exception ignored in" traceback
    assert time.monotonic() - t0 < 15  # interrupted, not run to its end
