"""Read and write factor graphs as libDAI ``.fg`` and UAI ``MARKOV`` files (gzip too).

Input/output: :class:`~slim_fg.relation_graph.compiled.CompiledFactorGraph`, whose
``variable_names`` are the file's variable labels (``.fg``: the integer labels as written;
UAI: the variable indices ``"0" .. "n-1"``).

Table orders differ between the formats and numpy: in a libDAI ``.fg`` factor the **first** listed
variable changes fastest (Fortran order), in UAI the **last** one does (C order). In memory, axis
``k`` of a table belongs to ``scope[k]`` in both cases.

Files are read line by line (the 50-entity graph is 33 MB of text), and gzip is detected by its
magic bytes, whatever the file name. Malformed input raises
:class:`~slim_fg.errors.FactorGraphError` naming the file and line.
"""

from __future__ import annotations

import gzip
import itertools
import os
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import IO

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import FactorGraphError
from slim_fg.io_utils import atomic_write, open_text
from slim_fg.relation_graph.compiled import CompiledFactorGraph

__all__ = ["read_factor_graph", "read_fg", "read_uai", "write_fg", "write_uai"]

PathLike = str | os.PathLike[str]


class _Tokens:
    """Whitespace tokens of a text stream, with line numbers for error messages."""

    def __init__(self, handle: IO[str], path: PathLike) -> None:
        self.lines: Iterator[str] = iter(handle)
        self.path = str(path)
        self.lineno = 0
        self.pending: list[str] = []

    def error(self, what: str) -> FactorGraphError:
        return FactorGraphError(f"{self.path}, line {max(self.lineno, 1)}: {what}")

    def _fill(self) -> bool:
        while not self.pending:
            line = next(self.lines, None)
            if line is None:
                return False
            self.lineno += 1
            if line.lstrip().startswith("#"):
                continue
            self.pending = line.split()[::-1]
        return True

    def word(self, what: str) -> str:
        if not self._fill():
            raise self.error(f"unexpected end of file, expected {what}")
        return self.pending.pop()

    def integer(self, what: str, low: int = 0) -> int:
        tok = self.word(what)
        try:
            val = int(tok)
        except ValueError:
            raise self.error(f"expected {what} (an integer), got {tok!r}") from None
        if val < low:
            raise self.error(f"expected {what} >= {low}, got {val}")
        return val

    def numbers(self, n: int, what: str, per_line: int = 0) -> NDArray[np.float64]:
        """Next ``n`` tokens as floats; bulk-reads ``per_line``-token lines when possible."""
        out: list[str] = []
        if per_line and not self.pending and n % per_line == 0:
            chunk = list(itertools.islice(self.lines, n // per_line))
            toks = " ".join(chunk).split()
            start_line = self.lineno
            self.lineno += len(chunk)
            if len(toks) == n and all(len(c.split()) == per_line for c in chunk):
                return self._floats(toks, what, start_line, per_line)
            out = toks  # irregular layout: keep what we read, continue token by token
            self.lineno = start_line + len(chunk)
        while len(out) < n:
            if not self._fill():
                raise self.error(f"unexpected end of file in {what} ({len(out)} of {n} numbers)")
            take = min(n - len(out), len(self.pending))
            out.extend(self.pending[::-1][:take])
            del self.pending[len(self.pending) - take:]
        if len(out) > n:
            self.pending = out[n:][::-1] + self.pending
            out = out[:n]
        return self._floats(out, what, None, 0)

    def _floats(
        self, toks: list[str], what: str, start_line: int | None, per_line: int
    ) -> NDArray[np.float64]:
        try:
            return np.array(toks, dtype=np.float64)
        except ValueError:
            for i, t in enumerate(toks):
                try:
                    float(t)
                except ValueError:
                    if start_line is not None and per_line:
                        self.lineno = start_line + i // per_line + 1
                    raise self.error(f"{what}: {t!r} is not a number") from None
            raise


# ------------------------------------------------------------------------------------ libDAI
def read_fg(path: PathLike) -> CompiledFactorGraph:
    """Read a libDAI ``.fg`` file (plain or gzip).

    Variables are ordered by increasing integer label and named by the label.

    Raises
    ------
    FactorGraphError
        Malformed file (message names file and line), or inconsistent cardinalities.
    """
    parsed = _fast_fg(path)
    if parsed is None:  # not plain numbers or not well formed: the line-aware parser explains
        parsed = _slow_fg(path)
    scopes, tables, card_of = parsed
    order = sorted(card_of)
    index = {lab: i for i, lab in enumerate(order)}
    try:
        return CompiledFactorGraph.from_arrays(
            [str(lab) for lab in order], [card_of[lab] for lab in order],
            [[index[lab] for lab in sc] for sc in scopes], tables,
        )
    except FactorGraphError as exc:
        raise FactorGraphError(f"{path}: {exc}") from None


_FgParse = tuple[list[list[int]], list[NDArray[np.float64]], dict[int, int]]


def _numbers(text: str) -> NDArray[np.float64] | None:
    """All whitespace-separated numbers of ``text`` (C speed), or None if any token is not one."""
    if "#" in text:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            return np.fromstring(text, dtype=np.float64, sep=" ")  # text mode is not deprecated
        except (DeprecationWarning, ValueError):
            return None


def _fast_fg(path: PathLike) -> _FgParse | None:
    """Parse a well-formed .fg file from one numeric array; None to fall back to the slow path."""
    with open_text(path) as handle:
        a = _numbers(handle.read())
    if a is None or a.size == 0:
        return None
    scopes: list[list[int]] = []
    tables: list[NDArray[np.float64]] = []
    card_of: dict[int, int] = {}
    n_total = a.size
    n_factors = float(a[0])
    if n_factors != int(n_factors) or n_factors < 0:
        return None
    p = 1
    for _ in range(int(n_factors)):
        if p >= n_total:
            return None
        n = float(a[p])
        if n != int(n) or n < 1:
            return None
        n = int(n)
        head = a[p + 1:p + 2 + 2 * n].tolist()  # labels, cards, nnz
        if len(head) != 2 * n + 1 or any(x != int(x) for x in head):
            return None
        labels = [int(x) for x in head[:n]]
        cards = [int(x) for x in head[n:2 * n]]
        nnz = int(head[2 * n])
        if min(labels) < 0 or min(cards) < 1 or nnz < 0 or len(set(labels)) != n:
            return None
        if any(card_of.setdefault(lab, c) != c for lab, c in zip(labels, cards)):
            return None
        p += 2 + 2 * n
        if p + 2 * nnz > n_total:
            return None
        ent = a[p:p + 2 * nnz].reshape(nnz, 2)
        p += 2 * nnz
        size = int(np.prod(cards))
        idx = ent[:, 0].astype(np.int64)
        if nnz and (idx.min() < 0 or idx.max() >= size or not np.array_equal(idx, ent[:, 0])):
            return None
        flat = np.zeros(size)
        flat[idx] = ent[:, 1]
        scopes.append(labels)
        tables.append(flat.reshape(cards, order="F"))
    if p != n_total:
        return None
    return scopes, tables, card_of


def _slow_fg(path: PathLike) -> _FgParse:
    """Token-by-token .fg parser whose errors name the line."""
    scopes: list[list[int]] = []
    tables: list[NDArray[np.float64]] = []
    card_of: dict[int, int] = {}
    with open_text(path) as handle:
        tok = _Tokens(handle, path)
        n_factors = tok.integer("the number of factors")
        for f in range(n_factors):
            n_vars = tok.integer(f"the number of variables of factor {f}", low=1)
            labels = [tok.integer(f"a variable label of factor {f}") for _ in range(n_vars)]
            cards = [tok.integer(f"a cardinality of factor {f}", low=1) for _ in range(n_vars)]
            if len(set(labels)) != n_vars:
                raise tok.error(f"factor {f} lists a variable twice: {labels}")
            for lab, c in zip(labels, cards):
                if card_of.setdefault(lab, c) != c:
                    raise tok.error(
                        f"factor {f}: variable {lab} has {c} states here but {card_of[lab]} "
                        "in an earlier factor"
                    )
            size = int(np.prod(cards))
            nnz = tok.integer(f"the number of nonzero entries of factor {f}")
            vals = tok.numbers(2 * nnz, f"entries of factor {f}", per_line=2).reshape(nnz, 2)
            idx = vals[:, 0]
            if nnz and (idx.min() < 0 or idx.max() >= size or np.any(idx != np.round(idx))):
                raise tok.error(f"factor {f}: entry index outside 0..{size - 1} (or not an integer)")
            flat = np.zeros(size)
            flat[idx.astype(np.int64)] = vals[:, 1]
            scopes.append(labels)
            tables.append(flat.reshape(cards, order="F"))
        if tok._fill():
            raise tok.error(f"unexpected text after the {n_factors} factors: {tok.pending[-1]!r}")
    return scopes, tables, card_of


def _fg_labels(graph: CompiledFactorGraph) -> list[int]:
    try:
        labels = [int(n) for n in graph.variable_names]
    except ValueError:
        return list(range(graph.n_variables))
    if len(set(labels)) != len(labels) or min(labels, default=0) < 0:
        return list(range(graph.n_variables))
    return labels


def write_fg(path: PathLike, graph: CompiledFactorGraph, *, gzip_output: bool | None = None) -> list[int]:
    """Write ``graph`` as a libDAI ``.fg`` file (all entries listed, first variable fastest).

    Labels are the variable names if they are distinct non-negative integers, else the indices.
    ``gzip_output`` defaults to ``path`` ending in ``.gz``. Returns the label of each variable.
    """
    labels = _fg_labels(graph)
    parts = [f"{graph.n_factors}\n"]
    for scope, table in graph.factors():
        vals = np.asarray(table).reshape(-1, order="F")
        parts.append(
            f"\n{len(scope)}\n{' '.join(str(labels[v]) for v in scope)}\n"
            f"{' '.join(str(int(graph.cardinalities[v])) for v in scope)}\n{vals.size}\n"
        )
        parts.append("".join(f"{i} {v!r}\n" for i, v in enumerate(vals.tolist())))
    _write_text(path, "".join(parts), gzip_output)
    return labels


# --------------------------------------------------------------------------------------- UAI
def read_uai(path: PathLike) -> CompiledFactorGraph:
    """Read a UAI ``MARKOV`` (or ``BAYES``) network file (plain or gzip); last variable fastest.

    Variables are named ``"0" .. "n-1"``.

    Raises
    ------
    FactorGraphError
        Malformed file (message names file and line).
    """
    with open_text(path) as handle:
        tok = _Tokens(handle, path)
        kind = tok.word("the network type MARKOV or BAYES")
        if kind.upper() not in ("MARKOV", "BAYES"):
            raise tok.error(f"expected the network type MARKOV or BAYES, got {kind!r}")
        n_vars = tok.integer("the number of variables")
        cards = [tok.integer(f"the cardinality of variable {i}", low=1) for i in range(n_vars)]
        n_factors = tok.integer("the number of factors")
        scopes: list[list[int]] = []
        for f in range(n_factors):
            arity = tok.integer(f"the scope size of factor {f}", low=1)
            sc = [tok.integer(f"a variable of factor {f}") for _ in range(arity)]
            bad = [v for v in sc if v >= n_vars]
            if bad:
                raise tok.error(f"factor {f}: variable {bad[0]} out of range 0..{n_vars - 1}")
            if len(set(sc)) != arity:
                raise tok.error(f"factor {f} lists a variable twice: {sc}")
            scopes.append(sc)
        tables: list[NDArray[np.float64]] = []
        for f, sc in enumerate(scopes):
            shape = [cards[v] for v in sc]
            n = tok.integer(f"the number of entries of factor {f}")
            if n != int(np.prod(shape)):
                raise tok.error(
                    f"factor {f} over variables {sc} has {n} entries; expected {int(np.prod(shape))}"
                )
            tables.append(tok.numbers(n, f"the table of factor {f}").reshape(shape))
        if tok._fill():
            raise tok.error(f"unexpected text after the {n_factors} tables: {tok.pending[-1]!r}")
    try:
        return CompiledFactorGraph.from_arrays([str(i) for i in range(n_vars)], cards, scopes, tables)
    except FactorGraphError as exc:
        raise FactorGraphError(f"{path}: {exc}") from None


def write_uai(path: PathLike, graph: CompiledFactorGraph, *, gzip_output: bool | None = None) -> None:
    """Write ``graph`` as a UAI ``MARKOV`` file (variables by index, last variable fastest)."""
    facs = graph.factors()
    parts = [
        "MARKOV\n", f"{graph.n_variables}\n",
        " ".join(str(int(c)) for c in graph.cardinalities) + "\n", f"{len(facs)}\n",
    ]
    parts.extend(f"{len(sc)} {' '.join(map(str, sc))}\n" for sc, _ in facs)
    for _, table in facs:
        vals = np.asarray(table).reshape(-1)
        parts.append(f"\n{vals.size}\n {' '.join(repr(v) for v in vals.tolist())}\n")
    _write_text(path, "".join(parts), gzip_output)


# ------------------------------------------------------------------------------------ common
def read_factor_graph(path: PathLike) -> CompiledFactorGraph:
    """Read ``.fg`` or UAI, chosen by the name (``.fg``, ``.uai``, optional ``.gz``) or content."""
    p = Path(path)
    name = p.name.lower().removesuffix(".gz")
    if name.endswith(".fg"):
        return read_fg(p)
    if name.endswith(".uai"):
        return read_uai(p)
    with open_text(p) as handle:
        head = handle.read(64).split()
    if head and head[0].upper() in ("MARKOV", "BAYES"):
        return read_uai(p)
    return read_fg(p)


def _write_text(path: PathLike, text: str, gzip_output: bool | None) -> None:
    use_gz = str(path).endswith(".gz") if gzip_output is None else gzip_output
    if use_gz:
        with atomic_write(path, "wb") as handle:
            handle.write(gzip.compress(text.encode("utf-8"), mtime=0))
    else:
        with atomic_write(path, "w") as handle:
            handle.write(text)
