"""numba kernels of the sequential loopy BP schedules (see ``docs/bp_engine.md``).

Input: a factor graph flattened into CSR-like arrays (:class:`slim_fg.relation_graph.bp_sequential.
SweepPlan` builds them) and the flat log-message array of :mod:`slim_fg.relation_graph.loopy_bp`.
Output: the messages updated in place, the iteration count, the last belief change and the
change after each sweep.

One sweep visits the factors one by one in the plan's order. For each factor it forms the
variable->factor messages ``q_k = bel_v / m_kv`` (rescaled to maximum 1) from running linear
per-variable beliefs ``bel_v = prod_f m_fv`` (kept at maximum 1), so every update sees all earlier
updates of the sweep (Gauss-Seidel); contracts the table with them into one new message per scope
position, normalises it to sum 1 (floor 1e-300), damps it geometrically and multiplies the
variable's belief by ``new / old``. No exp or log inside a sweep (an earlier log-domain kernel
spent half its time in them). After a sweep the beliefs are rebuilt from the messages (no
round-off drift) and libDAI's stopping rule is applied: the largest change of a variable belief,
and of a factor belief once the variable beliefs met ``tol``. The Bethe log Z is computed from the
final log-messages.

The kernels are compiled on first use and cached on disk by numba (``cache=True``); numba is
imported only when a sequential schedule runs, so the parallel schedule never pays for it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Same floor as :data:`slim_fg.relation_graph.loopy_bp.LOG_FLOOR` (kept literal: the kernel
#: module must not import the engine, which imports it).
LOG_FLOOR = -1000.0
_TINY = 1e-300
#: In the stopping check and the Bethe log Z, LLVM may reassociate sums and fuse multiply-adds
#: (no "no-NaN / no-inf" assumptions; results move by ~1e-16). The sweeps keep exact IEEE order:
#: the same flags there were 1.5x faster on an isolated contraction but no faster in a sweep.
_FAST = {"reassoc", "contract"}


@njit(cache=True, error_model="numpy")
def greedy_colours(ptr, edge_var, order, n_var, first_colour):  # pragma: no cover - numba
    """Greedy colouring: each factor of ``order`` gets the lowest colour not yet used by a
    factor sharing one of its variables; returns ``(n_factors,)`` colours (others -1)."""
    n_fac = ptr.shape[0] - 1
    colour = np.full(n_fac, -1, np.int64)
    max_deg = 0
    deg = np.zeros(n_var, np.int64)
    for e in range(edge_var.shape[0]):
        deg[edge_var[e]] += 1
    for v in range(n_var):
        max_deg = max(max_deg, deg[v])
    max_ar = 1
    for f in range(n_fac):
        max_ar = max(max_ar, ptr[f + 1] - ptr[f])
    n_words = (max_ar * max_deg) // 64 + 1
    used = np.zeros((n_var, n_words), np.uint64)
    for i in range(order.shape[0]):
        f = order[i]
        c = 0
        while True:
            w = c // 64
            bit = np.uint64(1) << np.uint64(c % 64)
            free = True
            for e in range(ptr[f], ptr[f + 1]):
                if used[edge_var[e], w] & bit:
                    free = False
                    break
            if free:
                break
            c += 1
        for e in range(ptr[f], ptr[f + 1]):
            used[edge_var[e], c // 64] |= np.uint64(1) << np.uint64(c % 64)
        colour[f] = c + first_colour
    return colour


@njit(cache=True, inline="always")
def _var_to_factor(svec, msg, var_off, edge_var, edge_msg, e, q, qo):  # pragma: no cover
    """Linear var->factor message of edge ``e`` into ``q[qo:qo+card]``, maximum 1; returns the
    log-maximum taken out."""
    v = edge_var[e]
    s0 = var_off[v]
    card = var_off[v + 1] - s0
    mo = edge_msg[e]
    mx = -np.inf
    for s in range(card):
        x = svec[s0 + s] - msg[mo + s]
        q[qo + s] = x
        if x > mx:
            mx = x
    for s in range(card):
        q[qo + s] = np.exp(q[qo + s] - mx)
    return mx


@njit(cache=True, inline="always")
def _scratch(max_ar, max_card):  # pragma: no cover - numba
    """Per-factor work arrays: messages ``q``, their offsets, cardinalities, a state tuple."""
    return (np.empty(max_ar * max_card), np.empty(max_ar, np.int64), np.empty(max_ar, np.int64),
            np.empty(max_ar, np.int64))


@njit(cache=True, inline="always")
def _first_state(idx, cards, ar):  # pragma: no cover - numba
    """Set ``idx[:ar]`` to the first state; returns the number of states."""
    size = 1
    for k in range(ar):
        size *= cards[k]
        idx[k] = 0
    return size


@njit(cache=True, inline="always")
def _next_state(idx, cards, ar):  # pragma: no cover - numba
    """Mixed-radix increment of the state tuple ``idx[:ar]``, last position fastest (C order)."""
    k = ar - 1
    while k >= 0:
        idx[k] += 1
        if idx[k] < cards[k]:
            return
        idx[k] = 0
        k -= 1


@njit(cache=True, inline="always")
def _triple6(tab, t0, q, o1, o2, out):  # pragma: no cover - numba
    """The arity-3 contraction of :func:`_factor_messages` for 6 x 6 x 6 tables (the SLiM
    consistency factor), unrolled over the last axis so that its six messages and table entries
    stay in registers (1.3-1.5x faster than the general loop)."""
    p0, p1, p2, p3, p4, p5 = q[o2], q[o2 + 1], q[o2 + 2], q[o2 + 3], q[o2 + 4], q[o2 + 5]
    r0 = r1 = r2 = r3 = r4 = r5 = 0.0
    for a in range(6):
        qa = q[a]
        acc0 = 0.0
        for b in range(6):
            base = t0 + (a * 6 + b) * 6
            t_0, t_1, t_2 = tab[base], tab[base + 1], tab[base + 2]
            t_3, t_4, t_5 = tab[base + 3], tab[base + 4], tab[base + 5]
            acc = t_0 * p0 + t_1 * p1 + t_2 * p2 + t_3 * p3 + t_4 * p4 + t_5 * p5
            qb = q[o1 + b]
            w = qa * qb
            r0 += w * t_0
            r1 += w * t_1
            r2 += w * t_2
            r3 += w * t_3
            r4 += w * t_4
            r5 += w * t_5
            acc0 += qb * acc
            out[o1 + b] += qa * acc
        out[a] = acc0
    out[o2], out[o2 + 1], out[o2 + 2] = r0, r1, r2
    out[o2 + 3], out[o2 + 4], out[o2 + 5] = r3, r4, r5


@njit(cache=True, error_model="numpy")
def _factor_messages(tab, t0, ar, cards, q, qoff, out, pre, idx):  # pragma: no cover
    """Unnormalised factor->variable messages of one factor into ``out[qoff[k]:...]``.

    ``tab[t0:]`` is the C-order table, ``cards[k]`` and ``q[qoff[k]:]`` position k's cardinality
    and var->factor message. Arity 1 to 3 have unrolled loops, higher arity a mixed-radix one.
    """
    for k in range(ar):
        for s in range(cards[k]):
            out[qoff[k] + s] = 0.0
    if ar == 1:
        for s in range(cards[0]):
            out[s] = tab[t0 + s]
    elif ar == 2:
        c0, c1 = cards[0], cards[1]
        o1 = qoff[1]
        for a in range(c0):
            acc = 0.0
            qa = q[a]
            for b in range(c1):
                t = tab[t0 + a * c1 + b]
                acc += t * q[o1 + b]
                out[o1 + b] += qa * t
            out[a] = acc
    elif ar == 3 and cards[0] == 6 and cards[1] == 6 and cards[2] == 6:
        _triple6(tab, t0, q, qoff[1], qoff[2], out)
    elif ar == 3:
        c0, c1, c2 = cards[0], cards[1], cards[2]
        o1, o2 = qoff[1], qoff[2]
        for a in range(c0):
            qa = q[a]
            acc0 = 0.0
            for b in range(c1):
                base = t0 + (a * c1 + b) * c2
                w = qa * q[o1 + b]
                acc = 0.0
                for c in range(c2):
                    t = tab[base + c]
                    acc += t * q[o2 + c]
                    out[o2 + c] += w * t
                acc0 += q[o1 + b] * acc
                out[o1 + b] += qa * acc
            out[a] = acc0
    else:
        for x in range(_first_state(idx, cards, ar)):
            t = tab[t0 + x]
            if t != 0.0:
                pre[0] = t
                for k in range(1, ar):
                    pre[k] = pre[k - 1] * q[qoff[k - 1] + idx[k - 1]]
                suf = 1.0
                for k in range(ar - 1, -1, -1):
                    out[qoff[k] + idx[k]] += pre[k] * suf
                    suf *= q[qoff[k] + idx[k]]
            _next_state(idx, cards, ar)


@njit(cache=True, error_model="numpy")
def _var_sums(svec, msg, var_off, edge_var, edge_msg):  # pragma: no cover
    svec[:] = 0.0
    for e in range(edge_var.shape[0]):
        v = edge_var[e]
        s0 = var_off[v]
        mo = edge_msg[e]
        for s in range(var_off[v + 1] - s0):
            svec[s0 + s] += msg[mo + s]


@njit(cache=True, inline="always", fastmath=_FAST)
def _products6(tab, t0, q, o1, o2, out):  # pragma: no cover - numba
    """:func:`_factor_products` for a 6 x 6 x 6 table, unrolled over the last axis (8x faster
    than the general loop: it dominated the stopping check and the Bethe log Z)."""
    p0, p1, p2, p3, p4, p5 = q[o2], q[o2 + 1], q[o2 + 2], q[o2 + 3], q[o2 + 4], q[o2 + 5]
    z = 0.0
    for a in range(6):
        qa = q[a]
        for b in range(6):
            w = qa * q[o1 + b]
            x = (a * 6 + b) * 6
            v0, v1, v2 = tab[t0 + x] * w * p0, tab[t0 + x + 1] * w * p1, tab[t0 + x + 2] * w * p2
            v3, v4, v5 = tab[t0 + x + 3] * w * p3, tab[t0 + x + 4] * w * p4, tab[t0 + x + 5] * w * p5
            out[x], out[x + 1], out[x + 2], out[x + 3], out[x + 4], out[x + 5] = v0, v1, v2, v3, v4, v5
            z += (v0 + v1) + (v2 + v3) + (v4 + v5)
    return z


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def _factor_products(tab, t0, ar, cards, q, qoff, out, idx):  # pragma: no cover
    """``out[x] = T(x) prod_k q_k(x_k)`` over the factor's C-order states; returns the sum."""
    if ar == 3 and cards[0] == 6 and cards[1] == 6 and cards[2] == 6:
        return _products6(tab, t0, q, qoff[1], qoff[2], out)
    z = 0.0
    if ar == 3:
        c0, c1, c2 = cards[0], cards[1], cards[2]
        o1, o2 = qoff[1], qoff[2]
        x = 0
        for a in range(c0):
            for b in range(c1):
                w = q[a] * q[o1 + b]
                for c in range(c2):
                    p = tab[t0 + x] * w * q[o2 + c]
                    out[x] = p
                    z += p
                    x += 1
        return z
    for x in range(_first_state(idx, cards, ar)):
        p = tab[t0 + x]
        for k in range(ar):
            p *= q[qoff[k] + idx[k]]
        out[x] = p
        z += p
        _next_state(idx, cards, ar)
    return z


@njit(cache=True, error_model="numpy")
def _factor_qs(svec, msg, var_off, ptr, edge_var, edge_msg, f, q, qoff, cards, max_card):  # pragma: no cover
    """Var->factor messages of factor ``f`` (maximum 1 each) into ``q``; returns the sum of the
    log-maxima (the scale taken out) and sets ``qoff``, ``cards``."""
    shift = 0.0
    for k in range(ptr[f + 1] - ptr[f]):
        qoff[k] = k * max_card
        shift += _var_to_factor(svec, msg, var_off, edge_var, edge_msg, ptr[f] + k, q, qoff[k])
        cards[k] = var_off[edge_var[ptr[f] + k] + 1] - var_off[edge_var[ptr[f] + k]]
    return shift


@njit(cache=True, error_model="numpy")
def _factor_qs_linear(bel, lin, var_off, ptr, edge_var, f, q, qoff, cards, max_card):  # pragma: no cover
    """Var->factor messages ``bel_v / m_fv`` of factor ``f`` (maximum 1 each) into ``q`` from
    linear beliefs and messages (kernel layout: factor f's messages at ``ptr[f] * max_card``)."""
    for k in range(ptr[f + 1] - ptr[f]):
        v = edge_var[ptr[f] + k]
        b0 = var_off[v]
        card = var_off[v + 1] - b0
        mo = (ptr[f] + k) * max_card
        qo = k * max_card
        qoff[k] = qo
        cards[k] = card
        mx = 0.0
        for s in range(card):
            x = bel[b0 + s] / lin[mo + s]
            q[qo + s] = x
            mx = max(mx, x)
        inv = 1.0 / mx
        for s in range(card):
            q[qo + s] *= inv


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def factor_belief_change(bel_a, lin_a, bel_b, lin_b, var_off, ptr, edge_var, fac_tab, tab,
                         max_card, max_ar, max_size):  # pragma: no cover
    """Largest L-inf change of a normalised factor belief ``T(x) prod_k q_k(x_k)`` between the
    linear beliefs and messages ``(bel_a, lin_a)`` and ``(bel_b, lin_b)``."""
    qa, qoff, cards, idx = _scratch(max_ar, max_card)
    qb = np.empty(max_ar * max_card)
    ba = np.empty(max_size)
    bb = np.empty(max_size)
    worst = 0.0
    for f in range(ptr.shape[0] - 1):
        ar = ptr[f + 1] - ptr[f]
        _factor_qs_linear(bel_a, lin_a, var_off, ptr, edge_var, f, qa, qoff, cards, max_card)
        _factor_qs_linear(bel_b, lin_b, var_off, ptr, edge_var, f, qb, qoff, cards, max_card)
        ia = 1.0 / max(_factor_products(tab, fac_tab[f], ar, cards, qa, qoff, ba, idx), _TINY)
        ib = 1.0 / max(_factor_products(tab, fac_tab[f], ar, cards, qb, qoff, bb, idx), _TINY)
        for x in range(_first_state(idx, cards, ar)):
            worst = max(worst, abs(bb[x] * ib - ba[x] * ia))
    return worst


@njit(cache=True, error_model="numpy")
def bethe_log_z(msg, var_off, ptr, edge_var, edge_msg, fac_tab, tab, tab_log_scale,
                max_card, max_ar, max_size):  # pragma: no cover
    """Bethe log Z at the log-messages ``msg`` (message form; see
    :func:`slim_fg.relation_graph.loopy_bp._bethe_log_z`): ``sum_a log Z_a + sum_i (1 - deg_i)
    log sum_x exp(S_i(x))``, since ``Z_ai = sum_x m_ai(x) q_ia(x) = sum_x exp(S_i(x))``.
    ``tab_log_scale[f]`` is the log of the factor by which factor f's table was scaled down."""
    n_var = var_off.shape[0] - 1
    svec = np.zeros(var_off[n_var])
    _var_sums(svec, msg, var_off, edge_var, edge_msg)
    q, qoff, cards, idx = _scratch(max_ar, max_card)
    b = np.empty(max_size)
    total = 0.0
    for f in range(ptr.shape[0] - 1):
        shift = _factor_qs(svec, msg, var_off, ptr, edge_var, edge_msg, f, q, qoff, cards,
                           max_card)
        za = _factor_products(tab, fac_tab[f], ptr[f + 1] - ptr[f], cards, q, qoff, b, idx)
        total += np.log(za) + shift + tab_log_scale[f]
    deg = np.zeros(n_var)
    for e in range(edge_var.shape[0]):
        deg[edge_var[e]] += 1.0
    for v in range(n_var):
        mx = -np.inf
        for s in range(var_off[v], var_off[v + 1]):
            mx = max(mx, svec[s])
        tot = 0.0
        for s in range(var_off[v], var_off[v + 1]):
            tot += np.exp(svec[s] - mx)
        total += (1.0 - deg[v]) * (np.log(tot) + mx)
    return total


@njit(cache=True, error_model="numpy")
def _linear_beliefs(bel, lin, var_off, ptr, edge_var, max_card):  # pragma: no cover
    """``bel_v = prod_f m_fv`` from the linear messages, rescaled to maximum 1 after each
    factor (no underflow while a state's belief is above 1e-300 of the maximum)."""
    bel[:] = 1.0
    for f in range(ptr.shape[0] - 1):
        for e in range(ptr[f], ptr[f + 1]):
            v = edge_var[e]
            b0 = var_off[v]
            mo = e * max_card
            mx = 0.0
            for s in range(var_off[v + 1] - b0):
                bel[b0 + s] *= lin[mo + s]
                mx = max(mx, bel[b0 + s])
            for s in range(var_off[v + 1] - b0):
                bel[b0 + s] /= mx


@njit(cache=True, error_model="numpy")
def _normalised(bel, var_off, out):  # pragma: no cover
    for v in range(var_off.shape[0] - 1):
        tot = 0.0
        for s in range(var_off[v], var_off[v + 1]):
            tot += bel[s]
        for s in range(var_off[v], var_off[v + 1]):
            out[s] = bel[s] / tot


@njit(cache=True, error_model="numpy")
def run_sweeps(var_off, ptr, edge_var, edge_msg, fac_tab, tab, constant, max_card, max_ar,
               max_size, msg, damping, tol, max_iter, history):  # pragma: no cover - numba
    """Sequential sweeps over the factors ``0..F-1`` (already in update order) until libDAI's
    stopping rule holds; returns ``(iterations, change, beliefs)``.

    Messages are kept linear, normalised to sum 1 and floored at ``exp(LOG_FLOOR)`` (1e-300 in
    practice: ``_TINY``), factor by factor in the kernel's own layout (factor f's at
    ``ptr[f] * max_card``, read in sweep order); beliefs as linear products rescaled to maximum 1,
    so a var->factor message is ``bel_v / m_fv``: no exp or log in a sweep. The final messages are
    written to ``msg`` (flat log-messages, engine layout ``edge_msg``). ``constant[f]`` marks
    factors whose messages do not depend on the others (unary), updated in the first sweep only
    when undamped. ``max_card``, ``max_ar``, ``max_size``: largest cardinality, arity, table."""
    n_var = var_off.shape[0] - 1
    n_states = var_off[n_var]
    n_fac = ptr.shape[0] - 1
    n_edges = ptr[n_fac]
    lin = np.empty(n_edges * max_card)
    for e in range(n_edges):  # start from the given log-messages (uniform: 0)
        for s in range(var_off[edge_var[e] + 1] - var_off[edge_var[e]]):
            lin[e * max_card + s] = max(np.exp(msg[edge_msg[e] + s]), _TINY)
    bel = np.empty(n_states)
    _linear_beliefs(bel, lin, var_off, ptr, edge_var, max_card)
    bel_prev = bel.copy()
    lin_prev = lin.copy()
    beliefs = np.empty(n_states)
    new_beliefs = np.empty(n_states)
    _normalised(bel, var_off, beliefs)
    q, qoff, cards, idx = _scratch(max_ar, max_card)
    out = np.empty(max_ar * max_card)
    pre = np.empty(max_ar)
    change = np.inf
    it = 0
    while it < max_iter:
        it += 1
        for f in range(n_fac):
            if constant[f] and it > 1 and damping == 0.0:
                continue
            ar = ptr[f + 1] - ptr[f]
            _factor_qs_linear(bel, lin, var_off, ptr, edge_var, f, q, qoff, cards, max_card)
            _factor_messages(tab, fac_tab[f], ar, cards, q, qoff, out, pre, idx)
            for k in range(ar):
                e = ptr[f] + k
                b0 = var_off[edge_var[e]]
                mo = e * max_card
                o = qoff[k]
                tot = 0.0
                for s in range(cards[k]):
                    tot += out[o + s]
                inv = 1.0 / max(tot, _TINY)
                mx = 0.0
                for s in range(cards[k]):
                    x = max(out[o + s] * inv, _TINY)
                    old = lin[mo + s]
                    if damping != 0.0:
                        x = old ** damping * x ** (1.0 - damping)
                    b = bel[b0 + s] * (x / old)
                    bel[b0 + s] = b
                    mx = max(mx, b)
                    lin[mo + s] = x
                inv = 1.0 / mx
                for s in range(cards[k]):
                    bel[b0 + s] *= inv
        _linear_beliefs(bel, lin, var_off, ptr, edge_var, max_card)  # no round-off drift
        _normalised(bel, var_off, new_beliefs)
        change = 0.0
        for s in range(n_states):
            change = max(change, abs(new_beliefs[s] - beliefs[s]))
        beliefs[:] = new_beliefs
        if change <= tol or it == max_iter:
            change = max(change, factor_belief_change(
                bel_prev, lin_prev, bel, lin, var_off, ptr, edge_var, fac_tab, tab,
                max_card, max_ar, max_size))
        history[it - 1] = change
        if change <= tol:
            break
        bel_prev[:] = bel
        lin_prev[:] = lin
    for e in range(n_edges):
        for s in range(var_off[edge_var[e] + 1] - var_off[edge_var[e]]):
            msg[edge_msg[e] + s] = max(np.log(lin[e * max_card + s]), LOG_FLOOR)
    return it, change, beliefs
