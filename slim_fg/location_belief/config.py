"""Configuration of the SLiM location belief: frozen dataclasses with their defaults and checks.

Every number of the model lives here, with its unit and the reason for its default. The
documentation ``docs/belief.md`` lists the same values; change both together.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from slim_fg.relation_graph.predicates import PredicateConfig

InitMode = Literal["unknown", "known", "static"]
INIT_MODES: tuple[str, ...] = ("unknown", "known", "static")
ResamplerName = Literal["systematic", "stratified", "multinomial"]
RESAMPLERS: tuple[str, ...] = ("systematic", "stratified", "multinomial")
ContextMode = Literal["full", "representative"]
CONTEXT_MODES: tuple[str, ...] = ("full", "representative")


def _check_sigma(owner: str, name: str, value: tuple[float, float, float]) -> None:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"{owner}.{name} must be 3 finite numbers >= 0 (x, y, z) [m], got {value!r}")


def _check_number(owner: str, name: str, value: float, low: float, high: float, *, open_low: bool = False) -> None:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and np.isfinite(value)
    ok = ok and (value > low if open_low else value >= low) and value <= high
    if not ok:
        bracket = "(" if open_low else "["
        raise ValueError(f"{owner}.{name} must be a number in {bracket}{low}, {high}], got {value!r}")


@dataclass(frozen=True)
class PredictionConfig:
    """Prediction potential phi_p: a zero-mean Gaussian step per update, per axis.

    The paper writes ``phi_p = exp(-d^T Sigma^-1 d)``; we parametrise the step directly by its
    standard deviation per axis (``d ~ N(0, diag(sigma^2))``, i.e. the paper's Sigma = 2 sigma^2).

    Parameters
    ----------
    furniture_sigma_m : (3,) step std [m] for classes with ``movable = False`` (tables, sofas):
        they rarely move, 2 cm in x/y and 5 mm in z keep the cloud from collapsing.
    movable_sigma_m : (3,) step std [m] for ``movable = True`` classes (cups, laptops): 10 cm
        in x/y, 2 cm in z (objects stay at their support height; the On tolerance is 5 cm).
    """

    furniture_sigma_m: tuple[float, float, float] = (0.02, 0.02, 0.005)
    movable_sigma_m: tuple[float, float, float] = (0.10, 0.10, 0.02)

    def __post_init__(self) -> None:
        _check_sigma("PredictionConfig", "furniture_sigma_m", self.furniture_sigma_m)
        _check_sigma("PredictionConfig", "movable_sigma_m", self.movable_sigma_m)


@dataclass(frozen=True)
class MeasurementConfig:
    """Measurement potential phi_m (paper eq. 2) with a Gaussian detection neighbourhood.

    For object i of class c, with ``in_E(x)`` the effective region test of the view and
    ``D`` the detections of class c, the potential of a particle at ``x`` is

    * no detection of c: ``P_FN`` if ``x`` in E, ``P_TN`` otherwise;
    * detections of c: ``m(x) P_TP + (1 - m(x)) P_FP q(x)`` with the match
      ``m(x) = max_d exp(-1/2 sum_a (x_a - p_d,a)^2 / s_i,a^2)`` and ``q(x) = P_FN / P_TN`` in
      E, 1 outside
      (an unmatched particle in E means the detection is a false positive *and* the object was
      missed there).

    ``s_i,a = detection_sigma_m + detection_size_factor * size_i,a`` [m] per axis a.

    Parameters
    ----------
    p_tp, p_fp, p_tn, p_fn : probabilities in [0, 1] of true/false positive/negative detection.
        Defaults 0.9 / 0.1 / 0.9 / 0.1 (a good detector inside its effective range).
    detection_sigma_m : base std [m] of the detected centre's error (depth noise). Default 0.1.
    detection_size_factor : extra std per metre of the object's side along each axis (the
        detected centre of a large object is less precise). Default 0.2.
    """

    p_tp: float = 0.9
    p_fp: float = 0.1
    p_tn: float = 0.9
    p_fn: float = 0.1
    detection_sigma_m: float = 0.1
    detection_size_factor: float = 0.2

    def __post_init__(self) -> None:
        for name in ("p_tp", "p_fp", "p_tn", "p_fn"):
            _check_number("MeasurementConfig", name, getattr(self, name), 0.0, 1.0)
        _check_number("MeasurementConfig", "detection_sigma_m", self.detection_sigma_m, 0.0, 1e3, open_low=True)
        _check_number("MeasurementConfig", "detection_size_factor", self.detection_size_factor, 0.0, 1e3)

    @classmethod
    def for_detector(cls, p_true_positive: float, p_false_positive: float, **kwargs: float) -> MeasurementConfig:
        """The measurement model of a detector with these rates (one source of truth).

        ``P_TP = p_true_positive``, ``P_FN = 1 - P_TP`` (a visible object missed),
        ``P_FP = p_false_positive`` and ``P_TN = 1 - P_FP``, so the filter assumes exactly the
        detector it has (:mod:`slim_fg.sim.profiles`). ``kwargs`` set the other fields.
        """
        tp, fp = float(p_true_positive), float(p_false_positive)
        return cls(p_tp=tp, p_fn=1.0 - tp, p_fp=fp, p_tn=1.0 - fp, **kwargs)


@dataclass(frozen=True)
class ContextConfig:
    """Context potential phi_c (paper eq. 3) and the neighbourhood Gamma(i).

    Parameters
    ----------
    neighbour_threshold : j is in Gamma(i) when ``1 - B(R_ij = Disjoint) > neighbour_threshold``
        (paper: 0.2).
    proximity_base_m, proximity_size_factor : the Proximity Gaussian has per-axis std
        ``proximity_base_m + proximity_size_factor * (size_i + size_j) / 2`` [m]; defaults 0.25 m
        and 0.5 (a cup near a 1.2 m table: 0.57 m along the table's length).
    disjoint_floor : phi_Disjoint = max(1 - sum of the other phi_r, disjoint_floor). Default 1e-3.
    pair_floor : the summed potential of one neighbour pair is clipped below at this value, so
        that 0/1 predicates never annihilate a belief: a particle that satisfies no likely
        relation is 50 times less likely, not impossible. Default 0.02: it also damps the Monte
        Carlo noise of the sum over a diffuse neighbour's M particles (a table whose cup is still
        uniform must not lock onto the few table particles that happen to be under a cup
        particle, each worth 1/M = 0.01); 1e-3 let the table's height drift by 6 cm in the
        cup-on-table test, 0.02 by under 4 cm.
    mode : ``"full"`` sums over all M of j's particles (O(n K M^2)); ``"representative"`` over
        ``n_representatives`` particles systematically resampled from j's belief, each carrying
        1/C of its mass (O(n K M C)).
    compounding : True (Algorithm 1 as printed): every update multiplies the whole context in
        again, so a strong relation (laptop On bed, 0.7 against Disjoint 0.1) can regrow a region
        that a negative view (P_FN / P_TN = 0.11) has just emptied within one update, and it
        outvotes repeated detections (an independent replay of 450 apartment episodes: the laptop
        detected 2-5 times at its true place, the mass within 0.5 m still fell from 0.5 to 0 in
        3-4 updates). False (default, a deliberate deviation): the context enters a particle's
        weight once and later updates multiply in only its change (log phi_c now - log phi_c at
        the particle's last update; reinvigorated particles get the whole context).
    max_ratio : bound on the context's likelihood ratio per update: the context factor that one
        update multiplies into the weights differs by at most this factor between any two
        particles of an object (log factor shifted so its maximum is 0, clipped below at
        ``-log max_ratio``). Default 4: one negative view of the noisy detector
        (P_FN / P_TN = 0.1) or one detection (>= 90) already beats it, so repeated evidence
        always wins over a relation prior. Chosen on apartment probe episodes (seeds 0-29,
        not the benchmark's): IDS-Unknown success 0.90 / 0.80 / 0.90 (coffee machine / cup /
        laptop) with 10, 1.00 / 0.90 / 0.97 with 4, 0.93 / 0.90 / 0.93 with 2 (more views).
        ``inf`` = unbounded (the paper).
    n_representatives : C of the representative mode. Default 16.
    max_pairs_per_chunk : particle pairs per batch of the pairwise arrays (2^17 = 1 MiB per
        float array; the dense path of clustered batches works in sub-batches of 2^15 pairs so
        that its many temporaries stay in the CPU cache).
    predicates : thresholds of the shared geometric predicates (On tolerance, ...).
    """

    neighbour_threshold: float = 0.2
    proximity_base_m: float = 0.25
    proximity_size_factor: float = 0.5
    disjoint_floor: float = 1e-3
    pair_floor: float = 0.02
    mode: ContextMode = "full"
    compounding: bool = False
    max_ratio: float = 4.0
    n_representatives: int = 16
    max_pairs_per_chunk: int = 2**17
    predicates: PredicateConfig = field(default_factory=PredicateConfig)

    @classmethod
    def paper(cls, **kwargs: object) -> ContextConfig:
        """Algorithm 1 as printed: the context compounds at every update and is unbounded."""
        return cls(compounding=True, max_ratio=float("inf"), **kwargs)  # type: ignore[arg-type]

    def __post_init__(self) -> None:
        _check_number("ContextConfig", "neighbour_threshold", self.neighbour_threshold, 0.0, 1.0)
        _check_number("ContextConfig", "proximity_base_m", self.proximity_base_m, 0.0, 1e3, open_low=True)
        _check_number("ContextConfig", "proximity_size_factor", self.proximity_size_factor, 0.0, 1e3)
        _check_number("ContextConfig", "disjoint_floor", self.disjoint_floor, 0.0, 1.0)
        _check_number("ContextConfig", "pair_floor", self.pair_floor, 0.0, 1.0)
        if not (isinstance(self.max_ratio, int | float) and self.max_ratio >= 1.0):
            raise ValueError(f"ContextConfig.max_ratio must be a number >= 1 (inf: unbounded), got {self.max_ratio!r}")
        if self.mode not in CONTEXT_MODES:
            raise ValueError(f"ContextConfig.mode must be one of {CONTEXT_MODES}, got {self.mode!r}")
        if not isinstance(self.n_representatives, int) or self.n_representatives < 1:
            raise ValueError(f"ContextConfig.n_representatives must be an int >= 1, got {self.n_representatives!r}")
        if not isinstance(self.max_pairs_per_chunk, int) or self.max_pairs_per_chunk < 1:
            raise ValueError(f"ContextConfig.max_pairs_per_chunk must be an int >= 1, got {self.max_pairs_per_chunk!r}")


@dataclass(frozen=True)
class ReinvigorationConfig:
    """How many particles are re-drawn each update, against particle decay.

    Each update, for every non-static object, ``round(fraction * M)`` particles (chosen at random
    among the resampled ones) are re-drawn: ``round(uniform_share * that)`` uniformly in free
    space (when a free-space sampler is given), the rest from the relational sources — rooms with
    weight B(R_i,room = In) and neighbours j with weight 1 - B(R_ij = Disjoint), the relation r
    drawn by B(R_ij = r) and the position placed so that the predicate of r holds against a
    particle of j. When the view has detections of the object's class, another
    ``round(detection_fraction * M)`` particles are drawn around them (the measurement's
    Gaussian). If every weight of an object vanishes, all M particles are re-drawn this way.

    Parameters
    ----------
    fraction : share of M re-drawn from rooms, neighbours and free space. Default 0.1.
    uniform_share : share of those drawn uniformly in free space. Default 0.2 (2 % of M).
    detection_fraction : share of M drawn around the class's detections. Default 0.1.
    resting_uniform_share : ``uniform_share`` for the objects the filter is given resting
        surfaces for (the search target). Default 1.0, a deliberate deviation: the target's
        re-drawn particles come uniformly from the observable resting points that no view has
        ruled out and the (bounded) context then weights them, which samples the context prior
        without bias. Relational draws concentrate on a landmark's few square metres and enter
        with the whole context on top, so a wrong relation (laptop In living room 1.0) kept
        the belief there after every view had ruled the room out. 0.2 = the paper's mix.
    resting_fraction : ``fraction`` for those objects. Default 0.5: the views' evidence map
        (:mod:`slim_fg.search.resting`) holds what was seen, so fresh draws weighted by it are
        draws from the posterior, and 50 of 100 particles a view keep the belief spread over
        all the area not yet seen (with 0.1 the resampled survivors clump and whole rooms lose
        their last particle; apartment probe, 10 trials x 3 targets: UDS success 0.70 / 0.80 /
        0.60 -> 1.00 / 0.90 / 0.70, 0.8 was no better).
    """

    fraction: float = 0.1
    uniform_share: float = 0.2
    detection_fraction: float = 0.1
    resting_uniform_share: float = 1.0
    resting_fraction: float = 0.5

    def __post_init__(self) -> None:
        _check_number("ReinvigorationConfig", "fraction", self.fraction, 0.0, 1.0)
        _check_number("ReinvigorationConfig", "uniform_share", self.uniform_share, 0.0, 1.0)
        _check_number("ReinvigorationConfig", "detection_fraction", self.detection_fraction, 0.0, 1.0)
        _check_number("ReinvigorationConfig", "resting_uniform_share", self.resting_uniform_share, 0.0, 1.0)
        _check_number("ReinvigorationConfig", "resting_fraction", self.resting_fraction, 0.0, 1.0 - self.detection_fraction)
        if self.fraction + self.detection_fraction > 1.0:
            raise ValueError(
                "ReinvigorationConfig.fraction + detection_fraction must be <= 1, got "
                f"{self.fraction} + {self.detection_fraction}"
            )


@dataclass(frozen=True)
class InitConfig:
    """Initial beliefs of the three benchmark modes.

    Parameters
    ----------
    n_particles : M particles per object (paper: 100).
    known_sigma_m : (3,) std [m] of the Gaussian around the prior in mode ``"known"``.
        Default (0.3, 0.3, 0.05): a metre-scale map error in x/y, objects keep their height.
    """

    n_particles: int = 100
    known_sigma_m: tuple[float, float, float] = (0.3, 0.3, 0.05)

    def __post_init__(self) -> None:
        if not isinstance(self.n_particles, int) or self.n_particles < 1:
            raise ValueError(f"InitConfig.n_particles must be an int >= 1, got {self.n_particles!r}")
        _check_sigma("InitConfig", "known_sigma_m", self.known_sigma_m)


@dataclass(frozen=True)
class ParticleFilterConfig:
    """All settings of one update of Algorithm 1.

    Parameters
    ----------
    prediction, measurement, context, reinvigoration : the sub-models (see their classes).
    resampler : ``"systematic"`` (default), ``"stratified"`` or ``"multinomial"``.
    """

    prediction: PredictionConfig = field(default_factory=PredictionConfig)
    measurement: MeasurementConfig = field(default_factory=MeasurementConfig)
    context: ContextConfig = field(default_factory=ContextConfig)
    reinvigoration: ReinvigorationConfig = field(default_factory=ReinvigorationConfig)
    resampler: ResamplerName = "systematic"

    def __post_init__(self) -> None:
        if self.resampler not in RESAMPLERS:
            raise ValueError(f"ParticleFilterConfig.resampler must be one of {RESAMPLERS}, got {self.resampler!r}")
