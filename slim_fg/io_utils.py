"""Small file helpers: checks before work, all-or-nothing writes, gzip reading, hashes.

* :func:`check_output_path` / :func:`check_input_file`: the CLI calls them on every path the user
  named before the first inference, episode or plot, so a bad path costs no work.
* :func:`atomic_write`: write to a temporary file beside the target and rename it on success.
  Inside :func:`all_or_nothing` the renames wait for the end of the block, so a command that writes
  several files leaves all of them or none (failure and Ctrl-C included).
* :func:`open_text`: read plain or gzipped text; undecodable bytes and broken gzip data raise
  :class:`~slim_fg.errors.InputFileError` naming the file.
"""

from __future__ import annotations

import contextvars
import gzip
import hashlib
import io
import os
import stat
import tempfile
import zlib
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any, cast

from slim_fg.errors import InputFileError, OutputPathError

GZIP_MAGIC = b"\x1f\x8b"

__all__ = [
    "all_or_nothing",
    "atomic_write",
    "check_input_file",
    "check_output_path",
    "decode_error",
    "finite_or_null",
    "is_gzip",
    "open_text",
]


def is_gzip(path: str | os.PathLike[str]) -> bool:
    """True if the file starts with the gzip magic bytes."""
    with open(path, "rb") as handle:
        return handle.read(2) == GZIP_MAGIC


def decode_error(path: str | os.PathLike[str], exc: BaseException) -> InputFileError:
    """The :class:`InputFileError` for a read of ``path`` that failed with ``exc``.

    ``exc``: a ``UnicodeDecodeError`` (binary file), ``EOFError`` (truncated gzip), or a
    ``zlib.error`` / ``gzip.BadGzipFile`` (corrupt gzip data).
    """
    if isinstance(exc, UnicodeDecodeError):
        byte = exc.object[exc.start : exc.start + 1]
        what = f"undecodable byte 0x{byte.hex()}" if byte else "undecodable bytes"
        return InputFileError(f"{path}: not a UTF-8 text file ({what})")
    if isinstance(exc, EOFError):
        return InputFileError(f"{path}: truncated gzip file (compressed data ends early)")
    return InputFileError(f"{path}: corrupt gzip data ({exc})")


#: Errors a read of a broken text / gzip file raises (converted by :func:`decode_error`).
DECODE_ERRORS: tuple[type[BaseException], ...] = (
    UnicodeDecodeError,
    EOFError,
    zlib.error,
    gzip.BadGzipFile,
)


class _NamedText(io.TextIOWrapper):
    """A text reader whose decode and gzip errors name its file."""

    def __init__(self, buffer: IO[bytes], path: str, encoding: str) -> None:
        super().__init__(cast(Any, buffer), encoding=encoding, newline="")
        self._path = path

    def read(self, size: int | None = -1) -> str:
        try:
            return super().read(size)
        except DECODE_ERRORS as exc:
            raise decode_error(self._path, exc) from None

    def readline(self, size: int = -1) -> str:  # type: ignore[override]
        try:
            return super().readline(size)
        except DECODE_ERRORS as exc:
            raise decode_error(self._path, exc) from None

    def __next__(self) -> str:  # type: ignore[override]
        try:
            return super().__next__()
        except DECODE_ERRORS as exc:
            raise decode_error(self._path, exc) from None


def open_text(path: str | os.PathLike[str], encoding: str = "utf-8") -> IO[str]:
    """Open a text file for reading, decompressing it on the fly if it is gzip.

    Reading raises :class:`~slim_fg.errors.InputFileError` naming ``path`` on bytes that are not
    ``encoding`` text and on truncated or corrupt gzip data.
    """
    buffer: IO[bytes] = (
        cast(IO[bytes], gzip.open(path, "rb")) if is_gzip(path) else open(path, "rb")
    )
    return _NamedText(buffer, str(path), encoding)


# ----------------------------------------------------------------------------- checks
def _writable(path: Path) -> bool:
    """``path`` may be written: access(2) allows it and, also for root, a write bit is set."""
    if not os.access(path, os.W_OK):
        return False
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        return bool(path.stat().st_mode & (stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    return True


def _nearest_existing(path: Path) -> Path:
    for candidate in [path, *path.parents]:
        if candidate.exists():
            return candidate
        if candidate.is_symlink():  # a dangling link
            raise OutputPathError(f"{candidate} is a broken symbolic link")
    return Path(".")


def check_output_path(
    path: str | os.PathLike[str], option: str = "--out", *, directory: bool = False
) -> Path:
    """Raise :class:`OutputPathError` (naming ``option`` and ``path``) unless it can be written.

    A file output must not be a folder and, if it exists, must be writable; a folder output
    (``directory=True``) must not be a file. The nearest existing ancestor must be a writable
    folder (missing parents are created at write time). Existing special files (``/dev/stdout``,
    ``/dev/full``) are accepted and written straight through. Folders and files without a write
    permission bit are refused also when running as root.
    """
    text = os.fspath(path)
    if not text:
        raise OutputPathError(f"{option}: empty path")
    p = Path(text)
    where = f"{option} {text}"
    try:
        if p.exists():
            if p.is_dir():
                if not directory:
                    raise OutputPathError(f"{where}: is a folder, not a file")
                if not _writable(p):
                    raise OutputPathError(f"{where}: folder is read-only")
                return p
            if directory:
                raise OutputPathError(f"{where}: is a file, not a folder")
            if not p.is_file():  # a device or FIFO: written straight through
                if not os.access(p, os.W_OK):
                    raise OutputPathError(f"{where}: not writable")
                return p
            if not _writable(p):
                raise OutputPathError(f"{where}: file is read-only")
        anc = _nearest_existing(p.parent)
        if not anc.is_dir():
            raise OutputPathError(f"{where}: {anc} is not a folder")
        if not _writable(anc):
            raise OutputPathError(f"{where}: cannot write in {anc} (read-only)")
    except OSError as exc:  # e.g. ENAMETOOLONG, ELOOP from stat
        raise OutputPathError(f"{where}: {exc.strerror or exc}") from None
    return p


def check_input_file(path: str | os.PathLike[str], option: str = "") -> Path:
    """Raise :class:`InputFileError` unless ``path`` is an existing, readable regular file."""
    text = os.fspath(path)
    where = f"{option} {text}".strip()
    p = Path(text)
    if not text:
        raise InputFileError(f"{option}: empty path")
    try:
        if not p.exists():
            raise InputFileError(f"{where}: no such file")
        if p.is_dir():
            raise InputFileError(f"{where}: is a folder, not a file")
        if not os.access(p, os.R_OK):
            raise InputFileError(f"{where}: not readable (permission denied)")
    except OSError as exc:
        raise InputFileError(f"{where}: {exc.strerror or exc}") from None
    return p


# ----------------------------------------------------------------------------- writing
def finite_or_null(data: Any) -> Any:
    """``data`` with every non-finite float (inf, NaN) replaced by None (JSON ``null``).

    For JSON outputs where infinity has a meaning (no path exists: an oracle length of inf), so
    that ``json.dump(..., allow_nan=False)`` writes valid JSON.
    """
    if isinstance(data, float):
        return data if data == data and abs(data) != float("inf") else None
    if isinstance(data, dict):
        return {k: finite_or_null(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [finite_or_null(v) for v in data]
    return data



class _Batch:
    """Renames (and created folders) that :func:`all_or_nothing` commits or rolls back."""

    def __init__(self) -> None:
        self.pending: list[tuple[str, Path]] = []
        self.created: list[Path] = []


_BATCH: contextvars.ContextVar[_Batch | None] = contextvars.ContextVar("slim_fg_batch", default=None)


def _unlink(name: str | Path) -> None:
    try:
        os.unlink(name)
    except OSError:
        pass


def _remove_empty(folders: list[Path]) -> None:
    for folder in reversed(folders):
        try:
            folder.rmdir()
        except OSError:
            pass


@contextmanager
def all_or_nothing() -> Iterator[None]:
    """Every :func:`atomic_write` inside the block renames its file only when the block ends.

    If the block raises (Ctrl-C included), every temporary file is removed and the folders the
    writes created are removed again when empty: the command leaves all of its outputs or none.
    Nested blocks join the outermost one.
    """
    if _BATCH.get() is not None:
        yield
        return
    batch = _Batch()
    token = _BATCH.set(batch)
    try:
        yield
    except BaseException:
        _BATCH.reset(token)
        for tmp, _target in batch.pending:
            _unlink(tmp)
        _remove_empty(batch.created)
        raise
    _BATCH.reset(token)
    for k, (tmp, target) in enumerate(batch.pending):
        try:
            os.replace(tmp, target)
        except BaseException:
            for rest, _t in batch.pending[k:]:
                _unlink(rest)
            raise


def _make_parents(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; return the ones created (outermost first)."""
    missing = [p for p in [folder, *folder.parents] if not p.exists()][::-1]
    folder.mkdir(parents=True, exist_ok=True)
    return missing


@contextmanager
def atomic_write(
    path: str | os.PathLike[str], mode: str = "w", encoding: str | None = "utf-8"
) -> Iterator[IO]:
    """Write to a temporary file beside ``path`` and rename it over ``path`` on success.

    If the body raises, the temporary file is removed and ``path`` is left untouched, so no
    half-written output ever appears. An existing special file (``/dev/stdout``) is written
    directly. Failed writes raise :class:`OutputPathError` naming ``path``.
    """
    target = Path(path)
    binary = "b" in mode
    enc = None if binary else encoding
    if target.exists() and not target.is_file() and not target.is_dir():
        try:
            with open(target, mode, encoding=enc) as handle:
                yield handle
        except OSError as exc:
            if exc.filename not in (None, str(target)):
                raise
            raise OutputPathError(f"cannot write {target}: {exc.strerror or exc}") from None
        return
    batch = _BATCH.get()
    tmp_name: str | None = None
    created: list[Path] = []
    try:
        created = _make_parents(target.parent)
        fd, tmp_name = tempfile.mkstemp(
            prefix=f".{target.name}.", suffix=".tmp", dir=target.parent
        )
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_name, 0o666 & ~umask)  # mkstemp makes 0600; outputs get the usual mode
        with os.fdopen(fd, mode, encoding=enc) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        if batch is not None:
            batch.pending.append((tmp_name, target))
            batch.created.extend(created)
        else:
            os.replace(tmp_name, target)
    except BaseException as exc:
        if tmp_name is not None:
            _unlink(tmp_name)
        _remove_empty(created)
        if isinstance(exc, OSError) and exc.filename in (None, tmp_name, str(target)):
            raise OutputPathError(f"cannot write {target}: {exc.strerror or exc}") from None
        raise


def file_sha256(path: str | os.PathLike[str]) -> str:
    """Hex SHA-256 of a file's bytes as stored, read in 1 MiB blocks (OSError if unreadable)."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
