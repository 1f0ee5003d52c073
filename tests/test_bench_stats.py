"""Intervals cut to the metric's range, the bootstrap over homes, time efficiency and bold."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from slim_fg.benchmark.intervals import Interval, bootstrap_interval, mean_interval
from slim_fg.benchmark.metrics import (
    robot_time_model,
    summarize_cell,
    time_efficiency_value,
    time_efficiency_values,
    wilson_interval,
)
from slim_fg.benchmark.tables import clear_best, markdown_table


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [  # Newcombe (1998), Stat. Med. 17:857, Table I, method 3 (Wilson score, no correction)
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0000, 0.1611),
        (1, 29, 0.0061, 0.1718),
    ],
)
def test_wilson_interval_matches_newcombe_1998(k, n, low, high):
    got = wilson_interval(k, n)
    assert (round(got.low, 4), round(got.high, 4)) == (low, high)


def exact_bootstrap_quantile(values: list[float], q: float) -> float:
    """The q-quantile of the exact bootstrap distribution of the mean (all n^n resamples)."""
    means = sorted(float(np.mean(c)) for c in itertools.product(values, repeat=len(values)))
    return means[math.floor(q * (len(means) - 1))]


def test_bootstrap_interval_matches_the_exact_bootstrap_distribution():
    values = [1.0, 2.0, 4.0, 8.0, 16.0]  # 5^5 = 3125 equally likely resamples
    got = bootstrap_interval(values, seed=0)
    assert got.mean == pytest.approx(6.2) and got.n == 5
    # 10 000 resamples: the percentiles lie within a percent of the exact 2.5 % / 97.5 % points
    assert exact_bootstrap_quantile(values, 0.015) <= got.low <= exact_bootstrap_quantile(values, 0.035)
    assert exact_bootstrap_quantile(values, 0.965) <= got.high <= exact_bootstrap_quantile(values, 0.985)
    assert (got.low, got.high) == pytest.approx((2.0, 11.4))  # the exact 2.5 % and 97.5 % points
    assert bootstrap_interval(values, seed=0) == got  # a fixed seed: the same interval


def test_bootstrap_interval_degenerate_and_bounded():
    assert math.isnan(bootstrap_interval([3.0]).low)
    assert bootstrap_interval([2.0, 2.0, 2.0]) == Interval(2.0, 2.0, 2.0, 3)
    # success rates of two homes, 0 and 1: resampled means 0, 0.5, 1 -> [0, 1], never outside
    both = bootstrap_interval([0.0, 1.0], bounds=(0.0, 1.0))
    assert (both.low, both.high) == (0.0, 1.0)
    cut = bootstrap_interval([0.0, 1.0], bounds=(0.25, 0.75))
    assert (cut.low, cut.high) == (0.25, 0.75)
    with pytest.raises(ValueError, match="finite"):
        bootstrap_interval([1.0, math.nan])


def test_t_interval_cut_to_the_range_keeps_no_negative_views():
    views = [1, 1, 1, 1, 1, 22]  # mean 4.5, t-interval [-4.5, 13.5]
    raw = mean_interval(views)
    assert raw.low < 0
    cut = mean_interval(views, bounds=(0.0, math.inf))
    assert (cut.low, cut.high) == (0.0, raw.high)


@pytest.mark.parametrize(
    ("success", "oracle", "time", "speed", "look", "expected"),
    [
        (True, 5.0, 15.0, 1.0, 10.0, 1.0),  # T = T* = 5 m / 1 m/s + 10 s
        (True, 5.0, 30.0, 1.0, 10.0, 0.5),  # twice T*
        (False, 5.0, 15.0, 1.0, 10.0, 0.0),  # a failure scores 0
        (True, 0.0, 10.0, 1.0, 10.0, 1.0),  # seen from the start: one look
        (True, 4.0, 14.0, 2.0, 5.0, 0.5),  # T* = 4 / 2 + 5 = 7 s
        (True, 5.0, 12.0, 1.0, 10.0, 1.0),  # faster than T* (a lucky early look): capped at 1
        (True, 0.0, 0.0, 1.0, 0.0, 1.0),  # T* = T = 0
    ],
)
def test_time_efficiency_of_one_episode(success, oracle, time, speed, look, expected):
    assert time_efficiency_value(success, oracle, time, speed, look) == pytest.approx(expected)


def _record(trial, success=True, time=30.0, oracle=None, **extra):
    record = {
        "key": f"h__cup__uds__t{trial:03d}", "scene": "h", "target": "cup", "method": "uds",
        "trial": trial, "success": success, "views": 2, "search_time_s": time,
        "path_length_m": 5.0, **extra,
    }
    if oracle is not None:
        record["oracle_path_length_m"] = oracle
    return record


def test_time_model_from_the_record_else_the_defaults():
    assert robot_time_model({}) == (1.0, 10.0)  # RobotConfig's defaults
    record = {"robot_max_speed_mps": 0.5, "robot_observation_time_s": 4.0}
    assert robot_time_model(record) == (0.5, 4.0)
    assert robot_time_model({"robot_max_speed_mps": -1, "robot_observation_time_s": True}) == (
        1.0, 10.0
    )
    te = time_efficiency_values([_record(0, time=28.0, oracle=5.0, **record)])
    assert te[0] == pytest.approx((5.0 / 0.5 + 4.0) / 28.0)  # T* = 14 s


def test_records_without_oracle_give_nan_time_efficiency_and_a_note():
    records = [_record(0, oracle=10.0), _record(1, oracle=10.0, time=40.0), _record(2)]
    te = time_efficiency_values(records)
    assert te[:2] == pytest.approx([20.0 / 30.0, 0.5]) and math.isnan(te[2])
    cell = summarize_cell(records)
    assert cell.time_efficiency is not None and cell.time_efficiency.n == 2
    assert cell.time_efficiency.mean == pytest.approx((2 / 3 + 0.5) / 2)
    assert cell.n_no_oracle == 1
    old = summarize_cell([_record(0), _record(1)])  # no record has an oracle: NaN, not 0
    assert old.time_efficiency is not None and math.isnan(old.time_efficiency.mean)
    text = markdown_table([old])
    assert "|  | Time Efficiency | – |" in text.splitlines()
    assert "2 trial(s) lack `oracle_path_length_m`" in text


def test_bold_only_where_the_best_interval_is_clear_of_the_others():
    a, b, c = Interval(2.0, 1.5, 2.5, 6), Interval(5.0, 4.0, 6.0, 6), Interval(6.0, 2.4, 9.0, 6)
    assert clear_best({"a": a, "b": b}, "views") == "a"  # fewest views, intervals apart
    assert clear_best({"a": a, "c": c}, "views") is None  # 2.5 > 2.4: they overlap
    assert clear_best({"a": a, "b": b}, "spl") == "b"  # higher is better
    assert clear_best({"a": a}, "views") is None  # one method: nothing to compare
    assert clear_best({"a": a, "b": Interval(5.0, math.nan, math.nan, 1)}, "views") is None
