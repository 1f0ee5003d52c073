"""numpy implementation of loopy BP (see :mod:`slim_fg.relation_graph.loopy_bp` and
``docs/bp_engine.md``): the precomputed factor blocks, the state-major flooding fast path, the
general block loop (any cardinalities, both schedules, log domain) and the Bethe log Z.

Input: a :class:`CompiledFactorGraph` and a :class:`~slim_fg.relation_graph.loopy_bp.BPConfig`.
Output of the runners: flat beliefs ``(n_states,)``, iterations, last change, per-iteration
changes and the flat log-messages (edge-major layout of ``bp_sequential.message_bases``).
"""

from __future__ import annotations

import contextlib
import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import NDArray

from slim_fg.relation_graph.bp_sequential import message_bases
from slim_fg.relation_graph.compiled import CompiledFactorGraph, FactorGroup

if TYPE_CHECKING:  # pragma: no cover
    from slim_fg.relation_graph.loopy_bp import BPConfig

#: Floor for log-messages and log-potentials. exp(-1000) is 0 in float64, and adding or removing
#: a few such terms keeps every finite log-message exact to ~1e-12, whereas -inf would turn the
#: "sum of all incoming messages minus this one" trick into inf - inf = nan.
LOG_FLOOR = -1000.0

#: Smallest normaliser accepted before dividing (guards all-zero messages in contradictory graphs).
_TINY = 1e-300


# ------------------------------------------------------------------------------- engine blocks
@dataclass
class _Block:
    """Precomputed arrays for updating some factors of one group."""

    arity: int
    shape: tuple[int, ...]
    n: int
    # contraction matrices per position: shared (P, s_k) or per-factor (n, s_k, P); log variants
    mats: list[NDArray[np.float64]]
    shared: bool
    const_log: NDArray[np.float64] | None  # unary groups: normalised log table (n, s)
    state_idx: list[NDArray[np.int64]]  # per position (n, s_k) into flat variable-state vector
    msg_idx: list[NDArray[np.int64] | slice]  # per position: where the block lives in msg
    table_flat: NDArray[np.float64]  # (1 or n, prod(shape)) for factor beliefs


def _make_block(
    g: FactorGroup, sel: NDArray[np.int64] | None, offsets: NDArray[np.int64],
    msg_base: list[int], log_domain: bool,
) -> _Block:
    tables = g.tables if (g.tables.shape[0] == 1 or sel is None) else g.tables[sel]
    scopes = g.scopes if sel is None else g.scopes[sel]
    n = scopes.shape[0]
    shape = g.shape
    arity = g.arity
    shared = g.tables.shape[0] == 1
    state_idx = [offsets[scopes[:, k]][:, None] + np.arange(shape[k]) for k in range(arity)]
    msg_idx: list[NDArray[np.int64] | slice] = []
    for k in range(arity):
        if sel is None:
            msg_idx.append(slice(msg_base[k], msg_base[k] + n * shape[k]))
        else:
            msg_idx.append(msg_base[k] + sel[:, None] * shape[k] + np.arange(shape[k]))
    const_log = None
    mats: list[NDArray[np.float64]] = []
    if arity == 1:
        t = tables.reshape(tables.shape[0], shape[0])
        t = t / t.sum(1, keepdims=True)
        with np.errstate(divide="ignore"):
            const_log = np.maximum(np.log(t), LOG_FLOOR)
        if const_log.shape[0] != n:
            const_log = np.broadcast_to(const_log, (n, shape[0])).copy()
    else:
        src = tables
        if log_domain:
            with np.errstate(divide="ignore"):
                src = np.maximum(np.log(tables), LOG_FLOOR)
        for k in range(arity):
            m = np.moveaxis(src, 1 + k, 1).reshape(src.shape[0], shape[k], -1)
            mats.append(np.ascontiguousarray(m[0].T if shared and not log_domain else
                                             (m[0] if shared else m)))
    return _Block(arity, shape, n, mats, shared, const_log, state_idx, msg_idx,
                  tables.reshape(tables.shape[0], -1))


def _outer(vecs: list[NDArray[np.float64]], log: bool) -> NDArray[np.float64]:
    """Row-wise outer product (or outer sum for log) of (n, s_j) arrays -> (n, prod s_j)."""
    out = vecs[0]
    for v in vecs[1:]:
        if log:
            out = (out[:, :, None] + v[:, None, :]).reshape(out.shape[0], -1)
        else:
            out = (out[:, :, None] * v[:, None, :]).reshape(out.shape[0], -1)
    return out


def _new_messages(
    b: _Block, excl: list[NDArray[np.float64]], log_domain: bool
) -> list[NDArray[np.float64]]:
    """Normalised log factor->variable messages for each position of block ``b``.

    ``excl[k]`` (n, s_k) are the unnormalised log variable->factor messages.
    """
    if b.const_log is not None:
        return [b.const_log]
    lq = [e - e.max(1, keepdims=True) for e in excl]
    out = []
    if log_domain:
        for k in range(b.arity):
            lo = _outer([lq[j] for j in range(b.arity) if j != k], log=True)  # (n, P)
            z = b.mats[k][None] + lo[:, None, :] if b.shared else b.mats[k] + lo[:, None, :]
            zmax = z.max(2, keepdims=True)
            lm = np.log(np.exp(z - zmax).sum(2)) + zmax[:, :, 0]
            lm = lm - lm.max(1, keepdims=True)
            lm = lm - np.log(np.exp(lm).sum(1, keepdims=True))
            out.append(np.maximum(lm, LOG_FLOOR))
        return out
    q = [np.exp(x) for x in lq]
    for k in range(b.arity):
        o = _outer([q[j] for j in range(b.arity) if j != k], log=False)  # (n, P)
        m = o @ b.mats[k] if b.shared else np.matmul(b.mats[k], o[:, :, None])[:, :, 0]
        s = m.sum(1, keepdims=True)
        with np.errstate(divide="ignore"):
            out.append(np.maximum(np.log(m / np.maximum(s, _TINY)), LOG_FLOOR))
    return out


#: Factors per chunk when comparing factor beliefs (keeps the (chunk, prod(shape)) temporaries in
#: cache instead of materialising all factor beliefs at once).
_CHUNK = 2048


def _factor_belief_change(
    b: _Block, q_old: list[NDArray[np.float64]], q_new: list[NDArray[np.float64]]
) -> float:
    """Largest L-inf change of block ``b``'s normalised factor beliefs.

    ``q_old[k]``, ``q_new[k]`` (n, s_k) are var->factor messages (any positive scale) of two
    successive iterations; the factor belief is ``table * outer(q_0, ..., q_{r-1})`` normalised.
    """
    worst = 0.0
    for a in range(0, b.n, _CHUNK):
        z = slice(a, min(a + _CHUNK, b.n))
        tab = b.table_flat if b.table_flat.shape[0] == 1 else b.table_flat[z]
        pair = []
        for qs in (q_old, q_new):
            full = _outer([q[z] for q in qs], log=False) * tab
            full /= np.maximum(full.sum(1, keepdims=True), _TINY)
            pair.append(full)
        worst = max(worst, float(np.abs(pair[1] - pair[0]).max()))
    return worst


def _factor_belief_change_sm(
    b: _Block, q_old: list[NDArray[np.float64]], q_new: list[NDArray[np.float64]]
) -> float:
    """As :func:`_factor_belief_change`, for state-major ``(s_k, n)`` messages."""
    tab = b.table_flat.T  # (prod(shape), 1 or n)
    worst = 0.0
    for a in range(0, b.n, _CHUNK):
        z = slice(a, min(a + _CHUNK, b.n))
        pair = []
        for qs in (q_old, q_new):
            full = qs[0][:, z]
            for v in qs[1:]:
                full = (full[:, None, :] * v[None, :, z]).reshape(-1, full.shape[1])
            full = full * (tab if tab.shape[1] == 1 else tab[:, z])
            full /= np.maximum(full.sum(0), _TINY)
            pair.append(full)
        worst = max(worst, float(np.abs(pair[1] - pair[0]).max()))
    return worst


class _Engine:
    """Flat message arrays and precomputed index arrays for one graph and config."""

    def __init__(self, graph: CompiledFactorGraph, config: BPConfig, classes: bool = False) -> None:
        self.graph = graph
        self.config = config
        cards = graph.cardinalities
        self.offsets = graph.state_offsets
        self.n_states = int(self.offsets[-1])
        self.uniform_card = int(cards[0]) if cards.size and (cards == cards[0]).all() else 0
        self.group_bases, self.n_msg = message_bases(graph)  # group by group, position by position
        self.full_blocks = [
            _make_block(g, None, self.offsets, self.group_bases[gi], config.log_domain)
            for gi, g in enumerate(graph.groups)
        ]
        esv = [b.state_idx[k].reshape(-1) for b in self.full_blocks for k in range(b.arity)]
        self.edge_state = np.concatenate(esv) if esv else np.zeros(0, dtype=np.int64)
        self.classes: list[list[_Block]] = []
        self.unary_first = any(g.arity == 1 for g in graph.groups)
        if classes:
            self.classes = self._colour_classes()

    # ------------------------------------------------------------------------ colouring
    def _colour_classes(self) -> list[list[_Block]]:
        """Greedy colouring of non-unary factors (no shared variable inside a colour)."""
        g_all = self.graph.groups
        unary = [(gi, None) for gi, g in enumerate(g_all) if g.arity == 1]
        rest = [gi for gi, g in enumerate(g_all) if g.arity > 1]
        classes: list[list[_Block]] = []
        if unary:
            classes.append([
                _make_block(g_all[gi], None, self.offsets, self.group_bases[gi],
                            self.config.log_domain) for gi, _ in unary
            ])
        if not rest:
            return classes
        # factors in global order
        gid = np.concatenate([np.full(g_all[gi].n_factors, gi) for gi in rest])
        fid = np.concatenate([np.arange(g_all[gi].n_factors) for gi in rest])
        order = np.argsort(np.concatenate([g_all[gi].factor_ids for gi in rest]), kind="stable")
        masks = [0] * self.graph.n_variables
        colour = np.empty(order.shape[0], dtype=np.int64)
        scopes_list = [g_all[gi].scopes.tolist() for gi in range(len(g_all))]
        for r in order.tolist():  # compile-time loop over factors (not in the iteration)
            sc = scopes_list[gid[r]][fid[r]]
            used = 0
            for v in sc:
                used |= masks[v]
            c = (~used & (used + 1)).bit_length() - 1
            bit = 1 << c
            for v in sc:
                masks[v] |= bit
            colour[r] = c
        for c in range(int(colour.max()) + 1):
            members = np.flatnonzero(colour == c)
            blocks = []
            for gi in rest:
                sel = fid[members[gid[members] == gi]]
                if sel.size:
                    blocks.append(_make_block(g_all[gi], np.sort(sel), self.offsets,
                                              self.group_bases[gi], self.config.log_domain))
            classes.append(blocks)
        return classes

    # ------------------------------------------------------------------------ helpers
    def var_sums(self, msg: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(
            np.bincount(self.edge_state, weights=msg, minlength=self.n_states), dtype=np.float64
        )

    def var_beliefs(self, svec: NDArray[np.float64]) -> NDArray[np.float64]:
        """Flat normalised variable beliefs from log sums (n_states,)."""
        if self.uniform_card:
            s = svec.reshape(-1, self.uniform_card)
            e = np.exp(s - s.max(1, keepdims=True))
            return (e / e.sum(1, keepdims=True)).reshape(-1)
        starts = self.offsets[:-1]
        cards = self.graph.cardinalities
        mx = np.repeat(np.maximum.reduceat(svec, starts), cards)
        e = np.exp(svec - mx)
        return e / np.repeat(np.add.reduceat(e, starts), cards)

    def split(self, excl: NDArray[np.float64], b: _Block) -> list[NDArray[np.float64]]:
        return [excl[b.msg_idx[k]].reshape(b.n, b.shape[k]) for k in range(b.arity)]

    def factor_change(self, excl_old: NDArray[np.float64], excl_new: NDArray[np.float64]) -> float:
        """Largest factor-belief change between two flat log var->factor message arrays."""
        worst = 0.0
        for b in self.full_blocks:
            if b.n == 0:
                continue
            qo = [np.exp(e - e.max(1, keepdims=True)) for e in self.split(excl_old, b)]
            qn = [np.exp(e - e.max(1, keepdims=True)) for e in self.split(excl_new, b)]
            worst = max(worst, _factor_belief_change(b, qo, qn))
        return worst


#: Contractions of at most this many multiply-adds (table size x factors) never run threaded:
#: OpenBLAS computes a GEMM with M*N*K <= 4 * 65536 on one thread (interface/gemm.c), so below
#: this the thread limit is a no-op and its ~0.6 ms cost is skipped.
_BLAS_SINGLE_THREAD_WORK = 65536


@functools.lru_cache(maxsize=1)
def _threadpool_controller() -> Any:
    """threadpoolctl's controller, built once per process (it scans the loaded libraries)."""
    try:
        from threadpoolctl import ThreadpoolController  # a scikit-learn dependency
    except ImportError:  # pragma: no cover
        return None
    return ThreadpoolController()


def _blas_threads(n: int | None, graph: CompiledFactorGraph | None = None
                  ) -> contextlib.AbstractContextManager[object]:
    """Limit BLAS threads to ``n`` for the duration of a run (no-op if None or unavailable, or
    if ``graph``'s contractions are too small for BLAS to thread)."""
    if n is None or (graph is not None and max(
            (int(np.prod(g.shape)) * g.n_factors for g in graph.groups), default=0
    ) <= _BLAS_SINGLE_THREAD_WORK):
        return contextlib.nullcontext()
    controller = _threadpool_controller()
    if controller is None:  # pragma: no cover
        return contextlib.nullcontext()
    return cast(contextlib.AbstractContextManager[object],
                controller.limit(limits=n, user_api="blas"))


def _run_generic(
    eng: _Engine, config: BPConfig
) -> tuple[NDArray[np.float64], int, float, list[float], NDArray[np.float64]]:
    """Any cardinalities, both schedules, both domains (list-of-blocks implementation)."""
    d = float(config.damping)
    msg = np.zeros(eng.n_msg)  # uniform start (log 1)
    svec = np.zeros(eng.n_states)
    excl = np.zeros(eng.n_msg)
    beliefs = eng.var_beliefs(svec)
    history: list[float] = []
    change = np.inf
    it = 0
    while it < config.max_iter:
        it += 1
        if config.schedule == "parallel":
            new = np.empty_like(msg)
            for b in eng.full_blocks:
                for k, m in enumerate(_new_messages(b, eng.split(excl, b), config.log_domain)):
                    new[b.msg_idx[k]] = m.reshape(-1)
            msg = new if d == 0.0 else d * msg + (1.0 - d) * new
        else:
            for ci, blocks in enumerate(eng.classes):
                for b in blocks:
                    ex = [svec[b.state_idx[k]] - msg[b.msg_idx[k]].reshape(b.n, b.shape[k])
                          for k in range(b.arity)]
                    for k, m in enumerate(_new_messages(b, ex, config.log_domain)):
                        old = msg[b.msg_idx[k]].reshape(b.n, b.shape[k])
                        upd = m if d == 0.0 else d * old + (1.0 - d) * m
                        msg[b.msg_idx[k]] = upd.reshape(-1) if isinstance(b.msg_idx[k], slice) else upd
                        if not (ci == 0 and eng.unary_first):
                            svec[b.state_idx[k]] += upd - old
                if ci == 0 and eng.unary_first:  # unary factors may share variables
                    svec = eng.var_sums(msg)
        svec = eng.var_sums(msg)  # (sequential: removes round-off drift of the += updates)
        excl_new = svec[eng.edge_state] - msg
        new_beliefs = eng.var_beliefs(svec)
        change = float(np.abs(new_beliefs - beliefs).max()) if beliefs.size else 0.0
        beliefs = new_beliefs
        if change <= config.tol or it == config.max_iter:
            change = max(change, eng.factor_change(excl, excl_new))
        excl = excl_new
        history.append(change)
        if change <= config.tol:
            break
    return beliefs, it, change, history, msg


def _run_parallel_uniform(
    eng: _Engine, config: BPConfig
) -> tuple[NDArray[np.float64], int, float, list[float], NDArray[np.float64]]:
    """Flooding schedule when every variable has the same cardinality ``c``.

    Same maths as :func:`_run_generic`, but on state-major ``(c, edges)`` arrays with
    preallocated buffers: every reduction runs over the short state axis 0 (numpy vectorises
    along the long edge axis), outer products broadcast along edges, and each contraction is one
    BLAS ``(c, P) @ (P, F)`` product. An iteration is a fixed, small number of numpy calls.
    """
    c = eng.uniform_card
    d = float(config.damping)
    n_var = eng.graph.n_variables
    n_edges = eng.n_msg // c
    edge_var = eng.edge_state.reshape(n_edges, c)[:, 0] // c
    flat_index = (np.arange(c)[:, None] * n_var + edge_var[None, :]).reshape(-1)
    msg = np.zeros((c, n_edges))
    new = np.empty((c, n_edges))
    q = np.ones((c, n_edges))  # var->factor messages, linear, max 1 per edge (uniform start)
    q_prev = np.ones((c, n_edges))
    log_domain = config.log_domain
    lq = np.zeros((c, n_edges))  # log var->factor messages (log-domain contraction only)
    ex = np.empty((c, n_edges))
    colmax = np.empty(n_edges)
    norm = np.empty(n_edges)
    consts: list[tuple[slice, NDArray[np.float64]]] = []
    ops: list[tuple[Any, ...]] = []
    rows_of: list[list[tuple[int, int]]] = []
    row = 0
    for b in eng.full_blocks:
        rows = [(row + k * b.n, row + (k + 1) * b.n) for k in range(b.arity)]
        rows_of.append(rows)
        row += b.arity * b.n
        if b.const_log is not None:
            value = b.const_log if log_domain else np.exp(b.const_log)
            consts.append((slice(rows[0][0], rows[0][1]), value.T.copy()))
            continue
        qs = [(lq if log_domain else q)[:, r0:r1] for r0, r1 in rows]
        buf = np.empty((c, c, b.n)) if b.arity == 3 else None  # shared by the 3 positions
        for k in range(b.arity):
            others = [qs[j] for j in range(b.arity) if j != k]
            cols = slice(rows[k][0], rows[k][1])
            if log_domain:  # only shared tables reach here (see run_loopy_bp)
                p_other = int(np.prod([b.shape[j] for j in range(b.arity) if j != k]))
                ops.append(("log", others, b.mats[k][:, :, None], np.empty((c, p_other, b.n)),
                            np.empty((c, b.n)), cols))
            elif b.shared:
                mat = np.ascontiguousarray(b.mats[k].T)  # (c, P)
                mat = mat / mat.max()  # scale only (see the no-normalisation note below)
                if buf is not None:
                    ops.append(("pair", others[0][:, None, :], others[1][None, :, :], buf,
                                buf.reshape(c * c, b.n), mat, cols))
                else:
                    ops.append(("shared", others, mat, cols))
            else:
                mats = b.mats[k] / b.mats[k].max(axis=(1, 2), keepdims=True)  # scale only
                ops.append(("table", others, mats, cols))
    beliefs = eng.var_beliefs(np.zeros(eng.n_states))
    history: list[float] = []
    change = np.inf
    it = 0
    while it < config.max_iter:
        it += 1
        for cols, value in consts:
            new[:, cols] = value
        for op in ops:
            if op[0] == "pair":
                _, qa, qb, buf3, buf2, mat, cols = op
                np.multiply(qa, qb, out=buf3)
                new[:, cols] = mat @ buf2
            elif op[0] == "shared":
                _, others, mat, cols = op
                o = others[0]
                for v in others[1:]:
                    o = (o[:, None, :] * v[None, :, :]).reshape(-1, o.shape[1])
                new[:, cols] = mat @ o
            elif op[0] == "log":
                _, others, ltab, z, zmax, cols = op
                lo = others[0]
                for v in others[1:]:
                    lo = (lo[:, None, :] + v[None, :, :]).reshape(-1, lo.shape[1])
                np.add(ltab, lo[None, :, :], out=z)  # (c, P, n) log-terms
                np.max(z, axis=1, out=zmax)
                z -= zmax[:, None, :]
                np.exp(z, out=z)
                new[:, cols] = np.log(z.sum(1)) + zmax
            else:
                _, others, mats, cols = op
                o = _outer([v.T for v in others], log=False)  # (n, P)
                new[:, cols] = np.matmul(mats, o[:, :, None])[:, :, 0].T
        if log_domain:
            np.max(new, axis=0, out=norm)
            new -= norm
            np.log(np.exp(new).sum(0), out=norm)
            new -= norm
        else:
            # No normalisation: beliefs, var->factor messages (shifted by their maximum) and
            # damped log-messages are invariant to a per-message scale, and the scale stays
            # bounded because every q has maximum 1 and every table maximum 1 (tables spanning
            # more than ~1e300 need log_domain=True). Saves three passes per iteration.
            with np.errstate(divide="ignore"):
                np.log(new, out=new)
        np.maximum(new, LOG_FLOOR, out=new)
        if d == 0.0:
            msg[...] = new
        else:
            msg *= d
            new *= 1.0 - d
            msg += new
        svec = np.bincount(flat_index, weights=msg.reshape(-1), minlength=c * n_var)
        svec = svec.reshape(c, n_var)
        np.take(svec.reshape(-1), flat_index, out=ex.reshape(-1))
        ex -= msg
        np.max(ex, axis=0, out=colmax)
        np.copyto(q_prev, q)  # the precomputed op views point into q, so q stays one buffer
        if log_domain:
            np.subtract(ex, colmax, out=lq)
            np.exp(lq, out=q)
        else:
            np.subtract(ex, colmax, out=q)
            np.exp(q, out=q)
        e = np.exp(svec - svec.max(0))
        new_beliefs = (e / e.sum(0)).T.reshape(-1)
        change = float(np.abs(new_beliefs - beliefs).max()) if beliefs.size else 0.0
        beliefs = new_beliefs
        if change <= config.tol or it == config.max_iter:
            for b, rows in zip(eng.full_blocks, rows_of):
                if b.n:
                    change = max(change, _factor_belief_change_sm(
                        b, [q_prev[:, r0:r1] for r0, r1 in rows],
                        [q[:, r0:r1] for r0, r1 in rows]))
        history.append(change)
        if change <= config.tol:
            break
    return beliefs, it, change, history, msg.T.reshape(-1)  # edge-major = the generic layout


def _logsumexp_rows(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """log(sum(exp(x), axis=1)) of an (n, s) array, stable."""
    mx = x.max(1)
    return np.log(np.exp(x - mx[:, None]).sum(1)) + mx


def _bethe_log_z(eng: _Engine, msg: NDArray[np.float64]) -> float:
    """Bethe log partition function from the flat log factor->variable messages ``msg``.

    Message form of the Bethe free energy at a BP fixed point (Yedidia, Freeman, Weiss 2005):
    ``log Z = sum_a log Z_a + sum_i log Z_i - sum_(a,i) log Z_ai`` with
    ``Z_a = sum_x f_a(x) prod_i q_ia(x_i)``, ``Z_i = sum_x prod_a m_ai(x)`` and
    ``Z_ai = sum_x m_ai(x) q_ia(x)`` (q: variable->factor, m: factor->variable messages). Every
    term is invariant to the scale of each message, so unnormalised messages are fine; on a
    tree it is the exact log Z. Uses the factor tables as given (not normalised).
    """
    svec = eng.var_sums(msg)
    excl = svec[eng.edge_state] - msg  # log q, unnormalised
    total = 0.0
    for b in eng.full_blocks:
        if b.n == 0:
            continue
        lq = eng.split(excl, b)
        shift = np.sum([e.max(1) for e in lq], axis=0)  # (n,)
        q = [np.exp(e - e.max(1, keepdims=True)) for e in lq]
        for a in range(0, b.n, _CHUNK):
            z = slice(a, min(a + _CHUNK, b.n))
            tab = b.table_flat if b.table_flat.shape[0] == 1 else b.table_flat[z]
            za = (_outer([v[z] for v in q], log=False) * tab).sum(1)
            with np.errstate(divide="ignore"):
                total += float((np.log(za) + shift[z]).sum())
    starts = eng.offsets[:-1]
    cards = eng.graph.cardinalities
    if eng.uniform_card:
        c = eng.uniform_card
        total += float(_logsumexp_rows(svec.reshape(-1, c)).sum())
        total -= float(_logsumexp_rows((msg + excl).reshape(-1, c)).sum())
    else:  # per-variable log-sum-exp over segments of the flat state vector
        mx = np.maximum.reduceat(svec, starts)
        total += float((np.log(np.add.reduceat(np.exp(svec - np.repeat(mx, cards)), starts)) + mx).sum())
        for b in eng.full_blocks:
            for k in range(b.arity):
                idx = b.msg_idx[k]
                both = (msg[idx] + excl[idx]).reshape(b.n, b.shape[k])
                total -= float(_logsumexp_rows(both).sum()) if b.n else 0.0
    return total
