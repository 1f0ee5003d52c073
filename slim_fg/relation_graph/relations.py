"""The six spatial relations of SLiM, in the one order used everywhere, and their inverses.

R_ij is the relation of subject i to object j: ``IN`` means "i is in j", ``CONTAIN`` means
"i contains j". One variable per unordered pair (i < j) carries R_ij; R_ji is its inverse.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np
from numpy.typing import NDArray


class Relation(IntEnum):
    """Spatial relation of a subject to an object; the value is the state index."""

    IN = 0
    ON = 1
    CONTAIN = 2
    SUPPORT = 3
    PROXIMITY = 4
    DISJOINT = 5

    @property
    def label(self) -> str:
        """Display name: ``"In"``, ``"On"``, ..."""
        return self.name.capitalize()

    def inverse(self) -> Relation:
        """The relation of the object to the subject (In <-> Contain, On <-> Support)."""
        return Relation(int(INVERSE_INDEX[self.value]))


#: Relation labels in state order.
RELATIONS: tuple[str, ...] = ("In", "On", "Contain", "Support", "Proximity", "Disjoint")
N_RELATIONS = len(RELATIONS)

#: ``INVERSE_INDEX[r]`` is the state index of the inverse of relation ``r``.
INVERSE_INDEX: NDArray[np.intp] = np.array([2, 3, 0, 1, 4, 5], dtype=np.intp)


def invert_distribution(belief: NDArray[np.floating]) -> NDArray[np.floating]:
    """Turn B(R_ij) into B(R_ji) by permuting the last axis (shape (..., 6))."""
    belief = np.asarray(belief)
    if belief.shape[-1] != N_RELATIONS:
        raise ValueError(f"expected a last axis of size {N_RELATIONS}, got shape {belief.shape}")
    return belief[..., INVERSE_INDEX]


def parse_relation(name: str) -> Relation:
    """Relation from its label, case-insensitive (``"on"`` -> ``Relation.ON``)."""
    try:
        return Relation[name.strip().upper()]
    except KeyError:
        raise ValueError(f"unknown relation {name!r}; expected one of {', '.join(RELATIONS)}") from None
