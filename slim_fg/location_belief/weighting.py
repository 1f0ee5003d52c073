"""Step 4 of Algorithm 1: log weights of stacked particles (measurement + context), bounded.

Input: the beliefs at t-1, the view, Gamma(i), the rooms and the neighbours' particles. Output:
(S, M) unnormalised log weights of the subjects' predicted particles (:class:`Weigher`), and the
bound on the context's ratio per update (:func:`bounded_log_factor`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from slim_fg.location_belief.config import ParticleFilterConfig
from slim_fg.location_belief.particles import ObjectParticles, RoomRegion
from slim_fg.location_belief.potentials import (
    context_potential,
    detection_sigma,
    log_measurement_potential,
    log_room_potential,
)
from slim_fg.observation import Detection, Observation, RegionTest

__all__ = ["Weigher", "bounded_log_factor", "check_beliefs", "detections_by_class"]


def detections_by_class(observation: Observation | None) -> dict[str, NDArray[np.float64]]:
    """Class name -> (D, 3) detected centres [m] of one view ({} without a view)."""
    if observation is None:
        return {}
    grouped: dict[str, list[NDArray[np.float64]]] = {}
    for det in observation.detections:
        if not isinstance(det, Detection):
            raise TypeError(f"Observation.detections must hold Detection objects, got {type(det).__name__}")
        grouped.setdefault(det.class_name, []).append(det.position_m)
    return {c: np.vstack(p) for c, p in grouped.items()}


def check_beliefs(beliefs: Mapping[str, ObjectParticles]) -> int:
    """Check the beliefs' types, names and common M; return M."""
    if not beliefs:
        raise ValueError("beliefs is empty; initialise them with initialize_beliefs(...)")
    sizes = set()
    for key, b in beliefs.items():
        if not isinstance(b, ObjectParticles):
            raise TypeError(f"beliefs[{key!r}] must be ObjectParticles, got {type(b).__name__}")
        if key != b.name:
            raise ValueError(f"beliefs key {key!r} differs from the belief's name {b.name!r}")
        sizes.add(b.n_particles)
    if len(sizes) != 1:
        raise ValueError(f"all beliefs must have the same number of particles M, got {sorted(sizes)}")
    return sizes.pop()


class Weigher:
    """Computes log phi_m + sum log phi_c for stacked particles of a subset of objects."""

    def __init__(
        self,
        beliefs: Mapping[str, ObjectParticles],
        observation: Observation | None,
        detections: dict[str, NDArray[np.float64]],
        gamma: dict[str, list[tuple[str, NDArray[np.float64]]]],
        rooms: dict[str, RoomRegion],
        neighbour_particles: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]],
        config: ParticleFilterConfig,
    ) -> None:
        self.beliefs = beliefs
        self.region: RegionTest | None = None if observation is None else observation.in_region
        self.detections = detections
        self.gamma = gamma
        self.rooms = rooms
        self.neighbour_particles = neighbour_particles
        self.config = config
        self.n_edges = 0
        self.log_context = np.zeros((0, 0))

    def __call__(self, subjects: Sequence[str], positions: NDArray[np.float64]) -> NDArray[np.float64]:
        """(S, M) log weights (unnormalised) for subjects' particles ``positions`` (S, M, 3)."""
        n_s, m = positions.shape[:2]
        logw = np.zeros((n_s, m))
        mcfg = self.config.measurement
        # Measurement: one region test per class over all particles of that class.
        by_class: dict[str, list[int]] = {}
        for row, name in enumerate(subjects):
            by_class.setdefault(self.beliefs[name].class_name, []).append(row)
        for class_name, rows in by_class.items():
            pts = positions[rows].reshape(-1, 3)
            inside: NDArray[np.bool_] | None = None
            if self.region is not None:
                flags = np.asarray(self.region(pts, class_name), dtype=bool).reshape(-1)
                if flags.shape != (pts.shape[0],):
                    raise ValueError(f"Observation.in_region returned shape {flags.shape} for {pts.shape[0]} points")
                inside = flags.reshape(len(rows), m)
            det = self.detections.get(class_name, np.empty((0, 3)))
            for k, row in enumerate(rows):  # objects of one class: sizes may differ
                sigma = detection_sigma(self.beliefs[subjects[row]].spec.size_m, mcfg)
                logw[row] += log_measurement_potential(
                    positions[row], None if inside is None else inside[k], det, sigma, mcfg
                )
        # Context against objects: all edges stacked (kept apart, in ``self.log_context``).
        logm, logw = logw, np.zeros((n_s, m))
        rows_e, x_j, w_j, s_i, s_j, b_e = [], [], [], [], [], []
        room_edges: list[tuple[int, str, NDArray[np.float64]]] = []
        for row, name in enumerate(subjects):
            for other, b in self.gamma.get(name, []):
                if other in self.rooms:
                    room_edges.append((row, other, b))
                    continue
                pos_j, wts_j = self.neighbour_particles[other]
                rows_e.append(row)
                x_j.append(pos_j)
                w_j.append(wts_j)
                s_i.append(self.beliefs[name].spec.size_m)
                s_j.append(self.beliefs[other].spec.size_m)
                b_e.append(b)
        ccfg = self.config.context
        # Edges are stacked by the neighbour's particle count L (M, C, or 1 for a static landmark).
        groups: dict[int, list[int]] = {}
        for e, pos_j in enumerate(x_j):
            groups.setdefault(pos_j.shape[0], []).append(e)
        for _, members in sorted(groups.items()):
            rows_arr = np.asarray([rows_e[e] for e in members], dtype=np.intp)
            phi = context_potential(
                positions[rows_arr],
                np.stack([s_i[e] for e in members]),
                np.stack([x_j[e] for e in members]),
                np.stack([w_j[e] for e in members]),
                np.stack([s_j[e] for e in members]),
                np.stack([b_e[e] for e in members]),
                ccfg,
            )
            with np.errstate(divide="ignore"):
                np.add.at(logw, rows_arr, np.log(phi))
        self.n_edges += len(rows_e)
        # Context against rooms: one membership test per room over all particles.
        if room_edges:
            flat = positions.reshape(-1, 3)
            inside_room = {
                r: self.rooms[r].contains(flat).reshape(n_s, m) for r in sorted({e[1] for e in room_edges})
            }
            with np.errstate(divide="ignore"):
                for row, room_name, b in room_edges:  # a loop over edges to rooms (few)
                    logw[row] += log_room_potential(inside_room[room_name][row], b, ccfg)
        self.log_context = logw
        return logm + logw


def bounded_log_factor(log_factor: NDArray[np.float64], max_ratio: float) -> NDArray[np.float64]:
    """A log factor per particle (S, M) whose ratio between any two particles of a row is bounded.

    Each row is shifted so that its largest finite entry is 0, then clipped below at
    ``-log max_ratio`` (``-inf`` entries too): multiplying it into the weights moves mass between
    two particles by at most ``max_ratio``. ``max_ratio = inf`` returns the input unchanged.
    """
    if not np.isfinite(max_ratio):
        return log_factor
    finite = np.where(np.isfinite(log_factor), log_factor, -np.inf)
    top = np.max(finite, axis=1, keepdims=True) if finite.shape[1] else np.zeros((finite.shape[0], 1))
    top = np.where(np.isfinite(top), top, 0.0)
    result: NDArray[np.float64] = np.maximum(log_factor - top, -np.log(max_ratio))
    return result
