"""Batched ray casting against a scene's boxes with an open3d ``RaycastingScene``.

Input: boxes (:class:`slim_fg.scene.model.Box`, upright, rotated about z). Output: for a batch of
rays, the distance to the first surface hit [m] and the index of the box hit, and visibility of
target points seen from origins (is the first hit beyond the point?).

All boxes go into ONE triangle mesh (12 triangles per box, in box order), so the triangle index
of a hit tells the box: ``box_index = primitive_id // 12``. Every query hands all its rays to
open3d in one ``(n_rays, 6)`` ``float32`` tensor; nothing loops over rays in Python.

open3d is imported here (and in the other geometry modules) only, so ``import slim_fg`` stays fast.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.scene.model import Box

#: The 12 triangles of a box over its 8 corners in :meth:`Box.corners` order (bottom face
#: counter-clockwise from above, then the top face). Outward winding.
BOX_TRIANGLES: NDArray[np.int32] = np.array(
    [
        [0, 2, 1], [0, 3, 2],  # bottom (z-)
        [4, 5, 6], [4, 6, 7],  # top (z+)
        [0, 1, 5], [0, 5, 4],  # y- side
        [1, 2, 6], [1, 6, 5],  # x+ side
        [2, 3, 7], [2, 7, 6],  # y+ side
        [3, 0, 4], [3, 4, 7],  # x- side
    ],
    dtype=np.int32,
)  # fmt: skip
TRIANGLES_PER_BOX = 12

#: Corner signs matching :meth:`Box.corners`.
_CORNER_SIGNS = np.array(
    [
        [-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
        [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1],
    ],
    dtype=np.float64,
)  # fmt: skip

#: Rays whose target is closer than this to the origin are treated as visible (no cast) [m].
_MIN_RAY_LENGTH_M = 1e-9


def box_arrays(
    boxes: Sequence[Box],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Stack boxes into arrays ``(centers (m, 3) [m], sizes (m, 3) [m], yaws (m,) [rad])``."""
    if not boxes:
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)
    centers = np.stack([b.center for b in boxes])
    sizes = np.stack([b.size for b in boxes])
    yaws = np.array([b.yaw for b in boxes], dtype=np.float64)
    return centers, sizes, yaws


def box_corners(
    centers: NDArray[np.float64], sizes: NDArray[np.float64], yaws: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Corners of many boxes at once.

    Parameters
    ----------
    centers : (m, 3) box centres [m].
    sizes : (m, 3) full extents along the box axes [m].
    yaws : (m,) rotations about +z [rad].

    Returns
    -------
    (m, 8, 3) corners [m], in :meth:`Box.corners` order.
    """
    local = _CORNER_SIGNS[None, :, :] * (0.5 * sizes[:, None, :])  # (m, 8, 3)
    c, s = np.cos(yaws)[:, None], np.sin(yaws)[:, None]  # (m, 1)
    x = c * local[..., 0] - s * local[..., 1]
    y = s * local[..., 0] + c * local[..., 1]
    return np.stack([x, y, local[..., 2]], axis=-1) + centers[:, None, :]


def box_mesh(boxes: Sequence[Box]) -> tuple[NDArray[np.float32], NDArray[np.uint32]]:
    """One triangle mesh of all boxes: ``(vertices (8m, 3) float32 [m], triangles (12m, 3))``."""
    centers, sizes, yaws = box_arrays(boxes)
    vertices = box_corners(centers, sizes, yaws).reshape(-1, 3)
    offsets = 8 * np.arange(len(boxes), dtype=np.int64)[:, None, None]  # (m, 1, 1)
    triangles = (BOX_TRIANGLES[None, :, :] + offsets).reshape(-1, 3)
    return vertices.astype(np.float32), triangles.astype(np.uint32)


@dataclass(frozen=True)
class RayHits:
    """First hits of a batch of rays.

    Attributes
    ----------
    t_hit_m : (n,) distance along the (unit) ray to the first surface [m]; inf where none.
    box_index : (n,) index of the box hit (into the caster's boxes), -1 where none.
    """

    t_hit_m: NDArray[np.float64]
    box_index: NDArray[np.int64]


class BoxRaycaster:
    """An open3d ``RaycastingScene`` over a list of boxes.

    Parameters
    ----------
    boxes : the occluding boxes.
    ids : optional name of each box (e.g. the scene's obstacle/object ids), for diagnostics.

    Attributes
    ----------
    boxes, ids : as given.
    n_boxes : number of boxes.
    """

    def __init__(self, boxes: Sequence[Box], ids: Sequence[str] | None = None) -> None:
        import open3d

        o3d: Any = open3d
        self.boxes: tuple[Box, ...] = tuple(boxes)
        if ids is None:
            ids = [f"box_{k}" for k in range(len(self.boxes))]
        if len(ids) != len(self.boxes):
            raise ValueError(f"BoxRaycaster: {len(ids)} ids for {len(self.boxes)} boxes")
        self.ids: tuple[str, ...] = tuple(ids)
        self.n_boxes = len(self.boxes)
        self._o3d: Any = o3d
        self._scene: Any = o3d.t.geometry.RaycastingScene()
        self._geometry_id: int | None = None
        if self.boxes:
            vertices, triangles = box_mesh(self.boxes)
            self._geometry_id = int(
                self._scene.add_triangles(o3d.core.Tensor(vertices), o3d.core.Tensor(triangles))
            )

    @property
    def raycasting_scene(self) -> Any:
        """The underlying ``open3d.t.geometry.RaycastingScene``."""
        return self._scene

    def cast(self, origins: NDArray[np.float64], directions: NDArray[np.float64]) -> RayHits:
        """Cast a batch of rays in one open3d call.

        Parameters
        ----------
        origins : (n, 3) or (3,) ray origins [m] (a single origin is broadcast).
        directions : (n, 3) UNIT ray directions.

        Returns
        -------
        :class:`RayHits` with the distance to the first hit [m] and the box hit.
        """
        directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
        n = directions.shape[0]
        origins = np.broadcast_to(np.asarray(origins, dtype=np.float64), (n, 3))
        if n == 0 or self._geometry_id is None:
            return RayHits(np.full(n, np.inf), np.full(n, -1, dtype=np.int64))
        rays = np.empty((n, 6), dtype=np.float32)
        rays[:, :3] = origins
        rays[:, 3:] = directions
        result = self._scene.cast_rays(self._o3d.core.Tensor(rays))
        t_hit = result["t_hit"].numpy().astype(np.float64)
        primitive = result["primitive_ids"].numpy().astype(np.int64)
        hit = np.isfinite(t_hit)
        box_index = np.where(hit, primitive // TRIANGLES_PER_BOX, -1)
        return RayHits(t_hit, box_index)

    def visible(
        self,
        origins: NDArray[np.float64],
        points: NDArray[np.float64],
        *,
        margin_m: float = 0.05,
        own_box: NDArray[np.int64] | None = None,
    ) -> NDArray[np.bool_]:
        """Whether each point is seen from its origin (one batched cast).

        A point is visible if the first surface on the segment origin -> point lies no nearer
        than ``distance - margin_m``, or if that surface belongs to the point's own box. Without
        ``own_box`` this is an any-hit test (open3d ``test_occlusions``) on the shortened
        segments; with it, a nearest-hit cast (``cast_rays``).

        Parameters
        ----------
        origins : (n, 3) or (3,) viewpoints [m].
        points : (n, 3) target points [m].
        margin_m : surfaces within this distance before the point do not block it [m].
        own_box : optional (n,) box index owning each point (-1: none); a first hit on the
            point's own box counts as visible.

        Returns
        -------
        (n,) bool.
        """
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        delta = points - np.asarray(origins, dtype=np.float64)
        distance = np.linalg.norm(delta, axis=1)
        long_enough = distance > _MIN_RAY_LENGTH_M
        unit = np.zeros_like(delta)
        unit[long_enough] = delta[long_enough] / distance[long_enough, None]
        origins_b = np.broadcast_to(np.asarray(origins, dtype=np.float64), points.shape)
        visible = np.ones(points.shape[0], dtype=bool)
        if own_box is None:
            # Any-hit test on the segments [origin, point - margin]: open3d's test_occlusions
            # stops at the first hit (about 5x faster than casting for the nearest one).
            reach = distance - margin_m
            cast = np.flatnonzero(long_enough & (reach > 0.0))
            visible[cast] = ~self.any_hit(origins_b[cast], unit[cast] * reach[cast, None])
            return visible
        hits = self.cast(origins_b[long_enough], unit[long_enough])
        clear = hits.t_hit_m >= distance[long_enough] - margin_m
        own = np.asarray(own_box, dtype=np.int64).reshape(-1)[long_enough]
        clear |= (own >= 0) & (hits.box_index == own)
        visible[long_enough] = clear
        return visible

    def any_hit(
        self, origins: NDArray[np.float64], segments: NDArray[np.float64]
    ) -> NDArray[np.bool_]:
        """Any-hit test of many segments in one open3d call (``test_occlusions``).

        Each segment has its own start, so segments seen from many camera poses (e.g.
        :meth:`slim_fg.sim.effective_region.EffectiveRegion.contains_many`) go in one call.

        Parameters
        ----------
        origins : (n, 3) segment starts [m], one per segment, or (3,) one start for all.
        segments : (n, 3) segment vectors [m] (start -> end).

        Returns
        -------
        (n,) bool, True where a surface lies on ``origin + t * segment`` for some t in [0, 1].

        Raises
        ------
        ValueError
            If ``origins`` is neither (3,), (1, 3) nor (n, 3) for the n segments.
        """
        segments = np.asarray(segments, dtype=np.float64).reshape(-1, 3)
        n = segments.shape[0]
        starts = np.asarray(origins, dtype=np.float64)
        if starts.shape not in ((3,), (1, 3), (n, 3)):
            raise ValueError(
                f"origins must have shape (3,) or ({n}, 3) for {n} segments, got {starts.shape}"
            )
        if n == 0 or self._geometry_id is None:
            return np.zeros(n, dtype=bool)
        rays = np.empty((n, 6), dtype=np.float32)
        rays[:, :3] = starts
        rays[:, 3:] = segments
        result = self._scene.test_occlusions(self._o3d.core.Tensor(rays), tnear=0.0, tfar=1.0)
        return np.asarray(result.numpy(), dtype=bool)
