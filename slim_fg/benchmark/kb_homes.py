"""Score the home-conditioned placement model on sets of homes: ranks, log p, calibration, intervals.

Input: sets of scene files (each set: a name and its homes), a KB and the placement model's
constants. Output: :class:`HomeSetResult` per set: one :class:`HomeRow` per placement (every own
placement of a target, every ``small_objects`` entry, every small landmark on a support),
:class:`SetScores` with 95 % bootstrap intervals over homes, a per-class breakdown and the
reliability table.

A row is scored by the home-conditioned model
(:func:`slim_fg.relation_graph.home_placement.home_placement`), the distribution over the home's
support instances:

* room: P(room class) summed over the instances in rooms of that class, ranked among the home's
  room classes (``room_top1``);
* support: P(support class | the true room instance), ranked among the classes standing in that
  room (``support_top1``, ``support_top3``, ``mrr``);
* log p: ln P(true room instance, true support class) (floored at 1e-6);
* calibration: every (room instance, support class) cell of the home is one prediction (its
  probability; hit if it is the truth): reliability in 10 equal bins, ``ece`` = sum over bins
  of (bin share) x |hit rate - mean p|; ``ece_top`` the same for each row's most probable cell.

Rank = 1 + the number of other classes scoring >= the truth. A placement on an anonymous support
(an obstacle) is scored for its room only. Intervals: the homes of a set resampled with
replacement (:data:`BOOTSTRAP_RESAMPLES`, seed :data:`BOOTSTRAP_SEED`), each metric the pooled
mean of the resampled homes' rows, 2.5 / 97.5 percentiles.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.relation_graph.home_placement import (
    DEFAULT_HOME_CONFIG,
    HomeModelConfig,
    cells,
    home_placement,
    home_supports,
    room_scores,
)
from slim_fg.relation_graph.placement_model import PlacementModel

__all__ = [
    "BOOTSTRAP_RESAMPLES",
    "BOOTSTRAP_SEED",
    "HomeRow",
    "HomeSetResult",
    "SetScores",
    "evaluate_home_set",
    "home_rows",
    "placements_of",
    "reliability",
]

#: Floor of a probability before its logarithm.
MIN_PROBABILITY = 1e-6
#: Bootstrap over homes: resamples and seed (fixed, so the intervals are reproducible).
BOOTSTRAP_RESAMPLES = 2000
BOOTSTRAP_SEED = 0
#: Reliability bins (equal width on [0, 1]).
N_BINS = 10
METRICS: tuple[str, ...] = ("support_top1", "support_top3", "mrr", "room_top1", "mean_log_p")


@dataclass(frozen=True)
class HomeRow:
    """One scored placement (``None``: not scored, see the module docstring)."""

    home: str
    object_class: str
    origin: str
    support_class: str | None
    room_class: str | None
    support_rank: int | None
    n_support_classes: int
    room_rank: int | None
    n_room_classes: int
    log_p: float | None
    cell_p: tuple[float, ...] = field(default=(), repr=False)
    cell_hit: int = -1


def placements_of(scene: Any) -> list[tuple[str, str, NDArray[np.float64], str | None, str | None]]:
    """(origin, class, position (3,), support id, own instance id) of every placement scored:
    targets' own placements, the scene's ``small_objects``, small landmarks on a support."""
    from slim_fg.vocabulary import load_vocabulary

    vocab = load_vocabulary()
    out: list[tuple[str, str, NDArray[np.float64], str | None, str | None]] = []
    for obj in scene.objects:
        if obj.is_target:
            out += [("target", obj.class_name, p.center, p.support, None) for p in obj.placements if not p.added]
        elif obj.support is not None and vocab.get(obj.class_name).size_class == "small":
            out.append(("landmark", obj.class_name, obj.box.center, obj.support, obj.id))
    for small in getattr(scene, "small_objects", ()) or ():
        out.append(("small", small.class_name, np.asarray(small.position), small.support, None))
    return out


def _rank(scores: dict[str, float], truth: str) -> int:
    value = scores[truth]
    return 1 + sum(1 for c, s in scores.items() if c != truth and s >= value)


def home_rows(scene: Any, model: PlacementModel, config: HomeModelConfig = DEFAULT_HOME_CONFIG) -> list[HomeRow]:
    """The :class:`HomeRow` s of one home."""
    supports = home_supports(scene)
    known = set(model._object_row)
    room_classes = tuple(sorted({r.class_name for r in scene.rooms}))
    rows = []
    cache: dict[tuple[str, str | None], NDArray[np.float64]] = {}
    cell_cache: dict[tuple[str, str | None], dict[tuple[str, str], float]] = {}
    where = [w for w in placements_of(scene) if w[1] in known]
    if scene.rooms and where:
        room_index = scene.room_at(np.array([w[2][:2] for w in where]))
    else:
        room_index = np.full(len(where), -1)
    for (origin, cls, _, support, own), k_room in zip(where, room_index.tolist()):
        key = (cls, own)
        if key not in cache:
            cache[key] = home_placement(model, cls, supports, config, exclude=own)
            cell_cache[key] = cells(cache[key], supports)
        p, cell = cache[key], cell_cache[key]
        room_class = scene.rooms[k_room].class_name if k_room >= 0 else None
        rooms = room_scores(p, supports, room_classes)
        room_rank = _rank(rooms, room_class) if room_class and p.sum() > 0 else None
        s_index = supports.ids.index(support) if support in supports.ids else -1
        support_class = supports.classes[s_index] if s_index >= 0 and supports.classes[s_index] != cls else None
        rank, n_classes, log_p, hit = None, 0, None, -1
        cell_p: tuple[float, ...] = ()
        if support_class is not None and p.sum() > 0:
            truth_room = supports.rooms[s_index]
            here = {c: v for (r, c), v in cell.items() if r == truth_room}
            n_classes = len(here)
            rank = _rank(here, support_class)
            keys = sorted(cell)
            cell_p = tuple(cell[k] for k in keys)
            hit = keys.index((truth_room, support_class))
            log_p = math.log(max(cell_p[hit], MIN_PROBABILITY))
        rows.append(HomeRow(scene.name, cls, origin, support_class, room_class, rank, n_classes, room_rank,
                            len(room_classes), log_p, cell_p, hit))
    return rows


def _row_values(row: HomeRow) -> dict[str, float]:
    """Metric -> this row's value (NaN where the row is not scored for it)."""
    nan = math.nan
    k = row.support_rank
    return {
        "support_top1": nan if k is None else float(k == 1),
        "support_top3": nan if k is None else float(k <= 3),
        "mrr": nan if k is None else 1.0 / k,
        "room_top1": nan if row.room_rank is None else float(row.room_rank == 1),
        "mean_log_p": nan if row.log_p is None else row.log_p,
    }


@dataclass(frozen=True)
class SetScores:
    """Pooled scores of some rows: each metric, its 95 % interval over homes, ``n`` rows scored."""

    values: dict[str, float]
    low: dict[str, float]
    high: dict[str, float]
    n: dict[str, int]
    homes: int
    ece: float
    ece_top: float


def reliability(rows: Sequence[HomeRow], top: bool = False) -> dict[str, list[float]]:
    """Reliability table over the rows' cells (``top``: each row's most probable cell only):
    per bin ``n``, mean ``p``, ``hit`` rate, and ``ece``."""
    p_all, hit_all = [], []
    for row in rows:
        if row.cell_hit < 0:
            continue
        p = np.asarray(row.cell_p)
        hits = np.zeros(p.size)
        hits[row.cell_hit] = 1.0
        if top:
            k = int(np.argmax(p))
            p, hits = p[k : k + 1], hits[k : k + 1]
        p_all.append(p)
        hit_all.append(hits)
    if not p_all:
        return {"n": [], "p": [], "hit": [], "ece": [math.nan]}
    p_cat, hit_cat = np.concatenate(p_all), np.concatenate(hit_all)
    bins = np.minimum((p_cat * N_BINS).astype(int), N_BINS - 1)
    n = np.bincount(bins, minlength=N_BINS).astype(float)
    mean_p = np.bincount(bins, p_cat, N_BINS) / np.maximum(n, 1)
    rate = np.bincount(bins, hit_cat, N_BINS) / np.maximum(n, 1)
    ece = float(np.sum(n / n.sum() * np.abs(rate - mean_p)))
    return {"n": n.tolist(), "p": mean_p.tolist(), "hit": rate.tolist(), "ece": [ece]}


def score_rows(rows: Sequence[HomeRow], seed: int = BOOTSTRAP_SEED) -> SetScores:
    """:class:`SetScores` of ``rows`` (intervals: homes resampled, see the module docstring)."""
    homes = sorted({r.home for r in rows})
    h_index = {h: k for k, h in enumerate(homes)}
    sums = np.zeros((len(METRICS), len(homes)))
    counts = np.zeros((len(METRICS), len(homes)))
    for row in rows:
        values_of = _row_values(row)
        for m, name in enumerate(METRICS):
            v = values_of[name]
            if not math.isnan(v):
                sums[m, h_index[row.home]] += v
                counts[m, h_index[row.home]] += 1
    with np.errstate(invalid="ignore", divide="ignore"):
        values = sums.sum(1) / counts.sum(1)
        rng = np.random.default_rng(seed)
        if homes:
            draw = rng.integers(0, len(homes), size=(BOOTSTRAP_RESAMPLES, len(homes)))
            boot = sums[:, draw].sum(2) / counts[:, draw].sum(2)  # (M, B)
            low, high = np.nanpercentile(boot, 2.5, axis=1), np.nanpercentile(boot, 97.5, axis=1)
        else:
            low = high = np.full(len(METRICS), math.nan)
    return SetScores(
        values={n: float(v) for n, v in zip(METRICS, values)},
        low={n: float(v) for n, v in zip(METRICS, low)},
        high={n: float(v) for n, v in zip(METRICS, high)},
        n={n: int(c) for n, c in zip(METRICS, counts.sum(1))},
        homes=len(homes),
        ece=reliability(rows)["ece"][0],
        ece_top=reliability(rows, top=True)["ece"][0],
    )


@dataclass(frozen=True)
class HomeSetResult:
    """One set of homes: rows, pooled scores, per-class scores, reliability tables."""

    name: str
    rows: tuple[HomeRow, ...]
    scores: SetScores
    per_class: dict[str, SetScores]
    calibration: dict[str, list[float]]

    def to_json(self) -> dict[str, Any]:
        """JSON-ready (NaN -> None; rows without their cell lists)."""

        def clean(value: Any) -> Any:
            if isinstance(value, float) and math.isnan(value):
                return None
            if isinstance(value, dict):
                return {k: clean(v) for k, v in value.items()}
            if isinstance(value, list | tuple):
                return [clean(v) for v in value]
            return value

        rows = [{k: v for k, v in asdict(r).items() if k not in ("cell_p", "cell_hit")} for r in self.rows]
        return clean({
            "name": self.name, "scores": asdict(self.scores),
            "per_class": {c: asdict(s) for c, s in self.per_class.items()},
            "calibration": self.calibration, "rows": rows,
        })


def evaluate_home_set(
    name: str,
    scenes: Sequence[Any],
    model: PlacementModel,
    config: HomeModelConfig = DEFAULT_HOME_CONFIG,
    classes: Sequence[str] | None = None,
) -> HomeSetResult:
    """Score ``model`` on the homes ``scenes`` (see the module docstring); ``classes``: only the
    placements of these object classes (None: all)."""
    keep = None if classes is None else set(classes)
    rows = tuple(r for scene in scenes for r in home_rows(scene, model, config)
                 if keep is None or r.object_class in keep)
    per_class = {c: score_rows([r for r in rows if r.object_class == c])
                 for c in sorted({r.object_class for r in rows})}
    return HomeSetResult(name, rows, score_rows(rows), per_class, reliability(rows))


#: Labels of the metrics in printed tables.
LABELS: dict[str, str] = {
    "support_top1": "support top-1", "support_top3": "support top-3", "mrr": "MRR",
    "room_top1": "room top-1", "mean_log_p": "mean log p",
}


def table_lines(result: HomeSetResult) -> list[str]:
    """A set's table (each metric with its interval over homes), then the per-class breakdown."""
    s = result.scores
    out = [f"home set {result.name}: {s.homes} home(s) with a scored placement, {len(result.rows)} placement(s)"]
    out.append(f"  {'metric':<14} {'value':>6}  {'95% interval (homes)':<20} {'n':>5}")
    for m in METRICS:
        out.append(f"  {LABELS[m]:<14} {s.values[m]:6.2f}  [{s.low[m]:5.2f}, {s.high[m]:5.2f}]{'':<7} {s.n[m]:5d}")
    out.append(f"  calibration: ECE {s.ece:.3f} over every (room, support class) cell, {s.ece_top:.3f} over "
               "each placement's most probable cell")
    out.append(f"  {'class':<16} {'n':>4} {'top-1':>6} {'top-3':>6} {'MRR':>6} {'room':>6} {'log p':>6}")
    for cls, c in result.per_class.items():
        v = c.values
        out.append(f"  {cls:<16} {c.n['room_top1']:4d} {v['support_top1']:6.2f} {v['support_top3']:6.2f} "
                   f"{v['mrr']:6.2f} {v['room_top1']:6.2f} {v['mean_log_p']:6.2f}")
    return out
