"""Worker processes that die with their parent and stay quiet on Ctrl-C.

:func:`worker_pool` is a :class:`concurrent.futures.ProcessPoolExecutor` (``forkserver`` on POSIX)
whose workers

- ignore SIGINT: Ctrl-C in a terminal signals the whole process group, and only the parent
  should react (one line, exit 130) instead of every worker printing a traceback;
- watch their parent: a daemon thread ends the worker (``os._exit``) within
  :data:`WATCH_INTERVAL_S` of the parent's death, even a SIGKILL, which no ``finally`` or
  ``atexit`` sees (the workers' own parent is the forkserver, so ``PR_SET_PDEATHSIG`` would
  not fire). On Linux the thread waits on a pidfd of the parent, elsewhere it polls.

Leaving the ``with`` block normally shuts the pool down (waiting for running tasks); leaving it
by an exception (KeyboardInterrupt included) cancels what is queued and terminates the workers
at once, without waiting. The benchmark and ``kb build`` use it.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import select
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from typing import Any

#: Seconds between two looks at the parent where no pidfd is available.
WATCH_INTERVAL_S = 0.5


def mp_context() -> Any:
    """``forkserver`` where available (no fork of a parent that holds threads), else ``spawn``."""
    if sys.platform != "win32" and "forkserver" in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("forkserver")
    return multiprocessing.get_context("spawn")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:  # a killed parent whose own parent has not reaped it yet is a zombie
        with open(f"/proc/{pid}/stat", encoding="ascii") as handle:
            return handle.read().rpartition(")")[2].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def _watch_parent(pid: int) -> None:
    pidfd = None
    if hasattr(os, "pidfd_open"):
        with contextlib.suppress(OSError):
            pidfd = os.pidfd_open(pid)
    if pidfd is not None and _alive(pid):
        poller = select.poll()
        poller.register(pidfd, select.POLLIN)
        while not poller.poll():  # readable once the process has exited
            pass
    else:
        while _alive(pid):
            time.sleep(WATCH_INTERVAL_S)
    os._exit(1)


def guard_worker(parent_pid: int) -> None:
    """Make this process a quiet, parent-bound worker (see the module docstring)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(
        target=_watch_parent, args=(parent_pid,), name="parent-watch", daemon=True
    ).start()


def _init(parent_pid: int, initializer: Callable[..., Any] | None, initargs: tuple) -> None:
    guard_worker(parent_pid)
    if initializer is not None:
        initializer(*initargs)


def terminate_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel the queued tasks and end the workers now (SIGTERM, then SIGKILL after 2 s)."""
    processes = list(getattr(pool, "_processes", {}).values())  # no public API before 3.14
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        with contextlib.suppress(Exception):
            process.terminate()
    deadline = time.monotonic() + 2.0
    for process in processes:
        with contextlib.suppress(Exception):
            process.join(max(0.0, deadline - time.monotonic()))
            if process.is_alive():
                process.kill()
                process.join(1.0)


def guarded_pool(
    jobs: int,
    initializer: Callable[..., Any] | None = None,
    initargs: tuple = (),
    context: Any = None,
) -> ProcessPoolExecutor:
    """A process pool of ``jobs`` guarded workers (see the module docstring), started with
    ``context`` (default :func:`mp_context`); ``initializer(*initargs)`` runs in each worker
    after the guard. End it with :func:`terminate_pool` on an error or interrupt."""
    return ProcessPoolExecutor(
        max_workers=jobs,
        mp_context=context if context is not None else mp_context(),
        initializer=_init,
        initargs=(os.getpid(), initializer, initargs),
    )


@contextlib.contextmanager
def worker_pool(
    jobs: int, initializer: Callable[..., Any] | None = None, initargs: tuple = ()
) -> Iterator[ProcessPoolExecutor]:
    """:func:`guarded_pool` as a context: shut down on success, terminated on any exception."""
    pool = guarded_pool(jobs, initializer, initargs)
    try:
        yield pool
    except BaseException:
        terminate_pool(pool)
        raise
    pool.shutdown(wait=True, cancel_futures=True)
