"""Benchmark: seeded sweeps of search episodes over scenes x targets x methods x trials.

Modules, each importing only those above it (no cycles):

- ``config``: names, seeds, :class:`BenchmarkConfig` (what a sweep runs), :class:`EpisodeSpec`;
- ``store``: the sweep folder's ``episodes.jsonl``, trajectories and lock;
- ``plan``: the episodes of a sweep, with the scene's placements;
- ``metrics``: means and intervals; ``executors``: run episodes (in process, a process pool, Dask);
- ``report``: the paper's Table I as Markdown/CSV and the figures;
- ``harness``: plans, runs and records a sweep (the only module that uses all of the above).

``synthetic`` is a fake episode for trying the harness without the search. See
``docs/benchmark.md``.
"""

from __future__ import annotations

from slim_fg.benchmark.config import (
    DEFAULT_TARGETS,
    METHOD_LABELS,
    METHODS,
    BenchmarkConfig,
    BenchmarkError,
    EpisodeSpec,
    episode_key,
    episode_seed,
    parse_methods,
    parse_targets,
)
from slim_fg.benchmark.harness import BenchmarkResult, run_benchmark
from slim_fg.benchmark.metrics import (
    CellSummary,
    Interval,
    mean_interval,
    summarize,
    wilson_interval,
)
from slim_fg.benchmark.plan import plan_episodes
from slim_fg.benchmark.store import EpisodeStore, load_records

__all__ = [
    "DEFAULT_TARGETS",
    "METHODS",
    "METHOD_LABELS",
    "BenchmarkConfig",
    "BenchmarkError",
    "BenchmarkResult",
    "CellSummary",
    "EpisodeSpec",
    "EpisodeStore",
    "Interval",
    "episode_key",
    "episode_seed",
    "load_records",
    "mean_interval",
    "parse_methods",
    "parse_targets",
    "plan_episodes",
    "run_benchmark",
    "summarize",
    "wilson_interval",
]
