"""libDAI .fg / UAI readers and writers, and the ``slim-fg fg solve`` command."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest

from slim_fg.cli.main import main
from slim_fg.errors import FactorGraphError
from slim_fg.relation_graph.compiled import CompiledFactorGraph
from slim_fg.relation_graph.fileio import (
    read_factor_graph,
    read_fg,
    read_uai,
    write_fg,
    write_uai,
)
from slim_fg.relation_graph.loopy_bp import run_loopy_bp

DATA = Path(__file__).parent / "data" / "bp"


def _same_graph(a: CompiledFactorGraph, b: CompiledFactorGraph) -> None:
    assert a.n_variables == b.n_variables and a.n_factors == b.n_factors
    np.testing.assert_array_equal(a.cardinalities, b.cardinalities)
    for (s1, t1), (s2, t2) in zip(a.factors(), b.factors()):
        assert s1 == s2
        np.testing.assert_allclose(t1, t2, rtol=1e-15, atol=0)


def test_fg_and_uai_agree() -> None:
    fg = read_fg(DATA / "slim_N5.fg")
    uai = read_uai(DATA / "slim_N5.uai")
    assert fg.variable_names == tuple(str(i) for i in range(10))
    assert fg.n_factors == 20 and [g.n_factors for g in fg.groups] == [10, 10]
    _same_graph(fg, uai)
    # the consistency table in the file (first variable fastest) is T[R_ij][R_ik][R_jk]
    table = np.asarray(json.loads((DATA / "consistency_table.json").read_text())["table"], float)
    tri = next(g for g in fg.groups if g.arity == 3)
    np.testing.assert_array_equal(tri.tables[0], np.where(table > 0, 1.0, 1e-6))
    _same_graph(read_fg(DATA / "slim_N8.fg.gz"), read_uai(DATA / "slim_N8.uai.gz"))


@pytest.mark.parametrize("suffix", ["", ".gz"])
def test_round_trip(tmp_path: Path, suffix: str) -> None:
    rng = np.random.default_rng(0)
    cards = [2, 3, 4]
    scopes = [[2, 0], [1], [0, 1, 2]]
    tables = [rng.random([cards[v] for v in s]) for s in scopes]
    tables[0][1, 0] = 0.0  # zero entries survive (.fg lists all entries)
    g = CompiledFactorGraph.from_arrays(["0", "1", "2"], cards, scopes, tables)
    write_fg(tmp_path / f"g.fg{suffix}", g)
    write_uai(tmp_path / f"g.uai{suffix}", g)
    if suffix:
        assert (tmp_path / "g.fg.gz").read_bytes()[:2] == b"\x1f\x8b"
    for back in (read_fg(tmp_path / f"g.fg{suffix}"), read_uai(tmp_path / f"g.uai{suffix}"),
                 read_factor_graph(tmp_path / f"g.uai{suffix}")):
        assert back.variable_names == ("0", "1", "2")
        for (s1, t1), (s2, t2) in zip(g.factors(), back.factors()):
            assert s1 == tuple(s2)
            np.testing.assert_array_equal(t1, t2)  # repr() keeps float64 exactly


def test_gzip_detected_by_content(tmp_path: Path) -> None:
    path = tmp_path / "plain_name.fg"
    path.write_bytes(gzip.compress((DATA / "slim_N5.fg").read_bytes()))
    _same_graph(read_fg(path), read_fg(DATA / "slim_N5.fg"))


def test_fg_sparse_entries_and_labels(tmp_path: Path) -> None:
    path = tmp_path / "s.fg"
    path.write_text("# comment\n2\n\n1\n7\n2\n1\n1 3.0\n\n2\n7 3\n2 2\n2\n0 1.0\n3 2.0\n")
    g = read_fg(path)
    assert g.variable_names == ("3", "7")
    (s0, t0), (s1, t1) = g.factors()
    assert s0 == (1,) and t0.tolist() == [0.0, 3.0]
    # factor over (7, 3): first listed variable (7) changes fastest
    assert s1 == (1, 0) and t1.tolist() == [[1.0, 0.0], [0.0, 2.0]]
    res = run_loopy_bp(g)
    np.testing.assert_allclose(res.marginals[1], [0.0, 1.0], atol=1e-9)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("2\n\n1\n0\n2\n1\n0 1.0\n", r"line 7: unexpected end of file, expected the number of var"),
        ("1\n\n1\n0\n2\n2\n0 1.0\n1 x\n", r"line 8: entries of factor 0: 'x' is not a number"),
        ("1\n\n1\n0\n2\n1\n5 1.0\n", r"line 7: factor 0: entry index outside 0..1"),
        ("2\n\n1\n0\n2\n1\n0 1\n\n1\n0\n3\n1\n0 1\n", r"line 11: factor 1: variable 0 has 3"),
        ("1\n\n1\n0\n2\n1\n0 1\nextra\n", "unexpected text after the 1 factors"),
        ("one\n", "line 1: expected the number of factors"),
    ],
)
def test_malformed_fg(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "bad.fg"
    path.write_text(text)
    with pytest.raises(FactorGraphError, match=f"bad.fg, {match}" if "line" in match else match):
        read_fg(path)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("BAYESIAN\n", "line 1: expected the network type"),
        ("MARKOV\n2\n2 2\n1\n2 0 5\n", "line 5: factor 0: variable 5 out of range"),
        ("MARKOV\n2\n2 2\n1\n2 0 1\n\n3\n1 1 1\n", "line 7: factor 0 over variables .* 3 entries"),
        ("MARKOV\n1\n2\n1\n1 0\n\n2\n1.0\n", "unexpected end of file in the table of factor 0"),
    ],
)
def test_malformed_uai(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "bad.uai"
    path.write_text(text)
    with pytest.raises(FactorGraphError, match=match):
        read_uai(path)


# ------------------------------------------------------------------------------------- CLI
def test_cli_solve_matches_libdai(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m.json"
    assert main(["fg", "solve", str(DATA / "slim_N8.fg.gz"), "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert said.startswith(f"wrote {out}: marginals of 28 variables (parallel, 148 iterations, converged, ")
    res = json.loads(out.read_text())
    assert res["method"] == "bp" and res["schedule"] == "parallel" and res["converged"] is True
    ref = json.loads((DATA / "libdai_reference.json").read_text())["8"]["BP_PARALL_damp0.5"]
    assert res["iterations"] == ref["iterations"] == 148
    assert res["seconds"] > 0
    got = np.array([res["marginals"][str(i)] for i in range(28)])
    np.testing.assert_allclose(got, np.array(ref["marginals"]), atol=1e-6)


def test_cli_solve_sequential_and_exact(tmp_path: Path) -> None:
    out = tmp_path / "s.json"
    assert main(["fg", "solve", str(DATA / "slim_N5.uai"), "--schedule", "sequential",
                 "--out", str(out)]) == 0
    seq = json.loads(out.read_text())
    assert seq["schedule"] == "sequential" and seq["damping"] == 0.0
    assert seq["converged"] and seq["iterations"] == 24
    out2 = tmp_path / "e.json"
    assert main(["fg", "solve", str(DATA / "slim_N5.fg"), "--method", "exact",
                 "--out", str(out2)]) == 0
    ex = json.loads(out2.read_text())
    ref = json.loads((DATA / "libdai_reference.json").read_text())["5"]["JTREE"]["marginals"]
    got = np.array([ex["marginals"][str(i)] for i in range(10)])
    np.testing.assert_allclose(got, np.array(ref), atol=1e-10)


def test_cli_exit_2_on_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.fg"
    bad.write_text("1\n\n1\n0\n2\n1\n0 oops\n")
    out = tmp_path / "m.json"
    assert main(["fg", "solve", str(bad), "--out", str(out)]) == 2
    assert "bad.fg, line 7" in capsys.readouterr().err
    assert not out.exists()
    assert main(["fg", "solve", str(DATA / "slim_N5.fg"), "--damping", "1", "--out",
                 str(out)]) == 2
    assert main(["fg", "solve", str(tmp_path / "missing.fg"), "--out", str(out)]) == 2
    assert not out.exists()


def test_fast_and_line_aware_fg_parsers_agree() -> None:
    """read_fg parses well-formed files from one numeric array and falls back to the
    line-aware parser (which names lines in errors) otherwise; both give the same graph."""
    from slim_fg.relation_graph.fileio import _fast_fg, _slow_fg

    for name in ("slim_N5.fg", "slim_N8.fg.gz"):
        fast = _fast_fg(DATA / name)
        slow = _slow_fg(DATA / name)
        assert fast is not None
        assert fast[0] == slow[0] and fast[2] == slow[2]
        for a, b in zip(fast[1], slow[1]):
            np.testing.assert_array_equal(a, b)
