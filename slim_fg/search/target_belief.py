"""The target's belief as an exact posterior on its observable resting lattice.

Input: the agent's :class:`~slim_fg.search.world.SearchWorld` (the target's observable resting
points, the furniture box and room of each), the target's
:class:`~slim_fg.relation_graph.placement.PlacementPrior` (P(room class), P(support | room)),
the landmarks' particle beliefs, and the views. Output: :class:`TargetPosterior`: mass per
observable resting point, for the planner (its cloud), the display (a deterministic sample) and
the stop rules.

The prior (recomputed whenever the landmark beliefs change)::

    prior(x) = (1 - u) * relational(x) + u * uniform(x)

``uniform`` is the UDS prior (``top_share`` of the mass uniform over furniture tops, the rest
over the floor); ``u`` (:data:`DEFAULT_UNIFORM_SHARE`) keeps every point possible, because
knowledge can be wrong. ``relational`` follows the placement prior generatively: a room instance
of class r holds ``P(r) / n_r`` (n_r rooms of that class); in it, landmark j of class c holds
``P(c | r) / n(c, r)`` of the room's mass (n(c, r): landmarks of class c in the room), spread
uniformly over the observable top of the furniture box j stands for; the rest of the room's mass
("on no tracked support") is spread like the uniform prior over the room's floor and the tops no
landmark claims. Which box a landmark is comes from its particles (each particle votes for the
boxes whose footprint it is near, :data:`MEMBERSHIP_STD_M`), so Known, Unknown and static
landmark beliefs all enter the same way, and a landmark the robot has not localised spreads its
share over the boxes its belief allows.

Each view multiplies in the detector's likelihood (:func:`~slim_fg.location_belief.lattice.view_log_likelihood`)
on the share of every point's 0.2 m cell that E covers (:data:`CELL_SUBPOINTS` sub-points per
cell), so the perfect detector empties a fully seen cell exactly and a half-seen one by half.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.location_belief import MeasurementConfig, ObjectParticles, ObjectSpec
from slim_fg.location_belief.lattice import LatticePosterior, view_log_likelihood
from slim_fg.location_belief.potentials import detection_sigma
from slim_fg.location_belief.resampling import systematic_picks
from slim_fg.observation import Observation
from slim_fg.relation_graph.placement import NO_ROOM, PlacementPrior
from slim_fg.search.world import TOP_SHARE, SearchWorld

__all__ = [
    "CELL_SUBPOINTS",
    "DEFAULT_UNIFORM_SHARE",
    "MEMBERSHIP_STD_M",
    "TargetPosterior",
]

#: Share of the prior spread uniformly (the UDS prior) beside the relational part. Chosen on the
#: apartment probe seeds (docs/search.md).
DEFAULT_UNIFORM_SHARE = 0.3
#: A landmark particle votes for a furniture box with weight exp(-d^2 / 2 s^2), d its distance
#: to the box's footprint [m] (0 inside): s = this.
MEMBERSHIP_STD_M = 0.3
#: A landmark's vote for a box in a room its class does not belong in keeps at least this share
#: of its vote (relative to the landmark's most likely room class): room relations are knowledge,
#: and knowledge can be wrong.
ROOM_FLOOR = 0.1
#: A detection of a landmark class marks the furniture box whose footprint is nearest, if within
#: this distance [m].
DETECTION_TO_BOX_M = 0.5
#: Floor of the particle votes: this much of a vote is spread evenly over the furniture boxes, so
#: that a box the landmarks' particles have left is still possible.
VOTE_FLOOR = 0.2
#: Sub-points per axis of a lattice cell for E's coverage (2 x 2 per cell).
CELL_SUBPOINTS = 2
#: Points of the deterministic sample that stands for the posterior (display, the landmarks'
#: context, the GMM's candidates).
SAMPLE_POINTS = 100


class TargetPosterior:
    """The target's exact posterior over its observable resting points.

    Parameters
    ----------
    world : the agent's map.
    target : the target's spec (class, size).
    measurement : the detector's model (P_TP, P_FP, position noise).
    placement : the target's placement prior; None or not informative: the uniform prior.
    top_share : share of the uniform prior on furniture tops (the rest on the floor).
    uniform_share : ``u`` above.
    class_rooms : landmark class -> {room class: B(R_class,room = In)}, the landmarks'
        relations to the room classes: a landmark not found yet is more likely a box in a room
        its class belongs in (a counter the robot has not seen is one of the kitchen's boxes).
    """

    def __init__(
        self,
        world: SearchWorld,
        target: ObjectSpec,
        measurement: MeasurementConfig,
        placement: PlacementPrior | None = None,
        *,
        top_share: float = TOP_SHARE,
        uniform_share: float = DEFAULT_UNIFORM_SHARE,
        class_rooms: Mapping[str, Mapping[str, float]] | None = None,
    ) -> None:
        if not 0.0 <= uniform_share <= 1.0:
            raise ValueError(f"uniform_share must be in [0, 1], got {uniform_share}")
        self.world = world
        self.target = target
        self.class_name = target.class_name
        self.measurement = measurement
        self.placement = placement if placement is not None and placement.informative else None
        self.uniform_share = float(uniform_share)
        self._class_rooms = {k: dict(v) for k, v in (class_rooms or {}).items()}
        mask = world.observable_mask(target.class_name)
        self.index = np.flatnonzero(mask)  # (Q,) into world.free_points
        self.points = world.resting_points(target.class_name)[self.index]  # (Q, 3)
        self.box = world.resting_box[self.index]  # (Q,) static box, -1 on the floor
        self.room = world.resting_room[self.index]  # (Q,) room, -1 outside every room
        on_top = self.box >= 0
        n_top, n_floor = int(on_top.sum()), int((~on_top).sum())
        if n_top == 0 or n_floor == 0:
            uniform = np.ones(self.index.size)
        else:
            uniform = np.where(on_top, top_share / n_top, (1.0 - top_share) / n_floor)
        self.uniform = uniform / max(float(uniform.sum()), 1e-300) if uniform.size else uniform
        self._boxes = world.scene.static_boxes()
        self._box_room = (
            np.asarray(world.scene.room_at(np.array([b.center for b in self._boxes])), dtype=np.intp)
            if self._boxes else np.zeros(0, np.intp)
        )
        self._box_points = np.bincount(self.box[on_top], minlength=len(self._boxes)) if self._boxes else np.zeros(0)
        n_obstacles = len(world.scene.obstacles)
        #: (B,) static boxes that may be a landmark: furniture, not walls.
        self._furniture = np.array(
            [k >= n_obstacles or world.scene.obstacles[k].kind != "wall" for k in range(len(self._boxes))],
            dtype=bool,
        )
        #: landmark class -> (B,) boxes a detection of the class landed on.
        self._found: dict[str, NDArray[np.bool_]] = {}
        #: landmark class -> (B,) log factor of "the box is one" from views that saw it without.
        self._not_class: dict[str, NDArray[np.float64]] = {}
        step = float(world.config.free_space_step_m)
        ticks = (np.arange(CELL_SUBPOINTS) + 0.5) / CELL_SUBPOINTS - 0.5
        grid = np.stack(np.meshgrid(ticks, ticks, indexing="ij"), axis=-1).reshape(-1, 2) * step
        self._cell_offsets = np.column_stack([grid, np.zeros(grid.shape[0])])  # (K, 3)
        self.sigma = detection_sigma(target.size_m, measurement)
        sensor = world.scene.sensor
        far = world.region.max_range_m(target.class_name)
        near = float(sensor.min_range_m)
        self.region_volume_m3 = (
            4.0 / 3.0 * np.tan(0.5 * sensor.hfov_rad) * np.tan(0.5 * sensor.vfov_rad) * (far**3 - near**3)
        )
        self._max_range = far
        if not self.index.size:
            raise ValueError(f"no observable resting point for {self.class_name!r}: no lattice posterior")
        self.posterior = LatticePosterior(self.points, self.prior({}))

    # --- prior -----------------------------------------------------------------------------
    def _particle_votes(self, landmarks: Mapping[str, ObjectParticles]) -> dict[str, NDArray[np.float64]]:
        """Landmark class -> (B,) the class's landmark particles' votes per furniture box (mean over
        its instances of each belief's share near the box, normalised over boxes)."""
        beliefs = list(landmarks.values())
        if not beliefs:
            return {}
        furniture = np.flatnonzero(self._furniture)
        votes = np.zeros((len(beliefs), len(self._boxes)))  # (L, B)
        if furniture.size:
            xy = np.concatenate([b.positions[:, :2] for b in beliefs])  # (N, 2), all landmarks' particles
            weights = np.concatenate([b.weights for b in beliefs])
            starts = np.cumsum([0] + [b.positions.shape[0] for b in beliefs[:-1]])
            near = np.exp(-0.5 * self._footprint_d2(xy) / MEMBERSHIP_STD_M**2) * weights  # (F, N)
            votes[:, furniture] = np.add.reduceat(near, starts, axis=1).T
        total = votes.sum(axis=1, keepdims=True)
        np.divide(votes, total, out=votes, where=total > 0)
        out: dict[str, list[NDArray[np.float64]]] = {}
        for belief, row in zip(beliefs, votes):
            out.setdefault(belief.class_name, []).append(row)
        return {c: np.mean(v, axis=0) for c, v in out.items()}

    def _footprint_d2(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """(F, M) squared distance [m2] from each of ``xy`` (M, 2) to each furniture footprint (0
        inside)."""
        centres, rotations, halves = self._footprints
        ox = xy[None, :, 0] - centres[:, 0, None]  # (F, M) [m]
        oy = xy[None, :, 1] - centres[:, 1, None]
        lx = np.abs(ox * rotations[:, 0, 0, None] + oy * rotations[:, 1, 0, None]) - halves[:, 0, None]
        ly = np.abs(ox * rotations[:, 0, 1, None] + oy * rotations[:, 1, 1, None]) - halves[:, 1, None]
        lx, ly = np.maximum(lx, 0.0), np.maximum(ly, 0.0)
        result: NDArray[np.float64] = lx * lx + ly * ly
        return result

    @cached_property
    def _footprints(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The furniture boxes' footprints: centres (F, 2), rotations (F, 2, 2), half sizes (F, 2)."""
        boxes = [self._boxes[b] for b in np.flatnonzero(self._furniture)]
        if not boxes:
            return np.zeros((0, 2)), np.zeros((0, 2, 2)), np.zeros((0, 2))
        return (
            np.array([b.center[:2] for b in boxes], dtype=np.float64),
            np.array([b.rotation[:2, :2] for b in boxes], dtype=np.float64),
            np.array([0.5 * np.asarray(b.size[:2]) for b in boxes], dtype=np.float64),
        )

    def box_classes(self, landmarks: Mapping[str, ObjectParticles]) -> dict[str, NDArray[np.float64]]:
        """Landmark class -> (B,) P(furniture box b is a landmark of that class).

        A box where a detection of the class landed is one (probability 1). The class's other
        instances (its landmark count minus the boxes found) are spread over the furniture boxes
        not found to be another class, in proportion to the class's particle votes (plus a floor),
        its relation to the box's room, and the views' negative evidence (a box inside E for the
        class with no detection of it keeps P_FN of its odds).
        """
        out: dict[str, NDArray[np.float64]] = {}
        if not self._boxes:
            return out
        votes = self._particle_votes(landmarks)
        counts: dict[str, int] = {}
        for belief in landmarks.values():
            counts[belief.class_name] = counts.get(belief.class_name, 0) + 1
        found_any = np.zeros(len(self._boxes), dtype=bool)
        for c in counts:
            found_any |= self._found.get(c, np.zeros(len(self._boxes), dtype=bool))
        rooms = self.world.scene.rooms
        box_room_class = [rooms[k].class_name if k >= 0 else None for k in self._box_room]
        floor = VOTE_FLOOR / max(int(self._furniture.sum()), 1)
        for c, n in counts.items():  # a loop over landmark classes
            found = self._found.get(c, np.zeros(len(self._boxes), dtype=bool))
            p = found.astype(np.float64)
            missing = max(n - int(found.sum()), 0)
            if missing:
                w = (votes.get(c, np.zeros(len(self._boxes))) + floor) * self._furniture * ~found_any
                relation = self._class_rooms.get(c)
                if relation:
                    best = max(max(relation.values()), 1e-12)
                    w = w * np.array([
                        max(relation.get(rc, 0.0) / best, ROOM_FLOOR) if rc is not None else ROOM_FLOOR
                        for rc in box_room_class
                    ])
                w = w * np.exp(self._not_class.get(c, np.zeros(len(self._boxes))))
                if w.sum() > 0:
                    p = p + np.minimum(missing * w / w.sum(), 1.0)
            out[c] = p
        return out

    def prior(self, landmarks: Mapping[str, ObjectParticles]) -> NDArray[np.float64]:
        """(Q,) the prior mass: (1 - u) relational + u uniform (see the module docstring)."""
        if self.placement is None:
            return self.uniform.copy()
        relational = self._relational(landmarks)
        total = float(relational.sum())
        if not total > 0.0:
            return self.uniform.copy()
        return (1.0 - self.uniform_share) * relational / total + self.uniform_share * self.uniform

    def _relational(self, landmarks: Mapping[str, ObjectParticles]) -> NDArray[np.float64]:
        placement = self.placement
        assert placement is not None
        rooms = self.world.scene.rooms
        n_rooms = max(len(rooms), 1)
        if placement.rooms == (NO_ROOM,) or not rooms:
            room_mass = np.full(n_rooms, 1.0 / n_rooms)
            room_class_index = np.zeros(n_rooms, dtype=np.intp)
            point_room = np.where(self.room >= 0, self.room, 0) if rooms else np.zeros(self.room.size, np.intp)
            box_room = np.where(self._box_room >= 0, self._box_room, 0) if rooms else np.zeros(len(self._boxes), np.intp)
        else:
            classes = [r.class_name for r in rooms]
            count = {c: classes.count(c) for c in classes}
            room_mass = np.array([placement.room_probability(c) / count[c] for c in classes])
            room_class_index = np.array(
                [placement.rooms.index(c) if c in placement.rooms else -1 for c in classes], dtype=np.intp
            )
            point_room, box_room = self.room, self._box_room
        n_boxes = len(self._boxes)
        box_mass = np.zeros(n_boxes)
        claimed = np.zeros(n_boxes)
        valid = box_room >= 0
        for c, p in self.box_classes(landmarks).items():  # a loop over landmark classes
            claimed += p
            if c not in placement.supports or not valid.any():
                continue
            s = placement.supports.index(c)
            per_room = np.zeros(n_rooms)  # expected boxes of class c per room
            np.add.at(per_room, box_room[valid], p[valid])
            rc = room_class_index[box_room[valid]]
            p_support = np.where(rc >= 0, placement.support_given_room[np.maximum(rc, 0), s], 0.0)
            share = room_mass[box_room[valid]] * p_support / np.maximum(per_room[box_room[valid]], 1.0)
            box_mass[valid] += p[valid] * share
        mass = np.zeros(self.index.size)
        on_top = self.box >= 0
        if n_boxes:
            per_point = np.where(self._box_points > 0, box_mass / np.maximum(self._box_points, 1), 0.0)
            mass[on_top] = per_point[self.box[on_top]]
        # the rest of each room: floor and unclaimed tops, like the uniform prior
        rest_weight = self.uniform.copy()
        if n_boxes:
            rest_weight[on_top] *= np.maximum(0.0, 1.0 - claimed[self.box[on_top]])
        on_boxes = np.zeros(n_rooms)  # every box's mass, seen or not: an unseen top's share is
        np.add.at(on_boxes, box_room[valid], box_mass[valid])  # dropped (the target is findable)
        inside = point_room >= 0
        for r in range(n_rooms):  # a loop over rooms (few)
            here = inside & (point_room == r)
            rest = max(float(room_mass[r] - on_boxes[r]), 0.0)
            if rest <= 0.0 or not here.any():
                continue
            w = rest_weight[here]
            if not w.sum() > 0.0:
                w = self.uniform[here]
            mass[here] += rest * w / w.sum()
        return mass

    def observe_landmarks(self, observation: Observation, classes: Sequence[str]) -> None:
        """Fold one view into the box map: which furniture box a detection of each landmark class
        landed on, and which boxes E saw without a detection of the class."""
        if not self._boxes:
            return
        n_boxes = len(self._boxes)
        centres = np.array([b.center for b in self._boxes])
        for c in classes:  # a loop over landmark classes
            found = self._found.setdefault(c, np.zeros(n_boxes, dtype=bool))
            hits = observation.detections_of(c)
            near_hit = np.zeros(n_boxes, dtype=bool)
            for det in hits:
                d = self._footprint_distance(det.position_m[:2])
                b = int(np.argmin(d))
                if d[b] <= DETECTION_TO_BOX_M:
                    found[b] = True
                    near_hit[b] = True
            if observation.in_region is None:
                continue
            seen = np.asarray(observation.in_region(centres, c), dtype=bool) & self._furniture & ~near_hit
            if seen.any():
                miss = max(1.0 - self.measurement.p_tp, 0.0)
                with np.errstate(divide="ignore"):
                    step = np.log(miss)
                self._not_class.setdefault(c, np.zeros(n_boxes))[seen] += step

    def _footprint_distance(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """(B,) distance [m] from a point (2,) to each furniture box's footprint (0 inside; inf for
        walls)."""
        out = np.full(len(self._boxes), np.inf)
        point = np.asarray(xy, dtype=np.float64).reshape(1, 2)
        out[self._furniture] = np.sqrt(self._footprint_d2(point)[:, 0])
        return out

    def refresh_prior(self, landmarks: Mapping[str, ObjectParticles]) -> None:
        """Recompute the prior from the landmarks' current beliefs (the views' evidence stays)."""
        if self.placement is not None:
            self.posterior.set_prior(self.prior(landmarks))

    # --- views -------------------------------------------------------------------------------
    def _cells_near(self, cameras: NDArray[np.float64]) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
        """The points a view from any of ``cameras`` (k, 3) may cover (within range + 0.3 m, not yet
        ruled out), and their cells' sub-points: ``(idx (a,), sub (a K, 3))``."""
        d = np.linalg.norm(self.points[:, None, :] - cameras[None, :, :], axis=-1)  # (Q, k) [m]
        near = np.any(d <= self._max_range + 0.3, axis=1) & np.isfinite(self.posterior.log_likelihood)
        idx = np.flatnonzero(near)
        sub = (self.points[idx, None, :] + self._cell_offsets[None]).reshape(-1, 3)
        return idx, sub

    def coverage(self, observation: Observation) -> NDArray[np.float64]:
        """(Q,) share of each point's cell inside the view's E (sub-points per cell)."""
        c = np.zeros(self.index.size)
        if observation.in_region is None:
            return c
        idx, sub = self._cells_near(observation.camera_pose[None, :3, 3])
        if idx.size == 0:
            return c
        inside = np.asarray(observation.in_region(sub, self.class_name), dtype=bool)
        c[idx] = inside.reshape(idx.size, -1).mean(axis=1)
        return c

    def seen_mass_many(self, T_world_camera: NDArray[np.float64]) -> NDArray[np.float64]:
        """(k,) the posterior mass the view from each of ``T_world_camera`` (k, 4, 4) would
        remove under the paper's perfect detector: the weights times each cell's share inside E
        (:meth:`coverage`'s sub-points), so that it equals ``coverage(view) @ weights``."""
        T = np.asarray(T_world_camera, dtype=np.float64).reshape(-1, 4, 4)
        if T.shape[0] == 0:
            return np.zeros(0)
        idx, sub = self._cells_near(T[:, :3, 3])
        if idx.size == 0:
            return np.zeros(T.shape[0])
        inside = self.world.region.contains_many(T, sub, self.class_name)  # (k, a K)
        share = inside.reshape(T.shape[0], idx.size, -1).mean(axis=2)  # (k, a)
        result: NDArray[np.float64] = share @ self.weights[idx]
        return result

    def add_view(self, observation: Observation) -> None:
        """Multiply in the view's likelihood (its E's coverage and its target detections)."""
        detections = np.array(
            [d.position_m for d in observation.detections_of(self.class_name)], dtype=np.float64
        ).reshape(-1, 3)
        ll = view_log_likelihood(
            self.coverage(observation),
            self.points,
            detections,
            p_tp=self.measurement.p_tp,
            p_fp=self.measurement.p_fp,
            sigma_m=self.sigma,
            region_volume_m3=self.region_volume_m3,
        )
        self.posterior.add_log_likelihood(ll)

    # --- reading -----------------------------------------------------------------------------
    @property
    def weights(self) -> NDArray[np.float64]:
        """(Q,) posterior mass per observable resting point."""
        return self.posterior.weights

    def cloud(
        self, min_share: float = 1e-7, cell_m: float = 0.0
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(points (q, 3), weights (q,))``: the points holding mass (> ``min_share`` of the
        largest), renormalised: what the planner scores views on. ``cell_m`` > 0 pools them into
        squares of that side per surface height (each cell's mass at its mass-weighted centroid):
        fewer points for the planner's E tests."""
        w = self.weights
        keep = w > min_share * float(w.max())
        points, mass = self.points[keep], w[keep] / w[keep].sum()
        if cell_m <= 0.0:
            return points, mass
        key = np.column_stack([np.floor(points[:, :2] / cell_m), np.round(points[:, 2] / 0.05)]).astype(np.int64)
        _, group = np.unique(key, axis=0, return_inverse=True)
        group = group.reshape(-1)
        total = np.bincount(group, weights=mass).astype(np.float64)
        centroid = np.column_stack([np.bincount(group, weights=mass * points[:, d]) for d in range(3)])
        return centroid / total[:, None], total

    def sample(self, n: int = SAMPLE_POINTS) -> ObjectParticles:
        """A static particle belief of ``n`` distinct points standing for the posterior, for
        display and the landmarks' context potential: the points deterministic systematic
        resampling picks (spread like the mass), then the heaviest others until there are
        ``n``; each keeps its posterior mass as its weight."""
        w = self.weights
        n = min(n, w.size)
        picks = np.unique(systematic_picks(w, n))
        if picks.size < n:
            rest = np.setdiff1d(np.argsort(-w, kind="stable"), picks, assume_unique=True)
            picks = np.concatenate([picks, rest[: n - picks.size]])
        with np.errstate(divide="ignore"):
            log_w = np.log(w[picks])
        if not np.any(np.isfinite(log_w)):
            log_w = np.zeros(picks.size)
        return ObjectParticles(self.target, self.points[picks], log_w, static=True)

    def mass_within(self, position: NDArray[np.float64], radius_m: float) -> float:
        """Posterior mass within ``radius_m`` of ``position`` (3,) [m]."""
        near = np.linalg.norm(self.points - np.asarray(position, dtype=np.float64), axis=1) <= radius_m
        return float(self.weights[near].sum())

    def mass_by_room(self) -> dict[str, float]:
        """Room id -> posterior mass (``""``: outside every room)."""
        rooms = self.world.scene.rooms
        w = self.weights
        out = {r.id: float(w[self.room == k].sum()) for k, r in enumerate(rooms)}
        out[""] = float(w[self.room < 0].sum())
        return out

    def describe(self) -> dict[str, Any]:
        """Diagnostics: points, resets, largest point mass."""
        return {"points": int(self.index.size), "resets": int(self.posterior.resets),
                "max_mass": float(self.weights.max())}


def placement_classes(landmarks: Sequence[ObjectSpec]) -> tuple[str, ...]:
    """The support classes of a placement prior for these landmarks (sorted, distinct)."""
    return tuple(sorted({lm.class_name for lm in landmarks}))
