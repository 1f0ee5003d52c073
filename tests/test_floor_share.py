"""The furniture-top share of a small target's belief is the floor share mined from the captions."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from slim_fg.search.agent_config import AgentConfig

TOOL = Path(__file__).resolve().parents[1] / "tools" / "floor_share.py"


def _tool():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("floor_share", TOOL)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_default_top_share_is_one_minus_the_bundled_captions_floor_share() -> None:
    tool = _tool()
    counts = tool.floor_counts([tool.CORPUS_DIR / name for name in tool.CAPTIONS])
    assert counts["cup"][1] > 10 * counts["cup"][0]  # cups stand on furniture in the captions
    share = tool.pooled_floor_share(counts)
    assert 0.0 < share < 0.05
    assert AgentConfig().top_share == pytest.approx(round(1.0 - share, 2))


def test_floor_share_counts_a_small_caption_file(tmp_path: Path) -> None:
    tool = _tool()
    captions = tmp_path / "captions.txt"
    captions.write_text(
        "a cup on the floor next to a bed\n"
        "a cup on a table\n"
        "a laptop on the desk\n"
        "a laptop sitting on a desk in an office\n",
        encoding="utf-8",
    )
    counts = tool.floor_counts([captions])
    assert counts["cup"] == (1.0, 1.0) and counts["laptop"] == (0.0, 2.0)
    assert tool.pooled_floor_share(counts) == pytest.approx(0.25)
