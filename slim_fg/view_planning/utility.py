"""Stage 5c: feasible view poses -> utilities U_DS (paper, eq. 6) and U_HS (eq. 7).

Input: per candidate the weight omega_n of the target component it looks at and its navigation
distance d_nav [m]; for the hybrid utility also the landmark components it sees. Output: one
utility per candidate (higher is better).

``U_DS = omega_n + alpha / arctan(sigma d_nav)``

``U_HS = U_DS + beta max_{j, n} CoOccur(o, o^j) omega^j_n I^j_n``

with CoOccur(o, o^j) = 1 - B(R_target,j = Disjoint) and I^j_n = 1 when the mean of landmark j's
n-th Gaussian lies in the effective region E of the candidate pose. Since every term of the max
is >= 0 (and an empty max counts as 0), U_HS >= U_DS.

The distance term is infinite at d_nav = 0. We evaluate it at ``max(d_nav, d_min_m)`` with
``d_min_m = 0.5`` m by default, so the term is bounded by alpha / arctan(sigma d_min) = 0.41
for the paper's alpha = 0.1 and sigma = 0.5: a view at the robot's feet is preferred, but not
by more than a component weight can outweigh. (With 0.1 m the bound would be 2.0, twenty times
the weight scale, and the nearest candidate would always win.)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "UtilityConfig",
    "direct_search_utility",
    "hybrid_search_utility",
    "landmark_bonus",
]


@dataclass(frozen=True)
class UtilityConfig:
    """Parameters of U_DS and U_HS (paper defaults alpha = 0.1, beta = 0.4, sigma = 0.5).

    Attributes
    ----------
    alpha : weight of the navigation-cost term (>= 0).
    beta : weight of the landmark term of U_HS (>= 0).
    sigma : slope of arctan(sigma d_nav) [1/m] (> 0); it plateaus beyond about 3 m.
    d_min_m : distances below this are clipped to it [m] (> 0); see the module docstring.
    form : ``'paper'``: eq. 6 / 7 as printed (omega plus the distance term). ``'rate'`` (default,
        our deviation): the same gain (omega, plus beta times the landmark term for U_HS)
        per second of the step it costs, ``gain / (d_nav / speed_m_s + look_time_s)``. With
        omega the visible mass of a view (a few per cent of a spread-out belief) the paper's
        distance term (0.07-0.41) outweighs the gain and the robot looks next to itself; with a
        small alpha it crosses the flat for one more per cent. The rate trades the two in the
        search's own currency, time.
    speed_m_s, look_time_s : the robot's speed [m/s] and the time one look costs [s] (``'rate'``).
    """

    alpha: float = 0.1
    beta: float = 0.4
    sigma: float = 0.5
    d_min_m: float = 0.5
    form: Literal["paper", "rate"] = "rate"
    speed_m_s: float = 1.0
    look_time_s: float = 10.0

    def __post_init__(self) -> None:
        for name in ("alpha", "beta"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"UtilityConfig.{name} must be finite and >= 0, got {value!r}")
        if self.form not in ("paper", "rate"):
            raise ValueError(f"UtilityConfig.form must be 'paper' or 'rate', got {self.form!r}")
        for name in ("sigma", "d_min_m", "speed_m_s", "look_time_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"UtilityConfig.{name} must be finite and > 0, got {value!r}")


def direct_search_utility(
    component_weight: NDArray[np.float64],
    nav_distance_m: NDArray[np.float64],
    config: UtilityConfig | None = None,
) -> NDArray[np.float64]:
    """Direct-search utility U_DS (eq. 6) per candidate.

    Parameters
    ----------
    component_weight : (n,) weight omega_n of the target component each candidate looks at.
    nav_distance_m : (n,) navigation distance from the robot to each candidate [m], >= 0;
        ``inf`` (unreachable) gives ``-inf``.
    config : alpha, sigma and the distance floor d_min_m.

    Returns
    -------
    (n,) ``omega_n + alpha / arctan(sigma max(d_nav, d_min_m))``, finite for reachable poses.
    """
    cfg = config if config is not None else UtilityConfig()
    w = np.asarray(component_weight, dtype=np.float64)
    d = np.asarray(nav_distance_m, dtype=np.float64)
    if w.shape != d.shape:
        raise ValueError(
            f"component_weight and nav_distance_m must have the same shape, got {w.shape} and {d.shape}"
        )
    if np.any(np.isnan(d)) or np.any(d < 0.0):
        raise ValueError("nav_distance_m must be >= 0 and not NaN (use inf for unreachable poses)")
    return _combine(w, d, cfg)


def _combine(
    gain: NDArray[np.float64], d: NDArray[np.float64], cfg: UtilityConfig
) -> NDArray[np.float64]:
    """Gain and navigation distance -> utility, in the configured form (-inf if unreachable)."""
    with np.errstate(invalid="ignore"):
        if cfg.form == "rate":
            utility = gain / (d / cfg.speed_m_s + cfg.look_time_s)
        else:
            utility = gain + cfg.alpha / np.arctan(cfg.sigma * np.maximum(d, cfg.d_min_m))
    result: NDArray[np.float64] = np.where(np.isfinite(d), utility, -np.inf)
    return result


def landmark_bonus(
    landmark_score: NDArray[np.float64], landmark_visible: NDArray[np.bool_] | NDArray[np.float64]
) -> NDArray[np.float64]:
    """``max_{j, n} CoOccur(o, o^j) omega^j_n I^j_n`` per candidate (0 when nothing is visible).

    Parameters
    ----------
    landmark_score : (L,) ``CoOccur(o, o^j) * omega^j_n`` for every landmark component (j, n),
        flattened over landmarks and their components; each in [0, 1].
    landmark_visible : (n, L) ``I^j_n`` per candidate and landmark component: bool, or a
        fraction in [0, 1] (the visible-mass form passes ``CoOccur_j * mass_j(E)`` here with
        score 1).

    Returns
    -------
    (n,) the largest ``score * visible`` of each candidate.
    """
    score = np.asarray(landmark_score, dtype=np.float64).reshape(-1)
    visible = np.asarray(landmark_visible, dtype=np.float64)
    if visible.ndim != 2 or visible.shape[1] != score.size:
        raise ValueError(
            f"landmark_visible must have shape (n, {score.size}) to match landmark_score, "
            f"got {visible.shape}"
        )
    if np.any(~np.isfinite(score)) or np.any(score < 0.0):
        raise ValueError("landmark_score must be finite and >= 0 (CoOccur * omega)")
    if np.any(~(visible >= 0.0)) or np.any(visible > 1.0 + 1e-9):
        raise ValueError("landmark_visible must be in [0, 1]")
    if score.size == 0:
        return np.zeros(visible.shape[0])
    result: NDArray[np.float64] = np.max(visible * score[None, :], axis=1)
    return result


def hybrid_search_utility(
    component_weight: NDArray[np.float64],
    nav_distance_m: NDArray[np.float64],
    landmark_score: NDArray[np.float64],
    landmark_visible: NDArray[np.bool_] | NDArray[np.float64],
    config: UtilityConfig | None = None,
) -> NDArray[np.float64]:
    """Hybrid-search utility U_HS (eq. 7) per candidate.

    Parameters
    ----------
    component_weight, nav_distance_m : as for :func:`direct_search_utility`, (n,).
    landmark_score : (L,) ``CoOccur(o, o^j) * omega^j_n`` per landmark component.
    landmark_visible : (n, L) ``I^j_n``: landmark component (j, n) is in E of candidate k.
    config : alpha, beta, sigma, d_min_m.

    Returns
    -------
    (n,) ``U_DS + beta * landmark_bonus`` (so U_HS >= U_DS).
    """
    cfg = config if config is not None else UtilityConfig()
    direct = direct_search_utility(component_weight, nav_distance_m, cfg)
    bonus = landmark_bonus(landmark_score, landmark_visible)
    if bonus.shape != direct.shape:
        raise ValueError(
            f"landmark_visible has {bonus.shape[0]} rows but there are {direct.shape[0]} candidates"
        )
    if cfg.form == "rate":
        w = np.asarray(component_weight, dtype=np.float64)
        return _combine(w + cfg.beta * bonus, np.asarray(nav_distance_m, dtype=np.float64), cfg)
    return direct + cfg.beta * bonus
