"""The picture of ``slim-fg kb eval --plot``: reliability diagrams and per-class scores per home set.

Input: :class:`~slim_fg.benchmark.kb_homes.HomeSetResult` s. Output: one PNG (written atomically):
left, the reliability diagram of every set (mean predicted p against the hit rate per bin, over
every (room, support class) cell; the diagonal is perfect calibration; marker area ~ cells in the
bin); right, support top-3 and room top-1 per object class of the first set, with the pooled
values' 95 % intervals over homes as error bars.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from slim_fg.benchmark.kb_homes import HomeSetResult

__all__ = ["plot_home_sets", "render_home_sets"]


def plot_home_sets(results: Sequence[HomeSetResult], path: str | Path) -> Path:
    """Draw ``results`` into ``path`` (PNG, atomically); returns the path."""
    from slim_fg.io_utils import atomic_write

    data = render_home_sets(results)
    out = Path(path)
    with atomic_write(out, "wb", encoding=None) as handle:
        handle.write(data)
    return out


def render_home_sets(results: Sequence[HomeSetResult]) -> bytes:
    """The PNG bytes of the picture of ``results``."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5))
    left.plot([0, 1], [0, 1], color="0.6", lw=1, ls="--")
    for result in results:
        cal = result.calibration
        n = np.asarray(cal["n"], dtype=float)
        if not n.size:
            continue
        keep = n > 0
        p, hit = np.asarray(cal["p"])[keep], np.asarray(cal["hit"])[keep]
        line = left.plot(p, hit, "-", lw=1)[0]
        left.scatter(p, hit, s=10 + 200 * n[keep] / n.sum(), color=line.get_color(),
                     label=f"{result.name} (ECE {result.scores.ece:.3f})")
    left.set(xlabel="predicted P(room, support class)", ylabel="share that was the truth",
             xlim=(0, 1), ylim=(0, 1), title="reliability over every cell of each home")
    left.legend(loc="upper left", fontsize=8)
    if results:
        first = results[0]
        classes = list(first.per_class)
        x = np.arange(len(classes))
        top3 = [first.per_class[c].values["support_top3"] for c in classes]
        room = [first.per_class[c].values["room_top1"] for c in classes]
        right.bar(x - 0.2, top3, 0.4, label="support top-3")
        right.bar(x + 0.2, room, 0.4, label="room top-1")
        s = first.scores
        for k, (m, label) in enumerate((("support_top3", "pooled top-3"), ("room_top1", "pooled room"))):
            right.axhspan(s.low[m], s.high[m], color=f"C{k}", alpha=0.12, label=f"{label}, 95% over homes")
        right.set_xticks(x, classes, rotation=60, ha="right", fontsize=7)
        right.set(ylim=(0, 1.05), title=f"per class: {first.name}")
        right.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    return buffer.getvalue()
