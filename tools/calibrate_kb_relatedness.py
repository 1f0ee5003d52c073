"""Calibrate the KB's relatedness constants (beta, pi_0) against the search's neighbour threshold.

Mines the bundled corpus once, then for every (``relations_per_object`` beta,
``outside_room_share`` pi_0) of a small grid scores the relations, builds the relation factor
graph for the paper's 13 entities and for the apartment's 19 (cup search), runs loopy BP with
both schedules (damped parallel, the default; and plain sequential) and counts how many of 12
labelled checks hold on the marginals ``1 - B(Disjoint)`` against the particle filter's
threshold 0.2:

* plausible (must be > 0.2): cup/kitchen; the 2nd best of cup/{coffee table, desk, sink, coffee
  machine}; laptop/desk; the best of laptop/{bedroom, living room}; coffee machine/kitchen;
  coffee machine/sink; apartment cup/kitchen; the 2nd best of apartment cup/{desk, sink,
  counter, coffee table};
* implausible (must be < 0.2): cup/bed, laptop/sink, coffee machine/bathroom, apartment cup/bed.

It also prints the largest difference between the two schedules' marginals per entity set (a
large value means loopy BP is multi-stable on that graph). The defaults in ``KnowledgeConfig``
(beta 24, pi_0 0.3) were the only grid point that passed all 12 checks with both schedules on the
caption KB they were chosen with; on today's combined KB beta 8-24 pass 11 (see
``docs/knowledge_base.md``).

Run: ``.venv/bin/python tools/calibrate_kb_relatedness.py [--beta 8 16 24] [--pi0 0.3 1]``.
"""

from __future__ import annotations

import argparse
import itertools
import warnings

import numpy as np

from slim_fg.knowledge_base.build import build_knowledge_base, bundled_corpora
from slim_fg.knowledge_base.relation_counts import KnowledgeConfig, MinedCounts, score_relations
from slim_fg.knowledge_base.store import KnowledgeBase
from slim_fg.relation_graph.build import Entity
from slim_fg.relation_graph.loopy_bp import BPConfig
from slim_fg.relation_graph.marginals import RelationMarginals, infer_relation_marginals
from slim_fg.vocabulary import Vocabulary, load_vocabulary

PAPER = ("sofa", "coffee table", "sink", "fridge", "bed", "desk", "coffee machine", "laptop", "cup",
         "kitchen", "living room", "bedroom", "bathroom")
APARTMENT = (
    ("cup", "cup", "object"), ("desk", "desk", "object"), ("office chair", "chair", "object"),
    ("bed", "bed", "object"), ("fridge", "fridge", "object"), ("counter#1", "counter", "object"),
    ("counter#2", "counter", "object"), ("counter#3", "counter", "object"),
    ("sink#1", "sink", "object"), ("sink#2", "sink", "object"), ("sofa", "sofa", "object"),
    ("coffee table", "coffee table", "object"), ("tv stand", "tv stand", "object"),
    ("tv", "tv", "object"), ("toilet", "toilet", "object"), ("bedroom", "bedroom", "room"),
    ("kitchen", "kitchen", "room"), ("living room", "living room", "room"),
    ("bathroom", "bathroom", "room"),
)
THRESHOLD = 0.2


def mine_bundled(vocab: Vocabulary) -> MinedCounts:
    """The bundled corpus's raw counts (mined once; scoring is what the grid varies)."""
    import slim_fg.knowledge_base.build as build_module

    captured: list[MinedCounts] = []
    original = build_module.score_relations

    def grab(total: MinedCounts, vocabulary: Vocabulary, config: KnowledgeConfig):  # type: ignore[no-untyped-def]
        captured.append(total)
        return original(total, vocabulary, config)

    build_module.score_relations = grab  # type: ignore[assignment]
    try:
        build_knowledge_base(bundled_corpora(), vocabulary=vocab)
    finally:
        build_module.score_relations = original
    return captured[0]


def knowledge_base(mined: MinedCounts, vocab: Vocabulary, config: KnowledgeConfig) -> KnowledgeBase:
    s = score_relations(mined, vocab, config)
    return KnowledgeBase(
        name="calibration", vocabulary=vocab, counts_array=s.counts, frequencies_array=s.frequencies,
        distribution_array=s.distribution, support_array=s.support, mentions=s.mentions,
        denominators=s.denominators, config=config.to_dict(), provenance={},
        vocabulary_sha256=vocab.sha256,
    )


def checks(m: RelationMarginals, ma: RelationMarginals) -> dict[str, tuple[float, bool]]:
    """Name -> (1 - B(Disjoint), passes) of the 12 labelled checks."""
    def c(mm: RelationMarginals, a: str, b: str) -> float:
        return float(1.0 - mm.belief(a, b)[5])

    def second(mm: RelationMarginals, names: tuple[str, ...]) -> float:
        return sorted(c(mm, "cup", x) for x in names)[-2]

    good = {
        "cup/kitchen": c(m, "cup", "kitchen"),
        "cup/2nd support": second(m, ("coffee table", "desk", "sink", "coffee machine")),
        "laptop/desk": c(m, "laptop", "desk"),
        "laptop/room": max(c(m, "laptop", x) for x in ("bedroom", "living room")),
        "coffee machine/kitchen": c(m, "coffee machine", "kitchen"),
        "coffee machine/sink": c(m, "coffee machine", "sink"),
        "apt cup/kitchen": c(ma, "cup", "kitchen"),
        "apt cup/2nd support": second(ma, ("desk", "sink#1", "counter#1", "coffee table")),
    }
    bad = {
        "cup/bed": c(m, "cup", "bed"),
        "laptop/sink": c(m, "laptop", "sink"),
        "coffee machine/bathroom": c(m, "coffee machine", "bathroom"),
        "apt cup/bed": c(ma, "cup", "bed"),
    }
    return {**{k: (x, x > THRESHOLD) for k, x in good.items()},
            **{k: (x, x < THRESHOLD) for k, x in bad.items()}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--beta", type=float, nargs="+", default=[8, 12, 16, 24, 32])
    parser.add_argument("--pi0", type=float, nargs="+", default=[0.3, 1.0, 3.0])
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    vocab = load_vocabulary()
    mined = mine_bundled(vocab)
    paper = [Entity(n, n, "room" if vocab.get(n).is_room else "object") for n in PAPER]
    apartment = [Entity(*a) for a in APARTMENT]  # type: ignore[arg-type]
    schedules = (BPConfig(), BPConfig(schedule="sequential", damping=0.0))
    for beta, pi0 in itertools.product(args.beta, args.pi0):
        kb = knowledge_base(mined, vocab,
                            KnowledgeConfig(relations_per_object=beta, outside_room_share=pi0))
        runs = [(infer_relation_marginals(paper, kb, s), infer_relation_marginals(apartment, kb, s))
                for s in schedules]
        dis = [float(np.abs(runs[0][k].beliefs - runs[1][k].beliefs).max()) for k in (0, 1)]
        res = [checks(*r) for r in runs]
        passed = [sum(ok for _x, ok in r.values()) for r in res]
        detail = " ".join(f"{k}={res[0][k][0]:.2f}/{res[1][k][0]:.2f}" for k in res[0])
        print(f"beta={beta:g} pi0={pi0:g}: passed {passed[0]}/12 (parallel) {passed[1]}/12 "
              f"(sequential), schedule disagreement paper {dis[0]:.2f} apartment {dis[1]:.2f} | {detail}")


if __name__ == "__main__":
    main()
