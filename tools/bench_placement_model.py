"""Benchmark: the placement model's own cost per episode, the counted homes against release 0.2's sources.

For each scene and target, back to back in one process (median of ``--repeats`` after a warm-up,
``time.perf_counter``): building :class:`PlacementModel` from the bundled KB and the target's rows
(``target_rows``, what the search's relation stage takes from it), and the home-conditioned
distribution over the scene's supports (``home_placement``), with the default constants (counted
homes and AI2-THOR's placements) and with release 0.2's (``without(["homes", "ithor"])``).
Prints milliseconds and the ratio default / reference. The rest of an episode's marginals (loopy
BP over the landmark and room classes, ``tools/bench_scene_marginals.py``) reads only the KB's
pair distributions, which the counted homes leave unchanged byte for byte.

Usage: ``python tools/bench_placement_model.py [--repeats 20]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from slim_fg.knowledge_base import load_knowledge_base  # noqa: E402
from slim_fg.relation_graph.home_placement import home_placement, home_supports  # noqa: E402
from slim_fg.relation_graph.placement_model import (  # noqa: E402
    DEFAULT_PLACEMENT_CONFIG,
    PlacementModel,
    PlacementModelConfig,
)
from slim_fg.relation_graph.scene_marginals import map_presence  # noqa: E402
from slim_fg.scene.scene_file import load_scene  # noqa: E402

SCENES = ["maps/apartment.yaml", *(f"maps/virtualhome/TestScene{k}.yaml" for k in range(1, 5))]


def _episode(kb: Any, config: PlacementModelConfig, target: str, scene: Any) -> None:
    """One episode's placement-model work: the model, the target's rows, the home's distribution."""
    model = PlacementModel(kb, config)
    supports = sorted({o.class_name for o in scene.landmarks()} - {target})
    model.target_rows(target, supports, sorted({r.class_name for r in scene.rooms}), map_presence(scene))
    home_placement(model, target, home_supports(scene))


def _time(kb: Any, config: PlacementModelConfig, target: str, scene: Any, repeats: int) -> float:
    """Median seconds of :func:`_episode` after one warm-up."""
    _episode(kb, config, target, scene)
    runs = []
    for _ in range(repeats):
        t = time.perf_counter()
        _episode(kb, config, target, scene)
        runs.append(time.perf_counter() - t)
    return statistics.median(runs)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--target", default="cup")
    args = parser.parse_args(argv)
    kb = load_knowledge_base()
    configs = {"default": DEFAULT_PLACEMENT_CONFIG, "release 0.2": DEFAULT_PLACEMENT_CONFIG.without(["homes", "ithor"])}
    print(f"{'scene':<12} {'default ms':>11} {'release 0.2 ms':>15} {'ratio':>6}")
    for path in SCENES:
        scene = load_scene(ROOT / path)
        ms = {name: 1000 * _time(kb, c, args.target, scene, args.repeats) for name, c in configs.items()}
        print(f"{scene.name:<12} {ms['default']:11.2f} {ms['release 0.2']:15.2f} {ms['default'] / ms['release 0.2']:6.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
