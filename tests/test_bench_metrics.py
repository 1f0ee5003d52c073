"""Metric definitions and Table I generation from a hand-written fixture (tests/data/bench)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import stats

from slim_fg.benchmark.harness import load_records
from slim_fg.benchmark.metrics import mean_interval, summarize, wilson_interval
from slim_fg.benchmark.report import markdown_table, write_report, write_tables

FIXTURE = Path(__file__).parent / "data" / "bench" / "episodes_fixture.jsonl"
T_975_DF2 = 4.302652729749462  # scipy.stats.t.ppf(0.975, 2)
Z_975 = 1.959963984540054  # scipy.stats.norm.ppf(0.975)


def wilson_by_hand(k: int, n: int, z: float = Z_975) -> tuple[float, float]:
    """Wilson score interval written out (E. B. Wilson 1927)."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


@pytest.fixture(scope="module")
def cells():
    return {(c.target, c.method): c for c in summarize(load_records(FIXTURE))}


def test_mean_interval_matches_scipy_t_interval():
    for seed in range(5):
        values = np.random.default_rng(seed).normal(10.0, 3.0, size=7)
        got = mean_interval(values)
        low, high = stats.t.interval(0.95, 6, loc=values.mean(), scale=stats.sem(values))
        assert_allclose([got.mean, got.low, got.high], [values.mean(), low, high], rtol=1e-12)
        assert got.n == 7


def test_mean_interval_degenerate_cases():
    single = mean_interval([4.0])
    assert single.mean == 4.0 and math.isnan(single.low) and math.isnan(single.high)
    flat = mean_interval([3.0, 3.0, 3.0])
    assert (flat.low, flat.mean, flat.high) == (3.0, 3.0, 3.0)
    with pytest.raises(ValueError, match="at least one value"):
        mean_interval([])
    with pytest.raises(ValueError, match="finite"):
        mean_interval([1.0, math.inf])
    with pytest.raises(ValueError, match="confidence"):
        mean_interval([1.0, 2.0], confidence=1.0)


@pytest.mark.parametrize(("k", "n"), [(0, 6), (1, 6), (3, 6), (5, 6), (6, 6), (2, 3), (17, 30)])
def test_wilson_interval_matches_formula(k, n):
    got = wilson_interval(k, n)
    low, high = wilson_by_hand(k, n)
    assert got.mean == k / n
    assert_allclose([got.low, got.high], [low, high], rtol=1e-9, atol=1e-12)
    assert 0.0 <= got.low <= got.mean <= got.high <= 1.0


def test_wilson_interval_rejects_bad_counts():
    with pytest.raises(ValueError, match="successes"):
        wilson_interval(4, 3)
    with pytest.raises(ValueError, match="successes"):
        wilson_interval(0, 0)


def test_failed_trials_count_in_the_means(cells):
    """Paper: metrics 'averaged across all trials'; the failed trial's 300 s is in the mean."""
    uds = cells[("cup", "uds")]
    assert (uds.n, uds.n_success) == (3, 2)
    assert uds.views.mean == 6.0
    assert uds.search_time_s.mean == pytest.approx((40.0 + 300.0 + 60.0) / 3, rel=1e-15)
    assert uds.path_length_m.mean == pytest.approx(9.0, rel=1e-15)
    assert uds.success_rate.mean == pytest.approx(2 / 3, rel=1e-15)


def test_fixture_intervals_by_hand(cells):
    uds = cells[("cup", "uds")]
    half = T_975_DF2 * 2.0 / math.sqrt(3.0)  # s = 2 for views 4, 6, 8
    assert_allclose([uds.views.low, uds.views.high], [6.0 - half, 6.0 + half], rtol=1e-12)
    assert_allclose([uds.success_rate.low, uds.success_rate.high], wilson_by_hand(2, 3), rtol=1e-9)
    # oracle ratios 5/2.5, 15/5, 7/3.5 = 2, 3, 2
    assert uds.oracle_ratio is not None and uds.oracle_path_length_m is not None
    assert uds.oracle_ratio.mean == pytest.approx(7 / 3, rel=1e-15)
    ratio_half = T_975_DF2 * np.std([2.0, 3.0, 2.0], ddof=1) / math.sqrt(3.0)
    assert uds.oracle_ratio.high == pytest.approx(7 / 3 + ratio_half, rel=1e-12)
    assert uds.oracle_path_length_m.mean == pytest.approx(11.0 / 3, rel=1e-15)

    ihs = cells[("cup", "ihs-unknown")]
    assert (ihs.views.low, ihs.views.mean, ihs.views.high) == (3.0, 3.0, 3.0)
    assert ihs.success_rate.mean == 1.0 and ihs.success_rate.high == pytest.approx(1.0)
    assert ihs.oracle_ratio is None  # no oracle field in these records

    laptop = cells[("laptop", "ihs-unknown")]
    assert laptop.n == 1 and math.isnan(laptop.views.low)
    assert laptop.success_rate.mean == 0.0


def test_summary_order_follows_table_one(cells):
    keys = [(c.target, c.method) for c in summarize(load_records(FIXTURE)[::-1])]
    # reversed input: targets in order of first appearance, methods in the paper's order
    assert keys == [("laptop", "ihs-unknown"), ("cup", "uds"), ("cup", "ihs-unknown")]


def test_table_csv_exact_numbers(tmp_path):
    write_tables(summarize(load_records(FIXTURE)), tmp_path)
    with open(tmp_path / "table.csv", newline="") as handle:
        rows = {(r["target"], r["method"]): r for r in csv.DictReader(handle)}
    assert len(rows) == 3
    uds = rows[("cup", "uds")]
    assert (uds["n"], uds["n_success"]) == ("3", "2")
    assert float(uds["views_mean"]) == 6.0
    half = T_975_DF2 * 2.0 / math.sqrt(3.0)
    assert float(uds["views_low"]) == pytest.approx(6.0 - half, rel=1e-12)
    assert float(uds["views_high"]) == pytest.approx(6.0 + half, rel=1e-12)
    assert float(uds["oracle_ratio_mean"]) == pytest.approx(7 / 3, rel=1e-15)
    laptop = rows[("laptop", "ihs-unknown")]
    assert (
        laptop["views_mean"] == "5.0" and laptop["views_low"] == "" and laptop["views_high"] == ""
    )
    assert laptop["oracle_ratio_mean"] == ""


def test_table_markdown_layout():
    text = markdown_table(summarize(load_records(FIXTURE)))
    lines = text.splitlines()
    assert lines[0] == "## Scene `tiny`"
    header = next(line for line in lines if line.startswith("| Target"))
    assert header == "| Target | Metric | UDS | IHS-Unknown |"
    half = T_975_DF2 * 2.0 / math.sqrt(3.0)
    views_row = f"| Cup | Views | 6.00 [{6 - half:.2f}, {6 + half:.2f}] | **3.00** [3.00, 3.00] |"
    assert views_row in lines
    # times 40, 300, 60: s = 144.68 s, half width 359.4 s (t-intervals are not clipped at 0)
    assert "|  | Search Time (s) | 133.3 [-226.1, 492.7] | **32.0** [27.0, 37.0] |" in lines
    assert "|  | Success Rate | 0.67 [0.21, 0.94] | **1.00** [0.44, 1.00] |" in lines
    assert "|  | Path / Oracle | 2.33 [0.90, 3.77] | – |" in lines
    # one trial: no interval; a single method in a row is not marked best
    assert "| Laptop | Views | – | 5.00 |" in lines
    assert "|  | Success Rate | – | 0.00 [0.00, 0.79] |" in lines
    assert sum(line.startswith("|  | Path / Oracle") for line in lines) == 1  # not for laptop


def test_write_report_writes_every_file(tmp_path):
    paths = write_report(load_records(FIXTURE), tmp_path)
    names = sorted(p.name for p in paths)
    assert names == ["metrics.png", "paths.png", "table.csv", "table.md"]
    for path in paths:
        assert path.stat().st_size > 100
    assert (tmp_path / "paths.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
