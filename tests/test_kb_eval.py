"""`slim-fg kb eval`: ranks of the true support / room under the search's class-level marginals."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from slim_fg.benchmark.kb_eval import evaluate_kb
from slim_fg.cli.main import main
from slim_fg.knowledge_base import build_knowledge_base, save_knowledge_base
from slim_fg.knowledge_base.sources import SourceWeights
from slim_fg.scene.scene_file import load_scene

DATA = Path(__file__).parent / "data" / "kb"
SCENE = DATA / "kb_eval_scene.yaml"


@pytest.fixture(scope="module")
def tiny_kb(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A KB of the two hand-made ProcTHOR files only: cup on counter 29, on desk 6; laptop on desk 33."""
    kb = build_knowledge_base(
        [DATA / "procthor_receptacles_tiny.json", DATA / "procthor_annotations_tiny.json"],
        weights=SourceWeights({"procthor": 1.0}), name="tiny",
    )
    return save_knowledge_base(kb, tmp_path_factory.mktemp("kb") / "tiny.json")


def test_exact_ranks(tiny_kb: Path) -> None:
    result = evaluate_kb([load_scene(SCENE)], tiny_kb)
    got = [(r.object, r.placement, r.support_class, r.support_rank, r.room_class, r.room_rank,
            r.n_landmark_classes, r.n_room_classes) for r in result.rows]
    assert got == [
        ("cup", 0, "counter", 1, "kitchen", 1, 3, 2),
        ("cup", 1, "desk", 2, "bedroom", 2, 3, 2),
        ("laptop", 0, "desk", 1, "bedroom", 1, 2, 2),  # a small landmark on a landmark
    ]
    s = result.overall
    assert (s.n, s.support_top1, s.support_top3, s.room_top1) == (3, pytest.approx(2 / 3), 1.0, pytest.approx(2 / 3))
    assert s.mrr == pytest.approx((1 + 0.5 + 1) / 3)
    assert 0 < result.rows[0].support_p <= 1  # type: ignore[operator]


def test_cli_json(tiny_kb: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "eval.json"
    assert main(["kb", "eval", "--scene", str(SCENE), "--kb", str(tiny_kb), "--json", str(out),
                 "--model", "placement"]) == 0
    data = json.loads(out.read_text())
    assert set(data["overall"]) == {"support_top1", "support_top3", "room_top1", "mrr", "mean_log_p", "n"}
    assert set(data["scenes"]) == {"kb_eval_tiny"} and len(data["rows"]) == 3
    printed = capsys.readouterr().out
    assert "kb_eval_tiny" in printed
    for column in ("support top-1 =", "support top-3 =", "room top-1 =", "MRR =", "mean log p ="):
        assert column in printed  # the legend: one line per column


def test_cli_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "eval.json"
    assert main(["kb", "eval", "--scene", str(tmp_path / "missing.yaml"), "--json", str(out)]) == 2
    assert main(["kb", "eval", "--scene", str(SCENE), "--kb", str(tmp_path / "no.json"), "--json", str(out)]) == 2
    assert main(["kb", "eval", "--scene", str(SCENE), str(SCENE), "--json", str(out)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 3
    assert not out.exists()


def test_added_placements_are_never_scored(tiny_kb: Path, tmp_path: Path) -> None:
    """Rows are the home's own placements: one marked ``origin: added`` (put there by ``scene import
    --add-placements``) is skipped, and a target with added placements only has no row."""
    text = SCENE.read_text()
    own_cup = "      - {position: [6.4, 2.5, 0.75], support: desk}\n"
    assert own_cup in text
    text = text.replace(
        own_cup,
        own_cup + "      - {position: [1.5, 2.5, 0.9], support: counter, origin: added}\n",
    )
    text += (
        "  - id: coffee_machine\n    class: coffee machine\n    target: true\n    placements:\n"
        "      - {position: [2.8, 2.5, 0.9], support: counter, origin: added}\n"
    )
    scene_path = tmp_path / "kb_eval_added.yaml"
    scene_path.write_text(text)
    scene = load_scene(scene_path)
    assert [p.origin for p in scene.target("cup").placements] == ["authored", "authored", "added"]
    result = evaluate_kb([scene], tiny_kb)
    got = [(r.object, r.placement, r.support_class) for r in result.rows]
    assert got == [("cup", 0, "counter"), ("cup", 1, "desk"), ("laptop", 0, "desk")]


# --- the home-conditioned model over sets of homes --------------------------------------------------
def test_home_rows_by_hand(tiny_kb: Path) -> None:
    import math

    from slim_fg.benchmark.kb_homes import home_rows
    from slim_fg.knowledge_base import load_knowledge_base
    from slim_fg.relation_graph.placement_model import DEFAULT_PLACEMENT_CONFIG, PlacementModel

    model = PlacementModel(load_knowledge_base(tiny_kb), DEFAULT_PLACEMENT_CONFIG)
    from slim_fg.relation_graph.home_placement import HomeModelConfig

    laptop, *rows = home_rows(load_scene(SCENE), model, HomeModelConfig(temperature=1.0))  # the laptop first
    assert [(r.object_class, r.support_class, r.room_class) for r in (*rows, laptop)] == [
        ("cup", "counter", "kitchen"), ("cup", "desk", "bedroom"), ("laptop", "desk", "bedroom")]
    # the supports: the counter (kitchen), the desk and the laptop (bedroom), one instance each:
    # P(room, class) = P(room) P(class | room) / the sum over the three
    k = model.room("cup")["kitchen"] * model.support("cup", "kitchen")["counter"]
    b = model.room("cup")["bedroom"] * model.support("cup", "bedroom")["desk"]
    lap = model.room("cup")["bedroom"] * model.support("cup", "bedroom")["laptop"]
    assert rows[0].log_p == pytest.approx(math.log(k / (k + b + lap)))
    assert rows[1].log_p == pytest.approx(math.log(b / (k + b + lap)))
    assert (rows[0].room_rank, rows[1].room_rank) == ((1, 2) if k > b + lap else (2, 1))
    assert rows[0].support_rank == 1 and rows[0].n_support_classes == 1
    assert rows[1].support_rank == (1 if b > lap else 2) and rows[1].n_support_classes == 2
    assert sum(rows[0].cell_p) == pytest.approx(1.0) and rows[0].cell_hit >= 0


def test_reliability_and_intervals_analytic() -> None:
    from slim_fg.benchmark.kb_homes import HomeRow, reliability, score_rows

    def row(home: str, p: tuple[float, ...], hit: int, rank: int) -> HomeRow:
        return HomeRow(home, "cup", "target", "desk", "bedroom", rank, 2, 1, 2, math.log(p[hit]), p, hit)

    import math

    rows = [row("a", (0.75, 0.25), 0, 1), row("a", (0.75, 0.25), 1, 2), row("b", (0.15, 0.85), 1, 1)]
    table = reliability(rows)
    # cells: 0.75 (hit), 0.25 (miss), 0.75 (miss), 0.25 (hit), 0.15 (miss), 0.85 (hit)
    n = table["n"]
    assert n[7] == 2 and n[2] == 2 and n[1] == 1 and n[8] == 1
    expected = (2 * abs(0.5 - 0.75) + 2 * abs(0.5 - 0.25) + 1 * 0.15 + 1 * 0.15) / 6
    assert table["ece"][0] == pytest.approx(expected)
    scores = score_rows(rows)
    assert scores.values["support_top1"] == pytest.approx(2 / 3) and scores.homes == 2
    assert scores == score_rows(rows)  # fixed seed
    for m in scores.values:
        assert scores.low[m] <= scores.values[m] + 1e-12 and scores.values[m] <= scores.high[m] + 1e-12
    # two homes: a resample is (a, a), (a, b), (b, a) or (b, b): top-1 1/2, 2/3, 2/3 or 1
    assert scores.low["support_top1"] == pytest.approx(0.5) and scores.high["support_top1"] == pytest.approx(1.0)


def test_cli_home_sets(tiny_kb: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    other = tmp_path / "b"
    other.mkdir()
    (other / "copy.yaml").write_text(SCENE.read_text().replace("name: kb_eval_tiny", "name: copy"))
    out, png = tmp_path / "e.json", tmp_path / "e.png"
    args = ["kb", "eval", "--scene", str(SCENE), "--scene", str(other / "copy.yaml"), "--kb", str(tiny_kb),
            "--json", str(out), "--plot", str(png)]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "home set kb: 1 home(s) with a scored placement, 3 placement(s)" in printed and "home set b:" in printed
    assert f"wrote {out}" in printed and f"wrote {png}" in printed and png.stat().st_size > 1000
    data = json.loads(out.read_text())
    assert [s["name"] for s in data["sets"]] == ["kb", "b"]
    first = data["sets"][0]
    assert set(first["per_class"]) == {"cup", "laptop"} and len(first["rows"]) == 3
    assert first["scores"] == data["sets"][1]["scores"] | {"homes": 1}
    assert main([*args, "--exclude-sources", "procthor"]) == 0
    without = json.loads(out.read_text())
    assert without["excluded_sources"] == ["procthor"]
    assert without["sets"][0]["rows"][0]["log_p"] != first["rows"][0]["log_p"]
    assert main(["kb", "eval", "--scene", str(SCENE), "--model", "plain", "--plot", str(png)]) == 2
