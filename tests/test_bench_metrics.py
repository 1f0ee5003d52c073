"""Metric definitions and Table I generation from a hand-written fixture (tests/data/bench)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import stats

from slim_fg.benchmark.metrics import (
    mean_interval,
    planning_median_ms,
    spl_value,
    spl_values,
    summarize,
    summarize_cell,
    wilson_interval,
)
from slim_fg.benchmark.report import markdown_table, write_report, write_tables
from slim_fg.benchmark.store import load_records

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
    # the best mean's interval overlaps the other method's: nothing bold (BOLD_RULE)
    views_row = f"| Cup | Views | 6.00 [{6 - half:.2f}, {6 + half:.2f}] | 3.00 [3.00, 3.00] |"
    assert views_row in lines
    # times 40, 300, 60: s = 144.68 s, half width 359.4 s: the t-interval [-226.1, 492.7] is
    # cut at 0 (a mean time cannot be negative)
    assert "|  | Search Time (s) | 133.3 [0.0, 492.7] | 32.0 [27.0, 37.0] |" in lines
    assert "|  | Success Rate | 0.67 [0.21, 0.94] | 1.00 [0.44, 1.00] |" in lines
    assert "**" not in text
    assert "Bold: the best mean of a row, only where its 95 % interval lies clear of" in text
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


# --- SPL and planning time ---------------------------------------------------------------------


def _record(trial: int, success: bool, path: float, oracle=None, **extra) -> dict:
    record = {
        "key": f"tiny__cup__uds__t{trial:03d}",
        "scene": "tiny",
        "target": "cup",
        "method": "uds",
        "trial": trial,
        "success": success,
        "views": 3,
        "search_time_s": 30.0,
        "path_length_m": path,
        **extra,
    }
    if oracle is not None:
        record["oracle_path_length_m"] = oracle
    return record


@pytest.mark.parametrize(
    ("success", "oracle", "path", "expected"),
    [
        (True, 4.0, 4.0, 1.0),  # drove the shortest path
        (False, 4.0, 4.0, 0.0),  # a failure scores 0 whatever the path
        (True, 4.0, 8.0, 0.5),  # twice the oracle
        (True, 0.0, 0.0, 1.0),  # seen from the start pose
        (True, 0.0, 3.0, 0.0),  # oracle 0 but drove 3 m
        (True, 5.0, 2.5, 1.0),  # shorter than the oracle (seen earlier by luck): capped at 1
    ],
)
def test_spl_value_of_one_episode(success, oracle, path, expected):
    assert spl_value(success, oracle, path) == pytest.approx(expected, abs=1e-15)


def test_spl_value_rejects_infinite_lengths():
    with pytest.raises(ValueError, match="finite lengths"):
        spl_value(True, math.inf, 3.0)


def test_spl_mean_interval_and_unsearchable_records_left_out():
    records = [
        _record(0, True, 4.0, 4.0),  # 1
        _record(1, False, 9.0, 4.0),  # 0
        _record(2, True, 8.0, 4.0),  # 0.5
        _record(3, False, 2.0, None, termination="unsearchable"),  # no oracle: left out
        _record(4, True, 2.0),  # oracle missing: left out
        _record(5, True, 2.0, math.inf),  # infinite oracle (Python API): left out
    ]
    assert_allclose(spl_values(records), [1.0, 0.0, 0.5])
    cell = summarize_cell(records)
    expected = mean_interval([1.0, 0.0, 0.5], bounds=(0.0, 1.0))
    assert (expected.low, expected.high) == (0.0, 1.0)  # t-interval [-0.74, 1.74] cut to [0, 1]
    assert cell.spl is not None
    assert (cell.spl.mean, cell.spl.low, cell.spl.high, cell.spl.n) == (
        pytest.approx(0.5),
        pytest.approx(expected.low),
        pytest.approx(expected.high),
        3,
    )
    assert cell.n == 6 and cell.n_unsearchable == 1
    assert cell.oracle_ratio is not None and cell.oracle_ratio.n == 3  # inf oracle left out too
    assert cell.planning_ms_median is None  # old records: no step times


def test_spl_absent_without_oracle_data():
    cell = summarize_cell([_record(0, True, 2.0), _record(1, False, 3.0)])
    assert cell.spl is None and cell.oracle_ratio is None


def test_planning_median_over_all_steps_of_the_cell():
    records = [
        _record(0, True, 4.0, 4.0, planning_times_s=[0.010, 0.030, 0.020]),
        _record(1, True, 4.0, 4.0, planning_times_s=[0.100]),
        _record(2, True, 4.0, 4.0, planning_times_s=[]),  # found from the start: no step
        _record(3, True, 4.0, 4.0),  # an old record without the field
    ]
    median = summarize_cell(records).planning_ms_median
    assert median is not None
    # steps 10, 30, 20, 100 ms -> median 25 ms (not the median of the episodes' medians, 60 ms)
    assert median.mean == pytest.approx(25.0) and median.n == 4
    assert math.isnan(median.low) and math.isnan(median.high)
    with pytest.raises(ValueError, match="planning_times_s"):
        planning_median_ms([_record(0, True, 1.0, planning_times_s=[-1.0])])


def test_tables_show_spl_and_planning(tmp_path):
    records = [
        _record(0, True, 4.0, 4.0, planning_times_s=[0.010, 0.020]),
        _record(1, True, 8.0, 4.0, planning_times_s=[0.030]),
    ]
    cells = summarize(records)
    lines = markdown_table(cells).splitlines()
    assert "|  | SPL | 0.75 [0.00, 1.00] |" in lines  # t-interval [-2.43, 3.93] cut to [0, 1]
    assert "|  | Planning (ms, median) | 20.0 |" in lines
    write_tables(cells, tmp_path)
    with open(tmp_path / "table.csv", newline="") as handle:
        (row,) = list(csv.DictReader(handle))
    assert float(row["spl_mean"]) == pytest.approx(0.75)
    assert float(row["planning_ms_median"]) == pytest.approx(20.0)
    assert row["n_unsearchable"] == "0"
    # the fixture's records carry no step times: the column stays empty, the row is not shown
    write_tables(summarize(load_records(FIXTURE)), tmp_path)
    with open(tmp_path / "table.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert all(r["planning_ms_median"] == "" for r in rows)
    assert "Planning" not in (tmp_path / "table.md").read_text()
