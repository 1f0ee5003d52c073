"""Loopy BP engine: exact on trees, libDAI parity on SLiM graphs, convergence, warnings."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from slim_fg.errors import ConvergenceWarning, FactorGraphError
from slim_fg.relation_graph.compiled import CompiledFactorGraph
from slim_fg.relation_graph.exact import brute_force_marginals, pgmpy_marginals
from slim_fg.relation_graph.fileio import read_fg
from slim_fg.relation_graph.loopy_bp import PARITY_CONFIG, BPConfig, run_loopy_bp

DATA = Path(__file__).parent / "data" / "bp"


@pytest.fixture(scope="module")
def reference() -> dict:
    return json.loads((DATA / "libdai_reference.json").read_text())


def _graph_path(n: int) -> Path:
    plain = DATA / f"slim_N{n}.fg"
    return plain if plain.exists() else DATA / f"slim_N{n}.fg.gz"


def random_tree_graph(
    rng: np.random.Generator, n_vars: int, cards: list[int], zeros: bool = False
) -> CompiledFactorGraph:
    """A factor tree: factors of arity 2 to 4 attach new variables to one existing variable.

    Each new factor shares exactly one variable with the variables already placed, so the
    factor graph is a tree; unary factors are added on random variables.
    """
    placed = [0]
    scopes: list[list[int]] = []
    nxt = 1
    while nxt < n_vars:
        arity = min(int(rng.integers(2, 5)), n_vars - nxt + 1)
        anchor = int(rng.choice(placed))
        new = list(range(nxt, nxt + arity - 1))
        nxt += arity - 1
        scope = [anchor, *new]
        rng.shuffle(scope)
        scopes.append(scope)
        placed.extend(new)
    for v in rng.choice(n_vars, size=max(1, n_vars // 2), replace=False):
        scopes.append([int(v)])
    tables = []
    for sc in scopes:
        t = rng.gamma(1.0, size=[cards[v] for v in sc])
        if zeros and len(sc) > 1:
            t = t * (rng.random(t.shape) > 0.3)
            t.reshape(-1)[0] += 0.5  # never all zero
        tables.append(t)
    return CompiledFactorGraph.from_arrays([f"x{i}" for i in range(n_vars)], cards, scopes, tables)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize(
    "config",
    [
        BPConfig(schedule="parallel", damping=0.0, tol=1e-12),
        PARITY_CONFIG,
        BPConfig(schedule="sequential", damping=0.0, tol=1e-12),
        BPConfig(schedule="parallel", damping=0.3, tol=1e-12, log_domain=True),
        BPConfig(schedule="sequential", damping=0.0, tol=1e-12, log_domain=True),
    ],
    ids=["parallel", "parity", "sequential", "parallel-log", "sequential-log"],
)
def test_bp_is_exact_on_trees(seed: int, config: BPConfig) -> None:
    rng = np.random.default_rng(seed)
    n_vars = 7
    mixed = [int(c) for c in rng.integers(2, 5, size=n_vars)]
    for cards in (mixed, [3] * n_vars):  # generic path and uniform-cardinality fast path
        graph = random_tree_graph(rng, n_vars, cards, zeros=seed % 2 == 1)
        res = run_loopy_bp(graph, config)
        exact = brute_force_marginals(graph)
        assert res.converged
        for got, want in zip(res.marginals, exact):
            np.testing.assert_allclose(got, want, atol=1e-8)
        assert res.log_z == pytest.approx(_brute_force_log_z(graph), abs=1e-7)  # Bethe is exact


def _brute_force_log_z(graph: CompiledFactorGraph) -> float:
    """log of the sum over all joint states of the product of the factor tables."""
    cards = [int(c) for c in graph.cardinalities]
    log_joint = np.zeros(cards)
    for g in graph.groups:
        for f in range(g.n_factors):
            scope = [int(v) for v in g.scopes[f]]
            table = np.asarray(g.table(f), dtype=np.float64)
            order = np.argsort(scope)
            table = np.transpose(table, order)
            shape = [cards[v] if v in scope else 1 for v in range(len(cards))]
            with np.errstate(divide="ignore"):
                log_joint = log_joint + np.log(table).reshape(shape)
    top = log_joint.max()
    return float(np.log(np.exp(log_joint - top).sum()) + top)


def test_tree_single_variable_and_unary_only() -> None:
    g = CompiledFactorGraph.from_arrays(["a", "b"], [2, 3], [[0], [1], [1]],
                                        [np.array([1.0, 3.0]), np.ones(3), np.array([1.0, 0, 1])])
    res = run_loopy_bp(g)
    np.testing.assert_allclose(res.marginals[0], [0.25, 0.75], atol=1e-8)
    np.testing.assert_allclose(res.marginals[1], [0.5, 0.0, 0.5], atol=1e-8)


def test_n5_bp_against_exact(reference: dict) -> None:
    """BP is not exact on the loopy SLiM graph: documented gap 0.098 (bench README)."""
    graph = read_fg(_graph_path(5))
    res = run_loopy_bp(graph)
    exact = np.array(reference["5"]["JTREE"]["marginals"])
    gap = float(np.abs(res.stacked() - exact).max())
    assert 0.09 < gap < 0.1
    # Bethe log Z -5.43 against the exact -5.12 (libDAI's JTREE), as the bench README says
    assert res.log_z == pytest.approx(reference["5"]["BP_PARALL_damp0.5"]["logZ"], abs=1e-6)
    assert res.log_z - reference["5"]["JTREE"]["logZ"] == pytest.approx(-0.315, abs=1e-3)
    # our exact reference agrees with libDAI's junction tree
    np.testing.assert_allclose(np.array(pgmpy_marginals(graph)), exact, atol=1e-10)


def test_log_z_can_be_skipped_without_changing_the_marginals() -> None:
    graph = read_fg(_graph_path(13))
    full = run_loopy_bp(graph, PARITY_CONFIG)
    quick = run_loopy_bp(graph, PARITY_CONFIG, log_z=False)
    assert np.isfinite(full.log_z) and np.isnan(quick.log_z)
    assert quick.iterations == full.iterations
    np.testing.assert_array_equal(quick.stacked(), full.stacked())


@pytest.mark.parametrize("n", [5, 6, 7, 8, 13, 20, 30])
def test_parity_with_libdai_damped_parallel(reference: dict, n: int) -> None:
    ref = reference[str(n)]["BP_PARALL_damp0.5"]
    graph = read_fg(_graph_path(n))
    res = run_loopy_bp(graph, PARITY_CONFIG)
    assert res.converged and ref["converged"]
    assert res.iterations == ref["iterations"]  # same start, damping and stopping rule
    np.testing.assert_allclose(res.stacked(), np.array(ref["marginals"]), atol=1e-6, rtol=0)
    assert res.log_z == pytest.approx(ref["logZ"], abs=1e-6)  # libDAI's Bethe logZ
    np.testing.assert_allclose(res.stacked().sum(1), 1.0, atol=1e-12)


def test_parity_log_domain_and_generic_path(reference: dict) -> None:
    ref = np.array(reference["8"]["BP_PARALL_damp0.5"]["marginals"])
    graph = read_fg(_graph_path(8))
    res = run_loopy_bp(graph, BPConfig(schedule="parallel", damping=0.5, log_domain=True))
    assert res.iterations == reference["8"]["BP_PARALL_damp0.5"]["iterations"]
    np.testing.assert_allclose(res.stacked(), ref, atol=1e-6, rtol=0)


@pytest.mark.parametrize("n", [5, 6, 7, 8, 13, 20, 30])
def test_sequential_converges_and_its_fixed_point(reference: dict, n: int) -> None:
    graph = read_fg(_graph_path(n))
    res = run_loopy_bp(graph, BPConfig(schedule="sequential", damping=0.0))
    assert res.converged and res.iterations < 200
    ref = np.array(reference[str(n)]["BP_PARALL_damp0.5"]["marginals"])
    gap = float(np.abs(res.stacked() - ref).max())
    # documented in docs/bp_engine.md: same fixed point as libDAI's reference for N = 5, 6, 8,
    # 13; another one (the one BP reaches when unaries act first, as evidence) for N = 7, 20, 30
    if n in (7, 20, 30):
        assert gap > 0.5
    else:
        assert gap < 1e-6


def test_non_convergence_warns(reference: dict) -> None:
    graph = read_fg(_graph_path(20))
    cfg = BPConfig(schedule="parallel", damping=0.0, max_iter=15)
    with pytest.warns(ConvergenceWarning, match="did not converge in 15 iterations"):
        res = run_loopy_bp(graph, cfg)
    assert not res.converged and res.iterations == 15 and res.max_change > 0.1
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = run_loopy_bp(graph, BPConfig(schedule="parallel", damping=0.0, max_iter=15,
                                           warn=False))
    assert not res.converged


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"schedule": "random"}, "schedule"),
        ({"damping": 1.0}, "damping"),
        ({"damping": -0.1}, "damping"),
        ({"tol": 0.0}, "tol"),
        ({"max_iter": 0}, "max_iter"),
    ],
)
def test_config_validation(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        BPConfig(**kwargs)


def test_run_accepts_pgmpy_model_and_rejects_others() -> None:
    graph = random_tree_graph(np.random.default_rng(4), 5, [2, 3, 2, 3, 2])
    direct = run_loopy_bp(graph)
    via_pgmpy = run_loopy_bp(graph.to_pgmpy())
    assert via_pgmpy.variable_names == direct.variable_names == ("x0", "x1", "x2", "x3", "x4")
    for a, b in zip(direct.marginals, via_pgmpy.marginals):
        np.testing.assert_allclose(a, b, atol=1e-14)
    np.testing.assert_array_equal(direct.marginal("x3"), direct.marginals[3])
    assert set(direct.as_dict()) == set(direct.variable_names)
    with pytest.raises(KeyError, match="no variable 'y'"):
        direct.marginal("y")
    with pytest.raises(FactorGraphError, match="CompiledFactorGraph or a pgmpy FactorGraph"):
        run_loopy_bp(object())


def _loopy_mixed_graph(rng: np.random.Generator, card: int) -> CompiledFactorGraph:
    """Loopy graph with shared arity-2 and arity-4 tables and per-factor arity-3 tables."""
    n = 8
    pair_sc = np.array([[i, (i + 1) % n] for i in range(n)])
    quad_sc = np.array([[0, 2, 4, 6], [1, 3, 5, 7]])
    tri_sc = np.array([[0, 3, 6], [1, 4, 7], [2, 5, 0]])
    return CompiledFactorGraph.from_groups(
        [f"v{i}" for i in range(n)], [card] * n,
        [
            (np.arange(n)[:, None], rng.gamma(2.0, size=(n, card))),
            (pair_sc, rng.gamma(2.0, size=(card, card))),
            (quad_sc, rng.gamma(2.0, size=(card,) * 4)),
            (tri_sc, rng.gamma(2.0, size=(3, card, card, card))),
        ],
    )


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("log_domain", [False, True])
def test_fast_path_equals_general_path(seed: int, log_domain: bool) -> None:
    """The state-major fast path and the general block path are the same algorithm."""
    from slim_fg.relation_graph import loopy_bp

    graph = _loopy_mixed_graph(np.random.default_rng(seed), card=3)
    cfg = BPConfig(schedule="parallel", damping=0.5, tol=1e-11, log_domain=log_domain)
    fast = run_loopy_bp(graph, cfg)
    eng = loopy_bp._Engine(graph, cfg)
    beliefs, iters, _change, _hist, msg = loopy_bp._run_generic(eng, cfg)
    assert fast.converged and fast.iterations == iters
    np.testing.assert_allclose(fast.stacked().reshape(-1), beliefs, atol=1e-10)
    # the two message layouts give one Bethe log Z
    assert fast.log_z == pytest.approx(loopy_bp._bethe_log_z(eng, msg), abs=1e-8)
    seq = run_loopy_bp(graph, BPConfig(schedule="sequential", damping=0.0, tol=1e-11))
    assert seq.converged and seq.n_colours > 2


def test_blas_threads_setting_does_not_change_results() -> None:
    graph = _loopy_mixed_graph(np.random.default_rng(5), card=2)
    a = run_loopy_bp(graph, BPConfig(blas_threads=1))
    b = run_loopy_bp(graph, BPConfig(blas_threads=None))
    np.testing.assert_allclose(a.stacked(), b.stacked(), atol=1e-13)
    with pytest.raises(ValueError, match="blas_threads"):
        BPConfig(blas_threads=0)
