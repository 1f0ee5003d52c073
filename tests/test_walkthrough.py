"""docs/walkthrough_own_home.md runs: its blocks in order, in one scratch folder (doc_blocks.py).

A ROS map imported as a scene, rooms and landmarks added by the page's Python, a knowledge base
built from the page's CSV, and a search in that home with that knowledge base that finds the cup.
"""

from __future__ import annotations

import csv
import json
import re
import shlex
from pathlib import Path

from doc_blocks import ROOT, commands, fenced_blocks, run_command, scratch_repo

from slim_fg.service.config import ServiceConfig

PAGE = ROOT / "docs" / "walkthrough_own_home.md"


def test_walkthrough_runs_in_order(tmp_path: Path, monkeypatch, capsys) -> None:
    scratch = scratch_repo(tmp_path, monkeypatch)
    text = PAGE.read_text(encoding="utf-8")
    blocks = fenced_blocks(PAGE)
    assert [lang for _l, lang, _b, mark in blocks if not mark] == ["bash", "python", "bash", "bash", "bash"]
    printed = []
    for line, lang, body, mark in blocks:
        if mark:
            assert re.match(r"not run: \S", mark), f"{PAGE.name}:{line}: a mark must give its reason"
            continue
        if lang == "python":
            exec(compile(body, f"{PAGE.name}:{line}", "exec"), {"__name__": "__walkthrough__"})
            continue
        for argv in commands(body):
            code = run_command(argv, f"{PAGE.name}:{line}")
            out, err = capsys.readouterr()
            assert code == 0, f"{shlex.join(argv)}: exit {code}\n{err}"  # search: 0 = found
            printed.append(out)
    # what the page quotes of the output is what the commands print
    quoted = re.search(r"`(wrote out/maps/my_home\.yaml: [^`]+)`", text)
    assert quoted is not None and quoted.group(1) in printed[0]
    assert "OK" in printed[1]
    episode = json.loads((scratch / "out" / "episode.json").read_text())
    assert episode["success"] is True
    # the service finds the scene and the knowledge base by the names the page gives
    config = ServiceConfig(data_dir=scratch / "out")
    assert config.resolve_scene("my_home") == scratch / "out" / "maps" / "my_home.yaml"
    assert config.resolve_kb("my_kb") == scratch / "out" / "kb" / "my_kb.json"


def test_walkthrough_quotes_its_corpus() -> None:
    text = PAGE.read_text(encoding="utf-8")
    with (ROOT / "tests" / "data" / "walkthrough" / "home_notes.csv").open(newline="") as f:
        notes = [row["note"] for row in csv.DictReader(f)]
    assert f"{len(notes)} notes" in text
    quotes = [" ".join(q.split()) for q in re.findall(r'notes such as "([^"]+)"', text)]
    assert quotes and all(q in notes for q in quotes), quotes
