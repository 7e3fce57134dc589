"""The Hessian of an NLP's Lagrangian, assembled from per-segment pieces that are reused.

IPOPT's exact Hessian is the most expensive part of building a solver: CasADi
differentiates the whole expression graph twice. A traverse NLP is a chain of phases
(:class:`~monkeybar_pin.ocp.transcription.nlp.Segment`) joined by small edge constraints, and its
Lagrangian is block diagonal over the phases plus the edges' terms. The phase blocks
depend only on the phase's structure, so a traverse of new knot counts or a new
layout needs no new second derivatives for a phase seen before: its Hessian function
is taken from a cache keyed by the segment's structure and called on the segment's
slice of the variables. Only the edges (and anything else outside the segments) are
differentiated anew.

A cached piece is reused only after a check that the segment's cost and constraints
agree with the cached ones at a fixed probe point, so a stale key cannot give a wrong
Hessian; anything unexpected (a segment that uses outside symbols) falls back to
CasADi's own Hessian.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable

import casadi as ca
import numpy as np

from monkeybar_pin.ocp.transcription.nlp import NLP, Segment

MAX_PIECES = 256
"""Segment Hessians kept (least recently used go first)."""
PROBE_SEED = 20261215
"""Seed of the probe point that checks a cached piece against a segment."""

_PIECES: OrderedDict[Hashable, tuple[ca.Function, ca.Function, list[np.ndarray]]] = OrderedDict()
_JACOBIANS: OrderedDict[Hashable, tuple[ca.Function, ca.Function, list[np.ndarray]]] = (
    OrderedDict())


def _vcat(parts: list[ca.SX]) -> ca.SX:
    return ca.vertcat(*parts) if parts else ca.SX(0, 1)


def _segment_exprs(nlp: NLP, seg: Segment) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
    w, p, g, cost = nlp.parts()
    f = ca.sum1(_vcat(cost[seg.cost[0]:seg.cost[1]]))
    return (_vcat(w[seg.w[0]:seg.w[1]]), _vcat(p[seg.p[0]:seg.p[1]]), f,
            _vcat(g[seg.g[0]:seg.g[1]]))


def _probe(fn: ca.Function) -> list[np.ndarray]:
    rng = np.random.default_rng(PROBE_SEED)
    return [rng.uniform(0.5, 1.5, fn.size1_in(i)) for i in range(fn.n_in())]


def _same(a: ca.Function, b: ca.Function, probe: list[np.ndarray]) -> bool:
    if [a.size_in(i) for i in range(a.n_in())] != [b.size_in(i) for i in range(b.n_in())]:
        return False
    for ya, yb in zip(a.call(probe), b.call(probe), strict=True):
        va, vb = np.asarray(ya, dtype=float), np.asarray(yb, dtype=float)
        if va.shape != vb.shape or not np.all(np.isfinite(va)):
            return False
        if not np.allclose(va, vb, rtol=1e-12, atol=1e-12):
            return False
    return True


def _cached(nlp: NLP, seg: Segment,
            store: OrderedDict[Hashable, tuple[ca.Function, ca.Function, list[np.ndarray]]],
            make: Callable[[ca.SX, ca.SX, ca.SX, ca.SX], ca.Function]) -> ca.Function | None:
    """The piece ``make(x_s, p_s, f_s, g_s)`` of a segment, from ``store`` when it matches."""
    made = nlp.memo.get(("segment", seg))  # the Hessian's and the Jacobian's pieces share it
    if made is None:
        x, p, f, g = _segment_exprs(nlp, seg)
        try:
            own = ca.Function("segment", [x, p], [f, g])
        except RuntimeError:  # the segment uses symbols of the rest of the NLP
            own = None
        made = nlp.memo[("segment", seg)] = (x, p, f, g, own)
    x, p, f, g, own = made
    if own is None:
        return None
    key = (seg.key, x.numel(), p.numel(), g.numel())
    hit = store.get(key)
    if hit is not None and _same(own, hit[0], hit[2]):
        store.move_to_end(key)
        return hit[1]
    piece = make(x, p, f, g)
    store[key] = (own, piece, _probe(own))
    while len(store) > MAX_PIECES:
        store.popitem(last=False)
    return piece


def _hessian_piece(x: ca.SX, p: ca.SX, f: ca.SX, g: ca.SX) -> ca.Function:
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.numel())
    hess = ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g), x)[0])
    return ca.Function("segment_hess", [x, p, lam_f, lam_g], [hess])


def _jacobian_piece(x: ca.SX, p: ca.SX, f: ca.SX, g: ca.SX) -> ca.Function:
    return ca.Function("segment_jac", [x, p], [g, ca.jacobian(g, x)])


def _piece(nlp: NLP, seg: Segment) -> ca.Function | None:
    """The segment's Hessian function ``(x_s, p_s, lam_f, lam_g_s) -> triu(H_s)``."""
    return _cached(nlp, seg, _PIECES, _hessian_piece)


def _offsets(parts: list[ca.SX]) -> np.ndarray:
    return np.concatenate([[0], np.cumsum([e.numel() for e in parts])]).astype(int)


def _rest(nlp: NLP, covered_g: set[int], covered_cost: set[int]) -> ca.Function:
    """Hessian function of everything outside the segments, on the full vectors."""
    w, p, g, cost = nlp.parts()
    x, par = _vcat(w), _vcat(p)
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", sum(e.numel() for e in g))
    rows = _offsets(g)
    lag = lam_f * ca.sum1(_vcat([c for i, c in enumerate(cost) if i not in covered_cost]))
    for i, expr in enumerate(g):
        if i not in covered_g and expr.numel():
            lag += ca.dot(lam_g[int(rows[i]):int(rows[i + 1])], expr)
    return ca.Function("rest_hess", [x, par, lam_f, lam_g],
                       [ca.triu(ca.hessian(lag, x)[0])])


def lagrangian_hessian(nlp: NLP) -> ca.Function | None:
    """``nlp_hess_l`` for ``casadi.nlpsol``: ``(x, p, lam_f, lam_g) -> triu(Hessian)``.

    The Hessian of ``lam_f f + lam_g' g`` with respect to the variables, the segments'
    blocks from the reused pieces. ``None`` when ``nlp`` has no segments or one of
    them is not self-contained (then CasADi's own Hessian is the one to use).
    """
    if not nlp.segments:
        return None
    w, p, g, _ = nlp.parts()
    wo, po, go = _offsets(w), _offsets(p), _offsets(g)
    X, P = ca.MX.sym("x", int(wo[-1])), ca.MX.sym("p", int(po[-1]))
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", int(go[-1]))
    blocks: list[ca.MX] = []
    at = 0
    covered_g: set[int] = set()
    covered_cost: set[int] = set()
    for seg in nlp.segments:
        piece = _piece(nlp, seg)
        (w0, w1), (p0, p1), (g0, g1) = (wo[list(seg.w)], po[list(seg.p)], go[list(seg.g)])
        if piece is None or w0 < at:
            return None
        if w0 > at:
            blocks.append(ca.MX(int(w0 - at), int(w0 - at)))
        blocks.append(piece(X[int(w0):int(w1)], P[int(p0):int(p1)], lam_f,
                            lam_g[int(g0):int(g1)]))
        at = int(w1)
        covered_g.update(range(*seg.g))
        covered_cost.update(range(*seg.cost))
    if at < wo[-1]:
        blocks.append(ca.MX(int(wo[-1] - at), int(wo[-1] - at)))
    hess = ca.diagcat(*blocks) + _rest(nlp, covered_g, covered_cost)(X, P, lam_f, lam_g)
    return ca.Function("nlp_hess_l", [X, P, lam_f, lam_g], [hess],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])


def constraint_jacobian(nlp: NLP) -> ca.Function | None:
    """``jac_g`` for ``casadi.nlpsol``: ``(x, p) -> (g, dg/dx)``.

    The rows of each segment's constraints from its reused Jacobian piece (nonzero
    only in the segment's own columns), every other constraint block differentiated
    anew. ``None`` when ``nlp`` has no segments or one of them is not self-contained
    or out of order (then CasADi's own Jacobian is the one to use).
    """
    if not nlp.segments:
        return None
    w, p, g, _ = nlp.parts()
    wo, po = _offsets(w), _offsets(p)
    n = int(wo[-1])
    X, P = ca.MX.sym("x", n), ca.MX.sym("p", int(po[-1]))
    x, par = _vcat(w), _vcat(p)
    starts = {seg.g[0]: seg for seg in nlp.segments}
    chunks: list[tuple[ca.MX, ca.MX] | int] = []  # a segment's (g, rows), or a rest block's size
    rest: list[ca.SX] = []
    i, last = 0, 0
    while i < len(g):
        seg = starts.get(i)
        if seg is None:
            rest.append(g[i])
            chunks.append(int(g[i].numel()))
            i += 1
            continue
        piece = _cached(nlp, seg, _JACOBIANS, _jacobian_piece)
        (w0, w1), (p0, p1) = wo[list(seg.w)], po[list(seg.p)]
        if piece is None or seg.g[1] <= seg.g[0] or w0 < last:
            return None
        gs, jac = piece(X[int(w0):int(w1)], P[int(p0):int(p1)])
        m = jac.size1()
        chunks.append((gs, ca.horzcat(ca.MX(m, int(w0)), jac, ca.MX(m, n - int(w1)))))
        last, i = int(w1), seg.g[1]
    if len(starts) != len(nlp.segments):
        return None
    g_rest = _vcat(rest)
    rest_g, rest_jac = ca.Function("rest_jac", [x, par],
                                   [g_rest, ca.jacobian(g_rest, x)])(X, P)
    values: list[ca.MX] = []
    rows: list[ca.MX] = []
    at = 0
    for chunk in chunks:
        if isinstance(chunk, int):
            values.append(rest_g[at:at + chunk])
            rows.append(rest_jac[at:at + chunk, :])
            at += chunk
        else:
            values.append(chunk[0])
            rows.append(chunk[1])
    return ca.Function("nlp_jac_g", [X, P], [ca.vertcat(*values), ca.vertcat(*rows)],
                       ["x", "p"], ["g", "jac_g_x"])


def clear() -> None:
    """Forget every cached segment Hessian and Jacobian."""
    _PIECES.clear()
    _JACOBIANS.clear()
