"""2-D navigation: inflated obstacle grid, signed distance field, all-goals path lengths, travel time.

Input: a :class:`slim_fg.scene.model.Scene` (static boxes and the robot's radius and height).
Output: a :class:`NavigationGrid` with

* the obstacle grid: every static box whose z range meets ``[0, robot.height_m]`` (between the
  floor and the top of the robot), rasterised at ``resolution_m`` (a cell is an obstacle when its
  centre lies in a box footprint; footprints thinner than a cell are widened to one cell);
* its signed distance field [m] (positive in free space, negative inside obstacles; the world
  bounds act as walls) and the *clearance* ``sdf - robot.radius_m``: the signed distance of the
  robot's disc to the obstacles, i.e. the distance field of the obstacles inflated by the radius
  (paper: the collision term c(tau) of the view-pose optimisation). A cell is free when its
  clearance is > 0;
* path lengths from one start to EVERY free cell in one pass: :func:`scipy.sparse.csgraph.dijkstra`
  on the graph of free cells with 16-connected moves (the 8 neighbours plus the 8 knight moves,
  no corner cutting), which keeps the error against the true Euclidean shortest path within
  about 3 % (8-connected: up to 8 %); :meth:`DistanceField.at` answers any number of goals from
  that one sweep, and :meth:`DistanceField.path_to` extracts and shortens the path;
* travel time along a path with the paper's limits (1 m/s, 1.7 rad/s).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import SceneError
from slim_fg.scene.model import Box, RobotConfig, Scene

#: Default cell edge [m].
DEFAULT_RESOLUTION_M = 0.05

#: Half of the 16-connected move set ``(di, dj)`` with the cells each move sweeps (must be free).
_MOVES: tuple[tuple[tuple[int, int], tuple[tuple[int, int], ...]], ...] = (
    ((1, 0), ()),
    ((0, 1), ()),
    ((1, 1), ((1, 0), (0, 1))),
    ((1, -1), ((1, 0), (0, -1))),
    ((2, 1), ((1, 0), (1, 1))),
    ((1, 2), ((0, 1), (1, 1))),
    ((2, -1), ((1, 0), (1, -1))),
    ((1, -2), ((0, -1), (1, -1))),
)
_CONNECTIVITY_MOVES = {8: _MOVES[:4], 16: _MOVES}


def _as_xy(xy: NDArray[np.float64]) -> NDArray[np.float64]:
    array = np.asarray(xy, dtype=np.float64)
    if array.ndim == 1:
        array = array.reshape(1, -1)
    if array.ndim != 2 or array.shape[1] < 2:
        raise ValueError(f"xy must have shape (n, 2), got {array.shape}")
    return array[:, :2]


def _shifted(mask: NDArray[np.bool_], di: int, dj: int) -> NDArray[np.bool_]:
    """``out[i, j] = mask[i + di, j + dj]`` (False outside the grid)."""
    nx, ny = mask.shape
    out = np.zeros_like(mask)
    src_i = slice(max(di, 0), nx + min(di, 0))
    dst_i = slice(max(-di, 0), nx + min(-di, 0))
    src_j = slice(max(dj, 0), ny + min(dj, 0))
    dst_j = slice(max(-dj, 0), ny + min(-dj, 0))
    out[dst_i, dst_j] = mask[src_i, src_j]
    return out


def wrap_angle(angle: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """Angles wrapped to [-pi, pi) [rad]."""
    return np.asarray((np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi)


def path_length_m(path: NDArray[np.float64]) -> float:
    """Length [m] of a polyline ``path`` (k, 2)."""
    path = _as_xy(path)
    if path.shape[0] < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def travel_time_s(
    path: NDArray[np.float64], start_yaw: float, end_yaw: float, robot: RobotConfig
) -> float:
    """Time [s] to follow ``path``: drive at top speed, turn on the spot at each corner.

    ``time = length / max_speed + (|heading_0 - start_yaw| + sum |corner turns|
    + |end_yaw - heading_last|) / max_turn_rate``, every turn wrapped to [-pi, pi) (paper: at most
    1 m/s and 1.7 rad/s). Acceleration is not modelled. A path of fewer than two distinct points
    costs just the turn from ``start_yaw`` to ``end_yaw``.

    Parameters
    ----------
    path : (k, 2) waypoints [m], start first.
    start_yaw, end_yaw : headings at the start and the goal [rad].
    robot : speed limits.

    Returns
    -------
    float [s].
    """
    path = _as_xy(path)
    steps = np.diff(path, axis=0) if path.shape[0] >= 2 else np.zeros((0, 2))
    lengths = np.linalg.norm(steps, axis=1)
    moving = lengths > 1e-9
    headings = np.arctan2(steps[moving, 1], steps[moving, 0])
    yaws = np.concatenate([[start_yaw], headings, [end_yaw]])
    turn = float(np.abs(wrap_angle(np.diff(yaws))).sum())
    return float(lengths.sum() / robot.max_speed_mps + turn / robot.max_turn_rate_radps)


class NavigationGrid:
    """Inflated 2-D obstacle grid of a scene, its distance field and its free-cell graph.

    Build with :meth:`from_scene`. Cell ``(i, j)`` has centre
    ``origin_m + ((i + 0.5) * resolution_m, (j + 0.5) * resolution_m)``.

    Attributes
    ----------
    resolution_m : cell edge [m].
    origin_m : (2,) lower-left corner of the grid [m] (the scene's xy bounds).
    obstacles : (nx, ny) bool, raw (not inflated) obstacle cells.
    sdf_m : (nx, ny) signed distance of each cell centre to the raw obstacles [m].
    clearance_grid_m : (nx, ny) ``sdf_m - robot.radius_m`` [m].
    free : (nx, ny) bool, ``clearance_grid_m > 0``.
    robot : the robot settings used.
    connectivity : 8 or 16.
    """

    def __init__(
        self,
        obstacles: NDArray[np.bool_],
        origin_m: NDArray[np.float64],
        resolution_m: float,
        robot: RobotConfig,
        connectivity: int = 16,
    ) -> None:
        from scipy.ndimage import distance_transform_edt

        if connectivity not in _CONNECTIVITY_MOVES:
            raise ValueError(f"connectivity must be 8 or 16, got {connectivity}")
        self.obstacles = np.asarray(obstacles, dtype=bool)
        self.origin_m = np.asarray(origin_m, dtype=np.float64)[:2].copy()
        self.resolution_m = float(resolution_m)
        self.robot = robot
        self.connectivity = int(connectivity)
        # Pad with one ring of obstacle cells: the bounds act as walls (and an empty grid has
        # something to measure against).
        padded = np.pad(self.obstacles, 1, constant_values=True)
        outside = distance_transform_edt(~padded)[1:-1, 1:-1] * self.resolution_m
        inside = distance_transform_edt(padded)[1:-1, 1:-1] * self.resolution_m
        half = 0.5 * self.resolution_m
        self.sdf_m = np.where(self.obstacles, -(inside - half), outside - half)
        self.clearance_grid_m = self.sdf_m - float(robot.radius_m)
        self.free = self.clearance_grid_m > 0.0

    # --- construction ------------------------------------------------------------------
    @classmethod
    def from_scene(
        cls,
        scene: Scene,
        resolution_m: float = DEFAULT_RESOLUTION_M,
        *,
        robot: RobotConfig | None = None,
        connectivity: int = 16,
    ) -> NavigationGrid:
        """Rasterise the static boxes of ``scene`` that block the robot's base.

        Parameters
        ----------
        scene : the scene.
        resolution_m : cell edge [m], > 0.
        robot : robot settings (default ``scene.robot``).
        connectivity : 8 or 16 (default; see module doc).

        Returns
        -------
        NavigationGrid.
        """
        resolution_m = float(resolution_m)
        if not resolution_m > 0.0:
            raise SceneError(f"navigation resolution_m must be > 0, got {resolution_m}")
        robot = robot if robot is not None else scene.robot
        lo, hi = scene.bounds_min[:2], scene.bounds_max[:2]
        shape = np.maximum(np.ceil((hi - lo) / resolution_m - 1e-9).astype(np.int64), 1)
        if int(np.prod(shape)) > 50_000_000:
            raise SceneError(
                f"scene {scene.name!r}: a {resolution_m} m navigation grid has "
                f"{int(np.prod(shape))} cells; use a coarser resolution"
            )
        obstacles = np.zeros((int(shape[0]), int(shape[1])), dtype=bool)
        for box in scene.static_boxes():  # loop over boxes (tens), each rasterised vectorised
            if box.z_min < robot.height_m and box.z_max > 0.0:
                _fill_footprint(obstacles, lo, resolution_m, box)
        return cls(obstacles, lo, resolution_m, robot, connectivity)

    # --- cells ---------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.obstacles.shape[0]), int(self.obstacles.shape[1]))

    def cell_of(self, xy: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        """``(cells (n, 2) int64 clipped to the grid, inside (n,) bool)`` of points (n, 2) [m]."""
        pts = _as_xy(xy)
        raw = np.floor((pts - self.origin_m) / self.resolution_m).astype(np.int64)
        shape = np.array(self.shape)
        inside = np.all((raw >= 0) & (raw < shape), axis=1)
        return np.clip(raw, 0, shape - 1), inside

    def cell_center(self, cells: NDArray[np.int64]) -> NDArray[np.float64]:
        """(n, 2) centres [m] of cells (n, 2)."""
        return self.origin_m + (np.asarray(cells, dtype=np.float64) + 0.5) * self.resolution_m

    def is_free(self, xy: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(n,) True where the robot centred at xy (n, 2) [m] is collision-free (cell test)."""
        cells, inside = self.cell_of(xy)
        return np.asarray(self.free[cells[:, 0], cells[:, 1]] & inside)

    def _interpolate(
        self, grid: NDArray[np.float64], xy: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        from scipy.ndimage import map_coordinates

        pts = _as_xy(xy)
        coords = ((pts - self.origin_m) / self.resolution_m - 0.5).T  # (2, n) cell coordinates
        values = map_coordinates(grid, coords, order=1, mode="nearest")
        outside = np.maximum(np.maximum(self.origin_m - pts, pts - self._upper_m), 0.0)
        # |outside| as np.linalg.norm(outside, axis=1) computes it, without its overhead (this
        # runs inside the pose optimiser's callbacks)
        return np.asarray(values - np.sqrt(np.add.reduce(outside * outside, axis=1)))

    @cached_property
    def _upper_m(self) -> NDArray[np.float64]:
        """(2,) upper corner of the grid's bounds [m]."""
        return np.asarray(self.origin_m + np.array(self.shape) * self.resolution_m)

    def obstacle_distance_m(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n,) signed distance [m] of points (n, 2) to the raw obstacles (bilinear)."""
        return self._interpolate(self.sdf_m, xy)

    def clearance_m(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n,) signed clearance [m] of the robot's disc at points (n, 2), bilinear.

        Positive: that far from touching an obstacle; negative: in collision. Points outside the
        bounds lose their distance to the bounds.
        """
        return self._interpolate(self.clearance_grid_m, xy)

    @cached_property
    def _nearest_free_index(self) -> NDArray[np.int64]:
        from scipy.ndimage import distance_transform_edt

        if not self.free.any():
            raise SceneError("the navigation grid has no free cell (robot too large or map full)")
        _, index = distance_transform_edt(~self.free, return_indices=True)
        return np.asarray(index, dtype=np.int64)  # (2, nx, ny)

    def snap_to_free(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """Move points (n, 2) [m] that are not free to the centre of the nearest free cell.

        Free points are returned unchanged; points outside the bounds are first clipped into it.
        """
        pts = _as_xy(xy).copy()
        cells, inside = self.cell_of(pts)
        blocked = ~(self.free[cells[:, 0], cells[:, 1]] & inside)
        if blocked.any():
            index = self._nearest_free_index
            c = cells[blocked]
            nearest = np.stack([index[0][c[:, 0], c[:, 1]], index[1][c[:, 0], c[:, 1]]], axis=1)
            pts[blocked] = self.cell_center(nearest)
        return pts

    def segment_free(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(n,) True where the straight segments a (n, 2) -> b (n, 2) run through free cells only.

        Each segment is sampled every half cell (ragged: short segments get few samples), all
        segments in one vectorised lookup.
        """
        a, b = _as_xy(a), _as_xy(b)
        a = np.broadcast_to(a, b.shape) if a.shape[0] == 1 else a
        n = b.shape[0]
        if n == 0:
            return np.zeros(0, dtype=bool)
        length = np.linalg.norm(b - a, axis=1)
        counts = np.ceil(length / (0.5 * self.resolution_m)).astype(np.int64) + 1  # >= 1 each
        owner = np.repeat(np.arange(n), counts)
        starts = np.cumsum(counts) - counts
        step = np.arange(owner.size) - starts[owner]
        t = step / np.maximum(counts[owner] - 1, 1)
        points = a[owner] + (b - a)[owner] * t[:, None]
        free = self.is_free(points)
        return np.asarray(np.logical_and.reduceat(free, starts))

    # --- graph search ----------------------------------------------------------------------
    @cached_property
    def graph(self) -> Any:
        """Sparse (N, N) adjacency of the free cells (flat index ``i * ny + j``), weights [m]."""
        from scipy.sparse import coo_matrix

        nx, ny = self.shape
        flat = np.arange(nx * ny, dtype=np.int64).reshape(nx, ny)
        rows, cols, weights = [], [], []
        for (di, dj), swept in _CONNECTIVITY_MOVES[self.connectivity]:  # loop over 8 moves
            ok = self.free & _shifted(self.free, di, dj)
            for si, sj in swept:
                ok &= _shifted(self.free, si, sj)
            src = flat[ok]
            rows.append(src)
            cols.append(src + di * ny + dj)
            weights.append(np.full(src.size, self.resolution_m * np.hypot(di, dj)))
        n = nx * ny
        return coo_matrix(
            (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
        ).tocsr()

    @cached_property
    def _undirected_graph(self) -> Any:
        """:attr:`graph` with every edge in both directions (a move's reverse has the same
        length), built once: Dijkstra with ``directed=False`` would rebuild it on every call."""
        return self.graph.maximum(self.graph.T).tocsr()

    def distances_from(self, start_xy: NDArray[np.float64], *, snap: bool = True) -> DistanceField:
        """Path lengths from ``start_xy`` to every cell, in one Dijkstra sweep.

        Parameters
        ----------
        start_xy : (2,) start [m].
        snap : move a start inside an (inflated) obstacle to the nearest free cell first; if
            False such a start raises.

        Returns
        -------
        DistanceField.

        Raises
        ------
        SceneError
            If the start is not free and ``snap`` is False.
        """
        from scipy.sparse.csgraph import dijkstra

        start = _as_xy(start_xy)[0]
        if not self.is_free(start)[0]:
            if not snap:
                raise SceneError(
                    f"start ({start[0]:.3f}, {start[1]:.3f}) m is inside an inflated obstacle "
                    f"(clearance {self.clearance_m(start)[0]:.3f} m); pass snap=True or move it"
                )
            start = self.snap_to_free(start)[0]
        cell = self.cell_of(start)[0][0]
        source = int(cell[0] * self.shape[1] + cell[1])
        dist, predecessors = dijkstra(
            self._undirected_graph, directed=True, indices=source, return_predecessors=True
        )
        return DistanceField(
            grid=self,
            start_xy=start,
            start_cell=cell,
            cell_distance_m=np.asarray(dist).reshape(self.shape),
            predecessors=np.asarray(predecessors, dtype=np.int64),
        )


@dataclass(frozen=True)
class DistanceField:
    """Path lengths from one start to every cell of a :class:`NavigationGrid`.

    Attributes
    ----------
    grid : the grid.
    start_xy : (2,) start [m] (after snapping).
    start_cell : (2,) its cell.
    cell_distance_m : (nx, ny) graph distance from the start cell's centre to each cell centre
        [m]; inf where unreachable or not free.
    predecessors : (nx * ny,) predecessor of each flat cell on its shortest path (-9999: none).
    """

    grid: NavigationGrid = field(repr=False)
    start_xy: NDArray[np.float64]
    start_cell: NDArray[np.int64]
    cell_distance_m: NDArray[np.float64] = field(repr=False)
    predecessors: NDArray[np.int64] = field(repr=False)

    def at(
        self,
        goals_xy: NDArray[np.float64],
        *,
        snap: bool = False,
        line_of_sight: bool = False,
    ) -> NDArray[np.float64]:
        """Path lengths [m] from the start to many goals (no new search).

        ``length = D[goal cell] + |goal - centre(goal cell)| + |start - centre(start cell)|``,
        ``|goal - start|`` within the start cell, and (``line_of_sight``) the straight distance
        wherever the straight segment is free (then exact; costs a segment test per goal, about
        30 times the lookup).

        Parameters
        ----------
        goals_xy : (n, 2) goals [m].
        snap : move goals inside inflated obstacles to the nearest free cell first; otherwise
            they get inf.
        line_of_sight : use the straight-line distance where the segment is free (default off:
            the graph value is within about 3 % of it).

        Returns
        -------
        (n,) [m]; inf for unreachable (or, without ``snap``, blocked) goals.
        """
        goals = _as_xy(goals_xy)
        if snap:
            goals = self.grid.snap_to_free(goals)
        cells, inside = self.grid.cell_of(goals)
        free = self.grid.free[cells[:, 0], cells[:, 1]] & inside
        centers = self.grid.cell_center(cells)
        start_offset = float(np.linalg.norm(self.start_xy - self.grid.cell_center(self.start_cell)))
        length = (
            self.cell_distance_m[cells[:, 0], cells[:, 1]]
            + np.linalg.norm(goals - centers, axis=1)
            + start_offset
        )
        straight = np.linalg.norm(goals - self.start_xy, axis=1)
        same_cell = np.all(cells == self.start_cell, axis=1)
        length = np.where(same_cell, straight, length)
        if line_of_sight and goals.shape[0]:
            check = free & np.isfinite(length) & ~same_cell
            if check.any():
                visible = self.grid.segment_free(self.start_xy[None, :], goals[check])
                length[np.flatnonzero(check)[visible]] = straight[check][visible]
        return np.asarray(np.where(free, length, np.inf))

    def reachable(self, goals_xy: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(n,) True for goals (n, 2) in free cells connected to the start."""
        return np.asarray(np.isfinite(self.at(goals_xy, line_of_sight=False)))

    def path_to(self, goal_xy: NDArray[np.float64], *, smooth: bool = True) -> NDArray[np.float64]:
        """The shortest path from the start to ``goal_xy`` (2,) [m].

        Parameters
        ----------
        goal_xy : (2,) goal [m] (snapped to the nearest free cell if blocked).
        smooth : shorten the cell path by skipping waypoints while the straight segment is free.

        Returns
        -------
        (k, 2) waypoints [m], the start first and the goal last.

        Raises
        ------
        SceneError
            If the goal cannot be reached from the start.
        """
        goal = self.grid.snap_to_free(_as_xy(goal_xy))[0]
        cell = self.grid.cell_of(goal)[0][0]
        ny = self.grid.shape[1]
        if not np.isfinite(self.cell_distance_m[cell[0], cell[1]]):
            raise SceneError(
                f"goal ({goal[0]:.3f}, {goal[1]:.3f}) m is not reachable from start "
                f"({self.start_xy[0]:.3f}, {self.start_xy[1]:.3f}) m"
            )
        node = int(cell[0] * ny + cell[1])
        source = int(self.start_cell[0] * ny + self.start_cell[1])
        chain = [node]
        while node != source:  # walk the predecessor chain (one step per path cell)
            node = int(self.predecessors[node])
            chain.append(node)
        flat = np.array(chain[::-1], dtype=np.int64)
        centers = self.grid.cell_center(np.stack([flat // ny, flat % ny], axis=1))
        path = (
            np.vstack([self.start_xy, centers[1:-1], goal])
            if flat.size > 1
            else np.vstack([self.start_xy, goal])
        )
        if smooth:
            path = _shortcut(self.grid, path)
        return path

    def travel_time_s(
        self, goal_xy: NDArray[np.float64], start_yaw: float, end_yaw: float
    ) -> float:
        """Travel time [s] along :meth:`path_to` with the grid's robot limits."""
        return travel_time_s(self.path_to(goal_xy), start_yaw, end_yaw, self.grid.robot)


def _shortcut(grid: NavigationGrid, path: NDArray[np.float64]) -> NDArray[np.float64]:
    """Greedy string pulling: from each kept waypoint jump to the farthest one in straight view."""
    kept = [0]
    i = 0
    k = path.shape[0]
    while i < k - 1:  # one iteration per output waypoint
        visible = grid.segment_free(path[i][None, :], path[i + 1 :])
        visible[0] = True  # the next waypoint is always reachable along the cell path
        i = i + 1 + int(np.flatnonzero(visible)[-1])
        kept.append(i)
    return path[np.array(kept)]


def _fill_footprint(
    obstacles: NDArray[np.bool_], origin: NDArray[np.float64], resolution: float, box: Box
) -> None:
    """Mark cells whose centre lies in the box's footprint (widened to >= one cell)."""
    size = np.maximum(box.size[:2], resolution * (1.0 + 1e-6))
    c, s = np.cos(box.yaw), np.sin(box.yaw)
    half = 0.5 * size
    extent = np.abs(c) * half[0] + np.abs(s) * half[1], np.abs(s) * half[0] + np.abs(c) * half[1]
    lo = box.center[:2] - np.array(extent)
    hi = box.center[:2] + np.array(extent)
    shape = np.array(obstacles.shape)
    i0 = np.clip(np.floor((lo - origin) / resolution - 0.5).astype(np.int64), 0, shape)
    i1 = np.clip(np.ceil((hi - origin) / resolution - 0.5).astype(np.int64) + 1, 0, shape)
    if np.any(i1 <= i0):
        return
    ii, jj = np.meshgrid(np.arange(i0[0], i1[0]), np.arange(i0[1], i1[1]), indexing="ij")
    cx = origin[0] + (ii + 0.5) * resolution - box.center[0]
    cy = origin[1] + (jj + 0.5) * resolution - box.center[1]
    local_x = c * cx + s * cy
    local_y = -s * cx + c * cy
    inside = (np.abs(local_x) <= half[0]) & (np.abs(local_y) <= half[1])
    obstacles[ii[inside], jj[inside]] = True
