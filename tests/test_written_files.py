"""Every command that writes says what it wrote, in the format its suffix names."""

from __future__ import annotations

from pathlib import Path

import pytest

from slim_fg.cli.main import main
from slim_fg.errors import OutputPathError
from slim_fg.figures import figure_format

SCENE = str(Path(__file__).parent / "data" / "search" / "two_rooms.yaml")
MAGIC = {".png": b"\x89PNG", ".jpg": b"\xff\xd8\xff", ".pdf": b"%PDF", ".svg": b"<?xml"}


@pytest.mark.parametrize(("suffix", "fmt"), [(".png", "png"), (".JPG", "jpeg"), (".jpeg", "jpeg"),
                                             (".pdf", "pdf"), (".svg", "svg"), ("", "png")])
def test_figure_format_follows_the_suffix(suffix, fmt):
    assert figure_format(f"x{suffix}") == fmt


def test_figure_format_refuses_what_it_cannot_write():
    with pytest.raises(OutputPathError, match=r"--plot x\.bmp: cannot write a \.bmp picture"):
        figure_format("x.bmp", "--plot")


def test_kb_marginals_names_its_files_and_writes_jpeg(tmp_path, capsys):
    jpg, js = tmp_path / "m.jpg", tmp_path / "m.json"
    assert main(["kb", "marginals", "--entities", "cup,table,kitchen", "--plot", str(jpg),
                 "--json", str(js)]) == 0
    out = capsys.readouterr().out
    assert f"wrote {js} (the marginals as JSON)" in out and f"wrote {jpg} (the heatmap)" in out
    assert jpg.read_bytes()[:3] == MAGIC[".jpg"]
    assert main(["kb", "marginals", "--plot", str(tmp_path / "m.bmp")]) == 2
    assert "cannot write a .bmp picture" in capsys.readouterr().err


@pytest.mark.parametrize("suffix", [".jpg", ".pdf", ".svg"])
def test_scene_render_writes_the_format_of_its_suffix(tmp_path, capsys, suffix):
    out = tmp_path / f"s{suffix}"
    assert main(["scene", "render", SCENE, "--out", str(out), "--dpi", "20"]) == 0
    assert out.read_bytes()[: len(MAGIC[suffix])] == MAGIC[suffix]
    assert f"wrote {out}" in capsys.readouterr().out
