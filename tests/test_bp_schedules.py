"""Sequential BP schedules (compiled sweeps): libDAI's SEQFIX step for step, the fixed point of
each schedule against libDAI's stored runs, the compiled kernel against the numpy loop, auto."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from slim_fg.cli.main import main
from slim_fg.errors import ConvergenceWarning
from slim_fg.relation_graph import loopy_bp
from slim_fg.relation_graph.compiled import CompiledFactorGraph
from slim_fg.relation_graph.fileio import read_fg
from slim_fg.relation_graph.loopy_bp import BPConfig, run_loopy_bp

DATA = Path(__file__).parent / "data" / "bp"
SIZES = [5, 6, 7, 8, 13, 20, 30]
SEQ = BPConfig(schedule="sequential", damping=0.0)  # tol 1e-9, as libDAI's runs


@pytest.fixture(scope="module")
def reference() -> dict:
    return json.loads((DATA / "libdai_reference.json").read_text())


def _graph(n: int) -> CompiledFactorGraph:
    plain = DATA / f"slim_N{n}.fg"
    return read_fg(plain if plain.exists() else DATA / f"slim_N{n}.fg.gz")


def _gap(res: loopy_bp.BPResult, ref: dict) -> float:
    return float(np.abs(res.stacked() - np.array(ref["marginals"])).max())


@pytest.mark.parametrize("n", SIZES)
def test_seqfix_is_libdai_seqfix(reference: dict, n: int) -> None:
    """File-order sweeps are libDAI's BP[updates=SEQFIX]: same sweep count, same fixed point."""
    ref = reference[str(n)]["BP_SEQFIX"]
    res = run_loopy_bp(_graph(n), BPConfig(schedule="seqfix", damping=0.0))
    assert res.converged and res.schedule == "seqfix"
    assert res.iterations == ref["iterations"]
    assert _gap(res, ref) < 1e-6
    assert res.log_z == pytest.approx(ref["logZ"], abs=1e-6)
    assert res.n_colours == _graph(n).n_factors  # one factor at a time


#: Which libDAI run the colour-order ``sequential`` schedule agrees with (docs/bp_engine.md);
#: None: none of them (N >= 20: the fixed point reached when the unaries act first).
SEQUENTIAL_POINT = {5: "BP_PARALL_damp0.5", 6: "BP_PARALL_damp0.5", 7: "BP_SEQFIX",
                    8: "BP_PARALL_damp0.5", 13: "BP_PARALL_damp0.5", 20: None, 30: None}
SEQUENTIAL_SWEEPS = {5: 24, 6: 25, 7: 78, 8: 39, 13: 122, 20: 24, 30: 12}


@pytest.mark.parametrize("n", SIZES)
def test_sequential_fixed_point(reference: dict, n: int) -> None:
    res = run_loopy_bp(_graph(n), SEQ)
    assert res.converged and res.iterations == SEQUENTIAL_SWEEPS[n]
    point = SEQUENTIAL_POINT[n]
    runs = {k: v for k, v in reference[str(n)].items() if k.startswith("BP_")}
    if point is None:
        assert min(_gap(res, r) for r in runs.values()) > 0.5
    else:
        assert _gap(res, runs[point]) < 1e-6
        assert res.log_z == pytest.approx(runs[point]["logZ"], abs=1e-6)
    # the damped parallel schedule reaches libDAI's reference everywhere (test_bp_engine)


def _mixed_graph(rng: np.random.Generator) -> CompiledFactorGraph:
    """Loopy, mixed cardinalities 2-4, arities 1-4, shared and per-factor tables, some zeros."""
    cards = [2, 3, 4, 3, 2, 4, 3]
    scopes = [[0, 1], [1, 2], [2, 3, 4], [4, 5, 6, 0], [6, 1], [3, 5], [0], [2], [5], [2, 0, 6]]
    tables = []
    for sc in scopes:
        t = rng.gamma(1.5, size=[cards[v] for v in sc])
        if len(sc) == 3:
            t = t * (rng.random(t.shape) > 0.2)
            t.reshape(-1)[0] += 0.5
        tables.append(t)
    return CompiledFactorGraph.from_arrays([f"x{i}" for i in range(7)], cards, scopes, tables)


@pytest.mark.parametrize("damping", [0.0, 0.4])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_sweeps_equal_numpy_sweeps(seed: int, damping: float) -> None:
    """The kernel and the numpy class-by-class loop (log domain) are one schedule."""
    graph = _mixed_graph(np.random.default_rng(seed))
    cfg = BPConfig(schedule="sequential", damping=damping, tol=1e-12, max_iter=500)
    compiled = run_loopy_bp(graph, cfg)
    numpy_loop = run_loopy_bp(graph, BPConfig(schedule="sequential", damping=damping,
                                              tol=1e-12, max_iter=500, log_domain=True))
    assert compiled.converged and compiled.iterations == numpy_loop.iterations
    assert compiled.n_colours == numpy_loop.n_colours
    for a, b in zip(compiled.marginals, numpy_loop.marginals):
        np.testing.assert_allclose(a, b, atol=1e-10)
    assert compiled.log_z == pytest.approx(numpy_loop.log_z, abs=1e-9)
    np.testing.assert_allclose(compiled.change_history[:5], numpy_loop.change_history[:5],
                               rtol=1e-6)


def test_compiled_log_z_equals_numpy_log_z() -> None:
    """Same messages, two Bethe log Z implementations."""
    from slim_fg.relation_graph import bp_sequential

    graph = _mixed_graph(np.random.default_rng(7))
    plan = bp_sequential.sweep_plan(graph, "colour")
    _b, _it, _c, _h, msg = bp_sequential.run_plan(plan, 0.0, 1e-10, 300)
    eng = loopy_bp._Engine(graph, BPConfig())
    assert bp_sequential.plan_log_z(plan, msg) == pytest.approx(
        loopy_bp._bethe_log_z(eng, msg), abs=1e-10)


def test_auto_picks_sequential_and_falls_back() -> None:
    graph = _graph(8)
    auto = run_loopy_bp(graph, BPConfig(schedule="auto"))
    seq = run_loopy_bp(graph, SEQ)
    assert auto.schedule == "auto: sequential" and auto.config.schedule == "auto"
    np.testing.assert_array_equal(auto.stacked(), seq.stacked())
    # too few sweeps: auto runs damped parallel instead (which does not converge in 3 either)
    with pytest.warns(ConvergenceWarning, match="auto"):
        short = run_loopy_bp(graph, BPConfig(schedule="auto", max_iter=3))
    assert short.schedule == "auto: parallel" and not short.converged
    assert short.config.schedule == "parallel" and short.config.damping == 0.5


def test_seqfix_has_no_log_domain() -> None:
    with pytest.raises(ValueError, match="seqfix"):
        BPConfig(schedule="seqfix", log_domain=True)


def test_cli_auto_says_what_it_picked(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m.json"
    assert main(["fg", "solve", str(DATA / "slim_N8.fg.gz"), "--schedule", "auto",
                 "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "(auto: sequential, 39 iterations, converged, " in said
    res = json.loads(out.read_text())
    assert res["schedule"] == "auto" and res["schedule_used"] == "auto: sequential"
    assert res["damping"] == 0.0 and res["iterations"] == 39


@pytest.mark.parametrize("schedule", ["parallel", "sequential", "seqfix", "auto"])
def test_degenerate_graphs_every_schedule(schedule: str) -> None:
    """No factors, unary factors only, a variable in no factor, a 1-state variable."""
    cfg = BPConfig(schedule=schedule, damping=0.5 if schedule == "parallel" else 0.0)  # type: ignore[arg-type]
    empty = run_loopy_bp(CompiledFactorGraph.from_arrays(["a"], [2], [], []), cfg)
    np.testing.assert_allclose(empty.marginals[0], [0.5, 0.5])
    assert empty.log_z == pytest.approx(np.log(2))
    g = CompiledFactorGraph.from_arrays(
        ["a", "b", "c", "d"], [2, 3, 3, 1], [[0], [1], [1], [3, 1]],
        [np.array([1.0, 3.0]), np.ones(3), np.array([1.0, 0, 1]), np.array([[1.0, 2.0, 3.0]])])
    res = run_loopy_bp(g, cfg)
    assert res.converged
    np.testing.assert_allclose(res.marginals[0], [0.25, 0.75], atol=1e-9)
    np.testing.assert_allclose(res.marginals[1], [0.25, 0.0, 0.75], atol=1e-9)
    np.testing.assert_allclose(res.marginals[2], [1 / 3] * 3, atol=1e-12)  # in no factor
    np.testing.assert_allclose(res.marginals[3], [1.0])
    # a tree: Bethe log Z is exact: 4 (a) * 4 (b with d) * 3 (c, free)
    assert res.log_z == pytest.approx(np.log(4 * 4 * 3), abs=1e-9)
