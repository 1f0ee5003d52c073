"""Benchmark: seeded sweeps of search episodes over scenes x targets x methods x trials.

``harness`` plans and runs the episodes and keeps ``episodes.jsonl``; ``executors`` runs them
(in process, a process pool, or Dask); ``metrics`` computes means and intervals; ``report``
writes the paper's Table I as Markdown/CSV and the figures; ``synthetic`` is a fake episode for
trying the harness without the search. See ``docs/benchmark.md``.
"""

from __future__ import annotations

from slim_fg.benchmark.harness import (
    DEFAULT_TARGETS,
    METHOD_LABELS,
    METHODS,
    BenchmarkConfig,
    BenchmarkError,
    BenchmarkResult,
    EpisodeSpec,
    EpisodeStore,
    episode_key,
    episode_seed,
    load_records,
    parse_methods,
    parse_targets,
    plan_episodes,
    run_benchmark,
)
from slim_fg.benchmark.metrics import (
    CellSummary,
    Interval,
    mean_interval,
    summarize,
    wilson_interval,
)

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
