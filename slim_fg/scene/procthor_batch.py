"""Import many ProcTHOR houses at once: ``slim-fg scene import FILE.jsonl.gz --format procthor``.

:func:`import_house_file` imports one line (``index``) or every line of a ``.json`` / ``.jsonl``
/ ``.jsonl.gz`` file, in ``jobs`` worker processes, each house to ``OUT_DIR/<stem>-<K>.yaml``
(K: the house's 0-based index in the file; messages name the file's 1-based line). Each worker
writes its scene file atomically; the parent only collects :class:`HouseOutcome` records and
makes the summary (:func:`summary_lines`).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from slim_fg.errors import SceneError
from slim_fg.scene.importing import PlacementTest


@dataclass(frozen=True)
class HouseOutcome:
    """What became of one house.

    Attributes
    ----------
    index : 0-based index of the house in the file.
    line : 1-based line number.
    path : the scene file written (None when the house was skipped).
    error : why the house was skipped (None when imported).
    n_targets : target instances kept (searchable).
    n_placements : every placement of the house: target instances and small objects.
    dropped : one line per target instance dropped (no reachable pose can detect it).
    skipped_objects : objects left out, by reason.
    unreachable_rooms : rooms the robot cannot reach from the start.
    summary : rooms, obstacles, landmarks and targets of the scene written.
    """

    index: int
    line: int
    path: str | None = None
    error: str | None = None
    n_targets: int = 0
    n_placements: int = 0
    dropped: tuple[str, ...] = ()
    skipped_objects: Counter[str] = field(default_factory=Counter)
    unreachable_rooms: tuple[str, ...] = ()
    summary: str = ""


def house_stem(path: str | Path) -> str:
    """``dev`` for ``dev.jsonl.gz``, ``house`` for ``house.json``."""
    name = Path(path).name
    for suffix in (".gz", ".jsonl", ".json"):
        name = name.removesuffix(suffix)
    return name


def scene_header(source: str, index: int, result: object) -> str:
    """The comment block at the top of an imported house's scene file."""
    from slim_fg.scene.procthor import ProcthorImport

    assert isinstance(result, ProcthorImport)
    lines = [
        f"Imported by `slim-fg scene import {source} --format procthor --index {index}` "
        f"(ProcTHOR, Apache-2.0; Deitke et al., NeurIPS 2022).",
        "Schema: maps/README.md. Units: metres, radians; z up; position = bottom centre.",
        f"Start pose: {result.start_rule}.",
        "Several objects of one target class (cup, cup_2, ...) are all present at once: the "
        "search ends at the first one detected.",
    ]
    if result.unreachable_rooms:
        lines.append(
            "Rooms the robot cannot reach from the start: " + ", ".join(result.unreachable_rooms)
        )
    lines += [d.describe() for d in result.dropped]
    return "\n".join(lines)


def _import_one(
    source: str,
    index: int,
    line: int,
    text: str,
    out: str,
    targets: Sequence[str] | None,
    placement_test: PlacementTest | None,
) -> HouseOutcome:
    """Worker: parse, import, check and write one house (errors become the outcome's reason)."""
    from slim_fg.scene.procthor import import_procthor, parse_house
    from slim_fg.scene.scene_file import save_scene

    where = f"{source}:{line}"
    try:
        house = parse_house(text, where)
        result = import_procthor(
            house,
            where=where,
            name=Path(out).stem,
            targets=targets,
            placement_test=placement_test,
        )
        save_scene(result.scene, out, header=scene_header(source, index, result))
    except SceneError as exc:
        return HouseOutcome(index, line, error=str(exc))
    return HouseOutcome(
        index,
        line,
        path=out,
        n_targets=len(result.scene.targets()),
        n_placements=result.n_placements,
        dropped=tuple(d.describe() for d in result.dropped),
        skipped_objects=result.skipped,
        unreachable_rooms=result.unreachable_rooms,
        summary=(
            f"{len(result.scene.rooms)} rooms, {len(result.scene.obstacles)} obstacles, "
            f"{len(result.scene.landmarks())} landmarks, {len(result.scene.targets())} targets"
        ),
    )


def import_house_file(
    source: str | Path,
    *,
    out_dir: str | Path | None = None,
    out: str | Path | None = None,
    index: int | None = None,
    jobs: int = 1,
    targets: Sequence[str] | None = None,
    placement_test: PlacementTest | None = None,
) -> list[HouseOutcome]:
    """Import house ``index`` of ``source`` to ``out``, or (``index`` None) every house to
    ``out_dir/<stem>-<K>.yaml``, in ``jobs`` processes; outcomes in file order.

    ``placement_test``: which target instances a reachable pose can detect (``slim-fg scene
    import`` passes :func:`slim_fg.sim.sanity.placement_reasons`, a module-level function, so it
    reaches the worker processes by name; the scene layer does not import the simulator).

    Raises
    ------
    SceneError
        ``index`` is past the last house, or the file cannot be read.
    """
    from slim_fg.scene.procthor import read_houses

    text = str(source)
    stem = house_stem(source)
    houses = list(read_houses(source))
    if index is not None:
        if not 0 <= index < len(houses):
            raise SceneError(
                f"{text}: --index {index}: the file holds {len(houses)} houses "
                f"(0..{len(houses) - 1})"
            )
        line, body = houses[index]
        return [_import_one(text, index, line, body, str(out), targets, placement_test)]
    assert out_dir is not None
    tasks = [
        (text, k, line, body, str(Path(out_dir) / f"{stem}-{k}.yaml"), targets, placement_test)
        for k, (line, body) in enumerate(houses)
    ]
    if jobs <= 1 or len(tasks) <= 1:
        return [_import_one(*task) for task in tasks]
    from slim_fg.workers import worker_pool

    with worker_pool(min(jobs, len(tasks))) as pool:
        futures = [pool.submit(_import_one, *task) for task in tasks]
        return [f.result() for f in futures]


def summary_lines(outcomes: Iterable[HouseOutcome], out_dir: str | Path) -> list[str]:
    """The summary of an ``--all`` import: one line, then one line per skipped house."""
    done = list(outcomes)
    ok = [o for o in done if o.error is None]
    objects: Counter[str] = Counter()
    for o in ok:
        objects.update(o.skipped_objects)
    unmapped = sum(v for k, v in objects.items() if k.startswith(("unmapped", "not floor")))
    kept = {k: v for k, v in objects.items() if k.startswith("kept")}
    other = {
        k: v for k, v in objects.items() if not k.startswith(("unmapped", "not floor", "kept"))
    }
    head = (
        f"imported {len(ok)} of {len(done)} houses into {out_dir}: "
        f"{sum(o.n_targets for o in ok)} target instances, "
        f"{sum(o.n_placements for o in ok)} placements, "
        f"{sum(len(o.dropped) for o in ok)} target instances no reachable pose can detect "
        f"(kept as small objects), {sum(len(o.unreachable_rooms) for o in ok)} rooms the robot "
        f"cannot reach; objects left out: {unmapped} of types with no class of ours"
        + "".join(f", {v} {k}" for k, v in sorted(other.items()))
        + "".join(f"; {v} {k}" for k, v in sorted(kept.items()))
        + f"; skipped {len(done) - len(ok)} houses"
    )
    return [head] + [f"skipped house {o.index} (line {o.line}): {o.error}" for o in done if o.error]


__all__ = ["HouseOutcome", "house_stem", "import_house_file", "scene_header", "summary_lines"]
