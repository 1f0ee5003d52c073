"""Executors: run episode specs and yield their outcomes as they finish.

Input: :class:`~slim_fg.benchmark.config.EpisodeSpec` list, an episode function and a
:class:`~slim_fg.benchmark.config.BenchmarkConfig` (``jobs``, ``executor``, ``scheduler``).
Output: an iterator of :class:`EpisodeOutcome`, in completion order. Workers only compute; the
caller (the harness, in the parent process) is the only writer of the episodes file.

Three ways to run:

- ``jobs == 1`` with the process executor: in this process, one after another (no pickling, easy
  to debug).
- ``executor="process"``: a :class:`concurrent.futures.ProcessPoolExecutor` of ``jobs`` workers
  started with the ``forkserver`` method (no fork of a parent that holds threads), on POSIX.
- ``executor="dask"``: a :class:`dask.distributed.Client` on ``scheduler`` (or on a local cluster
  of ``jobs`` single-threaded worker processes when no address is given); results come back
  through ``dask.distributed.as_completed``. The episode function must be importable on the
  workers (install slim-fg there).
"""

from __future__ import annotations

import logging
import multiprocessing
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from slim_fg.benchmark.config import BenchmarkConfig, EpisodeFn, EpisodeSpec

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class EpisodeOutcome:
    """One finished episode.

    Attributes
    ----------
    spec : what ran.
    result : the episode function's dict (None if it raised).
    error : ``"ExceptionType: message"`` if it raised (None otherwise).
    wall_time_s : wall time of the episode function in its worker [s] (0 if it raised).
    """

    spec: EpisodeSpec
    result: Mapping[str, Any] | None
    error: str | None
    wall_time_s: float


def timed_episode(episode_fn: EpisodeFn, spec: EpisodeSpec) -> tuple[dict, float]:
    """Run one episode; return its result and its wall time [s].

    The trajectory is dropped from the result of trials other than 0 (only trial 0's are kept),
    so it is not shipped back from the worker.
    """
    started = time.perf_counter()
    args = (spec.scene_path, spec.target, spec.method, spec.seed, spec.placement, spec.kb_path)
    # Only a non-default variant is passed, so episode functions without the keyword still work.
    extra = {} if spec.variant == "default" else {"variant": spec.variant}
    result = dict(episode_fn(*args, **extra))
    wall_time_s = time.perf_counter() - started
    if spec.trial != 0:
        result.pop("trajectory", None)
    return result, wall_time_s


def _describe(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


def run_serial(specs: Sequence[EpisodeSpec], episode_fn: EpisodeFn) -> Iterator[EpisodeOutcome]:
    """Run the episodes here, one after another."""
    for spec in specs:
        try:
            result, wall_time_s = timed_episode(episode_fn, spec)
        except Exception as exc:  # an episode's failure is reported, not fatal to the sweep
            logger.debug("episode %s raised", spec.key, exc_info=True)
            yield EpisodeOutcome(spec, None, _describe(exc), 0.0)
        else:
            yield EpisodeOutcome(spec, result, None, wall_time_s)


def _mp_context() -> Any:
    if sys.platform != "win32" and "forkserver" in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("forkserver")
    return multiprocessing.get_context("spawn")


def run_process_pool(
    specs: Sequence[EpisodeSpec], episode_fn: EpisodeFn, jobs: int
) -> Iterator[EpisodeOutcome]:
    """Run the episodes on ``jobs`` local worker processes, yielding as they finish."""
    if not specs:
        return
    pool = ProcessPoolExecutor(max_workers=min(jobs, len(specs)), mp_context=_mp_context())
    try:
        futures: dict[Future, EpisodeSpec] = {
            pool.submit(timed_episode, episode_fn, spec): spec for spec in specs
        }
        for future in as_completed(futures):
            spec = futures[future]
            exc = future.exception()
            if exc is not None:
                yield EpisodeOutcome(spec, None, _describe(exc), 0.0)
            else:
                result, wall_time_s = future.result()
                yield EpisodeOutcome(spec, result, None, wall_time_s)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def run_dask(
    specs: Sequence[EpisodeSpec], episode_fn: EpisodeFn, scheduler: str | None, jobs: int
) -> Iterator[EpisodeOutcome]:
    """Run the episodes on a Dask cluster, yielding as they finish.

    Parameters
    ----------
    specs, episode_fn : what to run.
    scheduler : address of a running scheduler (``tcp://host:8786``); None starts a
        :class:`dask.distributed.LocalCluster` of ``jobs`` worker processes with one thread each
        (closed again at the end).
    jobs : workers of the local cluster (ignored with an address).
    """
    if not specs:
        return
    from dask.distributed import Client, LocalCluster
    from dask.distributed import as_completed as dask_as_completed

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        futures = {
            client.submit(timed_episode, episode_fn, spec, pure=False): spec for spec in specs
        }
        for future in dask_as_completed(list(futures)):
            spec = futures[future]
            if future.status == "error":
                yield EpisodeOutcome(spec, None, _describe(future.exception()), 0.0)
            else:
                result, wall_time_s = future.result()
                yield EpisodeOutcome(spec, result, None, wall_time_s)
            future.release()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_episodes(
    specs: Sequence[EpisodeSpec], episode_fn: EpisodeFn, config: BenchmarkConfig
) -> Iterator[EpisodeOutcome]:
    """Run ``specs`` the way ``config`` asks (see the module docstring)."""
    if config.executor == "dask":
        return run_dask(specs, episode_fn, config.scheduler, int(config.jobs))
    if int(config.jobs) == 1:
        return run_serial(specs, episode_fn)
    return run_process_pool(specs, episode_fn, int(config.jobs))
