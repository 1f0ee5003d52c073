"""The class-level placement model scored like ``kb eval --model home``, for the home model's gain.

Usage: ``python tools/kb_class_level.py [--classes cup,laptop,coffee_machine] SCENE ...``

Per placement (the rows of :mod:`slim_fg.benchmark.kb_homes`): the room class ranked by the
class-level P(r | o) among the home's room classes, the support class ranked by P(c | o, r)
among the classes standing in the true room: no conditioning on which rooms and supports the
home has, how many or how big. Printed for the default constants and for release 0.2's sources
(``without(["homes", "ithor", "bddl"])``); ``kb eval`` gives the home-conditioned model's.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from slim_fg.benchmark.kb_homes import placements_of  # noqa: E402
from slim_fg.knowledge_base import load_knowledge_base  # noqa: E402
from slim_fg.relation_graph.home_placement import home_supports  # noqa: E402
from slim_fg.relation_graph.placement_model import DEFAULT_PLACEMENT_CONFIG, PlacementModel  # noqa: E402
from slim_fg.scene.scene_file import load_scene  # noqa: E402


def _rank(scores: dict[str, float], truth: str) -> int:
    return 1 + sum(1 for c, v in scores.items() if c != truth and v >= scores[truth])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenes", nargs="+")
    parser.add_argument("--classes", default=None, help="only these object classes (comma-separated)")
    args = parser.parse_args(argv)
    keep = None if args.classes is None else {c.strip().replace("_", " ") for c in args.classes.split(",")}
    kb = load_knowledge_base()
    scenes = [load_scene(p) for p in args.scenes]
    configs = {"default": DEFAULT_PLACEMENT_CONFIG,
               "release 0.2": DEFAULT_PLACEMENT_CONFIG.without(["homes", "ithor", "bddl"])}
    for name, config in configs.items():
        model = PlacementModel(kb, config)
        room_hits, top3, rr = [], [], []
        for scene in scenes:
            supports = home_supports(scene)
            rooms = sorted({r.class_name for r in scene.rooms})
            for _, cls, position, support, _ in placements_of(scene):
                if (keep is not None and cls not in keep) or cls not in model._object_row:
                    continue
                k = int(scene.room_at(np.asarray(position)[None, :2])[0]) if scene.rooms else -1
                if k < 0:
                    continue
                p_room = model.room(cls)
                room_hits.append(_rank({r: p_room[r] for r in rooms}, scene.rooms[k].class_name) == 1)
                if support not in supports.ids:
                    continue
                i = supports.ids.index(support)
                if supports.classes[i] == cls or not supports.room_classes[i]:
                    continue
                here = {c for c, r in zip(supports.classes, supports.rooms) if r == supports.rooms[i] and c != cls}
                p_support = model.support(cls, supports.room_classes[i])
                rank = _rank({c: p_support.get(c, 0.0) for c in here}, supports.classes[i])
                top3.append(rank <= 3)
                rr.append(1.0 / rank)
        print(f"{name}: class-level room top-1 {np.mean(room_hits):.2f} (n {len(room_hits)}), "
              f"support top-3 {np.mean(top3):.2f}, MRR {np.mean(rr):.2f} (n {len(rr)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
