"""Executors: run episode specs and yield their outcomes as they finish.

Input: :class:`~slim_fg.benchmark.config.EpisodeSpec` list, an episode function and a
:class:`~slim_fg.benchmark.config.BenchmarkConfig` (``jobs``, ``executor``, ``scheduler``).
Output: an iterator of :class:`EpisodeOutcome`, in completion order. Workers only compute; the
caller (the harness, in the parent process) is the only writer of the episodes file.

Three ways to run:

- ``jobs == 1`` with the process executor: in this process, one after another (no pickling, easy
  to debug).
- ``executor="process"``: a :class:`concurrent.futures.ProcessPoolExecutor` of ``jobs`` workers
  started with the ``forkserver`` method (no fork of a parent that holds threads), on POSIX,
  from :func:`slim_fg.workers.worker_pool`: the workers ignore Ctrl-C (the parent handles it and
  terminates them) and end themselves within a second of the parent's death, even a SIGKILL.
- ``executor="dask"``: a :class:`dask.distributed.Client` on ``scheduler`` (or on a local cluster
  of ``jobs`` single-threaded worker processes when no address is given); results come back
  through ``dask.distributed.as_completed``. The episode function must be importable on the
  workers (install slim-fg there). A local cluster's worker processes end with the parent (Dask's
  nanny ties them to it). :func:`check_executor` tests, before any episode, that Dask is
  installed and that a scheduler address answers Dask's handshake (within
:data:`CONNECT_TIMEOUT_S`).
"""

from __future__ import annotations

import asyncio
import functools
import logging
import os
import socket
import time
import uuid
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor, as_completed
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from slim_fg.benchmark.config import BenchmarkError
from slim_fg.io_utils import file_sha256
from slim_fg.workers import worker_pool

if TYPE_CHECKING:
    from slim_fg.benchmark.config import BenchmarkConfig, EpisodeFn, EpisodeSpec

logger = logging.getLogger(__name__)

#: Seconds to wait for a Dask scheduler to answer before giving up.
CONNECT_TIMEOUT_S = 3.0

#: Dask settings of the local cluster's workers. An episode is pure Python and numpy in the
#: worker's task thread; by default the worker's event loop takes the GIL from it every 20 ms
#: (tick), samples its stack every 10 ms (statistical profiler) and polls the system and memory
#: every 0.5 s / 0.1 s, which made the same episodes about 1.2-1.4x slower in a worker than in a
#: plain process (1.1x with these; tools/bench_executors.py). A remote cluster's workers take
#: the same settings from their environment (docs/benchmark.md, Sweeps on a cluster).
LOCAL_CLUSTER_CONFIG: dict[str, Any] = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "5s",
}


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


def on_worker(spec: EpisodeSpec) -> EpisodeSpec:
    """``spec`` with its scene and KB files' paths made absolute, for a worker in another folder.

    A Dask worker runs in its own working directory (often on another machine), so a relative
    ``--scene maps/x.yaml`` would name another file there, or none. The record keeps the path as
    given (the caller records the original spec), so a sweep's records do not depend on the
    executor.
    """
    kb_path = None if spec.kb_path is None else _absolute(spec.kb_path)
    return replace(spec, scene_path=_absolute(spec.scene_path), kb_path=kb_path)


def _absolute(path: str) -> str:
    """The absolute path of an existing file; anything else as it is (a bundled scene's name,
    such as ``apartment``, is resolved by the worker's own installation)."""
    return os.path.abspath(path) if os.path.isfile(path) else path


class WorkerMismatchError(BenchmarkError):
    """A Dask worker does not see what the sweep was planned with (another slim-fg version,
    or another or no scene / knowledge-base / vocabulary file at the path)."""


@dataclass(frozen=True)
class WorkerCheck:
    """What a Dask worker must see as the submitting machine does.

    Attributes
    ----------
    version : slim-fg's version.
    files : ``(what, path, sha256)`` of the files an episode reads: the scene (when it is a
        file here), the knowledge base (``--kb`` or the bundled one) and the bundled vocabulary.
    """

    version: str
    files: tuple[tuple[str, str, str], ...]


def worker_check(spec: EpisodeSpec) -> WorkerCheck:
    """The :class:`WorkerCheck` of ``spec`` (as :func:`on_worker` sends it), from this machine."""
    from slim_fg import __version__
    from slim_fg.paths import default_kb_path, default_vocabulary_path

    kb = spec.kb_path if spec.kb_path is not None else str(default_kb_path())
    files = [("knowledge base", kb), ("vocabulary", str(default_vocabulary_path()))]
    if os.path.isfile(spec.scene_path):
        files.insert(0, ("scene", spec.scene_path))
    return WorkerCheck(__version__, tuple((what, path, _sha256(path)) for what, path in files))


def checked_episode(
    episode_fn: EpisodeFn, spec: EpisodeSpec, check: WorkerCheck
) -> tuple[dict, float]:
    """:func:`timed_episode` on a Dask worker, once the worker is seen to have ``check``'s
    slim-fg version and files (:class:`WorkerMismatchError` naming what differs otherwise).

    The bundled KB and vocabulary are compared at the worker's own install paths, so they may
    live elsewhere there; the scene and ``--kb`` files must be at the paths ``spec`` gives.
    """
    from slim_fg import __version__
    from slim_fg.paths import default_kb_path, default_vocabulary_path

    bundled = {"vocabulary": str(default_vocabulary_path())}
    if spec.kb_path is None:
        bundled["knowledge base"] = str(default_kb_path())
    problems = (
        [] if __version__ == check.version else [f"slim-fg {__version__}, not {check.version}"]
    )
    for what, path, expected in check.files:
        here = bundled.get(what, path)
        try:
            found = _sha256(here)
        except OSError:
            problems.append(f"no {what} file {here}")
            continue
        if found != expected:
            problems.append(f"another {what} {here} (sha256 {found[:12]}, not {expected[:12]})")
    if problems:
        raise WorkerMismatchError(
            f"the worker on {socket.gethostname()} has {'; '.join(problems)}; install the same "
            "slim-fg on every worker and give it the files at the same paths (docs/benchmark.md, "
            "Sweeps on a cluster)"
        )
    return timed_episode(episode_fn, spec)


def _sha256(path: str) -> str:
    """sha256 of a file, cached per (path, size, mtime) in this process (OSError if missing)."""
    stat = os.stat(path)
    return _sha256_of(path, stat.st_size, stat.st_mtime_ns)


@functools.lru_cache(maxsize=64)
def _sha256_of(path: str, size: int, mtime_ns: int) -> str:
    return file_sha256(path)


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


def run_process_pool(
    specs: Sequence[EpisodeSpec], episode_fn: EpisodeFn, jobs: int
) -> Iterator[EpisodeOutcome]:
    """Run the episodes on ``jobs`` local worker processes, yielding as they finish."""
    if not specs:
        return
    with worker_pool(min(jobs, len(specs))) as pool:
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
    import dask.config
    from dask.distributed import Client, LocalCluster
    from dask.distributed import as_completed as dask_as_completed

    # Dask logs its own INFO lines (cluster start, every connection) and, when a Ctrl-C stops
    # workers mid-episode, ERROR tracebacks from its nannies: keep them for -v only (a failed
    # episode is reported through its future, not through Dask's log).
    verbose = logging.getLogger().getEffectiveLevel() <= logging.INFO
    quiet = logging.INFO if verbose else logging.CRITICAL
    logging.getLogger("distributed").setLevel(quiet)
    cluster = None
    if scheduler is None:
        with dask.config.set(LOCAL_CLUSTER_CONFIG):  # the nannies pass it to their workers
            cluster = LocalCluster(
                n_workers=jobs,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",  # no fixed port: two sweeps at once do not collide
                silence_logs=quiet,
            )
        client = Client(cluster)
    else:
        timeout = f"{CONNECT_TIMEOUT_S}s"
        try:  # the comm timeout bounds the handshake too (a port that accepts, then is silent)
            with dask.config.set({"distributed.comm.timeouts.connect": timeout}):
                client = Client(scheduler, timeout=timeout)
        except Exception as exc:  # refused, timed out, or something else answered
            reason = " ".join(f"{type(exc).__name__}: {exc}".split())
            raise BenchmarkError(
                f"cannot connect to the Dask scheduler at {scheduler} "
                f"({reason if len(reason) <= 120 else reason[:117] + '...'})"
            ) from None
    try:
        run = uuid.uuid4().hex[:8]  # task keys unique to this run: two sweeps never share one
        futures = {}
        for spec in specs:
            sent = on_worker(spec)
            task = client.submit(
                checked_episode,
                episode_fn,
                sent,
                worker_check(sent),
                key=f"{spec.key}-{run}",
                pure=False,
            )
            futures[task] = spec
        # A task whose worker dies is run again elsewhere by the scheduler (up to its
        # distributed.scheduler.allowed-failures, 3 by default, then KilledWorker); its future
        # completes once either way, so every episode comes back exactly once. Results are
        # gathered on the client's event loop as tasks finish (with_results), not by one
        # blocking round trip per episode from this thread.
        done = dask_as_completed(list(futures), with_results=True, raise_errors=False)
        for future, value in done:
            spec = futures.pop(future)
            if future.status == "finished":
                result, wall_time_s = value
                outcome = EpisodeOutcome(spec, result, None, wall_time_s)
            else:  # the episode raised, KilledWorker, or cancelled: result() raises it here
                try:
                    future.result()
                except Exception as exc:
                    outcome = EpisodeOutcome(spec, None, _describe(exc), 0.0)
                else:
                    outcome = EpisodeOutcome(spec, None, f"task {future.status}", 0.0)
            future.release()
            yield outcome
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _host_port(address: str) -> tuple[str, int] | None:
    """``(host, port)`` of a ``tcp://`` / ``tls://`` (or bare ``host:port``) address, None for
    other protocols; BenchmarkError if it has no valid port."""
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    if scheme not in ("tcp", "tls"):
        return None
    host, _, port = rest.rstrip("/").rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise BenchmarkError(
            f"--scheduler {address!r}: expected tcp://HOST:PORT (e.g. tcp://127.0.0.1:8786)"
        )
    return host.strip("[]"), int(port)


def check_executor(config: BenchmarkConfig) -> None:
    """Before any episode: Dask is importable and a scheduler address accepts a connection.

    Raises :class:`BenchmarkError` (one line) otherwise, within about
    :data:`CONNECT_TIMEOUT_S` for an address that does not answer.
    """
    if config.executor != "dask":
        return
    try:
        import dask.distributed  # noqa: F401
    except ImportError as exc:
        raise BenchmarkError(
            f"--executor dask needs dask.distributed ({exc}); pip install 'dask[distributed]'"
        ) from None
    if config.scheduler is None:
        return
    where = _host_port(config.scheduler)
    try:
        if where is not None:  # a refused port fails at once, without Dask's retries
            with socket.create_connection(where, timeout=CONNECT_TIMEOUT_S):
                pass
        # Dask's own handshake, which Dask does not time out (a port that accepts, then is
        # silent, would hang the Client), run in a thread so a caller's event loop is no matter.
        with ThreadPoolExecutor(1) as thread:
            thread.submit(asyncio.run, _handshake(config.scheduler)).result()
    except Exception as exc:
        if isinstance(exc, TimeoutError):
            reason = f"no answer within {CONNECT_TIMEOUT_S:g} s"
        elif isinstance(exc, OSError) and exc.strerror:
            reason = exc.strerror
        else:
            reason = " ".join(f"{type(exc).__name__}: {exc}".split())[:120]
        raise BenchmarkError(
            f"cannot reach the Dask scheduler at {config.scheduler} ({reason}); start one "
            "(`dask scheduler`) or leave --scheduler out for a local cluster"
        ) from None


async def _handshake(address: str) -> None:
    """Open and close one Dask comm to ``address`` within :data:`CONNECT_TIMEOUT_S`."""
    from distributed.comm import connect

    comm = await asyncio.wait_for(connect(address, timeout=CONNECT_TIMEOUT_S), CONNECT_TIMEOUT_S)
    await comm.close()


def run_episodes(
    specs: Sequence[EpisodeSpec], episode_fn: EpisodeFn, config: BenchmarkConfig
) -> Iterator[EpisodeOutcome]:
    """Run ``specs`` the way ``config`` asks (see the module docstring)."""
    if config.executor == "dask":
        return run_dask(specs, episode_fn, config.scheduler, int(config.jobs))
    if int(config.jobs) == 1:
        return run_serial(specs, episode_fn)
    return run_process_pool(specs, episode_fn, int(config.jobs))
