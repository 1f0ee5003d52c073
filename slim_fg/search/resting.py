"""The target's resting surfaces as the belief uses them: observable resting points and view evidence.

Input: the agent's :class:`~slim_fg.search.world.SearchWorld` (its resting-point lattice and which
of its points a reachable camera pose can see), the target class and the belief's measurement
model. Output: an :class:`ObservableResting`, the
:class:`~slim_fg.location_belief.particles.RestingSurfaces` of the target: fresh particles are
drawn on observable resting points (floor and furniture tops that some reachable pose sees) and
carry the log-likelihood of every earlier view, kept per lattice point.

The evidence map: after a view without a detection of the target class, each lattice point (at
the class's centre height) in the view's E adds ``log(max(P_FN / P_TN, CELL_MISS))``: the point
stands for its 0.2 m cell, part of which may lie outside E, so even the paper's perfect detector
(P_FN = 0) leaves a seen cell :data:`CELL_MISS` of its weight; a view
with a target detection leaves the map as it is (its positive evidence lives in the surviving
particles). A point is looked up at its nearest lattice point within
:data:`EVIDENCE_RADIUS_M` (farther points: 0, no evidence).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.location_belief import MeasurementConfig
from slim_fg.observation import Observation
from slim_fg.search.world import TOP_SHARE, SearchWorld

__all__ = ["EVIDENCE_RADIUS_M", "SPREAD_HEIGHT_SCALE", "ObservableResting"]

#: A lattice point stands for its cell (0.2 m x 0.2 m of surface); a view whose E holds the
#: point may still miss an object at the cell's edge (E's boundary crosses the cell), so one
#: negative view leaves a cell at least this share of its weight, whatever the detector's P_FN.
CELL_MISS = 0.1

#: A particle takes the evidence of its nearest lattice point within this distance [m] (the
#: lattice step is 0.2 m, so every resting point has one within 0.15 m).
EVIDENCE_RADIUS_M = 0.3

#: When a particle's mass is spread over nearby lattice points, height differences count this
#: many times more than horizontal ones: a particle on a table top spreads over the table top,
#: not onto the floor under it (tops and floor differ by >= 0.3 m in height, 3 m here).
SPREAD_HEIGHT_SCALE = 10.0
_SPREAD_SCALE = np.array([1.0, 1.0, SPREAD_HEIGHT_SCALE])  # x, y, z weights of a spread distance


class ObservableResting:
    """Observable resting points of one target class, with the evidence of the views so far.

    Parameters
    ----------
    world : the agent's map.
    class_name : the target's class (E and the range depend on it).
    measurement : the belief's measurement model (P_FN, P_TN of a negative view).
    top_share : share of uniform draws (and of the spread's uniform part) on furniture tops; the
        rest goes to the floor (see ``AgentConfig.top_share``).
    """

    def __init__(
        self,
        world: SearchWorld,
        class_name: str,
        measurement: MeasurementConfig,
        top_share: float = TOP_SHARE,
    ) -> None:
        if not 0.0 <= top_share <= 1.0:
            raise ValueError(f"top_share must be in [0, 1], got {top_share}")
        self.world = world
        self.class_name = class_name
        self.top_share = float(top_share)
        self.points = world.resting_points(class_name)  # (F, 3) the lattice at centre height
        self.observable = world.observable_mask(class_name)  # (F,)
        self.log_map = np.zeros(self.points.shape[0])  # (F,) log-likelihood of the views so far
        ratio = measurement.p_fn / measurement.p_tn if measurement.p_tn > 0 else 1.0
        self.negative_log_ratio = float(np.log(max(ratio, CELL_MISS)))
        self._observable_index = np.flatnonzero(self.observable)  # (Q,) the lattice points E can see
        on_top = self._observable_index >= world.floor_points.shape[0]  # free_points: floor first
        n_top, n_floor = int(on_top.sum()), int((~on_top).sum())
        if n_top == 0 or n_floor == 0:  # one kind only: uniform over what there is
            self._uniform_prior = np.ones(on_top.size)
        else:  # (Q,) uniform over each kind, top_share of the total on the tops
            self._uniform_prior = np.where(
                on_top, self.top_share / n_top, (1.0 - self.top_share) / n_floor
            )
        self._tree: Any = None
        self._cell_cache: dict[float, tuple[NDArray[np.float64], NDArray[np.intp]]] = {}

    def add_view(self, observation: Observation) -> None:
        """Fold one view into the evidence map (only views without a target detection count)."""
        if observation.detections_of(self.class_name) or observation.in_region is None:
            return
        candidates = np.flatnonzero(self.observable & np.isfinite(self.log_map))
        if candidates.size == 0:
            return
        inside = np.asarray(observation.in_region(self.points[candidates], self.class_name), dtype=bool)
        self.log_map[candidates[inside]] += self.negative_log_ratio

    def cleared_share(self) -> float:
        """Share of the observable resting points that at least one view has seen."""
        n = int(self.observable.sum())
        return float(np.sum(self.observable & (self.log_map < 0.0)) / n) if n else 0.0

    def spread(
        self,
        positions: NDArray[np.float64],
        weights: NDArray[np.float64],
        bandwidth_m: float,
        uniform_share: float,
        cell_m: float = 0.0,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The belief as mass on the observable lattice, for scoring views (the planner's cloud).

        Each particle's weight is spread over the observable lattice points within 2 x
        ``bandwidth_m`` of it (Gaussian kernel of that std, heights scaled by
        :data:`SPREAD_HEIGHT_SCALE`), in proportion to kernel x the evidence map there, so a
        particle keeps its mass (it already carries its own evidence) but moves it off the cells a
        view has emptied; then ``uniform_share`` of the total is added like the prior
        (``top_share`` of it uniform over the observable tops, the rest over the floor) x
        evidence. A view scored on this cloud sees the area the particles stand for, not how many
        of 100 samples happen to fall in its E.

        Parameters
        ----------
        positions : (M, 3) particle positions [m].
        weights : (M,) normalised particle weights.
        bandwidth_m : kernel standard deviation [m].
        uniform_share : share of the mass spread uniformly (x evidence) over the observable points.
        cell_m : > 0 pools the result into squares of this side [m] per surface height (the
            cells' centroids carry their points' mass): fewer points for the planner to test.

        Returns
        -------
        ``(points (Q, 3), weights (Q,))``: observable lattice points and their normalised mass
        (the particles themselves if no lattice point is observable).
        """
        index = self._observable_index
        w = np.asarray(weights, dtype=np.float64).reshape(-1)
        x = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
        if index.size == 0 or x.shape[0] == 0:
            return x, w
        points = self.points[index]
        evidence = np.exp(self.log_map[index])
        tree = self._spread_tree()
        scaled = x * _SPREAD_SCALE
        neighbours = tree.query_ball_point(scaled, 2.0 * bandwidth_m)
        counts = np.fromiter((len(n) for n in neighbours), dtype=np.intp, count=len(neighbours))
        owner = np.repeat(np.arange(x.shape[0]), counts)
        point = np.fromiter((i for n in neighbours for i in n), dtype=np.intp, count=int(counts.sum()))
        d2 = np.sum((tree.data[point] - scaled[owner]) ** 2, axis=1)  # tree.data: scaled points
        kernel = np.exp(-0.5 * d2 / bandwidth_m**2) * evidence[point]
        total = np.bincount(owner, weights=kernel, minlength=x.shape[0])
        share = np.where(total[owner] > 0.0, kernel / np.where(total[owner] > 0.0, total[owner], 1.0), 0.0)
        mass = np.bincount(point, weights=w[owner] * share, minlength=index.size).astype(np.float64)
        spread_total = float(mass.sum())
        if spread_total <= 0.0:
            mass = evidence.copy()
            spread_total = float(mass.sum())
        uniform = self._uniform_prior * evidence
        mass = mass + uniform_share * spread_total * uniform / max(float(uniform.sum()), 1e-300)
        mass = mass / float(mass.sum())
        if cell_m > 0.0:
            centroids, group = self._cells(cell_m)
            return centroids, np.bincount(group, weights=mass, minlength=centroids.shape[0]).astype(np.float64)
        return points, mass

    def _cells(self, cell_m: float) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
        """Observable points pooled into ``cell_m`` squares per surface height: the cells'
        centroids (G, 3) and each point's cell (Q,). Cached per size."""
        cached = self._cell_cache.get(cell_m)
        if cached is None:
            points = self.points[self._observable_index]
            key = np.column_stack(
                [np.floor(points[:, :2] / cell_m), np.round(points[:, 2] / 0.05)]
            ).astype(np.int64)
            _, group = np.unique(key, axis=0, return_inverse=True)
            group = group.reshape(-1)
            count = np.bincount(group).astype(np.float64)
            centroids = np.column_stack(
                [np.bincount(group, weights=points[:, d]) / count for d in range(3)]
            )
            cached = (centroids, group)
            self._cell_cache[cell_m] = cached
        return cached

    def _spread_tree(self) -> Any:
        if self._tree is None:
            from scipy.spatial import cKDTree

            self._tree = cKDTree(self.points[self._observable_index] * _SPREAD_SCALE)
        return self._tree

    # --- RestingSurfaces ----------------------------------------------------------------------
    def sample(self, n: int, rng: np.random.Generator) -> NDArray[np.float64]:
        """``n`` observable resting points, drawn like the prior (``top_share`` on tops; the
        evidence map then weights them)."""
        return self.world.sample_observable(self.class_name, n, rng, self.top_share)

    def snap(self, points: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """The nearest observable resting point of each point (within 0.6 m), see ``snap_to_observable``."""
        return self.world.snap_to_observable(self.class_name, points)

    def log_evidence(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n,) the evidence map at the nearest lattice point within :data:`EVIDENCE_RADIUS_M`."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if self.points.shape[0] == 0 or pts.shape[0] == 0:
            return np.zeros(pts.shape[0])
        distance, index = self.world.nearest_resting(self.class_name, pts)
        return np.where(distance <= EVIDENCE_RADIUS_M, self.log_map[index], 0.0)
