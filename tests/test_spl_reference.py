"""The placement-set oracle's SPL (slim_fg.benchmark.spl_reference) against the benchmark's oracle."""

from __future__ import annotations

import numpy as np
import pytest

from slim_fg.benchmark.spl_reference import placement_reference
from slim_fg.paths import default_scene_path
from slim_fg.search.episode import load_world, oracle_path_length, resolve_target
from slim_fg.sim.detector import Detector


@pytest.fixture(scope="module")
def apartment():
    return load_world(default_scene_path())


def test_coffee_machine_reference_agrees_with_the_oracle(apartment) -> None:
    scene, world = apartment
    ref = placement_reference(scene, world, "coffee machine")
    target = resolve_target(scene, "coffee machine")
    for k, oracle in enumerate(ref.oracle_m):
        trial = scene.with_placements({target.id: k})
        want = oracle_path_length(trial, world, Detector(trial, world.geometry), trial.object(target.id))
        assert oracle == pytest.approx(want, abs=0.06)  # one navigation cell
    assert sorted(ref.order) == [0, 1]
    first = ref.order[0]
    assert ref.path_m[first] == pytest.approx(ref.oracle_m[first], abs=0.06)  # straight to the first
    second = ref.order[1]
    assert ref.path_m[second] > ref.oracle_m[second]  # the second pays for the first
    assert ref.spl[first] == pytest.approx(1.0, abs=0.05)
    assert ref.mean_spl == pytest.approx(np.mean(ref.spl)) and 0.5 < ref.mean_spl < 1.0


def test_reference_from_another_start_uses_that_start(apartment) -> None:
    """``start_xy``: the oracle paths are measured from there (the scene's own start gives the
    default answer; a start beside a placement's detecting cells gives oracle 0 there)."""
    from dataclasses import replace

    from slim_fg.benchmark.spl_reference import detecting_cells

    scene, world = apartment
    target = resolve_target(scene, "coffee machine")
    cells = [detecting_cells(scene, world, target.id, k) for k in range(len(target.placements))]
    same = placement_reference(
        scene, world, "coffee machine", start_xy=np.asarray(scene.start_pose[:2]), cells=cells
    )
    assert same == placement_reference(scene, world, "coffee machine")
    grid = world.navigation
    free_xy = grid.cell_center(np.argwhere(grid.free))
    beside = free_xy[np.flatnonzero(cells[1])[0]]
    moved = placement_reference(scene, world, "coffee machine", start_xy=beside, cells=cells)
    assert moved.oracle_m[1] == pytest.approx(0.0, abs=0.06) and moved.spl[1] == pytest.approx(1.0)
    want = placement_reference(replace(scene, start_pose=(*beside, 0.0)), world, "coffee machine")
    assert moved.oracle_m == pytest.approx(want.oracle_m) and moved.spl == pytest.approx(want.spl)


def test_reference_stops_and_time_follow_the_time_model(apartment) -> None:
    """Expected looks and time: seen from the start is one look and 10 s; the first placement
    of the best order is seen at the second stop (one drive), the second after it or at it, and
    each time is path / 1 m/s + looks x 10 s."""
    import dataclasses

    from slim_fg.benchmark.spl_reference import detecting_cells

    scene, world = apartment
    ref = placement_reference(scene, world, "coffee machine")
    first, second = ref.order
    assert ref.stops[first] == 2 and ref.stops[second] in (2, 3)
    for path, looks, time in zip(ref.path_m, ref.stops, ref.time_s, strict=True):
        assert time == pytest.approx(path / scene.robot.max_speed_mps + looks * scene.robot.observation_time_s)
    assert ref.mean_stops == pytest.approx(np.mean(ref.stops))
    assert ref.mean_time_s == pytest.approx(np.mean(ref.time_s))
    target = resolve_target(scene, "coffee machine")
    cells = [detecting_cells(scene, world, target.id, k) for k in range(len(target.placements))]
    free_xy = world.navigation.cell_center(np.argwhere(world.navigation.free))
    beside = free_xy[np.flatnonzero(cells[1])[0]]
    moved = placement_reference(scene, world, "coffee machine", start_xy=beside, cells=cells)
    assert moved.stops[1] == 1 and moved.time_s[1] == pytest.approx(10.0)
    slow = dataclasses.replace(scene, robot=dataclasses.replace(scene.robot, max_speed_mps=0.5))
    halved = placement_reference(slow, world, "coffee machine")
    assert halved.time_s[first] == pytest.approx(2 * ref.path_m[first] + 10.0 * ref.stops[first])
