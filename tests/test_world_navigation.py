"""Navigation grid, signed distance field, all-goals distances and travel time."""

from __future__ import annotations

import heapq

import numpy as np
import pytest
from numpy.testing import assert_allclose
from world_helpers import make_scene, wall

from slim_fg.errors import SceneError
from slim_fg.scene.model import Box, Obstacle, RobotConfig
from slim_fg.scene.navigation import NavigationGrid, path_length_m, travel_time_s

RES = 0.05
ROBOT = RobotConfig(radius_m=0.3, height_m=1.2)


def _fence_grid(resolution=RES, connectivity=16):
    """10 m x 6 m; a fence x in [4.9, 5.1], y in [0, 4] (from the bottom edge up)."""
    scene = make_scene(
        [wall("fence", 4.9, 0.0, 5.1, 4.0)], bounds_max=(10.0, 6.0, 3.0), robot=ROBOT
    )
    return NavigationGrid.from_scene(scene, resolution, connectivity=connectivity)


def _around_fence_length(start, goal, corners=((4.9, 4.0), (5.1, 4.0)), r=0.3):
    """Hand-computed shortest path over the fence's top, inflated by r: tangent, arc, top, arc,
    tangent (start left of the fence, goal right, both below its top)."""

    def tangent_and_arc(point, corner, side):
        d = np.hypot(point[0] - corner[0], point[1] - corner[1])
        tangent = np.sqrt(d**2 - r**2)
        alpha = np.arctan2(point[1] - corner[1], point[0] - corner[0])  # corner -> point
        # Tangent point direction from the corner, on the upper side of the fence.
        beta = alpha - side * np.arccos(r / d)
        arc = abs(np.angle(np.exp(1j * (beta - np.pi / 2))))  # to the top point (angle pi/2)
        return tangent + r * arc

    top = corners[1][0] - corners[0][0]
    return tangent_and_arc(start, corners[0], +1) + top + tangent_and_arc(goal, corners[1], -1)


def test_path_length_around_an_obstacle():
    grid = _fence_grid()
    start, goal = np.array([2.0, 1.0]), np.array([8.0, 1.0])
    expected = _around_fence_length(start, goal)
    assert_allclose(expected, 9.048, atol=1e-3)  # 2 x 4.1617 tangents + 0.2 top + 2 x 0.2623 arcs
    field = grid.distances_from(start)
    length = field.at(goal[None, :])[0]
    # 16-connected moves: within 3 % (direction error) plus two cells (inflated-boundary cells).
    assert expected - 2 * RES <= length <= expected * 1.03 + 2 * RES
    path = field.path_to(goal)
    assert_allclose(path[0], start)
    assert_allclose(path[-1], goal)
    assert np.all(grid.clearance_m(path) > -1e-9)
    assert np.all(grid.segment_free(path[:-1], path[1:]))
    # The shortened path hugs the inflated fence: within two cells of the hand value.
    assert abs(path_length_m(path) - expected) < 2 * RES


def test_straight_line_where_visible():
    grid = _fence_grid()
    field = grid.distances_from([2.0, 1.0])
    goals = np.array([[2.0, 5.0], [4.0, 2.0], [1.0, 1.0]])
    straight = np.hypot(*(goals - [2.0, 1.0]).T)
    assert_allclose(field.at(goals, line_of_sight=True), straight, rtol=1e-12)
    graph = field.at(goals)  # graph estimate: never shorter, at most 3 % + a cell longer
    assert np.all(graph >= straight - 1e-12) and np.all(graph <= 1.03 * straight + RES)
    assert field.path_to([4.0, 2.0]).shape == (2, 2)


def test_unreachable_and_blocked_goals():
    # A closed box room in the middle: its inside is unreachable from outside.
    walls = [
        wall("s", 3.0, 3.0, 7.0, 3.1),
        wall("n", 3.0, 6.9, 7.0, 7.0),
        wall("w", 3.0, 3.0, 3.1, 7.0),
        wall("e", 6.9, 3.0, 7.0, 7.0),
    ]
    grid = NavigationGrid.from_scene(make_scene(walls, robot=ROBOT))
    field = grid.distances_from([1.0, 1.0])
    d = field.at(np.array([[5.0, 5.0], [3.05, 5.0], [9.0, 9.0]]))
    assert np.isinf(d[0]) and np.isinf(d[1]) and np.isfinite(d[2])
    assert field.reachable(np.array([[5.0, 5.0], [9.0, 9.0]])).tolist() == [False, True]
    # With snapping, the goal inside the wall moves to the nearest free cell (outside the room).
    assert np.isfinite(field.at(np.array([[3.05, 5.0]]), snap=True)[0])
    with pytest.raises(SceneError, match="not reachable"):
        field.path_to([5.0, 5.0])


def test_sdf_sign_and_magnitude_near_a_wall():
    grid = _fence_grid()
    points = np.array([[4.0, 2.0], [4.5, 2.0], [5.0, 2.0], [6.2, 2.0], [2.0, 5.0]])
    sdf = grid.obstacle_distance_m(points)
    # 0.9 m and 0.4 m west of the fence; inside it (0.1 m from each face); 1.1 m east; and
    # 1.0 m below the upper bound (the bounds act as walls).
    expected = np.array([0.9, 0.4, -0.1, 1.1, 1.0])
    assert np.all(np.sign(sdf) == np.sign(expected))
    assert_allclose(sdf, expected, atol=RES / 2 + 1e-9)
    assert_allclose(grid.clearance_m(points), sdf - ROBOT.radius_m)
    assert grid.is_free(points).tolist() == [True, True, False, True, True]
    # Outside the bounds the distance keeps falling.
    assert grid.clearance_m(np.array([[-1.0, 3.0]]))[0] < -1.0


def test_snap_to_free():
    grid = _fence_grid()
    snapped = grid.snap_to_free(np.array([[5.0, 2.0], [3.0, 3.0]]))
    assert_allclose(snapped[1], [3.0, 3.0])  # free points stay
    assert grid.is_free(snapped).all()
    # From the fence's middle the nearest free cell lies 0.1 + 0.3 m to either side.
    assert abs(abs(snapped[0, 0] - 5.0) - 0.4) <= RES
    field = grid.distances_from([5.0, 2.0])  # snapped start
    assert grid.is_free(field.start_xy[None, :])[0]
    with pytest.raises(SceneError, match="inside an inflated obstacle"):
        grid.distances_from([5.0, 2.0], snap=False)


def _reference_dijkstra(grid, start_cell):
    """Slow, obviously correct Dijkstra with heapq over the same 16-connected move rules."""
    free = grid.free
    nx, ny = free.shape
    moves = []
    for di, dj in [(1, 0), (0, 1), (1, 1), (1, -1), (2, 1), (1, 2), (2, -1), (1, -2)]:
        for s in (1, -1):
            a, b = s * di, s * dj
            if abs(a) + abs(b) == 1:
                swept = []
            elif abs(a) == 1 and abs(b) == 1:
                swept = [(a, 0), (0, b)]
            elif abs(a) == 2:
                swept = [(a // 2, 0), (a // 2, b)]
            else:
                swept = [(0, b // 2), (a, b // 2)]
            moves.append((a, b, swept, grid.resolution_m * np.hypot(a, b)))
    dist = np.full((nx, ny), np.inf)
    dist[start_cell] = 0.0
    heap = [(0.0, start_cell)]
    while heap:
        d, (i, j) = heapq.heappop(heap)
        if d > dist[i, j]:
            continue
        for a, b, swept, w in moves:
            ti, tj = i + a, j + b
            if not (0 <= ti < nx and 0 <= tj < ny and free[ti, tj]):
                continue
            if any(not free[i + si, j + sj] for si, sj in swept):
                continue
            if d + w < dist[ti, tj]:
                dist[ti, tj] = d + w
                heapq.heappush(heap, (d + w, (ti, tj)))
    return dist


def test_all_goals_equal_per_goal_dijkstra():
    grid = _fence_grid(resolution=0.2)  # 50 x 30 cells keeps the reference quick
    start = np.array([2.0, 1.0])
    field = grid.distances_from(start)
    reference = _reference_dijkstra(grid, tuple(int(c) for c in field.start_cell))
    assert_allclose(field.cell_distance_m, reference, rtol=1e-12)
    # One sweep from the start == one sweep from each goal back to the start (symmetry).
    rng = np.random.default_rng(5)
    goals = grid.snap_to_free(rng.uniform([0.5, 0.5], [9.5, 5.5], size=(15, 2)))
    forward = field.at(goals, line_of_sight=False)
    backward = np.array(
        [grid.distances_from(g).at(start[None, :], line_of_sight=False)[0] for g in goals]
    )
    assert_allclose(forward, backward, rtol=1e-12)


def test_connectivity_8_is_longer_on_oblique_paths():
    start, goal = np.array([0.5, 4.5]), np.array([4.0, 5.5])  # oblique, clear line of sight
    g8 = _fence_grid(connectivity=8).distances_from(start).at(goal[None, :], line_of_sight=False)
    g16 = _fence_grid(connectivity=16).distances_from(start).at(goal[None, :], line_of_sight=False)
    true = np.hypot(*(goal - start))
    assert true <= g16[0] < g8[0]
    assert g16[0] < 1.03 * true + 2 * RES


def test_travel_time():
    robot = RobotConfig(max_speed_mps=1.0, max_turn_rate_radps=1.7)
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    # 2 m at 1 m/s, a quarter turn at the corner, no final turn.
    assert_allclose(travel_time_s(path, 0.0, np.pi / 2, robot), 2.0 + (np.pi / 2) / 1.7)
    # Start facing backwards: half a turn first; end facing -x: a quarter turn (wrapped) more.
    assert_allclose(
        travel_time_s(path, np.pi, np.pi, robot), 2.0 + (np.pi + np.pi / 2 + np.pi / 2) / 1.7
    )
    # Turning on the spot.
    assert_allclose(travel_time_s(np.zeros((1, 2)), 0.0, -3.0, robot), 3.0 / 1.7)
    grid = _fence_grid()
    field = grid.distances_from([2.0, 1.0])
    t = field.travel_time_s([8.0, 1.0], 0.0, 0.0)
    assert t > path_length_m(field.path_to([8.0, 1.0]))  # turns cost time


def test_obstacles_above_the_robot_do_not_block():
    shelf = Obstacle("high_shelf", Box([5.0, 3.0, 1.8], [1.0, 6.0, 0.4]), "furniture")
    grid = NavigationGrid.from_scene(make_scene([shelf], robot=ROBOT))
    assert not grid.obstacles.any()
    assert grid.is_free(np.array([[5.0, 3.0]]))[0]


def test_navigation_input_errors():
    scene = make_scene()
    with pytest.raises(SceneError, match="resolution_m must be > 0"):
        NavigationGrid.from_scene(scene, 0.0)
    with pytest.raises(ValueError, match="connectivity must be 8 or 16"):
        NavigationGrid.from_scene(scene, connectivity=4)
    with pytest.raises(ValueError, match=r"xy must have shape \(n, 2\)"):
        NavigationGrid.from_scene(scene).is_free(np.zeros((3, 1)))
