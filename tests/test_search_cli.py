"""``slim-fg search`` and ``slim-fg demo``: outputs, exit codes, pictures."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from slim_fg.cli.main import main

SCENE = str(Path(__file__).parent / "data" / "search" / "two_rooms.yaml")
FIELDS = {
    "scene": str, "target": str, "method": str, "seed": int, "success": bool, "views": int,
    "search_time_s": float, "path_length_m": float, "trajectory": list, "view_poses": list,
}


def test_search_json_plot_and_gif(tmp_path, capsys):
    out, png, gif = tmp_path / "e.json", tmp_path / "p.png", tmp_path / "b.gif"
    code = main(["search", "--scene", SCENE, "--target", "coffee_mug", "--method", "ids_unknown",
                 "--seed", "4", "--max-time", "60", "--json", str(out), "--plot", str(png),
                 "--gif", str(gif), "--oracle"])
    data = json.loads(out.read_text())
    assert code == (0 if data["success"] else 1)
    for key, kind in FIELDS.items():
        assert isinstance(data[key], kind), key
    assert data["scene"] == SCENE and data["target"] == "cup" and data["method"] == "ids-unknown"
    assert data["seed"] == 4 and data["search_time_s"] <= 60.0
    assert len(data["view_poses"]) == data["views"]
    assert all(len(p) == 3 for p in data["trajectory"])
    assert data["oracle_path_length_m"] == pytest.approx(2.61, abs=0.15)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    printed = capsys.readouterr().out
    assert "views:" in printed and "search time:" in printed and "path length:" in printed
    for path in (out, png, gif):  # every file written is named
        assert f"wrote {path} (" in printed


def test_search_plot_writes_the_format_of_its_suffix(tmp_path, capsys):
    jpg = tmp_path / "p.jpg"
    main(["search", "--scene", SCENE, "--target", "cup", "--method", "uds", "--seed", "4",
          "--max-time", "20", "--plot", str(jpg)])
    assert jpg.read_bytes()[:3] == b"\xff\xd8\xff"  # JPEG, not PNG bytes under a .jpg name
    assert f"wrote {jpg} (" in capsys.readouterr().out


@pytest.mark.parametrize(("option", "name"), [("--plot", "p.bmp"), ("--plot", "p.gif"), ("--gif", "b.png")])
def test_search_refuses_a_picture_suffix_it_cannot_write(tmp_path, capsys, option, name):
    assert main(["search", "--scene", SCENE, option, str(tmp_path / name)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{option} {tmp_path / name}:" in err
    assert not (tmp_path / name).exists()


def test_search_takes_a_bundled_scene_by_name_from_any_folder(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["search", "--scene", "apartmnt"]) == 2
    assert "did you mean 'apartment'?" in capsys.readouterr().err
    assert main(["scene", "list"]) == 0
    listed = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in listed][:2] == ["apartment", "kitchen_living"]
    assert main(["scene", "check", "virtualhome/TestScene1"]) == 0
    assert "OK  (TestScene1)" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--method", "greedy"], "unknown method 'greedy'"),
        (["--target", "sofa"], "no target of class 'sofa'"),
        (["--target", "spaceship"], "unknown class 'spaceship'"),
        (["--placement", "7"], "--placement 7"),
        (["--scene", "no/such/scene.yaml"], "scene file not found"),
    ],
)
def test_search_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, argv, message):
    out = tmp_path / "e.json"
    base = ["search", "--scene", SCENE, "--json", str(out)]
    if "--scene" in argv:
        base = ["search", "--json", str(out)]
    assert main([*base, *argv]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
