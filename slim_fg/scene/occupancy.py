"""Scenes from ROS occupancy maps ("bring your own map").

A ROS ``map_server`` map is a ``.yaml`` with ``image`` (PGM/PNG, relative to the yaml),
``resolution`` [m/cell], ``origin`` [x, y, yaw] (world pose of the *lower-left* pixel's corner;
yaw must be 0 here), ``negate``, ``occupied_thresh`` and ``free_thresh``. A pixel's occupancy is
``(255 - p) / 255`` (``p / 255`` if ``negate``): dark is occupied. Image row 0 is the top, i.e.
the largest y.

:func:`scene_from_occupancy_map` merges the occupied cells into axis-aligned rectangles (greedy:
grow right, then down) and turns each into a wall box from the floor to ``wall_height``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from numpy.typing import NDArray

from slim_fg.errors import SceneError, SizeLimitError
from slim_fg.io_utils import open_text
from slim_fg.scene.model import Box, Obstacle, RobotConfig, Room, Scene, SceneObject, SensorConfig

#: Largest map image (pixels) read: 2.5e7 is a 250 m x 250 m map at 5 cm (the import then peaks
#: near 2 GB).
MAX_MAP_CELLS = 25_000_000
#: Coarsest map cell [m] and farthest map origin [m] accepted (beyond, sizes lose meaning).
MAX_RESOLUTION_M = 100.0
MAX_COORDINATE_M = 1e6


@dataclass(frozen=True)
class OccupancyGrid:
    """A ROS occupancy map read into arrays.

    Attributes
    ----------
    image : (rows, cols) uint8 grey image as stored (row 0 = max y).
    occupied : (rows, cols) bool, occupancy > occupied_thresh.
    free : (rows, cols) bool, occupancy < free_thresh (the rest is unknown).
    resolution : cell size [m].
    origin : (2,) world xy of the lower-left corner of the image [m].
    """

    image: NDArray[np.uint8]
    occupied: NDArray[np.bool_]
    free: NDArray[np.bool_]
    resolution: float
    origin: NDArray[np.float64]

    @property
    def size_m(self) -> NDArray[np.float64]:
        """(2,) extent in x and y [m]."""
        return np.array([self.image.shape[1], self.image.shape[0]]) * self.resolution

    def cell_rect(
        self, row: int, col: int, n_rows: int = 1, n_cols: int = 1
    ) -> tuple[float, float, float, float]:
        """World rectangle ``(x_min, y_min, x_max, y_max)`` [m] of a block of cells."""
        rows = self.image.shape[0]
        x0 = self.origin[0] + col * self.resolution
        x1 = x0 + n_cols * self.resolution
        y1 = self.origin[1] + (rows - row) * self.resolution
        y0 = y1 - n_rows * self.resolution
        return float(x0), float(y0), float(x1), float(y1)


def read_occupancy_map(map_yaml_path: str | Path) -> OccupancyGrid:
    """Read a ROS map_server ``.yaml`` + image.

    Raises
    ------
    FileNotFoundError
        If the yaml or its image is missing.
    SceneError
        If a field is missing or malformed (the message names the file and field).
    """
    from PIL import Image

    path = Path(map_yaml_path)
    with open_text(path) as handle:
        try:
            meta = yaml.safe_load(handle)
        except yaml.YAMLError as exc:
            raise SceneError(f"{path}: not valid YAML: {' '.join(str(exc).split())}") from None
    if not isinstance(meta, dict):
        raise SceneError(f"{path}: expected a mapping with image, resolution, origin")
    for key in ("image", "resolution", "origin"):
        if key not in meta:
            raise SceneError(f"{path}: {key}: missing")
    try:
        resolution = float(meta["resolution"])
        origin = [float(v) for v in meta["origin"]]
        occupied_thresh = float(meta.get("occupied_thresh", 0.65))
        free_thresh = float(meta.get("free_thresh", 0.196))
        negate = bool(int(meta.get("negate", 0)))
    except (TypeError, ValueError) as exc:
        raise SceneError(f"{path}: malformed number: {exc}") from None
    if not (np.isfinite(resolution) and 0 < resolution <= MAX_RESOLUTION_M):
        raise SceneError(
            f"{path}: resolution: must be a number in (0, {MAX_RESOLUTION_M:g}] m, got {resolution}"
        )
    if len(origin) < 2:
        raise SceneError(f"{path}: origin: expected [x, y, yaw], got {meta['origin']!r}")
    if not all(np.isfinite(origin)) or max(abs(v) for v in origin) > MAX_COORDINATE_M:
        raise SceneError(
            f"{path}: origin: must be finite numbers within +-{MAX_COORDINATE_M:g} m, got "
            f"{meta['origin']!r}"
        )
    for key, value in (("occupied_thresh", occupied_thresh), ("free_thresh", free_thresh)):
        if not 0.0 <= value <= 1.0:
            raise SceneError(f"{path}: {key}: must be in [0, 1], got {value}")
    if len(origin) < 2:
        raise SceneError(f"{path}: origin: expected [x, y, yaw], got {meta['origin']!r}")
    if len(origin) > 2 and abs(origin[2]) > 1e-9:
        raise SceneError(f"{path}: origin: a rotated map (yaw {origin[2]}) is not supported")
    image_path = path.parent / str(meta["image"])
    if not image_path.is_file():
        raise FileNotFoundError(f"{path}: image: no file {image_path}")
    try:
        with Image.open(image_path) as img:
            if img.width * img.height > MAX_MAP_CELLS:
                raise SizeLimitError(
                    f"{path}: image: {img.width} x {img.height} cells, above the limit of "
                    f"{MAX_MAP_CELLS:.3g} (slim_fg.scene.occupancy.MAX_MAP_CELLS); use a coarser map"
                )
            image = np.array(img.convert("L"), dtype=np.uint8)
    except SizeLimitError:
        raise
    except (OSError, ValueError, Image.DecompressionBombError) as exc:
        raise SceneError(f"{path}: image: cannot read {image_path}: {exc}") from None
    if image.ndim != 2 or image.size == 0:
        raise SceneError(f"{path}: image: {image_path} is empty")
    occupancy = image.astype(np.float64) / 255.0 if negate else (255.0 - image) / 255.0
    return OccupancyGrid(
        image=image,
        occupied=occupancy > occupied_thresh,
        free=occupancy < free_thresh,
        resolution=resolution,
        origin=np.array(origin[:2]),
    )


def merge_cells_into_rectangles(mask: NDArray[np.bool_]) -> list[tuple[int, int, int, int]]:
    """Cover the True cells of ``mask`` with disjoint rectangles, greedily.

    Scans rows top to bottom; at each uncovered cell grows right as far as the mask allows, then
    down while the whole run stays True and uncovered.

    Returns
    -------
    list of ``(row, col, n_rows, n_cols)``.
    """
    todo = np.array(mask, dtype=bool)
    rects = []
    rows, cols = todo.shape
    for r in range(rows):  # one-off import, not a hot path
        c = 0
        while c < cols:
            if not todo[r, c]:
                c += 1
                continue
            run = todo[r, c:]
            width = int(np.argmin(run)) if not run.all() else len(run)
            height = 1
            while r + height < rows and todo[r + height, c : c + width].all():
                height += 1
            todo[r : r + height, c : c + width] = False
            rects.append((r, c, height, width))
            c += width
    return rects


def scene_from_occupancy_map(
    map_yaml_path: str | Path,
    rooms: Sequence[Room] = (),
    objects: Sequence[SceneObject] = (),
    *,
    name: str | None = None,
    start_pose: tuple[float, float, float] | None = None,
    wall_height: float = 2.5,
    unknown_is_occupied: bool = False,
    min_cells: int = 1,
    sensor: SensorConfig | None = None,
    robot: RobotConfig | None = None,
    validate: bool = True,
) -> Scene:
    """Build a :class:`Scene` from a ROS occupancy map, plus rooms and objects you provide.

    Parameters
    ----------
    map_yaml_path : the map's ``.yaml``.
    rooms : room regions (the map has none).
    objects : landmarks and targets. Occupied cells inside a non-target object's footprint (grown
        by one cell) are left to that object instead of becoming walls.
    name : scene name (default: the yaml's stem).
    start_pose : ``(x, y, yaw)``; default: the free cell farthest from any obstacle.
    wall_height : height of the wall boxes [m].
    unknown_is_occupied : treat unknown cells as walls too.
    min_cells : drop rectangles with fewer cells (speckle).
    sensor, robot : settings (defaults if None).
    validate : run :func:`slim_fg.scene.scene_file.validate_scene`.

    Returns
    -------
    Scene whose bounds are the map's extent (z from 0 to ``wall_height``).
    """
    from scipy import ndimage

    grid = read_occupancy_map(map_yaml_path)
    blocked = grid.occupied | (~grid.free if unknown_is_occupied else False)
    rows, cols = blocked.shape
    # cells covered by furniture belong to the furniture, not to walls
    rr, cc = np.mgrid[0:rows, 0:cols]
    centers = np.column_stack(
        [
            grid.origin[0] + (cc.ravel() + 0.5) * grid.resolution,
            grid.origin[1] + (rows - rr.ravel() - 0.5) * grid.resolution,
        ]
    )
    furniture = np.zeros_like(blocked)
    for obj in objects:
        if obj.is_target:
            continue
        pts = np.column_stack([centers, np.full(len(centers), obj.box.center[2])])
        inside = obj.box.contains(pts, margin=grid.resolution).reshape(rows, cols)
        blocked &= ~inside
        furniture |= inside
    obstacles = []
    for k, (r, c, h, w) in enumerate(merge_cells_into_rectangles(blocked)):
        if h * w < min_cells:
            continue
        x0, y0, x1, y1 = grid.cell_rect(r, c, h, w)
        obstacles.append(
            Obstacle(
                id=f"map_wall_{k}",
                box=Box(
                    center=np.array([(x0 + x1) / 2, (y0 + y1) / 2, wall_height / 2]),
                    size=np.array([x1 - x0, y1 - y0, wall_height]),
                ),
                kind="wall",
            )
        )
    if start_pose is None:
        robot_cfg = robot or RobotConfig()
        # the start keeps clear of walls and of every object the caller gave
        clearance = ndimage.distance_transform_edt(grid.free & ~blocked & ~furniture)
        best = np.unravel_index(int(np.argmax(clearance)), clearance.shape)
        r, c = int(best[0]), int(best[1])
        if clearance[r, c] * grid.resolution < robot_cfg.radius_m:
            raise SceneError(f"{map_yaml_path}: no free cell is wide enough for the robot")
        x0, y0, x1, y1 = grid.cell_rect(int(r), int(c))
        start_pose = ((x0 + x1) / 2, (y0 + y1) / 2, 0.0)
    lo = np.array([grid.origin[0], grid.origin[1], 0.0])
    hi = np.array([*(grid.origin + grid.size_m), max(wall_height, 0.1)])
    scene = Scene(
        name=name or Path(map_yaml_path).stem,
        source=str(map_yaml_path),
        bounds_min=lo,
        bounds_max=hi,
        obstacles=tuple(obstacles),
        rooms=tuple(rooms),
        objects=tuple(objects),
        start_pose=start_pose,
        sensor=sensor or SensorConfig(),
        robot=robot or RobotConfig(),
        description=f"walls from occupancy map {Path(map_yaml_path).name}",
    )
    if validate:
        from slim_fg.scene.scene_file import validate_scene

        validate_scene(scene)
    return scene
