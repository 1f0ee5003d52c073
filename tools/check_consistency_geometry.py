"""Check F_LC against box geometry with many samples (the numbers in docs/relations.md, section 3).

Draws ``--samples`` physical three-box configurations per seed, records the relation triples the
predicates give, and compares them with the rule table (T1..T7) and the documented exceptions.
Exit status 1 if a rule-consistent triple is never realised or a realised triple is neither
consistent nor a documented exception.

Usage: ``python tools/check_consistency_geometry.py [--samples 3000000] [--seeds 10 11]``
"""

from __future__ import annotations

import argparse
import sys

import numpy as np


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=3_000_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[10, 11])
    parser.add_argument("--chunk", type=int, default=500_000)
    args = parser.parse_args(argv)

    from slim_fg.relation_graph.consistency_factor import (
        GEOMETRIC_EXCEPTIONS,
        consistency_mask,
        describe_triple,
        permute_triples,
        realised_triples,
        sample_physical_triples,
    )

    rules = consistency_mask()
    exc = np.zeros_like(rules)
    for triple, _rule, _why in GEOMETRIC_EXCEPTIONS:
        exc[triple] = True
    exc = permute_triples(exc)
    status = 0
    for seed in args.seeds:
        rng = np.random.default_rng(seed)
        counts = np.zeros((6, 6, 6), dtype=np.int64)
        kept = 0
        left = args.samples
        while left > 0:
            n = min(left, args.chunk)
            centers, sizes = sample_physical_triples(n, rng=rng)
            counts += realised_triples(centers, sizes)
            kept += centers.shape[0]
            left -= n
        real = counts > 0
        missing = [describe_triple(t) for t in np.argwhere(rules & ~real)]
        extra = [describe_triple(t) for t in np.argwhere(real & ~rules & ~exc)]
        print(f"seed {seed}: {kept} physical configurations kept of {args.samples}; realised "
              f"{int(real.sum())} triples = {int((real & rules).sum())} consistent + "
              f"{int((real & exc).sum())} documented exceptions; min count on consistent "
              f"{int(counts[rules].min())}, on exceptions {int(counts[exc].min())}")
        if missing or extra:
            status = 1
            print(f"  never realised: {missing}\n  undocumented: {extra}")
    return status


if __name__ == "__main__":
    sys.exit(main())
