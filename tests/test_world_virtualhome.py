"""Sensing and distance sanity on the imported VirtualHome scenes (maps/virtualhome/*.yaml).

For each scene: the robot fits at its start pose, and every placement of every target is
detectable (geometry only) from some free pose reachable from the start.
"""

from __future__ import annotations

import numpy as np
import pytest

from slim_fg.paths import maps_dir
from slim_fg.sim.sanity import world_sanity

SCENES = sorted((maps_dir() / "virtualhome").glob("*.yaml"))


@pytest.mark.slow
@pytest.mark.skipif(not SCENES, reason="no maps/virtualhome/*.yaml in this checkout")
@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_virtualhome_scene_sanity(path):
    from slim_fg.scene.scene_file import load_scene

    scene = load_scene(path)
    report = world_sanity(scene)
    assert report.problems() == []
    assert report.start_clearance_m > 0.0
    assert len(report.placements) >= 3  # coffee machine, laptop, cup at least once each
    assert {p.class_name for p in report.placements} >= {"coffee machine", "laptop", "cup"}
    assert all(np.isfinite(p.best_path_m) for p in report.placements)
