"""Benchmark harness: run the (scene, target, method, trial) episodes of a plan, keep every result.

Input: a :class:`~slim_fg.benchmark.config.BenchmarkConfig` (scenes, targets, methods, trials, seed, executor) and an
episode function with the signature of :func:`slim_fg.search.episode.run_episode`.
Output: ``DIR/episodes.jsonl`` (one JSON object per finished episode, appended and fsynced by the
parent process at once), ``DIR/trajectories/<key>.json`` for trial 0, and the report files of
:mod:`slim_fg.benchmark.report` (tables and figures).

Trials follow the paper (Sec. "Simulation Experiments"): every trial starts at the scene's start
pose; trial ``k`` puts the target at placement ``k mod n_placements`` (each target has equally
possible locations) and runs with a seed derived from ``(seed, scene, target, trial)`` only, so
every method sees exactly the same trial conditions.

Resume semantics: each record carries an episode key ``scene__target__method__tNNN`` and the
sweep's ``config_hash`` (:mod:`slim_fg.benchmark.identity`). A rerun with the same ``DIR`` and
the same identity reads the file, skips every key it holds and runs the rest; another identity,
or records without or with another hash, are refused (:func:`open_sweep`) unless ``force_new``
moves the old sweep into ``DIR/archive/``. A last line cut short by a kill is dropped (and the
file truncated back to its last complete line); any other malformed line is an error naming the
file and line. Every input is checked before the first episode.
"""

from __future__ import annotations

import importlib
import logging
import math
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from slim_fg import __version__
from slim_fg.benchmark.config import (
    BenchmarkConfig,
    BenchmarkError,
    EpisodeFn,
    EpisodeSpec,
    PlacementsFn,
    TargetsFn,
)
from slim_fg.benchmark.executors import check_executor
from slim_fg.benchmark.identity import SweepIdentity, sweep_identity
from slim_fg.benchmark.metrics import UNSEARCHABLE
from slim_fg.benchmark.plan import (
    check_inputs,
    plan_sweep,
    scene_paths,
    scene_placements,
    scene_target_classes,
    scene_time_model,
)
from slim_fg.benchmark.resume import open_sweep, plan_extent, remove_if_unused
from slim_fg.benchmark.store import (
    EPISODES_FILE,
    EpisodeStore,
    check_output_dir,
    jsonable,
    sweep_lock,
    write_sweep_config,
    write_trajectory,
)

logger = logging.getLogger(__name__)

#: Fields every episode result must carry (the metrics of Table I).
REQUIRED_EPISODE_FIELDS: tuple[str, ...] = ("success", "views", "search_time_s", "path_length_m")

#: Fields of an episode result that are not copied into ``episodes.jsonl``.
DROPPED_EPISODE_FIELDS: tuple[str, ...] = ("trajectory",)


def make_record(spec: EpisodeSpec, result: Mapping[str, Any], wall_time_s: float) -> dict:
    """The ``episodes.jsonl`` record of one finished episode.

    The episode's fields (less the trajectory) plus the harness's own: ``key``, ``scene``
    (label), ``scene_path``, ``target``, ``method``, ``trial``, ``seed``, ``placement`` (these
    override the episode's fields of the same name), ``wall_time_s`` and, for an episode on an
    added placement (``--placements all``), ``placement_origin: "added"`` (the report gives it
    a row of its own).

    Raises
    ------
    BenchmarkError
        If a field of :data:`REQUIRED_EPISODE_FIELDS` is missing or invalid (``success`` not a
        bool, ``views`` not an int >= 0, a time or length not a finite number >= 0),
        ``oracle_path_length_m`` is present and neither a finite number >= 0 nor ``inf``
        (``inf``: an unsearchable episode, recorded as such; see :func:`_mark_unsearchable`), or
        ``planning_times_s`` (optional, seconds per planning step) is not a list of finite
        numbers >= 0.
    """
    if not isinstance(result, Mapping):
        raise BenchmarkError(f"episode {spec.key}: expected a dict, got {type(result).__name__}")
    missing = [name for name in REQUIRED_EPISODE_FIELDS if name not in result]
    if missing:
        raise BenchmarkError(f"episode {spec.key}: result lacks {missing}")
    record = {k: jsonable(v) for k, v in result.items() if k not in DROPPED_EPISODE_FIELDS}
    if not isinstance(record["success"], bool):
        raise BenchmarkError(
            f"episode {spec.key}: success must be a bool, got {result['success']!r}"
        )
    views = record["views"]
    if isinstance(views, bool) or not isinstance(views, int) or views < 0:
        raise BenchmarkError(f"episode {spec.key}: views must be an int >= 0, got {views!r}")
    oracle = record.get("oracle_path_length_m")
    if isinstance(oracle, float) and math.isinf(oracle) and oracle > 0:
        _mark_unsearchable(spec, record)
    for name in ("search_time_s", "path_length_m", "oracle_path_length_m"):
        if name not in record or (name == "oracle_path_length_m" and record[name] is None):
            continue
        value = record[name]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise BenchmarkError(f"episode {spec.key}: {name} must be a number, got {value!r}")
        if not math.isfinite(value) or value < 0:
            raise BenchmarkError(f"episode {spec.key}: {name} must be finite and >= 0, got {value}")
        record[name] = float(value)
    if record.get("planning_times_s") is not None:
        times = record["planning_times_s"]
        if not isinstance(times, list) or not all(
            isinstance(t, int | float) and not isinstance(t, bool) and math.isfinite(t) and t >= 0
            for t in times
        ):
            raise BenchmarkError(
                f"episode {spec.key}: planning_times_s must be a list of finite seconds >= 0, "
                f"got {times!r}"
            )
        record["planning_times_s"] = [float(t) for t in times]
    record.update(
        key=spec.key,
        scene=spec.scene,
        scene_path=spec.scene_path,
        target=spec.target,
        method=spec.method,
        trial=spec.trial,
        seed=spec.seed,
        placement=spec.placement,
        wall_time_s=float(wall_time_s),
    )
    if spec.added:
        record["placement_origin"] = "added"
    return record


def _mark_unsearchable(spec: EpisodeSpec, record: dict[str, Any]) -> None:
    """Turn the record of an episode whose oracle path is infinite into an unsearchable one.

    No free pose reachable from the start detects the target at this placement, so no method
    can find it: the record keeps the episode's views, time and path, with ``success`` False,
    ``termination`` ``"unsearchable"`` (the episode's own in ``episode_termination``) and
    ``oracle_path_length_m`` None (JSON has no infinity). SPL and path / oracle leave it out.
    """
    logger.warning(
        "episode %s: no reachable pose can detect %s at placement %d; recorded as unsearchable "
        "(run `slim-fg scene check %s`)",
        spec.key,
        spec.target,
        spec.placement,
        spec.scene_path,
    )
    record["episode_termination"] = record.get("termination")
    record["episode_success"] = record["success"]
    record.update(success=False, termination=UNSEARCHABLE, oracle_path_length_m=None)


# --- running -----------------------------------------------------------------------------------


def load_callable(spec: str) -> Callable[..., Any]:
    """The function named by ``"package.module:function"``."""
    module_name, sep, attribute = spec.partition(":")
    if not sep or not module_name or not attribute:
        raise BenchmarkError(f"expected 'module:function', got {spec!r}")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise BenchmarkError(f"cannot import {module_name!r} for {spec!r}: {exc}") from exc
    function = getattr(module, attribute, None)
    if not callable(function):
        raise BenchmarkError(f"{module_name!r} has no function {attribute!r}")
    return function


def default_episode_fn() -> EpisodeFn:
    """:func:`slim_fg.search.episode.run_episode`, or BenchmarkError if it is not built."""
    try:
        from slim_fg.search.episode import run_episode
    except ImportError as exc:
        raise BenchmarkError(
            f"the search loop slim_fg.search.episode.run_episode is not available ({exc})"
        ) from exc
    return run_episode


@dataclass(frozen=True)
class BenchmarkResult:
    """What :func:`run_benchmark` did.

    Attributes
    ----------
    out_dir : the output folder.
    n_planned : episodes in the plan.
    n_skipped : episodes already in ``episodes.jsonl`` (not rerun).
    n_run : episodes run and recorded now.
    failed : ``{key: error message}`` of episodes that raised (not recorded; a rerun retries
        them).
    records : the records of the planned episodes found in ``episodes.jsonl`` after the run.
    wall_time_s : wall time of the run [s].
    outputs : report files written.
    config_hash : the sweep's configuration hash (:mod:`slim_fg.benchmark.identity`).
    archived : where ``force_new`` moved the previous sweep's files (None: nothing moved).
    skipped : ``(scene label, target)`` pairs the plan skipped (the home lacks the class).
    extended : how this run extended the folder's sweep (``trials 2 -> 6``; empty if not).
    """

    out_dir: Path
    n_planned: int
    n_skipped: int
    n_run: int
    failed: Mapping[str, str] = field(default_factory=dict)
    records: tuple[dict, ...] = ()
    wall_time_s: float = 0.0
    outputs: tuple[Path, ...] = ()
    config_hash: str = ""
    archived: Path | None = None
    skipped: tuple[tuple[str, str], ...] = ()
    extended: tuple[str, ...] = ()

    @property
    def complete(self) -> bool:
        """True if every planned episode is recorded."""
        return len(self.records) == self.n_planned


def run_benchmark(
    config: BenchmarkConfig,
    out_dir: str | os.PathLike[str],
    *,
    episode_fn: EpisodeFn | None = None,
    n_placements: PlacementsFn = scene_placements,
    progress: bool | None = None,
    report: bool = True,
    force_new: bool = False,
    targets_fn: TargetsFn = scene_target_classes,
    home_sets: Mapping[str, str] | None = None,
) -> BenchmarkResult:
    """Run every episode of ``config`` not yet in ``out_dir/episodes.jsonl``, then report.

    Everything is checked before the first episode (the output folder, the KB, the scenes, the
    targets, the variant, the executor; see :func:`slim_fg.benchmark.plan.check_inputs`), and a
    folder that holds episodes of another configuration is refused (see
    :mod:`slim_fg.benchmark.identity`); a failed check leaves nothing behind.

    Parameters
    ----------
    config : the sweep.
    out_dir : output folder (created).
    episode_fn : the episode function (default :func:`default_episode_fn`). With ``jobs > 1``
        or dask it must be importable by name (a module-level function), as it is pickled.
    n_placements : ``(scene_path, target) -> indices or count`` (default: the searchable
        placements of the scene file, :func:`scene_placements`); it raises
        :class:`~slim_fg.benchmark.config.MissingTargetError` for a home without the class.
    progress : show a tqdm bar on stderr; None shows it only when stderr is a terminal (the
        CLI ends with one summary line either way).
    report : write tables and figures (:func:`slim_fg.benchmark.report.write_report`).
    force_new : start afresh: move a previous sweep's files in ``out_dir`` to
        ``out_dir/archive/<UTC time>-<config hash>/`` (nothing is deleted) instead of resuming.
    targets_fn : ``scene_path -> target classes`` of a home, for ``config.targets`` None
        (default: the scene file's, :func:`~slim_fg.benchmark.plan.scene_target_classes`).
    home_sets : ``{scene label: home set}`` for the report (default: the folder holding each
        scene file; :func:`slim_fg.benchmark.homesets.home_set_of`).

    Returns
    -------
    BenchmarkResult. Episodes that raised are listed in ``failed`` and not recorded.

    Raises
    ------
    BenchmarkError
        For an invalid input or output folder, or a folder holding another configuration's
        episodes (the message says what differs and how to start a new folder).
    """
    started = time.perf_counter()
    out = Path(out_dir)
    check_output_dir(out)
    plan = plan_sweep(config, n_placements, targets=targets_fn)
    specs = list(plan.specs)
    function = episode_fn if episode_fn is not None else default_episode_fn()
    check_inputs(config, scenes=episode_fn is None)
    time_models = (
        {spec.scene: scene_time_model(spec.scene_path) for spec in specs}
        if episode_fn is None
        else {}
    )
    identity = sweep_identity(config, function, n_placements)
    check_executor(config)
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    try:
        with sweep_lock(out):
            store = EpisodeStore(out / EPISODES_FILE)
            extent = plan_extent(specs)
            done, identity, archived, extended = open_sweep(
                out, store, identity, force_new, extent
            )
            if extended:
                logger.info("extending the sweep in %s: %s", out, "; ".join(extended))
            write_sweep_config(
                out,
                {
                    "slim_fg_version": __version__,
                    **config.to_json(),
                    **identity.to_json(),
                    "plan_extent": extent,
                },
            )
            todo = [spec for spec in specs if spec.key not in done]
            n_skipped = len(specs) - len(todo)
            if n_skipped:
                logger.info(
                    "%s: %d of %d episodes already done", store.path, n_skipped, len(specs)
                )
            extra = len(set(done) - {spec.key for spec in specs})
            if extra:
                logger.info("%s holds %d episodes outside this plan (ignored)", store.path, extra)
            show = sys.stderr.isatty() if progress is None else progress
            failed = _run_and_record(
                todo, function, config, store, done, len(specs), show, identity, time_models
            )
            records = tuple(done[spec.key] for spec in specs if spec.key in done)
            outputs: tuple[Path, ...] = ()
            if report and records:
                from slim_fg.benchmark.report import write_report

                outputs = tuple(
                    write_report(
                        records,
                        out,
                        scene_paths=scene_paths(specs),
                        skipped=plan.skipped,
                        home_sets=home_sets,
                    )
                )
    except BaseException:
        if created:
            remove_if_unused(out)
        raise
    return BenchmarkResult(
        out_dir=out,
        n_planned=len(specs),
        n_skipped=n_skipped,
        n_run=len(todo) - len(failed),
        failed=failed,
        records=records,
        wall_time_s=time.perf_counter() - started,
        outputs=outputs,
        config_hash=identity.config_hash,
        archived=archived,
        skipped=plan.skipped,
        extended=tuple(extended),
    )


def _run_and_record(
    todo: Sequence[EpisodeSpec],
    episode_fn: EpisodeFn,
    config: BenchmarkConfig,
    store: EpisodeStore,
    done: dict[str, dict],
    n_total: int,
    show_progress: bool,
    identity: SweepIdentity,
    time_models: Mapping[str, Mapping[str, float]],
) -> dict[str, str]:
    """Run ``todo``; append each good result to ``store`` and ``done`` as it arrives.

    Returns ``{key: error message}`` of the episodes that raised or returned a bad result.
    """
    from tqdm import tqdm

    from slim_fg.benchmark.executors import run_episodes

    failed: dict[str, str] = {}
    with tqdm(
        total=n_total,
        initial=n_total - len(todo),
        desc="bench",
        unit="episode",
        disable=not show_progress,
        file=sys.stderr,
        dynamic_ncols=True,
    ) as bar:
        for outcome in run_episodes(todo, episode_fn, config):
            bar.update(1)
            spec = outcome.spec
            if outcome.error is not None or outcome.result is None:
                failed[spec.key] = outcome.error or "no result"
                logger.error("episode %s failed: %s", spec.key, failed[spec.key])
                continue
            try:
                record = make_record(spec, outcome.result, outcome.wall_time_s)
                record.update(
                    time_models.get(spec.scene, {}),
                    config_hash=identity.config_hash,
                    scene_sha256=identity.scene_sha256(spec.scene),
                )
            except BenchmarkError as exc:
                failed[spec.key] = str(exc)
                logger.error("%s", exc)
                continue
            if spec.trial == 0:
                write_trajectory(store.path.parent, spec.key, outcome.result)
            store.append(record)
            done[spec.key] = record
            bar.set_postfix_str(spec.key, refresh=False)
    return failed


