"""The episode store of a sweep folder: ``episodes.jsonl``, trajectories, the folder lock.

Only the parent process writes here (workers return results). Imports nothing of the benchmark
package but :mod:`slim_fg.benchmark.config`.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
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


def jsonable(value: Any) -> Any:
    """``value`` with numpy scalars/arrays turned into plain Python (for ``json.dumps``)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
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


