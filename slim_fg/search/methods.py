"""The five search methods of the paper's Table I, as data.

=====================  ========  ==================  ===========================================
method                 utility   landmark belief     context potential (relation marginals)
=====================  ========  ==================  ===========================================
``uds``                U_DS      not tracked         off: the target alone, uninformed
``ids-known-static``   U_DS      noisy prior, fixed  on
``ids-known-dynamic``  U_DS      noisy prior, moves  on
``ids-unknown``        U_DS      uniform, moves      on
``ihs-unknown``        U_HS      uniform, moves      on
=====================  ========  ==================  ===========================================

"Noisy prior": each landmark's prior is its true centre plus a Gaussian step of variance 2 m^2 in
x and y (paper), drawn once per episode from the episode's generator.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from slim_fg.errors import SlimError


@dataclass(frozen=True)
class SearchMethod:
    """How one method searches.

    Attributes
    ----------
    name : CLI name (``ihs-unknown``).
    label : the paper's name (``IHS-Unknown``).
    utility : ``'direct'`` (U_DS, eq. 6) or ``'hybrid'`` (U_HS, eq. 7).
    landmark_mode : ``'none'`` (not tracked), ``'unknown'``, ``'known'`` or ``'static'``.
    use_context : whether the context potential (relation marginals) couples the beliefs.
    """

    name: str
    label: str
    utility: Literal["direct", "hybrid"]
    landmark_mode: Literal["none", "unknown", "known", "static"]
    use_context: bool


METHODS: dict[str, SearchMethod] = {
    m.name: m
    for m in (
        SearchMethod("uds", "UDS", "direct", "none", False),
        SearchMethod("ids-known-static", "IDS-Known-Static", "direct", "static", True),
        SearchMethod("ids-known-dynamic", "IDS-Known-Dynamic", "direct", "known", True),
        SearchMethod("ids-unknown", "IDS-Unknown", "direct", "unknown", True),
        SearchMethod("ihs-unknown", "IHS-Unknown", "hybrid", "unknown", True),
    )
}

#: Method names in the column order of the paper's Table I.
METHOD_NAMES: tuple[str, ...] = tuple(METHODS)


class UnknownMethodError(SlimError, ValueError):
    """A method name that is not one of :data:`METHOD_NAMES`."""


def get_method(name: str) -> SearchMethod:
    """The method called ``name`` (case-insensitive; ``_`` and ``-`` are the same)."""
    key = name.strip().lower().replace("_", "-")
    try:
        return METHODS[key]
    except KeyError:
        raise UnknownMethodError(
            f"unknown method {name!r}; choose one of {', '.join(METHOD_NAMES)}"
        ) from None
