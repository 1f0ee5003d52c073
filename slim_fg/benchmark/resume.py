"""Opening a sweep folder for a run: what it holds may be resumed, extended or must be refused.

A folder never mixes configurations (:mod:`slim_fg.benchmark.identity`: what shapes an
episode), and a rerun never quietly reports less than the folder's sweep: its *extent*
(:func:`plan_extent`: trials per cell, methods, and the (home, target) rows of every scene) is
stored in ``config.json`` (``plan_extent``). A rerun whose plan covers the stored extent resumes
it, and one that covers more *extends* it (:func:`extent_changes` says how: ``trials 2 -> 6``,
``methods + ids-unknown``, ``scenes + b``, ``targets of a + laptop``); one that leaves part of
it out (fewer trials, a method, scene or target fewer) is refused, naming the setting.
``--force-new`` moves the old sweep into ``archive/`` instead.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

from slim_fg.benchmark.config import BenchmarkError, EpisodeSpec, row_target, scene_label
from slim_fg.benchmark.identity import SweepIdentity, differences
from slim_fg.benchmark.store import (
    ARCHIVE_DIR,
    CONFIG_FILE,
    EPISODES_FILE,
    LOCK_FILE,
    TRAJECTORY_DIR,
    EpisodeStore,
    archive_sweep,
    read_sweep_config,
)

logger = logging.getLogger(__name__)


def plan_extent(specs: Iterable[EpisodeSpec]) -> dict[str, Any]:
    """What a plan covers: ``{"trials": n, "methods": [...], "rows": {scene: [row, ...]}}``
    (rows: targets, ``"cup (added)"`` for added placements), JSON-ready."""
    trials = 0
    methods: dict[str, None] = {}
    rows: dict[str, dict[str, None]] = {}
    for spec in specs:
        trials = max(trials, spec.trial + 1)
        methods.setdefault(spec.method)
        rows.setdefault(spec.scene, {}).setdefault(row_target(spec.target, spec.added))
    return {
        "trials": trials,
        "methods": list(methods),
        "rows": {scene: list(targets) for scene, targets in rows.items()},
    }


def stored_extent(stored: Mapping[str, Any]) -> dict[str, Any] | None:
    """The extent a ``config.json`` records: its ``plan_extent``, or one rebuilt from the
    settings an older slim-fg stored (``trials``, ``methods``, ``targets``, ``scenes``); None
    if it holds neither."""
    extent = stored.get("plan_extent")
    if isinstance(extent, Mapping):
        return dict(extent)
    trials, methods = stored.get("trials"), stored.get("methods")
    targets, scenes = stored.get("targets"), stored.get("scenes")
    if not (isinstance(trials, int) and isinstance(methods, list) and isinstance(scenes, list)):
        return None
    rows = {scene_label(str(s)): list(targets) if isinstance(targets, list) else [] for s in scenes}
    return {"trials": trials, "methods": list(methods), "rows": rows}


def _listed(names: Iterable[str]) -> str:
    return ", ".join(names)


def extent_changes(old: Mapping[str, Any], new: Mapping[str, Any]) -> tuple[list[str], list[str]]:
    """``(left_out, added)``: what the new extent leaves out of the old (each a phrase, e.g.
    ``trials 6 -> 2``, ``methods - ihs-unknown``) and what it adds (``trials 2 -> 6``)."""
    left_out: list[str] = []
    added: list[str] = []
    was, now = int(old.get("trials", 0)), int(new.get("trials", 0))
    if now != was:
        (left_out if now < was else added).append(f"trials {was} -> {now}")
    old_methods, new_methods = list(old.get("methods", [])), list(new.get("methods", []))
    if missing := [m for m in old_methods if m not in new_methods]:
        left_out.append(f"methods - {_listed(missing)}")
    if extra := [m for m in new_methods if m not in old_methods]:
        added.append(f"methods + {_listed(extra)}")
    old_rows, new_rows = dict(old.get("rows", {})), dict(new.get("rows", {}))
    if missing := [s for s in old_rows if s not in new_rows]:
        left_out.append(f"scenes - {_listed(missing)}")
    if extra := [s for s in new_rows if s not in old_rows]:
        added.append(f"scenes + {_listed(extra)}")
    for scene in (s for s in old_rows if s in new_rows):
        if missing := [t for t in old_rows[scene] if t not in new_rows[scene]]:
            left_out.append(f"targets of {scene} - {_listed(missing)}")
        if extra := [t for t in new_rows[scene] if t not in old_rows[scene]]:
            added.append(f"targets of {scene} + {_listed(extra)}")
    return left_out, added


def open_sweep(
    out: Path,
    store: EpisodeStore,
    identity: SweepIdentity,
    force_new: bool,
    extent: Mapping[str, Any] | None = None,
) -> tuple[dict[str, dict], SweepIdentity, Path | None, list[str]]:
    """The records already in ``out`` that this run may keep, the identity to store, the
    archive folder (``force_new``) or None, and how this run extends the folder's sweep
    (phrases of :func:`extent_changes`; empty when it runs the same plan or starts afresh).

    Raises BenchmarkError if ``out`` holds episodes of another configuration, or episodes
    without a configuration hash (written by slim-fg 0.x before hashes; they cannot be
    checked), or a sweep that this run's plan (``extent``, :func:`plan_extent`) leaves part of
    out, unless ``force_new``.
    """
    stored = read_sweep_config(out)
    if force_new:
        old = SweepIdentity.from_json(stored) if stored is not None else None
        archived = archive_sweep(out, old.config_hash if old is not None else "unhashed")
        if archived is not None:
            logger.info("moved the previous sweep in %s to %s", out, archived)
        return {}, identity, archived, []
    with quiet("slim_fg.benchmark.store"):  # its warnings come once, with the repair below
        done = store.load(repair=False)  # a refused run changes nothing, not even a cut line
    if not done:
        return store.load(repair=True), identity, None, []
    old = SweepIdentity.from_json(stored) if stored is not None else None
    how = (
        f"to keep them, rerun with the settings stored in {out / CONFIG_FILE}; otherwise give a "
        f"new --out folder, or add --force-new to move them to {out / ARCHIVE_DIR}/ and start "
        "afresh"
    )
    if old is None:
        raise BenchmarkError(
            f"{out} holds {len(done)} episodes recorded without a configuration hash (by an older "
            f"slim-fg), so they cannot be checked against this run; give a new --out folder, or "
            f"add --force-new to move them to {out / ARCHIVE_DIR}/ and start afresh"
        )
    changes = differences(old, identity)
    if changes:
        raise BenchmarkError(
            f"{out} holds {len(done)} episodes of another configuration ({'; '.join(changes)}); "
            + how
        )
    merged = old.merged(identity)
    stray = [
        key
        for key, record in done.items()
        if record.get("config_hash") != identity.config_hash
        or record.get("scene_sha256") != merged.scene_sha256(str(record.get("scene")))
    ]
    if stray:
        raise BenchmarkError(
            f"{store.path}: {len(stray)} of {len(done)} episodes (e.g. {stray[0]}) carry another "
            f"configuration hash or scene hash than {out / CONFIG_FILE}; " + how
        )
    extended: list[str] = []
    before = stored_extent(stored) if stored is not None and extent is not None else None
    if before is not None and extent is not None:
        left_out, extended = extent_changes(before, extent)
        if left_out:
            raise BenchmarkError(
                f"{out} holds a sweep that this run leaves part of out ({'; '.join(left_out)}); "
                f"rerun with its settings (in {out / CONFIG_FILE}) or more, which extends it, "
                f"give a new --out folder, or add --force-new to move it to {out / ARCHIVE_DIR}/ "
                "and start afresh"
            )
    return store.load(repair=True), merged, None, extended


@contextlib.contextmanager
def quiet(logger_name: str) -> Iterator[None]:
    """Hold back the warnings of ``logger_name`` for a while."""
    quieted = logging.getLogger(logger_name)
    level = quieted.level
    quieted.setLevel(logging.ERROR)
    try:
        yield
    finally:
        quieted.setLevel(level)


def remove_if_unused(out: Path) -> None:
    """Remove the folder this run created if no episode was recorded in it (a trajectory is
    written just before its record, so one may be there without it)."""
    if (out / EPISODES_FILE).exists():
        return
    for path in [out / LOCK_FILE, out / CONFIG_FILE, *(out / TRAJECTORY_DIR).glob("*.json")]:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
    for folder in (out / TRAJECTORY_DIR, out):
        with contextlib.suppress(OSError):
            folder.rmdir()
