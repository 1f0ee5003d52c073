"""A synthetic, deterministic stand-in for the search episode, to exercise the harness.

:func:`synthetic_episode` has the signature and result fields of
:func:`slim_fg.search.episode.run_episode` but simulates nothing: its numbers are drawn from a
generator seeded by ``(seed, method)``, with better methods (in the paper's order) needing fewer
views. Use it to try the harness, the executors and the report quickly::

    slim-fg bench --episode-fn slim_fg.benchmark.synthetic:synthetic_episode --out /tmp/bench

Its tables mean nothing about SLiM.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from slim_fg.benchmark.config import METHODS

#: Mean views per method (the paper's order of merit, loosely).
_MEAN_VIEWS: dict[str, float] = {
    "uds": 10.0,
    "ids-known-static": 11.0,
    "ids-known-dynamic": 7.0,
    "ids-unknown": 6.5,
    "ihs-unknown": 4.5,
}

TIME_LIMIT_S = 300.0


def synthetic_episode(
    scene_path: str,
    target: str,
    method: str,
    seed: int,
    placement: int,
    kb_path: str | None = None,
) -> dict[str, Any]:
    """A fake episode: the fields of ``slim-fg search --json`` plus ``oracle_path_length_m``.

    The same arguments always give the same result. The oracle length depends on ``(seed,
    placement)`` only, as a real oracle depends on the start and the target, not the method.
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}")
    rng = np.random.default_rng([int(seed), METHODS.index(method), int(placement)])
    oracle_rng = np.random.default_rng([int(seed), int(placement), 7919])
    oracle_m = float(oracle_rng.uniform(2.0, 6.0))
    views = int(1 + rng.poisson(_MEAN_VIEWS[method]))
    steps = rng.uniform(0.8, 2.2, size=views)  # [m] driven between views
    path_length_m = oracle_m + float(steps.sum())
    search_time_s = min(TIME_LIMIT_S, 6.0 * views + path_length_m / 1.0)
    success = bool(rng.random() > 0.04 * views)
    headings = rng.uniform(-math.pi, math.pi, size=views)
    xy = np.cumsum(np.stack([np.cos(headings), np.sin(headings)], axis=1) * steps[:, None], axis=0)
    view_poses = [[float(x), float(y), float(a)] for (x, y), a in zip(xy, headings)]
    trajectory = [[0.0, 0.0, 0.0], *view_poses]
    return {
        "scene": scene_path,
        "target": target,
        "method": method,
        "seed": int(seed),
        "placement": int(placement),
        "success": success,
        "views": views,
        "search_time_s": float(search_time_s),
        "path_length_m": float(path_length_m),
        "oracle_path_length_m": oracle_m,
        "trajectory": trajectory,
        "view_poses": view_poses,
    }


def one_placement(scene_path: str, target: str) -> int:
    """Placements function for tests: every target has 1 placement."""
    return 1


def two_placements(scene_path: str, target: str) -> int:
    """Placements function for tests: every target has 2 placements (as in the paper)."""
    return 2
