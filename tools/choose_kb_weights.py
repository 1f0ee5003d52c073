"""Choose the bundled KB's source weights on the apartment only (never on the VirtualHome homes).

Usage: ``python tools/choose_kb_weights.py`` (about a minute). Builds the all-sources KB for a
small grid of ProcTHOR and ConceptNet weights (captions fixed at 1), scores each with
``slim_fg.benchmark.kb_eval`` on ``maps/apartment.yaml`` and prints one row per setting, sorted
by mean reciprocal rank of the true support, then room top-1, then mean log probability.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from slim_fg.benchmark.kb_eval import evaluate_kb  # noqa: E402
from slim_fg.knowledge_base import build_knowledge_base, bundled_corpora, save_knowledge_base  # noqa: E402
from slim_fg.knowledge_base.sources import SourceWeights  # noqa: E402
from slim_fg.scene.scene_file import load_scene  # noqa: E402

PROCTHOR = (0.25, 0.5, 1.0, 2.0)
CONCEPTNET = (0.5, 1.0)


def main() -> int:
    scene = load_scene(ROOT / "maps" / "apartment.yaml")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for wp in PROCTHOR:
            for wc in CONCEPTNET:
                weights = SourceWeights({"captions": 1.0, "conceptnet": wc, "procthor": wp})
                kb = build_knowledge_base(bundled_corpora(), jobs=2, weights=weights)
                path = Path(tmp) / f"kb_{wp}_{wc}.json"
                save_knowledge_base(kb, path)
                s = evaluate_kb([scene], path).overall
                rows.append((s.mrr, s.room_top1, s.mean_log_p, wp, wc, s))
    rows.sort(key=lambda r: (-r[0], -r[1], -r[2]))
    print("procthor conceptnet  support_top1 support_top3 room_top1  mrr  mean_log_p")
    for *_, wp, wc, s in rows:
        print(f"{wp:8g} {wc:10g}  {s.support_top1:12.2f} {s.support_top3:12.2f} {s.room_top1:9.2f} "
              f"{s.mrr:5.2f} {s.mean_log_p:10.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
