"""Named episode configurations (slim_fg.search.variants) and their path through the benchmark."""

from __future__ import annotations

import math

import pytest

from slim_fg.benchmark.config import EpisodeSpec
from slim_fg.benchmark.executors import timed_episode
from slim_fg.search.episode import EpisodeConfig
from slim_fg.search.variants import ABLATIONS, UnknownVariantError, episode_config, parse_variant


def test_default_is_ours_and_paper_switches_every_change_off():
    ours = episode_config("default")
    assert ours == EpisodeConfig()
    assert ours.sensor_profile == "paper" and ours.agent.stop_rule == "first-detection"
    assert ours.agent.planner.omega == "visible-mass" and ours.agent.planner.utility.form == "rate"
    assert ours.relation_model == "placement" and ours.relations == "kb"
    assert ours.agent.target_belief == "posterior" and ours.agent.approach_candidates
    paper = episode_config("paper")
    assert paper.sensor_profile == "paper"  # the paper's own detector
    assert paper.agent.stop_rule == "confirmed"
    assert paper.fixed_measurement is not None and paper.fixed_measurement.p_fp == 0.1
    assert paper.agent.filter.context.compounding and math.isinf(paper.agent.filter.context.max_ratio)
    assert not paper.agent.resting
    assert paper.agent.planner.omega == "component-weight"
    assert paper.agent.planner.utility.form == "paper"
    assert paper.agent.planner.particle_anchors == 0
    assert paper.agent.filter.reinvigoration.resting_fraction == 0.1
    assert paper.agent.filter.reinvigoration.resting_uniform_share == 0.2
    assert paper.agent.localised_std_m == 0.0
    assert not paper.agent.hybrid_on_top
    assert paper.relation_model == "plain" and episode_config("bp-plain").relation_model == "plain"
    assert episode_config("bp-clamped").relation_model == "clamped"
    assert paper.agent.target_belief == "particles" and not paper.agent.approach_candidates
    assert paper.agent.gmm.max_components == 6 and paper.agent.planner.view.n_candidates == 8
    assert episode_config("relations-oracle").relations == "oracle"


def test_each_ablation_changes_one_thing_and_tokens_compose():
    base = EpisodeConfig()
    for token in ABLATIONS:
        if token not in ("default", "paper"):
            assert episode_config(token) != base, token
    both = episode_config("noisy, confirmed")
    assert both.sensor_profile == "noisy" and both.agent.stop_rule == "confirmed"
    assert parse_variant("") == ("default",)


def test_unknown_token_is_named():
    with pytest.raises(UnknownVariantError, match="'fast'"):
        parse_variant("noisy,fast")


def test_the_harness_passes_a_non_default_variant_only():
    seen = []

    def fake(scene, target, method, seed, placement, kb, **kwargs):  # type: ignore[no-untyped-def]
        seen.append(kwargs)
        return {"success": True}

    spec = EpisodeSpec("s.yaml", "s", "cup", "uds", 1, 7, 0)
    timed_episode(fake, spec)
    timed_episode(fake, EpisodeSpec("s.yaml", "s", "cup", "uds", 1, 7, 0, variant="noisy"))
    assert seen == [{}, {"variant": "noisy"}]


def test_start_random_token():
    assert episode_config("start-random").start == "random"
    assert EpisodeConfig().start == "scene" and episode_config("paper").start == "scene"
