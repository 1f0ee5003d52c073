"""The placement model conditioned on one home: P(support instance | object class, home).

Input: a :class:`~slim_fg.relation_graph.placement_model.PlacementModel` (class-level
P(r | o) and P(c | o, r)), the home's support instances (:class:`HomeSupports`: class, room
instance, room class, footprint area of each; :func:`home_supports` reads them from a scene) and
:class:`HomeModelConfig`. Output: (n,) P(sigma | o, H) over the home's support instances, and its
sums by room class (:func:`room_scores`) and by (room instance, support class) (:func:`cells`).

In home H the object o stands on one of H's support instances sigma (class c, room instance rho
of class r):

    psi(sigma) = P(r | o) P(c | o, r) * n(c, rho)^(kappa - 1) * N(r)^(kappa - 1) * (A_sigma / mean A_c)^gamma
    P(sigma | o, H) = psi(sigma)^(1/T) / sum_sigma' psi(sigma')^(1/T)

with n(c, rho) the instances of class c in room rho, N(r) the rooms of class r, A the footprint
area [m^2] and mean A_c the mean over H's instances of c. kappa = 0 is the generative model "o
picks (r, c) from the class-level P(r | o) P(c | o, r), then one of the N(r) rooms of class r and
one of the n(c, rho) instances of c there, all uniformly, and tries again while that room has
no c" (conditioning on landing on a support the home has: tested against that enumeration);
kappa = 1 makes every instance a place of its own (two desks hold twice a desk's mass); gamma > 0
gives a larger instance of a class more of its class's mass; T is a temperature (> 1 flattens).
Which rooms and supports the home has, how many and how big, so enter once each; the KB's
class-level numbers enter once each (P(c | o, r) is the room-conditional, not multiplied by a
second room belief). A support outside every room counts for the room class ``""`` with
P(c | o) (a home without rooms: every support).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.relation_graph.placement import PlacementPrior
from slim_fg.relation_graph.placement_model import PlacementModel

__all__ = ["DEFAULT_HOME_CONFIG", "HomeModelConfig", "HomeSupports", "cells", "home_placement", "home_prior",
           "home_supports", "room_scores"]


@dataclass(frozen=True)
class HomeModelConfig:
    """Constants of the home-conditioned model (chosen on the probe homes, docs/knowledge_base.md).

    Attributes
    ----------
    instance_exponent : kappa in [0, 1] (0: one choice per class; 1: per instance).
    size_exponent : gamma >= 0, the footprint area's exponent within a class.
    temperature : T > 0.
    """

    instance_exponent: float = 0.0
    size_exponent: float = 0.0
    temperature: float = 1.4

    def __post_init__(self) -> None:
        if not 0.0 <= float(self.instance_exponent) <= 1.0:
            raise ValueError(f"HomeModelConfig.instance_exponent must be in [0, 1], got {self.instance_exponent}")
        if not float(self.size_exponent) >= 0.0:
            raise ValueError(f"HomeModelConfig.size_exponent must be >= 0, got {self.size_exponent}")
        if not float(self.temperature) > 0.0:
            raise ValueError(f"HomeModelConfig.temperature must be > 0, got {self.temperature}")


#: The bundled constants: kappa 0, gamma 0, T 1.4, chosen on the ProcTHOR probe homes held out by
#: halves (tools/choose_home_model.py; docs/knowledge_base.md), never on the dev homes.
DEFAULT_HOME_CONFIG = HomeModelConfig()


@dataclass(frozen=True)
class HomeSupports:
    """A home's support instances, index-aligned (n each).

    Attributes
    ----------
    ids : instance ids.
    classes : support classes (vocabulary object classes).
    rooms : room instance ids (``""``: outside every room).
    room_classes : room classes (``""`` likewise).
    area : (n,) footprint areas [m^2], > 0.
    all_rooms : (room id, room class) of every room of the home, with or without supports
        (N(r) counts them; empty: the rooms the supports name).
    """

    ids: tuple[str, ...]
    classes: tuple[str, ...]
    rooms: tuple[str, ...]
    room_classes: tuple[str, ...]
    area: NDArray[np.float64]
    all_rooms: tuple[tuple[str, str], ...] = ()

    def __len__(self) -> int:
        return len(self.ids)


def home_supports(scene: Any) -> HomeSupports:
    """The support instances of a :class:`~slim_fg.scene.model.Scene`: its landmarks (non-target
    objects of a vocabulary class), each with the room holding its box centre."""
    marks = list(scene.landmarks())
    all_rooms = tuple((r.id, r.class_name) for r in scene.rooms)
    if not marks:
        return HomeSupports((), (), (), (), np.zeros(0), all_rooms)
    centres = np.array([o.box.center[:2] for o in marks])
    where = scene.room_at(centres) if scene.rooms else np.full(len(marks), -1)
    rooms = tuple(scene.rooms[int(k)].id if k >= 0 else "" for k in where)
    room_classes = tuple(scene.rooms[int(k)].class_name if k >= 0 else "" for k in where)
    area = np.array([max(float(o.box.size[0] * o.box.size[1]), 1e-4) for o in marks])
    return HomeSupports(tuple(o.id for o in marks), tuple(o.class_name for o in marks), rooms, room_classes, area,
                        all_rooms)


def _class_level(model: PlacementModel, obj: str, supports: HomeSupports) -> NDArray[np.float64]:
    """(n,) P(r | o) P(c | o, r) of each instance (P(c | o) outside every room)."""
    i = model._object(obj)
    out = np.zeros(len(supports))
    for k, (c, r) in enumerate(zip(supports.classes, supports.room_classes)):
        j = model._object_row.get(c)
        if j is None or c == obj:
            continue
        if r and r in model._room_col:
            col = model._room_col[r]
            out[k] = model.room_given_object[i, col] * model.support_given_room[i, col, j]
        else:
            out[k] = model.support_given_object[i, j]
    return out


def home_placement(
    model: PlacementModel,
    obj: str,
    supports: HomeSupports,
    config: HomeModelConfig = DEFAULT_HOME_CONFIG,
    *,
    exclude: str | None = None,
) -> NDArray[np.float64]:
    """(n,) P(sigma | obj, home) over ``supports`` (the module docstring's formula); ``exclude``:
    an instance id that cannot hold the object (the object itself). All zero if nothing can."""
    psi = _class_level(model, obj, supports)
    if exclude is not None and exclude in supports.ids:
        psi[supports.ids.index(exclude)] = 0.0
    kappa, gamma = float(config.instance_exponent), float(config.size_exponent)
    cell = list(zip(supports.classes, supports.rooms))
    present = psi > 0
    n_cell: dict[tuple[str, str], int] = {}
    rooms_of: dict[str, set[str]] = {}
    for room_id, room_class in supports.all_rooms:
        rooms_of.setdefault(room_class, set()).add(room_id)
    area_sum: dict[str, list[float]] = {}
    for k, key in enumerate(cell):
        rooms_of.setdefault(supports.room_classes[k], set()).add(supports.rooms[k])
        if present[k]:
            n_cell[key] = n_cell.get(key, 0) + 1
            area_sum.setdefault(key[0], []).append(float(supports.area[k]))
    weight = np.zeros(len(supports))
    for k, key in enumerate(cell):
        if not present[k]:
            continue
        n_rooms = max(len(rooms_of[supports.room_classes[k]]), 1)
        w = (n_cell[key] * n_rooms) ** (kappa - 1.0)
        if gamma:
            w *= (supports.area[k] / np.mean(area_sum[key[0]])) ** gamma
        weight[k] = w
    psi = psi * weight
    if config.temperature != 1.0:
        psi = np.where(psi > 0, psi, 0.0) ** (1.0 / float(config.temperature))
    total = psi.sum()
    return psi / total if total > 0 else psi


def room_scores(p: NDArray[np.float64], supports: HomeSupports, room_classes: tuple[str, ...]) -> dict[str, float]:
    """P(room class | object, home): the instance probabilities summed by room class."""
    out = dict.fromkeys(room_classes, 0.0)
    for k, r in enumerate(supports.room_classes):
        if r in out:
            out[r] += float(p[k])
    return out


def cells(p: NDArray[np.float64], supports: HomeSupports) -> dict[tuple[str, str], float]:
    """P(room instance, support class | object, home) (the instance probabilities summed)."""
    out: dict[tuple[str, str], float] = {}
    for k, key in enumerate(zip(supports.rooms, supports.classes)):
        out[key] = out.get(key, 0.0) + float(p[k])
    return out


def home_prior(
    model: PlacementModel,
    obj: str,
    supports: HomeSupports,
    config: HomeModelConfig = DEFAULT_HOME_CONFIG,
    *,
    rest: float = 0.0,
) -> PlacementPrior:
    """The home model as the belief stage's :class:`PlacementPrior` (an interface for the search;
    not used by it yet): P(room class r) = the home model's mass in rooms of class r, and
    P(c | r) = (1 - ``rest``) x its mass on class c there / P(r), so that the belief stage's
    instance mass P(r) P(c | r) / n(c, r) is the home model's P(instance) x (1 - ``rest``) when
    the instances of one (room class, class) share their mass (gamma = 0); ``rest`` in [0, 1) is
    kept for untracked places (the floor)."""
    if not 0.0 <= rest < 1.0:
        raise ValueError(f"rest must be in [0, 1), got {rest}")
    p = home_placement(model, obj, supports, config)
    rooms = tuple(sorted({r for r in supports.room_classes if r})) or ("",)
    classes = tuple(sorted(set(supports.classes)))
    mass = np.zeros((len(rooms), len(classes)))
    for k, (c, r) in enumerate(zip(supports.classes, supports.room_classes)):
        if r in rooms:
            mass[rooms.index(r), classes.index(c)] += p[k]
    room = mass.sum(axis=1)
    table = (1.0 - rest) * mass / np.maximum(room[:, None], 1e-300)
    return PlacementPrior(rooms, classes, room, table, origin="home-model")
