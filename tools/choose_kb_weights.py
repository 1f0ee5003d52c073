"""Choose the bundled KB's source weights on held-out ProcTHOR placements (never on a scene file).

Usage: ``python tools/choose_kb_weights.py [--jobs N]`` (about 30 s on 2 cores).

``knowledge/corpus/procthor/receptacles.json`` is split into two halves per receptacle type
(:func:`slim_fg.knowledge_base.heldout.split_receptacles`: placement instances dealt out
alternately). For each setting of the grid (captions 1; ConceptNet 0, 0.5, 1; ProcTHOR 0.25,
0.5, 1, 2, 4) and each direction (train on half A, score on half B, and the reverse), the KB is
built from the bundled captions, ConceptNet, the training half and placement-annotations.json,
and scored on the held-out half's placements (:func:`~slim_fg.knowledge_base.heldout.score_heldout`:
the true receptacle class's probability among the mapping's receptacle classes, under the KB's
pairwise B(On) + B(In)). The two directions are pooled (placement-weighted). Rows are sorted by
held-out mean log p (the choice), then MRR; the first row is the bundled default
(``slim_fg.knowledge_base.sources.DEFAULT_WEIGHTS``). Reference rows (ProcTHOR weight 0 and
captions 0) are printed below the grid and are not candidates.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from slim_fg.knowledge_base import build_knowledge_base, bundled_corpora  # noqa: E402
from slim_fg.knowledge_base.heldout import (  # noqa: E402
    HeldoutScores,
    heldout_counts,
    mean_scores,
    receptacle_candidates,
    score_heldout,
    split_receptacles,
)
from slim_fg.knowledge_base.procthor import load_procthor_mapping  # noqa: E402
from slim_fg.knowledge_base.sources import SourceWeights  # noqa: E402

PROCTHOR = (0.25, 0.5, 1.0, 2.0, 4.0)
CONCEPTNET = (0.0, 0.5, 1.0)
#: Not candidates: what the held-out score is without ProcTHOR's training half / without captions.
REFERENCE = ((1.0, 0.5, 0.0), (0.0, 0.0, 1.0))


def heldout_grid(settings: list[tuple[float, float, float]], jobs: int = 2) -> list[tuple[tuple[float, float, float], HeldoutScores]]:
    """``[((captions, conceptnet, procthor), pooled held-out scores)]`` for each setting."""
    files = bundled_corpora()
    receptacles = next(p for p in files if p.name == "receptacles.json")
    others = [p for p in files if p != receptacles]
    mapping = load_procthor_mapping()
    candidates = receptacle_candidates(mapping)
    halves = split_receptacles(json.loads(receptacles.read_text(encoding="utf-8")))
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        paths = []
        for k, half in enumerate(halves):
            path = Path(tmp) / f"receptacles_half{k}.json"
            path.write_text(json.dumps(half, allow_nan=False), encoding="utf-8")
            paths.append(path)
        tests = [heldout_counts(half, mapping) for half in halves]
        for wcap, wcn, wpt in settings:
            weights = SourceWeights({"captions": wcap, "conceptnet": wcn, "procthor": wpt})
            parts = []
            for train, test in ((0, 1), (1, 0)):
                kb = build_knowledge_base([*others, paths[train]], jobs=jobs, weights=weights)
                parts.append(score_heldout(kb, tests[test], candidates))
            results.append(((wcap, wcn, wpt), mean_scores(parts)))
    return results


def _row(setting: tuple[float, float, float], s: HeldoutScores) -> str:
    wcap, wcn, wpt = setting
    return (f"{wcap:8g} {wcn:10g} {wpt:8g}  {s.mean_log_p:10.3f} {s.mrr:6.3f} {s.top1:6.3f} {s.top3:6.3f}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    grid = [(1.0, wc, wp) for wc in CONCEPTNET for wp in PROCTHOR]
    rows = heldout_grid(grid, jobs=args.jobs)
    rows.sort(key=lambda r: (-r[1].mean_log_p, -r[1].mrr))
    n = rows[0][1]
    print(f"held-out ProcTHOR placements: {n.placements:g} ({n.pairs} object/receptacle pairs, both halves)")
    header = "captions conceptnet procthor  mean_log_p    mrr   top1   top3"
    print(header)
    for setting, s in rows:
        print(_row(setting, s))
    print("reference (not candidates):")
    for setting, s in heldout_grid(list(REFERENCE), jobs=args.jobs):
        print(_row(setting, s))
    best = rows[0][0]
    print(f"chosen (best held-out mean log p): captions={best[0]:g},conceptnet={best[1]:g},procthor={best[2]:g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
