"""build_relation_graph reproduces the libDAI reference graphs (layout, tables, marginals)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from slim_fg.relation_graph.build import Entity, build_relation_graph
from slim_fg.relation_graph.fileio import read_factor_graph
from slim_fg.relation_graph.loopy_bp import PARITY_CONFIG, run_loopy_bp
from slim_fg.relation_graph.marginals import marginals_from_bp

DATA = Path(__file__).parent / "data" / "relations"


class FilePrior:
    """Prior that returns the reference file's unary factor of pair (o_i, o_j)."""

    name = "bench-file"

    def __init__(self, unary: np.ndarray, n: int) -> None:
        self.unary = unary
        self.n = n

    def distribution(self, subject_class: str, object_class: str) -> np.ndarray:
        i, j = int(subject_class[1:]), int(object_class[1:])
        if i > j:
            raise KeyError("the bench graph only has i < j pairs")
        return self.unary[i * (2 * self.n - i - 1) // 2 + (j - i - 1)]


@pytest.mark.parametrize("n", [8, 13])
def test_rebuilt_graph_equals_reference_file_and_libdai(n: int) -> None:
    ref_graph = read_factor_graph(DATA / f"slim_N{n}.fg.gz")
    p = n * (n - 1) // 2
    unary = np.stack([ref_graph.factor(v)[1] for v in range(p)])
    assert [ref_graph.factor(v)[0] for v in range(p)] == [(v,) for v in range(p)]
    ents = [Entity(f"o{i}", f"o{i}") for i in range(n)]
    g = build_relation_graph(ents, FilePrior(unary, n))

    # same factors in the same order, same scopes, same tables
    assert g.compiled.n_factors == ref_graph.n_factors
    ours, theirs = g.compiled.factors(), ref_graph.factors()
    for (s1, t1), (s2, t2) in zip(ours, theirs):
        assert s1 == s2
        np.testing.assert_allclose(t1, t2 / t2.sum() if len(s1) == 1 else t2, rtol=1e-12)

    ref = json.loads((DATA / "libdai_parallel_damped.json").read_text())[str(n)]
    assert ref["var_names"] == list(g.variable_names)
    result = run_loopy_bp(g.compiled, PARITY_CONFIG)
    assert result.converged and ref["converged"]
    m = marginals_from_bp(g, result)
    np.testing.assert_allclose(m.beliefs, np.asarray(ref["marginals"]), atol=1e-6, rtol=0)
    assert m.belief("o0", "o1").tolist() == pytest.approx(ref["marginals"][0], abs=1e-6)
