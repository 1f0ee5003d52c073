"""Particle beliefs over object locations, rooms as fixed regions, and the initial beliefs.

Input: the objects to track (name, class, size), their optional priors, the rooms and a sampler of
free space. Output: one :class:`ObjectParticles` per object — M weighted particles (object centre,
world frame [m]) with normalised log weights — and its summaries (mean, covariance, mass in a
region, effective sample size) for the planner and for users.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from slim_fg.location_belief.config import INIT_MODES, InitConfig, PredictionConfig

__all__ = [
    "FreeSpaceSampler",
    "ObjectParticles",
    "ObjectSpec",
    "Region",
    "RestingSurfaces",
    "RoomRegion",
    "free_space_sampler",
    "initialize_beliefs",
]

#: The default initial-belief settings (frozen, shared).
DEFAULT_INIT_CONFIG = InitConfig()

#: ``(n, rng) -> (n, 3)`` points [m] drawn uniformly from the free space of the map.
FreeSpaceSampler = Callable[[int, np.random.Generator], NDArray[np.float64]]


class RestingSurfaces(Protocol):
    """Where one object can rest and be seen, and what earlier views said there.

    The filter uses it for the objects it is given for (the search target): their uniform draws
    come from :meth:`sample`, their relational draws are moved onto a resting surface by
    :meth:`snap` (those it cannot place are drawn by :meth:`sample`), and every fresh particle
    gets :meth:`log_evidence` added to its log weight, so a re-drawn particle carries the
    evidence of the earlier views as the surviving ones do.
    """

    def sample(self, n: int, rng: np.random.Generator) -> NDArray[np.float64]:
        """``n`` resting points (n, 3) [m] that some reachable pose can see and no view has ruled out."""
        ...

    def snap(self, points: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Points (n, 3) moved to the nearest observable resting point; (n,) False where none is near."""
        ...

    def log_evidence(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n,) log-likelihood of the earlier views' detections at ``points`` (n, 3) (0: none)."""
        ...


@runtime_checkable
class Region(Protocol):
    """Anything with a vectorised membership test (a room, a box, a view region)."""

    def contains(self, points: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Bool (n,): which of ``points`` (n, 3) [m] lie in the region."""
        ...


def _as_points(points: ArrayLike, what: str) -> NDArray[np.float64]:
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{what} must have shape (n, 3) [m], got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} contains NaN or infinite values")
    return arr


def _as_vector3(value: ArrayLike, what: str, *, nonnegative: bool = False) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=np.float64).reshape(-1)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)) or (nonnegative and np.any(arr < 0)):
        sign = " >= 0" if nonnegative else ""
        raise ValueError(f"{what} must be 3 finite numbers{sign} (x, y, z) [m], got {value!r}")
    return arr


@dataclass(frozen=True)
class ObjectSpec:
    """An object to track: entity name (key of the relation marginals), class and size.

    Attributes
    ----------
    name : entity name, unique (``"cup"``, ``"table_2"``); several entities may share a class.
    class_name : canonical vocabulary class (matched against ``Detection.class_name``).
    size_m : (3,) full box size [m].
    movable : whether the class moves often (larger prediction noise).
    """

    name: str
    class_name: str
    size_m: NDArray[np.float64]
    movable: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"ObjectSpec.name must be a non-empty string, got {self.name!r}")
        object.__setattr__(self, "size_m", _as_vector3(self.size_m, f"ObjectSpec({self.name!r}).size_m", nonnegative=True))

    @classmethod
    def from_vocabulary(cls, name: str, class_phrase: str, vocabulary: Any) -> ObjectSpec:
        """Spec with the class's canonical name, typical size and ``movable`` flag.

        ``vocabulary`` is a :class:`slim_fg.vocabulary.Vocabulary` (anything with ``get``).
        """
        info = vocabulary.get(class_phrase)
        return cls(name=name, class_name=info.name, size_m=np.asarray(info.size_m, dtype=np.float64), movable=bool(info.movable))


@dataclass(frozen=True)
class ObjectParticles:
    """The belief over one object's location: M weighted particles.

    Attributes
    ----------
    spec : the object (name, class, size, movable).
    positions : (M, 3) particle positions, object centre, world frame [m].
    log_weights : (M,) log weights, normalised (``logsumexp(log_weights) == 0``).
    static : True for a landmark held fixed at its prior (mode ``"static"``): the filter neither
        predicts nor re-weights it, but it still acts as a neighbour of the others.
    log_context : (M,) log context potential each particle received at its last update, or None
        before the first; the non-compounding context (``ContextConfig.compounding = False``)
        multiplies in only its change.
    """

    spec: ObjectSpec
    positions: NDArray[np.float64]
    log_weights: NDArray[np.float64]
    static: bool = False
    log_context: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        pos = _as_points(self.positions, f"ObjectParticles({self.spec.name!r}).positions")
        logw = np.asarray(self.log_weights, dtype=np.float64).reshape(-1)
        if logw.shape != (pos.shape[0],) or pos.shape[0] == 0:
            raise ValueError(
                f"ObjectParticles({self.spec.name!r}): need M >= 1 positions and M log weights, got "
                f"positions {pos.shape} and log_weights {np.shape(self.log_weights)}"
            )
        if np.any(np.isnan(logw)) or np.any(logw == np.inf):
            raise ValueError(f"ObjectParticles({self.spec.name!r}).log_weights contain NaN or +inf")
        top = float(np.max(logw))
        total = top + float(np.log(np.sum(np.exp(logw - top)))) if np.isfinite(top) else top  # logsumexp
        if not np.isfinite(total):
            raise ValueError(f"ObjectParticles({self.spec.name!r}).log_weights are all -inf")
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "log_weights", logw - total)

    # -- convenience ------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def class_name(self) -> str:
        return self.spec.class_name

    @property
    def n_particles(self) -> int:
        return int(self.positions.shape[0])

    @property
    def weights(self) -> NDArray[np.float64]:
        """(M,) normalised weights (sum 1)."""
        w: NDArray[np.float64] = np.exp(self.log_weights)
        return w / w.sum()

    def with_particles(self, positions: ArrayLike, log_weights: ArrayLike) -> ObjectParticles:
        """A copy with new particles (weights normalised), same spec and static flag."""
        return replace(
            self,
            positions=np.asarray(positions, dtype=np.float64),
            log_weights=np.asarray(log_weights, dtype=np.float64),
            log_context=None,
        )

    def _with_normalised(
        self,
        positions: NDArray[np.float64],
        log_weights: NDArray[np.float64],
        log_context: NDArray[np.float64] | None = None,
    ) -> ObjectParticles:
        """Like :meth:`with_particles` for the filter's own output (finite (M, 3) positions and
        log weights already normalised), without re-checking them."""
        new = object.__new__(ObjectParticles)
        for name, value in (
            ("spec", self.spec),
            ("positions", positions),
            ("log_weights", log_weights),
            ("static", self.static),
            ("log_context", log_context),
        ):
            object.__setattr__(new, name, value)
        return new

    # -- summaries --------------------------------------------------------------------------
    def mean(self) -> NDArray[np.float64]:
        """(3,) weighted mean position [m]."""
        result: NDArray[np.float64] = self.weights @ self.positions
        return result

    def covariance(self) -> NDArray[np.float64]:
        """(3, 3) weighted covariance [m^2] (biased, weights sum to 1)."""
        centred = self.positions - self.mean()
        result: NDArray[np.float64] = (centred * self.weights[:, None]).T @ centred
        return result

    def effective_sample_size(self) -> float:
        """Kish's ESS ``1 / sum(w^2)`` in [1, M]."""
        w = self.weights
        return float(1.0 / np.sum(w * w))

    def mass_in(self, region: Region | Callable[[NDArray[np.float64]], NDArray[np.bool_]]) -> float:
        """Probability mass of the belief inside ``region``.

        Parameters
        ----------
        region : a :class:`Region` (``contains(points)``, e.g. a :class:`RoomRegion`) or a
            callable ``points (M, 3) -> bool (M,)``.
        """
        test = region.contains if isinstance(region, Region) else region
        inside = np.asarray(test(self.positions), dtype=bool)
        if inside.shape != (self.n_particles,):
            raise ValueError(f"region test returned shape {inside.shape}, expected ({self.n_particles},)")
        return float(self.weights[inside].sum())

    def equal_weight_sample(self, n: int, *, rng: np.random.Generator) -> NDArray[np.float64]:
        """(n, 3) positions resampled (systematic) to equal weight, e.g. for a GMM fit."""
        from slim_fg.location_belief.resampling import systematic_resample

        result: NDArray[np.float64] = self.positions[systematic_resample(self.weights, rng=rng, n=n)]
        return result


@dataclass(frozen=True)
class RoomRegion:
    """A room as a fixed region: a polygon footprint (k, 2) [m] extruded from z_min to z_max.

    Attributes
    ----------
    name : entity name used with the relation marginals (``"kitchen"``).
    class_name : vocabulary class of the room.
    polygon : (k, 2) footprint vertices [m], world frame, in order (either orientation).
    z_min, z_max : floor and ceiling heights [m].
    """

    name: str
    class_name: str
    polygon: NDArray[np.float64]
    z_min: float = 0.0
    z_max: float = 2.5

    def __post_init__(self) -> None:
        poly = np.asarray(self.polygon, dtype=np.float64)
        if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 3 or not np.all(np.isfinite(poly)):
            raise ValueError(f"RoomRegion({self.name!r}).polygon must be (k >= 3, 2) finite [m], got shape {poly.shape}")
        if not self.z_max > self.z_min:
            raise ValueError(f"RoomRegion({self.name!r}): z_max must exceed z_min, got {self.z_min}, {self.z_max}")
        object.__setattr__(self, "polygon", poly)
        # Edge end points for the crossing test, computed once; axis-aligned rectangles are
        # sampled without rejection.
        object.__setattr__(self, "_edges", (poly[:, 0], poly[:, 1], np.roll(poly[:, 0], -1), np.roll(poly[:, 1], -1)))
        rectangle = poly.shape[0] == 4 and np.unique(poly[:, 0]).size == 2 and np.unique(poly[:, 1]).size == 2
        rectangle = rectangle and bool(np.all((np.diff(np.vstack([poly, poly[:1]]), axis=0) == 0).sum(axis=1) == 1))
        object.__setattr__(self, "_is_rectangle", rectangle)

    @classmethod
    def from_box(cls, name: str, class_name: str, lower: ArrayLike, upper: ArrayLike) -> RoomRegion:
        """An axis-aligned room with corners ``lower`` = (x, y, z) min and ``upper`` max [m]."""
        lo = _as_vector3(lower, "lower")
        hi = _as_vector3(upper, "upper")
        poly = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
        return cls(name=name, class_name=class_name, polygon=poly, z_min=float(lo[2]), z_max=float(hi[2]))

    @classmethod
    def from_room(cls, room: Any, name: str | None = None) -> RoomRegion:
        """Adapt a scene room (attributes ``id``, ``class_name``, ``polygon``, ``z_min``, ``z_max``)."""
        return cls(
            name=str(room.id) if name is None else name,
            class_name=str(room.class_name),
            polygon=np.asarray(room.polygon, dtype=np.float64),
            z_min=float(room.z_min),
            z_max=float(room.z_max),
        )

    @property
    def bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Axis-aligned bounding box (lower (3,), upper (3,)) [m]."""
        lo = np.array([*self.polygon.min(axis=0), self.z_min])
        hi = np.array([*self.polygon.max(axis=0), self.z_max])
        return lo, hi

    def contains(self, points: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Bool (n,): point in the footprint (even-odd crossing rule; closed bounds for an
        axis-aligned rectangle) and z_min <= z <= z_max."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if self._is_rectangle:  # type: ignore[attr-defined]
            lo, hi = self.bounds
            box: NDArray[np.bool_] = np.all((pts >= lo) & (pts <= hi), axis=1)
            return box
        x, y = pts[:, 0:1], pts[:, 1:2]
        x0, y0, x1, y1 = self._edges  # type: ignore[attr-defined]
        straddles = (y0 > y) != (y1 > y)  # (n, k): edge crosses the horizontal line through the point
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        crossings = np.sum(straddles & (x < x_cross), axis=1)
        in_footprint = (crossings % 2) == 1
        result: NDArray[np.bool_] = in_footprint & (pts[:, 2] >= self.z_min) & (pts[:, 2] <= self.z_max)
        return result

    def sample(self, n: int, *, rng: np.random.Generator) -> NDArray[np.float64]:
        """(n, 3) points uniform in the room (rejection from the bounding box)."""
        lo, hi = self.bounds
        if self._is_rectangle:  # type: ignore[attr-defined]
            rect: NDArray[np.float64] = rng.uniform(lo, hi, size=(n, 3))
            return rect
        out = np.empty((0, 3))
        for _ in range(64):  # iterations, not particles: a convex room accepts most draws
            need = n - out.shape[0]
            if need <= 0:
                break
            cand = rng.uniform(lo, hi, size=(2 * need + 8, 3))
            out = np.vstack([out, cand[self.contains(cand)][:need]])
        if out.shape[0] < n:
            raise ValueError(f"RoomRegion({self.name!r}): could not sample inside the polygon; is it degenerate?")
        return out


def free_space_sampler(free: FreeSpaceSampler | ArrayLike | None) -> FreeSpaceSampler | None:
    """Normalise free space to a sampler ``(n, rng) -> (n, 3)``.

    Parameters
    ----------
    free : a sampler, an array (F, 3) of free points [m] (drawn uniformly with replacement),
        or None (no uniform draws).
    """
    if free is None or callable(free):
        return free  # type: ignore[return-value]
    points = _as_points(free, "free space points")
    if points.shape[0] == 0:
        raise ValueError("free space points are empty; pass at least one point or None")

    def sample(n: int, rng: np.random.Generator) -> NDArray[np.float64]:
        result: NDArray[np.float64] = points[rng.integers(0, points.shape[0], size=n)]
        return result

    return sample


def _draw_free(sampler: FreeSpaceSampler, n: int, rng: np.random.Generator, what: str) -> NDArray[np.float64]:
    pts = _as_points(sampler(n, rng), what)
    if pts.shape[0] != n:
        raise ValueError(f"{what}: the free-space sampler returned {pts.shape[0]} points, expected {n}")
    return pts


def prediction_sigma(spec: ObjectSpec, config: PredictionConfig) -> NDArray[np.float64]:
    """(3,) per-axis step std [m] of the prediction potential for this object."""
    return np.asarray(config.movable_sigma_m if spec.movable else config.furniture_sigma_m, dtype=np.float64)


def initialize_beliefs(
    objects: Sequence[ObjectSpec],
    mode: str | Mapping[str, str],
    *,
    priors: Mapping[str, ArrayLike] | None = None,
    free_space: FreeSpaceSampler | ArrayLike | None = None,
    config: InitConfig = DEFAULT_INIT_CONFIG,
    rng: np.random.Generator,
) -> dict[str, ObjectParticles]:
    """Initial beliefs in the benchmark's modes.

    Parameters
    ----------
    objects : the objects to track; names must be unique.
    mode : one mode for all, or a mapping name -> mode (every object named). Modes:
        ``"unknown"``: M particles uniform over free space (needs ``free_space``);
        ``"known"``: Gaussian N(prior, diag(known_sigma_m^2)) around a (possibly wrong) prior;
        ``"static"``: all M particles at the prior, flagged static (never updated).
    priors : name -> (3,) prior centre [m]; needed for every "known" or "static" object.
    free_space : free-space sampler or (F, 3) free points (see :func:`free_space_sampler`).
    config : M and the Known spread.
    rng : randomness; each object draws from its own child (spawned in input order).

    Returns
    -------
    dict name -> ObjectParticles, in the input order, uniform weights.

    Raises
    ------
    ValueError
        Duplicate names, unknown modes, a missing prior, or "unknown" without free space.
    """
    names = [o.name for o in objects]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(f"object names must be unique, got duplicates {dup}")
    modes = {n: mode for n in names} if isinstance(mode, str) else dict(mode)
    sampler = free_space_sampler(free_space)
    priors = {} if priors is None else priors
    m = config.n_particles
    children = rng.spawn(len(objects))
    beliefs: dict[str, ObjectParticles] = {}
    for spec, child in zip(objects, children, strict=True):
        obj_mode = modes.get(spec.name)
        if obj_mode not in INIT_MODES:
            raise ValueError(f"initialization mode of {spec.name!r} must be one of {INIT_MODES}, got {obj_mode!r}")
        if obj_mode == "unknown":
            if sampler is None:
                raise ValueError(f"mode 'unknown' for {spec.name!r} needs free_space (a sampler or free points)")
            positions = _draw_free(sampler, m, child, f"free space for {spec.name!r}")
        else:
            if spec.name not in priors:
                raise ValueError(f"mode {obj_mode!r} for {spec.name!r} needs priors[{spec.name!r}] (a (3,) centre [m])")
            prior = _as_vector3(priors[spec.name], f"priors[{spec.name!r}]")
            if obj_mode == "known":
                positions = prior + child.normal(size=(m, 3)) * np.asarray(config.known_sigma_m)
            else:
                positions = np.repeat(prior[None, :], m, axis=0)
        beliefs[spec.name] = ObjectParticles(
            spec=spec, positions=positions, log_weights=np.full(m, -np.log(m)), static=obj_mode == "static"
        )
    return beliefs
