"""The episode store of a sweep folder: ``episodes.jsonl``, trajectories, ``config.json``, the lock.

Only the parent process writes here (workers return results). ``config.json`` holds the sweep's
settings and its identity (:mod:`slim_fg.benchmark.identity`); ``--force-new`` moves an old
sweep's files into ``archive/`` (:func:`archive_sweep`). Imports nothing of the benchmark package
but :mod:`slim_fg.benchmark.config`.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import tempfile
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from slim_fg.benchmark.config import BenchmarkError
from slim_fg.io_utils import atomic_write

logger = logging.getLogger(__name__)

EPISODES_FILE = "episodes.jsonl"
LOCK_FILE = ".lock"
TRAJECTORY_DIR = "trajectories"
CONFIG_FILE = "config.json"
ARCHIVE_DIR = "archive"


def jsonable(value: Any) -> Any:
    """``value`` with numpy scalars/arrays turned into plain Python (for ``json.dumps``); a
    non-finite number inside a list (a blind turn's NaN view mass) becomes None. Top-level fields
    are left as they are: :func:`~slim_fg.benchmark.harness.make_record` checks those."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [None if isinstance(v, float) and not math.isfinite(v) else jsonable(v) for v in value]
    return value



# --- episodes file -----------------------------------------------------------------------------


class EpisodeStore:
    """The append-only ``episodes.jsonl`` of a sweep.

    Parameters
    ----------
    path : the file; created (with its folder) on the first append.

    Notes
    -----
    Only the process that owns the store writes to it; each :meth:`append` writes one full line,
    flushes and fsyncs before returning, so a record that was appended survives a kill.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)

    def load(self, repair: bool = True) -> dict[str, dict]:
        """Read every record, keyed by episode key (later duplicates are ignored).

        Parameters
        ----------
        repair : mend a last line left unfinished by an interrupted write: one that is not
            valid JSON is cut off the file, one that is valid only lacks its newline, which is
            added. With False the file is left as it is (and such a broken line skipped).

        Returns
        -------
        ``{key: record}`` in file order.

        Raises
        ------
        BenchmarkError
            For a malformed line other than an unfinished last one, or a record without a
            ``key``; the message names the file and line.
        """
        if not self.path.exists():
            return {}
        data = self.path.read_bytes()
        lines = data.split(b"\n")
        tail = lines.pop()  # b"" when the file ends with a newline, else an unfinished line
        records: dict[str, dict] = {}
        for number, raw in enumerate(lines, start=1):
            if raw.strip():
                self._add(records, self._parse(raw, number), number)
        if tail.strip():
            number = len(lines) + 1
            try:
                record = self._parse(tail, number)
            except BenchmarkError:
                logger.warning("%s:%d: dropping a truncated last line", self.path, number)
                fix, keep = b"", len(data) - len(tail)
            else:
                self._add(records, record, number)
                fix, keep = b"\n", len(data)
            if repair:
                with open(self.path, "r+b") as handle:
                    handle.truncate(keep)
                    handle.seek(keep)
                    handle.write(fix)
                    handle.flush()
                    os.fsync(handle.fileno())
        return records

    def _parse(self, raw: bytes, number: int) -> dict:
        try:
            record = json.loads(raw)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise BenchmarkError(f"{self.path}:{number}: malformed JSON line ({exc})") from None
        if not isinstance(record, dict) or not isinstance(record.get("key"), str):
            raise BenchmarkError(f"{self.path}:{number}: record without a 'key' field")
        return record

    def _add(self, records: dict[str, dict], record: dict, number: int) -> None:
        if record["key"] in records:
            logger.warning("%s:%d: duplicate key %s ignored", self.path, number, record["key"])
        else:
            records[record["key"]] = record

    def append(self, record: Mapping[str, Any]) -> None:
        """Append one record as a JSON line, flushed and fsynced."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        line = json.dumps(jsonable(record), sort_keys=True, allow_nan=False) + "\n"
        with open(self.path, "a", encoding="utf-8") as handle:
            handle.write(line)
            handle.flush()
            os.fsync(handle.fileno())


def load_records(path: str | os.PathLike[str]) -> list[dict]:
    """The records of an ``episodes.jsonl`` file (read only; a truncated last line is skipped)."""
    return list(EpisodeStore(path).load(repair=False).values())


def write_trajectory(out_dir: Path, key: str, result: Mapping[str, Any]) -> Path:
    """Write ``out_dir/trajectories/<key>.json`` (trajectory and view poses), atomically."""
    path = out_dir / TRAJECTORY_DIR / f"{key}.json"
    payload = {
        "key": key,
        "trajectory": jsonable(result.get("trajectory", [])),
        "view_poses": jsonable(result.get("view_poses", [])),
    }
    with atomic_write(path) as handle:
        json.dump(payload, handle)
    return path


def read_trajectory(out_dir: str | os.PathLike[str], key: str) -> dict | None:
    """The trajectory side file of ``key``, or None if there is none."""
    path = Path(out_dir) / TRAJECTORY_DIR / f"{key}.json"
    if not path.is_file():
        return None
    with open(path, encoding="utf-8") as handle:
        payload: dict = json.load(handle)
    return payload


@contextlib.contextmanager
def sweep_lock(out_dir: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``out_dir`` (``out_dir/.lock``) so two sweeps never share it.

    Raises :class:`BenchmarkError` at once if another process holds it. Where ``fcntl`` is
    missing (Windows) no lock is taken.
    """
    try:
        import fcntl
    except ImportError:
        yield
        return
    with open(out_dir / LOCK_FILE, "a") as handle:
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise BenchmarkError(
                f"{out_dir}: another slim-fg bench is running on this folder"
            ) from None
        try:
            yield
        finally:
            fcntl.flock(handle.fileno(), fcntl.LOCK_UN)



# --- the folder --------------------------------------------------------------------------------


def check_output_dir(out_dir: str | os.PathLike[str]) -> None:
    """Check that ``out_dir`` can hold a sweep, creating nothing: an existing folder must be
    writable, a missing one must have a writable folder as its nearest existing parent.

    Raises :class:`BenchmarkError` naming the path otherwise. (A temporary file is made and
    removed to test writing, so a read-only file system is caught even for root.)
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise BenchmarkError(f"--out {out}: exists and is not a folder")
    probe = out
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise BenchmarkError(f"--out {out}: cannot create it, {probe} is not a folder")
    try:
        fd, name = tempfile.mkstemp(prefix=".slim-fg-probe.", dir=probe)
        os.close(fd)
        os.unlink(name)
    except OSError as exc:
        where = "" if probe == out else f" (in {probe})"
        raise BenchmarkError(
            f"--out {out}: cannot write there{where}: {exc.strerror or exc}"
        ) from None
    for name in (EPISODES_FILE, CONFIG_FILE):
        if (out / name).exists() and not (out / name).is_file():
            raise BenchmarkError(f"--out {out}: {out / name} is not a file")


def read_sweep_config(out_dir: str | os.PathLike[str]) -> dict[str, Any] | None:
    """The folder's ``config.json`` (None if there is none; BenchmarkError if unreadable)."""
    path = Path(out_dir) / CONFIG_FILE
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise BenchmarkError(
            f"{path}: cannot read the sweep's configuration ({exc}); move the folder aside or "
            "use --force-new"
        ) from None
    if not isinstance(data, dict):
        raise BenchmarkError(f"{path}: not a sweep configuration (expected a JSON object)")
    return data


def write_sweep_config(out_dir: str | os.PathLike[str], payload: Mapping[str, Any]) -> Path:
    """Write ``config.json`` atomically (NaN and infinity refused)."""
    path = Path(out_dir) / CONFIG_FILE
    with atomic_write(path) as handle:
        json.dump(jsonable(payload), handle, indent=2, allow_nan=False)
        handle.write("\n")
    return path


def sweep_files(out_dir: str | os.PathLike[str]) -> list[Path]:
    """The files and folders a sweep wrote into ``out_dir`` (that exist), in name order."""
    out = Path(out_dir)
    names = {EPISODES_FILE, CONFIG_FILE, TRAJECTORY_DIR, "table.md", "table.csv"}
    found = [out / n for n in names if (out / n).exists()]
    found += [p for p in out.glob("*.png") if p.name.startswith(("paths", "metrics"))]
    return sorted(found)


def archive_sweep(out_dir: str | os.PathLike[str], tag: str) -> Path | None:
    """Move the sweep's files into ``out_dir/archive/<UTC time>-<tag>/`` (for ``--force-new``).

    Nothing is deleted; other files in ``out_dir`` stay. Returns the archive folder, or None if
    there was nothing to move.
    """
    out = Path(out_dir)
    files = sweep_files(out)
    if not files:
        return None
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    target = out / ARCHIVE_DIR / f"{stamp}-{tag}"
    suffix = 1
    while target.exists():
        suffix += 1
        target = out / ARCHIVE_DIR / f"{stamp}-{tag}-{suffix}"
    target.mkdir(parents=True)
    for path in files:
        os.replace(path, target / path.name)
    return target
