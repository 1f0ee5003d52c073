"""Utilities U_DS (eq. 6) and U_HS (eq. 7) (slim_fg.view_planning.utility)."""

from __future__ import annotations

import numpy as np
import pytest

from slim_fg.view_planning import (
    UtilityConfig,
    direct_search_utility,
    hybrid_search_utility,
    landmark_bonus,
)


def test_direct_utility_reference_values() -> None:
    cfg = UtilityConfig(form="paper")  # eq. 6 as printed: alpha 0.1, sigma 0.5, d_min 0.5 m
    u = direct_search_utility(np.array([0.6, 0.6, 0.2]), np.array([2.0, 4.0, 1.0]), cfg)
    np.testing.assert_allclose(
        u, [0.6 + 0.1 / np.arctan(1.0), 0.6 + 0.1 / np.arctan(2.0), 0.2 + 0.1 / np.arctan(0.5)]
    )
    np.testing.assert_allclose(u[0], 0.6 + 0.4 / np.pi, rtol=1e-12)


def test_rate_utility_is_gain_per_second_of_the_step() -> None:
    cfg = UtilityConfig(speed_m_s=0.5, look_time_s=10.0)  # form "rate", the default
    u = direct_search_utility(np.array([0.3, 0.3, 0.6]), np.array([0.0, 5.0, np.inf]), cfg)
    np.testing.assert_allclose(u[:2], [0.3 / 10.0, 0.3 / 20.0])
    assert u[2] == -np.inf
    score, visible = np.array([1.0]), np.array([[0.5], [0.0], [0.0]])
    u_hs = hybrid_search_utility(np.array([0.3, 0.3, 0.6]), np.array([0.0, 5.0, np.inf]), score, visible, cfg)
    np.testing.assert_allclose(u_hs[:2], [(0.3 + 0.4 * 0.5) / 10.0, 0.3 / 20.0])


def test_direct_utility_falls_with_distance_and_is_finite_at_zero() -> None:
    d = np.array([0.0, 0.1, 0.5, 0.75, 1.0, 2.0, 3.0, 5.0, 10.0, 100.0])
    u = direct_search_utility(np.full(d.size, 0.3), d, UtilityConfig(form="paper"))
    assert np.all(np.isfinite(u))
    assert u[0] == u[1] == u[2]  # clipped at d_min_m = 0.5 m
    assert u[2] == pytest.approx(0.3 + 0.1 / np.arctan(0.25))
    assert np.all(np.diff(u[2:]) < 0.0)
    assert u[-1] == pytest.approx(0.3 + 0.1 / (np.pi / 2), abs=1e-3)  # plateau


def test_unreachable_is_minus_inf_and_bad_distances_raise() -> None:
    u = direct_search_utility(np.array([0.5, 0.5]), np.array([1.0, np.inf]))
    assert np.isfinite(u[0]) and u[1] == -np.inf
    with pytest.raises(ValueError, match=">= 0 and not NaN"):
        direct_search_utility(np.array([0.5]), np.array([-1.0]))
    with pytest.raises(ValueError, match="same shape"):
        direct_search_utility(np.array([0.5, 0.1]), np.array([1.0]))


def test_landmark_bonus_is_the_max_visible_score() -> None:
    score = np.array([0.9 * 0.6, 0.9 * 0.4, 0.5 * 1.0])  # landmark A (2 comps), landmark B
    visible = np.array([[0, 0, 0], [1, 1, 0], [0, 1, 1], [1, 1, 1]], dtype=bool)
    np.testing.assert_allclose(landmark_bonus(score, visible), [0.0, 0.54, 0.5, 0.54])
    np.testing.assert_array_equal(landmark_bonus(np.zeros(0), np.zeros((3, 0), bool)), np.zeros(3))
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        landmark_bonus(score, visible[:, :2])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_hybrid_is_at_least_direct(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, L = 40, 12
    w, d = rng.uniform(0, 1, n), rng.uniform(0, 8, n)
    score, visible = rng.uniform(0, 1, L), rng.random((n, L)) < 0.3
    cfg = UtilityConfig(form="paper")
    u_ds = direct_search_utility(w, d, cfg)
    u_hs = hybrid_search_utility(w, d, score, visible, cfg)
    assert np.all(u_hs >= u_ds)
    np.testing.assert_allclose(u_hs - u_ds, 0.4 * landmark_bonus(score, visible))
    none_visible = hybrid_search_utility(w, d, score, np.zeros((n, L), bool), cfg)
    np.testing.assert_array_equal(none_visible, u_ds)


def test_bad_utility_config_raises() -> None:
    with pytest.raises(ValueError, match="sigma"):
        UtilityConfig(sigma=0.0)
    with pytest.raises(ValueError, match="alpha"):
        UtilityConfig(alpha=-1.0)
