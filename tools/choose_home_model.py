"""Choose the home-conditioned placement model's constants on the ProcTHOR probe homes, held out.

Usage: ``python tools/choose_home_model.py [../shared/homes/procthor/probe.jsonl.gz | DIR/*.yaml]``
(about 3 minutes of CPU; the docs' table: ``/tmp/procthor/probe/*.yaml`` as ``slim-fg scene
import --format procthor --all`` writes them).

The 120 probe homes are split in two halves (alternately, in file order). For each half, a KB is
built from every bundled corpus except the bundled homes counts, plus the placement counts of the
*other* half (source ``homes``), and the half is scored with
:func:`slim_fg.benchmark.kb_homes.home_rows`; both directions are pooled. Grid: the
weights of AI2-THOR's, BEHAVIOR-1K's and the homes' counts (one weight per source for its
pairwise and its per-room counts), the per-room pseudocount k, the instance exponent kappa and
the temperature T, jointly (gamma fixed, see GAMMAS). Criterion: the pooled held-out
mean log p of every scored placement (all classes), the best first. The dev homes are never read.
"""

from __future__ import annotations

import argparse
import itertools
import re
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from make_home_counts import load_homes  # noqa: E402

from slim_fg.benchmark.kb_homes import HomeRow, home_rows, score_rows  # noqa: E402
from slim_fg.knowledge_base import build_knowledge_base, bundled_corpora  # noqa: E402
from slim_fg.knowledge_base.placement_counts import home_records, write_home_counts  # noqa: E402
from slim_fg.relation_graph.home_placement import HomeModelConfig  # noqa: E402
from slim_fg.relation_graph.placement_model import PlacementModel, PlacementModelConfig  # noqa: E402

TARGETS = ("cup", "laptop", "coffee machine")
#: The home model's grid, searched jointly with the weights (gamma 0.5 was worse than 0 at every
#: setting of the first two runs, at T 1.1: fixed at 0 to keep the run near 3 CPU-minutes).
GAMMAS = (0.0,)
TEMPERATURES = (1.0, 1.2, 1.4, 1.6)


def _config(w_ithor: float, w_bddl: float, w_homes: float, k: float) -> PlacementModelConfig:
    counts = {"ithor": w_ithor, "bddl": w_bddl, "homes": w_homes}
    return PlacementModelConfig(
        source_weights={"captions": 1.0, "procthor": 1.0, "housekeep": 0.0, **counts},
        conditional_weights=counts, conditional_pseudocount=k,
    )


def _summary(rows: list[HomeRow]) -> str:
    s = score_rows(rows)
    t = score_rows([r for r in rows if r.object_class in TARGETS])
    v, tv = s.values, t.values
    return (f"all: log p {v['mean_log_p']:.4f} top-3 {v['support_top3']:.3f} MRR {v['mrr']:.3f} "
            f"room {v['room_top1']:.3f} ECE {s.ece:.4f} | targets: log p {tv['mean_log_p']:.3f} "
            f"top-3 {tv['support_top3']:.3f} room {tv['room_top1']:.3f} ECE {t.ece:.4f} top-ECE {t.ece_top:.3f}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("probe", nargs="*", default=[str(ROOT.parent / "shared/homes/procthor/probe.jsonl.gz")])
    args = parser.parse_args(argv)
    # in file order: scene files by the number in their name (probe-2 before probe-10), as the
    # houses stand in the .jsonl.gz, so either input gives the same halves
    paths = sorted(args.probe, key=lambda p: [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", Path(p).name)])
    homes = list(load_homes(paths))
    halves = [homes[0::2], homes[1::2]]
    corpora = [p for p in bundled_corpora() if p.parent.name != "homes"]
    kbs = []
    with tempfile.TemporaryDirectory() as tmp:
        for h in range(2):
            counts = Path(tmp) / f"half{1 - h}.csv"
            write_home_counts([r for scene in halves[1 - h] for r in home_records(scene)], counts)
            kbs.append(build_knowledge_base([*corpora, counts]))
    results = []
    grid = itertools.product((0.0, 1.0), (0.0, 1.0), (0.0, 1.0, 4.0), (3.0, 10.0, 30.0))
    for w_i, w_b, w_h, k in grid:
        models = [PlacementModel(kb, _config(w_i, w_b, w_h, k)) for kb in kbs]
        for kappa, gamma, temperature in itertools.product((0.0, 1.0), GAMMAS, TEMPERATURES):
            home = HomeModelConfig(instance_exponent=kappa, size_exponent=gamma, temperature=temperature)
            rows = [r for h in range(2) for scene in halves[h] for r in home_rows(scene, models[h], home)]
            crit = score_rows(rows).values["mean_log_p"]
            results.append((crit, (w_i, w_b, w_h, k, kappa, gamma, temperature)))
            print(f"ithor {w_i:g} bddl {w_b:g} homes {w_h:g} k {k:g} kappa {kappa:g} gamma {gamma:g} "
                  f"T {temperature:g}: {_summary(rows)}", flush=True)
    results.sort(key=lambda x: -x[0])
    print("best:", results[0][1], f"{results[0][0]:.4f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
