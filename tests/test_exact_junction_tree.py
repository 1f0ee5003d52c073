"""Exact inference by the junction tree: libDAI's test graphs and published outputs, brute force."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from slim_fg.cli.main import main
from slim_fg.errors import InconsistentEvidenceError, SizeLimitError
from slim_fg.relation_graph.compiled import CompiledFactorGraph
from slim_fg.relation_graph.exact import (
    brute_force_marginals,
    check_exact_size,
    exact_marginals,
    pgmpy_marginals,
)
from slim_fg.relation_graph.fileio import read_factor_graph
from slim_fg.relation_graph.junction_tree import elimination_order, junction_tree

DATA = Path(__file__).parent / "data"
LIBDAI = DATA / "libdai"


def _libdai_out(path: Path) -> dict[str, dict[str, list[float]]]:
    """Marginals per method block of a libDAI ``testdai`` output file: {method: {label: p}}."""
    blocks: dict[str, dict[str, list[float]]] = {}
    current: dict[str, list[float]] = {}
    for line in path.read_text().splitlines():
        m = re.match(r"# \(\{x(\d+)\}, \((.*)\)\)$", line)
        if m:
            current[m.group(1)] = [float(x) for x in m.group(2).split(",")]
        elif line and not line.startswith("#"):
            current = blocks.setdefault(line.split()[0], {})
    return blocks


def _log_z_brute(graph: CompiledFactorGraph) -> float:
    """log Z by the full joint table (tiny graphs only)."""
    n = graph.n_variables
    joint = np.ones([int(c) for c in graph.cardinalities])
    for scope, table in graph.factors():
        perm = np.argsort(scope)
        shape = [1] * n
        for k in perm:
            shape[scope[k]] = table.shape[k]
        joint = joint * np.transpose(table, perm).reshape(shape)
    return math.log(joint.sum())


def test_testfast_equals_libdai_published_exact_and_jtree_marginals() -> None:
    graph = read_factor_graph(LIBDAI / "testfast.fg")
    published = _libdai_out(LIBDAI / "testfast.out")
    got = dict(zip(graph.variable_names, exact_marginals(graph)))
    assert len(got) == 16
    for method in ("EXACT", "JTREE_HUGIN"):
        ref = published[method]
        assert sorted(ref) == sorted(got)
        for label, p in ref.items():  # printed to 4 significant digits
            np.testing.assert_allclose(got[label], p, atol=5.1e-5, err_msg=f"{method} x{label}")
    # and BP's printed marginals differ from them (the file tells the methods apart)
    assert max(abs(got[k][0] - v[0]) for k, v in published["BP_SEQFIX"].items()) > 0.09


def test_testfast_brute_force_marginals_and_log_z() -> None:
    graph = read_factor_graph(LIBDAI / "testfast.fg")  # 16 binary variables: 65 536 states
    res = junction_tree(graph)
    for a, b in zip(res.marginals, brute_force_marginals(graph)):
        np.testing.assert_allclose(a, b, atol=1e-13)
    assert res.log_partition == pytest.approx(_log_z_brute(graph), abs=1e-11)


def test_alarm_network_solves_exactly_and_equals_pgmpy() -> None:
    graph = read_factor_graph(LIBDAI / "alarm.fg")  # 37 variables, 1.7e16 joint states
    order = check_exact_size(graph)
    assert order.max_clique_states <= 1e4
    res = junction_tree(graph)
    for a, b in zip(res.marginals, pgmpy_marginals(graph)):
        np.testing.assert_allclose(a, b, atol=1e-12)
    # a Bayesian network's CPTs multiply to a distribution: Z = 1 but for the file's 0.333 rows
    assert -1e-3 < res.log_partition <= 0.0


def test_alarm_cli_exact(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "alarm.json"
    assert main(["fg", "solve", str(LIBDAI / "alarm.fg"), "--method", "exact",
                 "--out", str(out)]) == 0
    got = json.loads(out.read_text())["marginals"]
    graph = read_factor_graph(LIBDAI / "alarm.fg")
    for name, ref in zip(graph.variable_names, pgmpy_marginals(graph)):
        np.testing.assert_allclose(got[name], ref, atol=1e-12)
    assert "exact" in capsys.readouterr().out


def test_slim_n5_equals_libdai_jtree_marginals_and_log_z() -> None:
    graph = read_factor_graph(DATA / "bp" / "slim_N5.fg")
    ref = json.loads((DATA / "bp" / "libdai_reference.json").read_text())["5"]["JTREE"]
    res = junction_tree(graph)
    np.testing.assert_allclose(np.array(res.marginals), np.array(ref["marginals"]), atol=1e-10)
    assert res.log_partition == pytest.approx(ref["logZ"], abs=1e-9)


@pytest.mark.parametrize("seed", range(12))
def test_random_graphs_equal_brute_force(seed: int) -> None:
    """Random scopes of arity 1-4 (higher-order factors), cardinalities 1-4, zeros in tables,
    several components and unconnected variables."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 9))
    cards = [int(c) for c in rng.integers(1, 5, size=n)]
    scopes: list[list[int]] = []
    for _ in range(int(rng.integers(1, 2 * n + 2))):
        k = int(rng.integers(1, min(n, 4) + 1))
        scopes.append([int(v) for v in rng.choice(n, size=k, replace=False)])
    tables = []
    for s in scopes:
        t = np.asarray(rng.random([cards[v] for v in s]) * 10.0 ** rng.integers(-30, 30))
        t[rng.random(t.shape) < 0.15] = 0.0
        t.flat[0] = max(float(t.flat[0]), 1e-300)  # keep Z > 0: state 0 of every factor positive
        tables.append(t)
    graph = CompiledFactorGraph.from_arrays([f"v{i}" for i in range(n)], cards, scopes, tables)
    res = junction_tree(graph)
    bf = brute_force_marginals(graph)
    for a, b in zip(res.marginals, bf):
        np.testing.assert_allclose(a, b, atol=1e-12)
    expected = sum(math.log(float(np.max(t))) for t in tables) + _log_z_brute(
        CompiledFactorGraph.from_arrays([f"v{i}" for i in range(n)], cards, scopes,
                                        [t / np.max(t) for t in tables]))
    assert res.log_partition == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_zero_partition_function_is_an_error_naming_the_factors() -> None:
    # a != b, b != c, a != c over binary variables: no joint state satisfies all three
    neq = 1.0 - np.eye(2)
    graph = CompiledFactorGraph.from_arrays(["a", "b", "c"], [2, 2, 2], [[0, 1], [1, 2], [0, 2]],
                                            [neq, neq, neq])
    assert junction_tree(graph).log_partition == -math.inf
    with pytest.raises(InconsistentEvidenceError, match="partition function 0"):
        exact_marginals(graph)


def test_limit_is_the_largest_clique_not_the_joint() -> None:
    graph = read_factor_graph(LIBDAI / "testfast.fg")
    largest = check_exact_size(graph).max_clique_states
    assert 100 < largest < 2**16  # the joint has 2**16 states
    with pytest.raises(SizeLimitError, match=r"clique table of .* above the limit of 100 "):
        exact_marginals(graph, max_states=100)
    assert len(exact_marginals(graph, max_states=largest)) == 16


def test_chain_has_width_one_and_larger_slim_graphs_are_refused_at_once() -> None:
    n = 40  # a chain of 40 ternary variables: 1.2e19 joint states, cliques of 9
    graph = CompiledFactorGraph.from_arrays(
        [str(i) for i in range(n)], [3] * n, [[i, i + 1] for i in range(n - 1)],
        [np.full((3, 3), 0.5) + np.eye(3)] * (n - 1))
    eo = elimination_order(graph)
    assert eo.treewidth == 1 and eo.max_clique_states == 9
    assert len(exact_marginals(graph)) == n
    big = read_factor_graph(DATA / "bp" / "slim_N8.fg.gz")
    with pytest.raises(SizeLimitError, match="--method bp"):
        check_exact_size(big)


def test_loopy_bp_on_testfast_equals_libdai_printed_bp() -> None:
    """The fixture also pins BP: libDAI's printed BP_SEQFIX marginals (every libDAI BP schedule
    prints the same ones on this graph), to the printed 4 digits."""
    from slim_fg.relation_graph.loopy_bp import run_loopy_bp

    graph = read_factor_graph(LIBDAI / "testfast.fg")
    bp = run_loopy_bp(graph)
    assert bp.converged
    got = dict(zip(graph.variable_names, bp.marginals))
    for label, p in _libdai_out(LIBDAI / "testfast.out")["BP_SEQFIX"].items():
        np.testing.assert_allclose(got[label], p, atol=5.1e-5, err_msg=f"x{label}")
