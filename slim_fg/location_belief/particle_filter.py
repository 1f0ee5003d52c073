"""Algorithm 1 of SLiM: one particle-filter update of every object's location belief at once.

Input: the beliefs at t-1 (name -> :class:`ObjectParticles`), the view's
:class:`~slim_fg.observation.Observation` (camera pose, detections, region test E), the relation
marginals B(R_ij) (anything with ``belief(subject, obj) -> (6,)``), the rooms and free space.
Output: the beliefs at t (a :class:`BeliefUpdate` with diagnostics, or the dict alone from
:func:`update_beliefs`).

For every object i that is not static:

1. resample M particles from o^i_{t-1} by weight (systematic by default);
2. predict: add the Gaussian step of phi_p (per class: furniture small, movable larger);
3. reinvigorate: overwrite a documented share of the particles with draws from rooms,
   related objects, the class's detections and free space (:mod:`.reinvigoration`);
4. weight: ``log alpha = log phi_m + sum_{j in Gamma(i)} log phi_c(o^i_t, o^j_{t-1})`` with j's
   *previous* weighted particles (so the update of each object does not depend on the order in
   which the others are processed), Gamma(i) = {j : 1 - B(R_ij = Disjoint) > 0.2}, rooms as
   fixed regions; normalise with ``logsumexp``;
5. if every weight vanished: re-draw all M particles from the reinvigoration sources and weight
   them again; if they vanish too, keep them with uniform weights (never NaN).

All particles of all objects are processed in stacked arrays; the pairwise context terms of all
edges are (E, M, L) arrays (L = M, or C representatives). Python loops run over objects, classes,
rooms and edge chunks only. Each object draws from its own generator, keyed by its name and one
draw from ``rng``, so a permutation of the input permutes the output.
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import logsumexp

from slim_fg.location_belief.config import ParticleFilterConfig
from slim_fg.location_belief.neighbours import DictRelationBeliefs, RelationBeliefs, neighbourhoods
from slim_fg.location_belief.particles import (
    FreeSpaceSampler,
    ObjectParticles,
    RestingSurfaces,
    RoomRegion,
    free_space_sampler,
    prediction_sigma,
)
from slim_fg.location_belief.potentials import (
    detection_sigma,
    predict_positions,
)
from slim_fg.location_belief.reinvigoration import NeighbourSource, RoomSource, draw_reinvigoration
from slim_fg.location_belief.resampling import resample, systematic_resample
from slim_fg.location_belief.weighting import (
    Weigher,
    bounded_log_factor,
    check_beliefs,
    detections_by_class,
)
from slim_fg.observation import Detection, Observation, RegionTest
from slim_fg.relation_graph.relations import Relation

__all__ = [
    "BeliefEnvironment",
    "BeliefUpdate",
    "DictRelationBeliefs",
    "LocationBelief",
    "RelationBeliefs",
    "bounded_log_factor",
    "filter_step",
    "neighbourhoods",
    "update_beliefs",
]

#: The default settings (a module-level singleton: configs are frozen).
DEFAULT_FILTER_CONFIG = ParticleFilterConfig()


@dataclass(frozen=True)
class BeliefEnvironment:
    """What the filter knows of the map: rooms (fixed regions) and free space.

    Attributes
    ----------
    rooms : the rooms, as fixed regions in the context potential and reinvigoration sources.
    free_space : sampler ``(n, rng) -> (n, 3)`` or (F, 3) free points [m]; None disables the
        uniform share of reinvigoration.
    resting : object name -> :class:`~slim_fg.location_belief.particles.RestingSurfaces`: for
        these objects (the search target) fresh particles are placed on observable resting
        surfaces and carry the earlier views' evidence.
    """

    rooms: tuple[RoomRegion, ...] = ()
    free_space: FreeSpaceSampler | None = None
    resting: Mapping[str, RestingSurfaces] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "rooms", tuple(self.rooms))
        names = [r.name for r in self.rooms]
        if len(set(names)) != len(names):
            raise ValueError(f"room names must be unique, got {names}")
        object.__setattr__(self, "free_space", free_space_sampler(self.free_space))


@dataclass(frozen=True)
class BeliefUpdate:
    """Result of one update.

    Attributes
    ----------
    beliefs : name -> belief at t, in the input order.
    neighbours : name -> Gamma(i) (object and room names, sorted), for updated objects.
    effective_sample_size : name -> ESS of the new weights (static objects: M).
    reset : names whose weights all vanished and whose particles were all re-drawn.
    n_edges : number of object-object context edges evaluated.
    """

    beliefs: dict[str, ObjectParticles]
    neighbours: dict[str, tuple[str, ...]] = field(default_factory=dict)
    effective_sample_size: dict[str, float] = field(default_factory=dict)
    reset: tuple[str, ...] = ()
    n_edges: int = 0


@functools.lru_cache(maxsize=4096)
def _name_key(name: str) -> tuple[int, ...]:
    """Four 32-bit words of the name's SHA-256: a stable spawn key."""
    return tuple(int(w) for w in np.frombuffer(hashlib.sha256(name.encode("utf-8")).digest()[:16], dtype=np.uint32))


def _keyed_rng(base_seed: int, name: str) -> np.random.Generator:
    """A generator determined by the update's seed and the entity name (not by the order)."""
    return np.random.default_rng(np.random.SeedSequence(entropy=base_seed, spawn_key=_name_key(name)))


def filter_step(
    beliefs: Mapping[str, ObjectParticles],
    observation: Observation | None,
    marginals: RelationBeliefs | None,
    *,
    environment: BeliefEnvironment = BeliefEnvironment(),
    config: ParticleFilterConfig = DEFAULT_FILTER_CONFIG,
    rng: np.random.Generator,
    neighbours: Mapping[str, Sequence[tuple[str, NDArray[np.float64]]]] | None = None,
) -> BeliefUpdate:
    """One update of Algorithm 1 over all objects, with diagnostics.

    Parameters
    ----------
    beliefs : name -> belief at t-1 (all with the same M).
    observation : the view (camera pose, detections, region test E); None for a prediction-only
        step with context (no measurement).
    marginals : relation marginals (``belief(subject, obj) -> (6,)``); None disables context.
    environment : rooms and free space.
    config : the model's settings.
    rng : one draw seeds the per-object generators.
    neighbours : Gamma(i) precomputed by :func:`neighbourhoods` for these names, rooms,
        marginals and threshold (the marginals do not change between views, so
        :class:`LocationBelief` computes it once); None computes it here.

    Returns
    -------
    BeliefUpdate
    """
    m = check_beliefs(beliefs)
    names = list(beliefs)
    rooms = {r.name: r for r in environment.rooms}
    clash = sorted(set(rooms) & set(names))
    if clash:
        raise ValueError(f"names used both by an object and a room: {clash}")
    base_seed = int(rng.integers(0, 2**63 - 1))
    active = [n for n in names if not beliefs[n].static]
    ccfg, rcfg = config.context, config.reinvigoration
    if neighbours is None:
        gamma = neighbourhoods(names, sorted(rooms), marginals, ccfg.neighbour_threshold, subjects=active)
    else:
        missing = [n for n in active if n not in neighbours]
        if missing:
            raise ValueError(f"neighbours lacks Gamma(i) for {missing}; recompute it with neighbourhoods(...)")
        gamma = {n: list(neighbours[n]) for n in active}
    detections = detections_by_class(observation)

    # One generator per object, keyed by its name; in the representative mode each object's
    # C representatives are its generator's first draw (for every object, needed or not). A
    # static landmark (all M particles at its prior) is one particle of weight 1 to the others.
    rngs = {n: _keyed_rng(base_seed, n) for n in names}
    weights = {n: beliefs[n].weights for n in names}
    neighbour_particles: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
    for j in names:
        bj = beliefs[j]
        if bj.static and np.all(bj.positions == bj.positions[0]):
            neighbour_particles[j] = (bj.positions[:1], np.ones(1))  # M copies of the prior: one
        elif ccfg.mode == "full":
            neighbour_particles[j] = (bj.positions, weights[j])
        else:
            c = ccfg.n_representatives
            idx = systematic_resample(weights[j], rng=rngs[j], n=c)
            neighbour_particles[j] = (bj.positions[idx], np.full(c, 1.0 / c))

    def sources(name: str) -> tuple[list[RoomSource], list[NeighbourSource]]:
        room_src, nb_src = [], []
        for other, b in gamma.get(name, []):
            if other in rooms:
                room_src.append(RoomSource(rooms[other], float(b[Relation.IN])))
            else:
                ob = beliefs[other]
                nb_src.append(NeighbourSource(ob.positions, weights[other], ob.spec.size_m, b))
        return room_src, nb_src

    def _fresh_particles(
        name: str, n_rel: int, n_unif: int, n_det: int, det: NDArray[np.float64], g: np.random.Generator
    ) -> NDArray[np.float64]:
        """Reinvigoration draws of one object; on observable resting surfaces where it has them."""
        b = beliefs[name]
        resting = environment.resting.get(name)
        room_src, nb_src = sources(name)
        fresh = draw_reinvigoration(
            n_rel,
            n_unif,
            n_det,
            size_i=b.spec.size_m,
            rooms=room_src,
            neighbours=nb_src,
            free_space=environment.free_space if resting is None else resting.sample,
            detected_positions=det,
            detection_sigma_m=detection_sigma(b.spec.size_m, config.measurement),
            config=ccfg,
            rng=g,
        )
        placed = fresh.shape[0] - n_det  # relational and uniform draws; detection draws come last
        if resting is not None and placed > 0:
            snapped, ok = resting.snap(fresh[:placed])
            if not ok.all():
                snapped[~ok] = resting.sample(int((~ok).sum()), g)
            fresh[:placed] = snapped
        return fresh

    # Steps 1-3 per object (own generator): resample, predict, reinvigorate.
    n_re = round(rcfg.fraction * m)
    n_uniform = round(rcfg.uniform_share * n_re)
    predicted = np.empty((len(active), m, 3))
    prev_context = np.zeros((len(active), m))  # log phi_c each particle had (0: fresh)
    fresh_evidence = np.zeros((len(active), m))  # earlier views' evidence a particle takes on
    for row, name in enumerate(active):  # a loop over objects; each step is vectorised over M
        b, g = beliefs[name], rngs[name]
        idx = resample(weights[name], config.resampler, rng=g)
        if b.log_context is not None:
            prev_context[row] = b.log_context[idx]
        x = predict_positions(b.positions[idx], prediction_sigma(b.spec, config.prediction), rng=g)
        resting = environment.resting.get(name)
        if resting is not None:
            # The step keeps an object on the resting lattice, its hypothesis space (else it
            # drifts off a table edge into the air or into a cabinet's footprint, where no view
            # sees it and no evidence is).
            snapped, on_surface = resting.snap(x)
            x[on_surface] = snapped[on_surface]
            # A survivor's weight holds the earlier views' evidence at its old position; the
            # prediction step moves it, so it takes the change of that evidence with it (a
            # particle that drifts into a region the views emptied is emptied too).
            before = resting.log_evidence(b.positions[idx])
            after = resting.log_evidence(x)
            with np.errstate(invalid="ignore"):
                fresh_evidence[row] = np.where(np.isfinite(before), after - before, after)
        det = detections.get(b.class_name, np.empty((0, 3)))
        n_det = round(rcfg.detection_fraction * m) if det.shape[0] else 0
        n_fresh = n_re if resting is None else round(rcfg.resting_fraction * m)
        n_unif = n_uniform if resting is None else round(rcfg.resting_uniform_share * n_fresh)
        fresh = _fresh_particles(name, n_fresh - n_unif, n_unif, n_det, det, g)
        if fresh.shape[0]:
            slots = g.permutation(m)[: fresh.shape[0]]  # random distinct slots
            x[slots] = fresh
            prev_context[row, slots] = 0.0
            if resting is not None:
                fresh_evidence[row, slots] = resting.log_evidence(fresh)
        predicted[row] = x

    # Step 4: weights of all particles of all objects at once.
    weigher = Weigher(beliefs, observation, detections, gamma, rooms, neighbour_particles, config)
    logw = weigher(active, predicted) if active else np.zeros((0, m))
    log_context = weigher.log_context if active else np.zeros((0, m))
    if active:
        applied = log_context
        if not ccfg.compounding:
            # The context enters each particle once: a surviving particle gets only the change
            # since its last update, a fresh one (reinvigorated, no history) the whole context.
            applied = log_context - np.where(
                np.isfinite(prev_context) & np.isfinite(log_context), prev_context, 0.0
            )
        logw = logw - log_context + bounded_log_factor(applied, ccfg.max_ratio) + fresh_evidence
    totals = logsumexp(logw, axis=1) if active else np.zeros(0)

    # Step 5: objects whose weights all vanished are re-drawn from their sources.
    reset = [active[r] for r in np.flatnonzero(~np.isfinite(totals))]
    if reset:
        share_det = rcfg.detection_fraction / max(rcfg.fraction + rcfg.detection_fraction, 1e-12)
        rows = [active.index(n) for n in reset]
        for row, name in zip(rows, reset, strict=True):
            b, g = beliefs[name], rngs[name]
            det = detections.get(b.class_name, np.empty((0, 3)))
            n_det = round(share_det * m) if det.shape[0] else 0
            share = rcfg.uniform_share if name not in environment.resting else rcfg.resting_uniform_share
            n_unif = round(share * (m - n_det))
            fresh = _fresh_particles(name, m - n_det - n_unif, n_unif, n_det, det, g)
            predicted[row, : fresh.shape[0]] = fresh[:m]
            fresh_evidence[row] = 0.0
            if name in environment.resting:
                fresh_evidence[row] = environment.resting[name].log_evidence(predicted[row])
        n_edges = weigher.n_edges
        logw[rows] = weigher(reset, predicted[rows])  # all fresh: the full context, once
        log_context[rows] = weigher.log_context
        logw[rows] += bounded_log_factor(weigher.log_context, ccfg.max_ratio) - weigher.log_context
        logw[rows] += fresh_evidence[rows]
        weigher.n_edges = n_edges  # count each edge once in the diagnostics
        totals[rows] = logsumexp(logw[rows], axis=1)
        dead = ~np.isfinite(totals)
        logw[dead] = 0.0  # every re-drawn particle impossible too: keep them, uniform weights
        totals[dead] = np.log(m)

    new: dict[str, ObjectParticles] = {}
    ess: dict[str, float] = {}
    rows_of = {n: r for r, n in enumerate(active)}
    for name in names:
        b = beliefs[name]
        if b.static:
            new[name] = b
            ess[name] = b.effective_sample_size()
            continue
        r = rows_of[name]
        new[name] = b._with_normalised(predicted[r], logw[r] - totals[r], log_context[r])
        ess[name] = new[name].effective_sample_size()
    return BeliefUpdate(
        beliefs=new,
        neighbours={n: tuple(o for o, _ in gamma[n]) for n in active},
        effective_sample_size=ess,
        reset=tuple(reset),
        n_edges=weigher.n_edges,
    )


def update_beliefs(
    beliefs: Mapping[str, ObjectParticles],
    observation: Observation | None,
    marginals: RelationBeliefs | None,
    *,
    environment: BeliefEnvironment = BeliefEnvironment(),
    config: ParticleFilterConfig = DEFAULT_FILTER_CONFIG,
    rng: np.random.Generator,
    neighbours: Mapping[str, Sequence[tuple[str, NDArray[np.float64]]]] | None = None,
) -> dict[str, ObjectParticles]:
    """One update of Algorithm 1; returns the new beliefs (see :func:`filter_step`)."""
    return filter_step(
        beliefs, observation, marginals, environment=environment, config=config, rng=rng, neighbours=neighbours
    ).beliefs


class LocationBelief:
    """Class form of the filter: owns the beliefs, the marginals, the map and a generator.

    ``LocationBelief(beliefs, marginals, environment=..., config=..., rng=...).update(obs)`` is
    :func:`filter_step` with the stored state (the procedure and class forms agree exactly for
    the same generator state).
    """

    def __init__(
        self,
        beliefs: Mapping[str, ObjectParticles],
        marginals: RelationBeliefs | None,
        *,
        environment: BeliefEnvironment = BeliefEnvironment(),
        config: ParticleFilterConfig = DEFAULT_FILTER_CONFIG,
        rng: np.random.Generator,
    ) -> None:
        check_beliefs(beliefs)
        self.beliefs: dict[str, ObjectParticles] = dict(beliefs)
        self.marginals = marginals
        self.environment = environment
        self.config = config
        self.rng = rng
        self.last_update: BeliefUpdate | None = None
        self._gamma = neighbourhoods(
            list(self.beliefs), [r.name for r in environment.rooms], marginals, config.context.neighbour_threshold
        )

    def update(self, observation: Observation | None) -> BeliefUpdate:
        """Run one update with ``observation`` and keep the new beliefs."""
        result = filter_step(
            self.beliefs,
            observation,
            self.marginals,
            environment=self.environment,
            config=self.config,
            rng=self.rng,
            neighbours=self._gamma,
        )
        self.beliefs = result.beliefs
        self.last_update = result
        return result

    def update_from(
        self, camera_pose: ArrayLike, detections: Sequence[Detection], in_region: RegionTest | None
    ) -> BeliefUpdate:
        """``update(beliefs, robot_pose, detections)`` style: builds the Observation."""
        return self.update(Observation(np.asarray(camera_pose, dtype=np.float64), tuple(detections), in_region))

    def __getitem__(self, name: str) -> ObjectParticles:
        try:
            return self.beliefs[name]
        except KeyError:
            raise KeyError(f"no belief named {name!r}; known: {', '.join(self.beliefs)}") from None

    def mean(self, name: str) -> NDArray[np.float64]:
        return self[name].mean()

    def covariance(self, name: str) -> NDArray[np.float64]:
        return self[name].covariance()

    def mass_in(self, name: str, region: Any) -> float:
        return self[name].mass_in(region)
