"""CompiledFactorGraph constructors, validation, pgmpy bridge; exact references agree."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from slim_fg.errors import FactorGraphError
from slim_fg.relation_graph.compiled import CompiledFactorGraph
from slim_fg.relation_graph.exact import (
    brute_force_marginals,
    exact_marginals,
    gtsam_marginals,
    pgmpy_marginals,
)
from slim_fg.relation_graph.loopy_bp import run_loopy_bp

DATA = Path(__file__).parent / "data" / "bp"


def slim_groups(n: int, seed: int = 0) -> tuple[list[str], list[tuple[np.ndarray, np.ndarray]]]:
    """The bench family built directly as stacked groups (unaries, then one shared 6x6x6 table)."""
    rng = np.random.default_rng([seed, n])
    pairs = list(itertools.combinations(range(n), 2))
    index = {p: i for i, p in enumerate(pairs)}
    unary = rng.dirichlet(np.ones(6), size=len(pairs)) + 1e-3
    unary /= unary.sum(1, keepdims=True)
    triples = np.array(
        [[index[(i, j)], index[(i, k)], index[(j, k)]]
         for i, j, k in itertools.combinations(range(n), 3)]
    )
    table = np.asarray(json.loads((DATA / "consistency_table.json").read_text())["table"], float)
    table = np.where(table > 0, 1.0, 1e-6)
    names = [f"R_{i}_{j}" for i, j in pairs]
    return names, [(np.arange(len(pairs))[:, None], unary), (triples, table)]


def test_from_groups_matches_file_and_reference() -> None:
    names, groups = slim_groups(8)
    g = CompiledFactorGraph.from_groups(names, [6] * len(names), groups)
    assert g.n_variables == 28 and g.n_factors == 28 + 56 and g.n_edges == 28 + 3 * 56
    tri = [gr for gr in g.groups if gr.arity == 3]
    assert len(tri) == 1 and tri[0].tables.shape == (1, 6, 6, 6) and tri[0].shared
    ref = json.loads((DATA / "libdai_reference.json").read_text())["8"]["BP_PARALL_damp0.5"]
    res = run_loopy_bp(g)
    assert res.iterations == ref["iterations"]
    np.testing.assert_allclose(res.stacked(), np.array(ref["marginals"]), atol=1e-6)


def test_from_arrays_dedupes_identical_tables_and_keeps_order() -> None:
    names, groups = slim_groups(5)
    (u_sc, u_tab), (t_sc, t_tab) = groups
    scopes = [list(s) for s in u_sc] + [list(s) for s in t_sc]
    tables = list(u_tab) + [t_tab.copy() for _ in range(len(t_sc))]
    # interleave: put a triplet first to check global order is kept
    scopes = scopes[-1:] + scopes[:-1]
    tables = tables[-1:] + tables[:-1]
    g = CompiledFactorGraph.from_arrays(names, [6] * 10, scopes, tables)
    assert sorted(gr.tables.shape[0] for gr in g.groups) == [1, 10]
    facs = g.factors()
    assert facs[0][0] == tuple(scopes[0]) and np.array_equal(facs[0][1], tables[0])
    assert facs[5][0] == tuple(scopes[5]) and np.array_equal(facs[5][1], tables[5])
    ref = CompiledFactorGraph.from_groups(names, [6] * 10, groups)
    np.testing.assert_allclose(run_loopy_bp(g).stacked(), run_loopy_bp(ref).stacked(), atol=1e-12)


def test_few_distinct_tables_split_into_shared_groups() -> None:
    rng = np.random.default_rng(3)
    t1, t2 = rng.random((2, 2, 2)), rng.random((2, 2, 2))
    scopes = np.array([[0, 1, 2], [1, 2, 3], [0, 2, 3], [0, 1, 3]] * 3)
    tables = np.stack([t1 if i % 3 else t2 for i in range(12)])
    g = CompiledFactorGraph.from_groups(list("abcd"), [2] * 4, [(scopes, tables)])
    assert sorted(gr.n_factors for gr in g.groups) == [4, 8]
    assert all(gr.tables.shape[0] == 1 for gr in g.groups)


def test_pgmpy_bridge_round_trip_and_exact_agree() -> None:
    rng = np.random.default_rng(1)
    cards = [2, 3, 2, 4]
    scopes = [[0, 1], [1, 2, 3], [3, 0], [2]]
    tables = [rng.random([cards[v] for v in s]) + 0.1 for s in scopes]
    g = CompiledFactorGraph.from_arrays(list("abcd"), cards, scopes, tables)
    model = g.to_pgmpy()
    back = CompiledFactorGraph.from_pgmpy(model)
    assert back.variable_names == g.variable_names
    np.testing.assert_array_equal(back.cardinalities, cards)
    for (s1, t1), (s2, t2) in zip(g.factors(), back.factors()):
        assert s1 == s2
        np.testing.assert_array_equal(t1, t2)
    bf = brute_force_marginals(g)
    for a, b, c in zip(bf, pgmpy_marginals(g), gtsam_marginals(g)):
        np.testing.assert_allclose(a, b, atol=1e-12)
        np.testing.assert_allclose(a, c, atol=1e-12)
    assert all(np.allclose(a, b) for a, b in zip(exact_marginals(g), bf))


def test_from_pgmpy_rejects_bad_models() -> None:
    from pgmpy.factors.discrete import DiscreteFactor
    from pgmpy.models import FactorGraph

    fg = FactorGraph()
    fg.add_nodes_from(["a", "b"])
    f1 = DiscreteFactor(["a", "b"], [2, 2], np.ones(4))
    f2 = DiscreteFactor(["a"], [3], np.ones(3))
    fg.add_factors(f1, f2)
    fg.add_edges_from([("a", f1), ("b", f1), ("a", f2)])
    with pytest.raises(FactorGraphError, match=r"variable 'a' has cardinality 2 .* but 3"):
        CompiledFactorGraph.from_pgmpy(fg)
    fg2 = FactorGraph()
    fg2.add_nodes_from(["a", "b"])
    f3 = DiscreteFactor(["a", "b"], [2, 2], np.ones(4))
    fg2.add_factors(f3)
    fg2.add_edges_from([("a", f3)])
    with pytest.raises(FactorGraphError, match=r"factor 0 over \['a', 'b'\].*without edge \['b'\]"):
        CompiledFactorGraph.from_pgmpy(fg2)


@pytest.mark.parametrize(
    ("groups", "match"),
    [
        ([(np.array([[0, 5]]), np.ones((2, 2)))], "out of range"),
        ([(np.array([[0, 0]]), np.ones((2, 2)))], "repeats a variable"),
        ([(np.array([[0, 1]]), np.ones((2, 3)))], "shape"),
        ([(np.array([[0, 1]]), -np.ones((2, 2)))], "negative"),
        ([(np.array([[0, 1]]), np.full((2, 2), np.nan))], r"a NaN entry \(nan\)"),
        ([(np.array([[0, 1]]), np.array([[0.7, np.inf], [1, 1]]))], r"an infinite entry \(inf\)"),
        ([(np.array([[0, 1]]), np.zeros((2, 2)))], "zero everywhere"),
        ([(np.array([[0, 2]]), np.ones((2, 2)))], "cardinalities"),
    ],
)
def test_from_groups_validation(groups: list, match: str) -> None:
    with pytest.raises(FactorGraphError, match=match):
        CompiledFactorGraph.from_groups(["a", "b", "c"], [2, 2, 3], groups)


def test_name_and_cardinality_validation() -> None:
    with pytest.raises(FactorGraphError, match="used twice"):
        CompiledFactorGraph.from_groups(["a", "a"], [2, 2], [])
    with pytest.raises(FactorGraphError, match="cardinality 0"):
        CompiledFactorGraph.from_groups(["a", "b"], [2, 0], [])
    with pytest.raises(FactorGraphError, match="factor 1: scope"):
        CompiledFactorGraph.from_arrays(["a", "b"], [2, 2], [[0], [0, 1]],
                                        [np.ones(2), np.ones(2)])
