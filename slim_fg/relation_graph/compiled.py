"""Flat-array form of a discrete factor graph, the input of :func:`run_loopy_bp`.

Input: a pgmpy ``FactorGraph``, or variable names, cardinalities, factor scopes and tables.
Output: :class:`CompiledFactorGraph`, whose factors sit in :class:`FactorGroup` s: all factors of one
group have the same arity and the same table shape, their scopes form one ``(F, arity)`` integer
array and their tables one stacked ``(F, *shape)`` array, or a single ``(1, *shape)`` table shared
by every factor of the group (the SLiM consistency factor: one 6x6x6 table for all triples).

Table axis convention: axis ``k`` of a factor's table belongs to variable ``scope[k]`` (pgmpy's and
numpy's order; file readers in :mod:`slim_fg.relation_graph.fileio` convert to it).

Validation is vectorised and cheap (pgmpy's ``check_model`` takes minutes on the 50-entity graph):
shapes against cardinalities, finite non-negative entries, no repeated variable in a scope, no
factor that is zero everywhere. Errors are :class:`~slim_fg.errors.FactorGraphError` naming the
factor and variable at fault.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import FactorGraphError

if TYPE_CHECKING:  # pragma: no cover
    from pgmpy.models import FactorGraph

__all__ = ["CompiledFactorGraph", "FactorGroup"]

#: Groups with at most this many distinct tables are split into one shared-table group per
#: distinct table (a batched matmul with one table is much faster than per-factor tables).
MAX_SHARED_TABLES = 16


@dataclass(frozen=True, eq=False)
class FactorGroup:
    """Factors of one arity and table shape, stored as stacked arrays.

    Attributes
    ----------
    scopes : ndarray of int64, shape (F, arity)
        Variable indices of each factor; axis ``k`` of the table belongs to ``scopes[:, k]``.
    tables : ndarray of float64, shape (F, *shape) or (1, *shape)
        Non-negative potentials; a leading 1 means one table shared by all ``F`` factors.
    factor_ids : ndarray of int64, shape (F,)
        Position of each factor in the graph's global factor order (file / insertion order).
    """

    scopes: NDArray[np.int64]
    tables: NDArray[np.float64]
    factor_ids: NDArray[np.int64]

    @property
    def arity(self) -> int:
        """Number of variables per factor."""
        return int(self.scopes.shape[1])

    @property
    def shape(self) -> tuple[int, ...]:
        """Table shape (cardinality of each scope position)."""
        return tuple(int(s) for s in self.tables.shape[1:])

    @property
    def n_factors(self) -> int:
        """Number of factors F in the group."""
        return int(self.scopes.shape[0])

    @property
    def shared(self) -> bool:
        """True if one table is shared by all factors of the group."""
        return self.tables.shape[0] == 1 and self.n_factors != 1

    def table(self, f: int) -> NDArray[np.float64]:
        """Table of the group's ``f``-th factor, shape ``self.shape``."""
        return self.tables[0 if self.tables.shape[0] == 1 else f]


@dataclass(frozen=True, eq=False)
class CompiledFactorGraph:
    """A discrete factor graph in flat-array form.

    Attributes
    ----------
    variable_names : tuple of str, length V
        Variable labels, in index order.
    cardinalities : ndarray of int64, shape (V,)
        Number of states of each variable.
    groups : tuple of FactorGroup
        The factors, grouped by arity and table shape (see module docstring).
    n_factors : int
        Total number of factors.
    """

    variable_names: tuple[str, ...]
    cardinalities: NDArray[np.int64]
    groups: tuple[FactorGroup, ...]
    n_factors: int

    # ----------------------------------------------------------------------------- properties
    @property
    def n_variables(self) -> int:
        """Number of variables V."""
        return len(self.variable_names)

    @property
    def n_edges(self) -> int:
        """Number of factor-variable edges."""
        return int(sum(g.n_factors * g.arity for g in self.groups))

    @property
    def state_offsets(self) -> NDArray[np.int64]:
        """Offset of each variable's first state in a flat state vector, shape (V + 1,)."""
        out = np.zeros(self.n_variables + 1, dtype=np.int64)
        np.cumsum(self.cardinalities, out=out[1:])
        return out

    def factor(self, index: int) -> tuple[tuple[int, ...], NDArray[np.float64]]:
        """Scope and table of the factor at global position ``index`` (slow; for tests and I/O)."""
        for g in self.groups:
            hit = np.flatnonzero(g.factor_ids == index)
            if hit.size:
                f = int(hit[0])
                return tuple(int(v) for v in g.scopes[f]), g.table(f)
        raise IndexError(f"factor index {index} out of range 0..{self.n_factors - 1}")

    def factors(self) -> list[tuple[tuple[int, ...], NDArray[np.float64]]]:
        """All factors as ``(scope, table)`` in global order (a Python loop; not for hot paths)."""
        out: list[Any] = [None] * self.n_factors
        for g in self.groups:
            for f in range(g.n_factors):
                out[int(g.factor_ids[f])] = (tuple(int(v) for v in g.scopes[f]), g.table(f))
        return out

    # ---------------------------------------------------------------------------- constructors
    @classmethod
    def from_groups(
        cls,
        variable_names: Sequence[str],
        cardinalities: Sequence[int] | NDArray[np.integer],
        groups: Sequence[tuple[Any, Any]],
        *,
        dedupe: bool = True,
    ) -> CompiledFactorGraph:
        """Build from pre-stacked groups (fast path, no Python loop over factors).

        Parameters
        ----------
        variable_names : sequence of str, length V
            Unique variable labels.
        cardinalities : sequence of int, length V
            States per variable (>= 1).
        groups : sequence of (scopes, tables)
            ``scopes`` is an int array (F, arity); ``tables`` is (F, *shape) or one table
            broadcastable to it ((*shape) or (1, *shape)), with ``shape[k] ==
            cardinalities[scopes[f, k]]``. Global factor order is group order, then row order.
        dedupe : bool
            Detect identical tables inside a per-factor group and split it into shared-table
            groups when there are at most :data:`MAX_SHARED_TABLES` distinct tables.

        Raises
        ------
        FactorGraphError
            On a shape, index, cardinality or value error; the message names the group, factor
            and variable.
        """
        names = tuple(str(n) for n in variable_names)
        cards = np.asarray(cardinalities, dtype=np.int64).reshape(-1)
        if cards.shape[0] != len(names):
            raise FactorGraphError(
                f"{len(names)} variable names but {cards.shape[0]} cardinalities"
            )
        if len(set(names)) != len(names):
            seen: set[str] = set()
            dup = next(n for n in names if n in seen or seen.add(n))  # type: ignore[func-returns-value]
            raise FactorGraphError(f"variable name {dup!r} is used twice")
        if cards.size and cards.min() < 1:
            bad = int(np.argmin(cards))
            raise FactorGraphError(
                f"variable {names[bad]!r} has cardinality {int(cards[bad])}; expected >= 1"
            )
        out_groups: list[FactorGroup] = []
        start = 0
        for gi, (scopes_in, tables_in) in enumerate(groups):
            scopes = np.asarray(scopes_in)
            if scopes.ndim == 1:
                scopes = scopes.reshape(-1, 1)
            if scopes.ndim != 2 or not np.issubdtype(scopes.dtype, np.integer):
                if scopes.size == 0:
                    scopes = scopes.reshape(0, max(1, scopes.shape[-1] if scopes.ndim else 1))
                    scopes = scopes.astype(np.int64)
                else:
                    raise FactorGraphError(
                        f"group {gi}: scopes must be an integer array (F, arity), got dtype "
                        f"{scopes.dtype} shape {scopes.shape}"
                    )
            scopes = scopes.astype(np.int64, copy=False)
            n_f, arity = scopes.shape
            if n_f == 0:
                continue
            if scopes.min() < 0 or scopes.max() >= len(names):
                f = int(np.flatnonzero((scopes < 0).any(1) | (scopes >= len(names)).any(1))[0])
                raise FactorGraphError(
                    f"group {gi}, factor {start + f}: variable index out of range 0..{len(names) - 1} "
                    f"in scope {scopes[f].tolist()}"
                )
            if arity > 1:
                srt = np.sort(scopes, axis=1)
                rep = (srt[:, 1:] == srt[:, :-1]).any(1)
                if rep.any():
                    f = int(np.flatnonzero(rep)[0])
                    raise FactorGraphError(
                        f"factor {start + f}: scope {[names[v] for v in scopes[f]]} repeats a variable"
                    )
            shape = tuple(int(c) for c in cards[scopes[0]])
            mismatch = (cards[scopes] != np.asarray(shape, dtype=np.int64)).any(1)
            if mismatch.any():
                f = int(np.flatnonzero(mismatch)[0])
                raise FactorGraphError(
                    f"factor {start + f}: scope {[names[v] for v in scopes[f]]} has cardinalities "
                    f"{cards[scopes[f]].tolist()}, but its group's tables have shape {list(shape)}"
                )
            tables = np.asarray(tables_in, dtype=np.float64)
            if tables.shape == shape:
                tables = tables.reshape((1, *shape))
            if tables.ndim != arity + 1 or tables.shape[1:] != shape or tables.shape[0] not in (1, n_f):
                raise FactorGraphError(
                    f"group {gi} (factors {start}..{start + n_f - 1}, first scope "
                    f"{[names[v] for v in scopes[0]]} with cardinalities {list(shape)}): tables "
                    f"have shape {list(tables.shape)}; expected "
                    f"({n_f if n_f == 1 else f'{n_f} or 1'}, {', '.join(map(str, shape))})"
                )
            _check_values(tables, names, scopes, start)
            ids = np.arange(start, start + n_f, dtype=np.int64)
            start += n_f
            out_groups.extend(_split_shared(scopes, tables, ids, dedupe))
        return cls(names, cards, _merge_shapes(out_groups), start)

    @classmethod
    def from_arrays(
        cls,
        variable_names: Sequence[str],
        cardinalities: Sequence[int] | NDArray[np.integer],
        scopes: Sequence[Sequence[int]],
        tables: Sequence[Any],
    ) -> CompiledFactorGraph:
        """Build from one scope and one table per factor (factor order = list order).

        Factors are grouped by arity and shape with one pass over the list, then passed to
        :meth:`from_groups` (which also detects identical tables). For hundreds of thousands of
        factors prefer :meth:`from_groups` with pre-stacked arrays.

        Raises
        ------
        FactorGraphError
            As :meth:`from_groups`; also if ``scopes`` and ``tables`` differ in length.
        """
        if len(scopes) != len(tables):
            raise FactorGraphError(f"{len(scopes)} scopes but {len(tables)} tables")
        cards = np.asarray(cardinalities, dtype=np.int64).reshape(-1)
        buckets: dict[tuple[int, ...], list[int]] = {}
        arrs = [np.asarray(t, dtype=np.float64) for t in tables]
        for i, t in enumerate(arrs):
            buckets.setdefault(t.shape, []).append(i)
        # keep global order: one group per run of equal shape would keep order exactly; we keep
        # order inside each bucket and record the original ids.
        graph_groups: list[tuple[Any, Any]] = []
        order: list[int] = []
        for shape, idx in buckets.items():
            sc = [scopes[i] for i in idx]
            bad = [i for i, s in zip(idx, sc) if len(s) != len(shape)]
            if bad:
                i = bad[0]
                raise FactorGraphError(
                    f"factor {i}: scope {list(scopes[i])} has {len(scopes[i])} variables but its "
                    f"table has {len(shape)} axes (shape {list(shape)})"
                )
            graph_groups.append(
                (np.asarray(sc, dtype=np.int64).reshape(len(idx), len(shape)),
                 np.stack([arrs[i] for i in idx]))
            )
            order.extend(idx)
        try:
            graph = cls.from_groups(variable_names, cards, graph_groups)
        except FactorGraphError as exc:
            raise FactorGraphError(_renumber_message(str(exc), order)) from None
        remap = np.asarray(order, dtype=np.int64)
        groups = tuple(
            FactorGroup(g.scopes, g.tables, remap[g.factor_ids]) for g in graph.groups
        )
        return cls(graph.variable_names, graph.cardinalities, groups, graph.n_factors)

    @classmethod
    def from_pgmpy(cls, model: FactorGraph) -> CompiledFactorGraph:
        """Compile a pgmpy ``FactorGraph`` of ``DiscreteFactor`` s (cheap validation).

        Variables are the graph's non-factor nodes in insertion order (variables that appear only
        in factors are appended). Each factor's graph neighbours must be exactly its variables.

        Raises
        ------
        FactorGraphError
            If a factor is not discrete, a factor's edges do not match its scope, a variable has
            two cardinalities, or a table has bad values; the message names factor and variable.
        """
        from pgmpy.factors.discrete import DiscreteFactor

        factors = list(model.factors)
        factor_set = {id(f) for f in factors}
        names: list[Any] = [n for n in model.nodes if id(n) not in factor_set
                            and not isinstance(n, DiscreteFactor)]
        index: dict[Any, int] = {n: i for i, n in enumerate(names)}
        card: dict[Any, int] = {}
        scopes: list[list[int]] = []
        tables: list[NDArray[np.float64]] = []
        for fi, f in enumerate(factors):
            if not isinstance(f, DiscreteFactor):
                raise FactorGraphError(f"factor {fi} is a {type(f).__name__}, not a DiscreteFactor")
            fvars = list(f.variables)
            if f in model:
                nbrs = set(model.neighbors(f))
                if nbrs != set(fvars):
                    extra = sorted(map(str, nbrs - set(fvars)))
                    missing = sorted(map(str, set(fvars) - nbrs))
                    raise FactorGraphError(
                        f"factor {fi} over {fvars}: graph edges do not match its scope "
                        f"(edges to non-scope variables {extra}, scope variables without edge "
                        f"{missing})"
                    )
            for v, c in zip(fvars, f.cardinality):
                if v not in index:
                    index[v] = len(names)
                    names.append(v)
                if card.setdefault(v, int(c)) != int(c):
                    raise FactorGraphError(
                        f"variable {v!r} has cardinality {card[v]} in one factor but {int(c)} in "
                        f"factor {fi} over {fvars}"
                    )
            scopes.append([index[v] for v in fvars])
            tables.append(np.asarray(f.values, dtype=np.float64))
        if len(set(map(str, names))) != len(names):
            raise FactorGraphError("two variables have the same string label")
        cards = [card.get(n, 1) for n in names]
        unused = [n for n in names if n not in card]
        if unused:
            raise FactorGraphError(
                f"variable {unused[0]!r} is in no factor, so its cardinality is unknown"
            )
        return cls.from_arrays([str(n) for n in names], cards, scopes, tables)

    # ------------------------------------------------------------------------------ exporters
    def to_pgmpy(self) -> FactorGraph:
        """Return an equivalent pgmpy ``FactorGraph`` (variables named by their labels)."""
        from pgmpy.factors.discrete import DiscreteFactor
        from pgmpy.models import FactorGraph

        model = FactorGraph()
        model.add_nodes_from(self.variable_names)
        facs = []
        edges: list[tuple[str, Any]] = []
        for scope, table in self.factors():
            vars_ = [self.variable_names[v] for v in scope]
            fac = DiscreteFactor(vars_, [int(self.cardinalities[v]) for v in scope], table.copy())
            facs.append(fac)
            edges.extend((v, fac) for v in vars_)
        model.add_factors(*facs)
        model.add_edges_from(edges)
        return model


# ------------------------------------------------------------------------------------ helpers
def _check_values(
    tables: NDArray[np.float64], names: tuple[str, ...], scopes: NDArray[np.int64], start: int
) -> None:
    """Raise FactorGraphError for non-finite, negative or all-zero tables."""
    flat = tables.reshape(tables.shape[0], -1)
    bad = ~np.isfinite(flat).all(1) | (flat < 0).any(1)
    if bad.any():
        t = int(np.flatnonzero(bad)[0])
        f = t if tables.shape[0] > 1 else 0
        row = flat[t]
        k = int(np.flatnonzero(~np.isfinite(row) | (row < 0))[0])
        what = "a NaN" if np.isnan(row[k]) else "an infinite" if np.isinf(row[k]) else "a negative"
        raise FactorGraphError(
            f"factor {start + f} over {[names[v] for v in scopes[f]]}: table has {what} entry "
            f"({float(row[k])!r}); potentials must be finite and >= 0"
        )
    zero = ~(flat > 0).any(1)
    if zero.any():
        t = int(np.flatnonzero(zero)[0])
        f = t if tables.shape[0] > 1 else 0
        raise FactorGraphError(
            f"factor {start + f} over {[names[v] for v in scopes[f]]}: table is zero everywhere"
        )


def _split_shared(
    scopes: NDArray[np.int64], tables: NDArray[np.float64], ids: NDArray[np.int64], dedupe: bool
) -> list[FactorGroup]:
    """Split a per-factor group into shared-table groups when it has few distinct tables."""
    n_f = scopes.shape[0]
    if tables.shape[0] == 1 or not dedupe:
        return [FactorGroup(scopes, tables, ids)]
    flat = tables.reshape(n_f, -1)
    if (flat == flat[0]).all():
        return [FactorGroup(scopes, tables[:1].copy(), ids)]
    uniq, inverse = np.unique(flat, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    if uniq.shape[0] > MAX_SHARED_TABLES or uniq.shape[0] * 4 > n_f:
        return [FactorGroup(scopes, tables, ids)]
    out = []
    for u in range(uniq.shape[0]):
        sel = np.flatnonzero(inverse == u)
        out.append(FactorGroup(scopes[sel], uniq[u].reshape((1, *tables.shape[1:])), ids[sel]))
    return out


def _merge_shapes(groups: list[FactorGroup]) -> tuple[FactorGroup, ...]:
    """Merge per-factor groups of equal shape (shared-table groups stay separate)."""
    merged: dict[tuple[int, ...], list[FactorGroup]] = {}
    out: list[FactorGroup] = []
    for g in groups:
        if g.tables.shape[0] == g.n_factors and g.n_factors > 0 and not g.shared:
            merged.setdefault(g.shape, []).append(g)
        else:
            out.append(g)
    for parts in merged.values():
        if len(parts) == 1:
            out.append(parts[0])
        else:
            out.append(
                FactorGroup(
                    np.concatenate([p.scopes for p in parts]),
                    np.concatenate([p.tables for p in parts]),
                    np.concatenate([p.factor_ids for p in parts]),
                )
            )
    out.sort(key=lambda g: int(g.factor_ids.min()))
    return tuple(out)


def _renumber_message(msg: str, order: list[int]) -> str:
    """Map 'factor K' in a from_groups message back to the caller's factor numbering."""
    import re

    def repl(m: re.Match[str]) -> str:
        k = int(m.group(1))
        return f"factor {order[k]}" if 0 <= k < len(order) else m.group(0)

    return re.sub(r"factor (\d+)(?!\.)", repl, msg)
