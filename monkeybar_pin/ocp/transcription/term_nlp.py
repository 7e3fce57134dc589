"""A phase's user terms (:mod:`monkeybar_pin.ocp.transcription.terms`) written into its NLP.

:func:`add_terms` evaluates every term at the phase's nodes (one mapped call per
block of nodes) and adds the costs, constraints and epigraph variables;
:func:`term_numbers` writes their numbers; :func:`step_bounds` gives the steps'
bounds of a ``"steps"`` term.
"""

from __future__ import annotations

from collections.abc import Hashable
from typing import Any

import casadi as ca
import numpy as np

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.transcription.nlp import NLP
from monkeybar_pin.ocp.transcription.schemes import Scheme, cubic_hermite
from monkeybar_pin.ocp.transcription.terms import (
    CATCH_KINDS,
    CONSTRAINT_KINDS,
    Term,
    grip_terms,
    node_function,
)
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.parametric import link_parameters, topology_key

_FUNCTIONS: dict[Hashable, tuple[ca.Function, int]] = {}


def term_function(term: Term, robot: Robot, n_bars: int) -> tuple[ca.Function, int]:
    """:func:`~monkeybar_pin.ocp.transcription.terms.node_function`, cached.

    Kept per term, topology and bar count.
    """
    key = (term.key, topology_key(robot), n_bars)
    if key not in _FUNCTIONS:
        _FUNCTIONS[key] = node_function(term, robot, n_bars)
    return _FUNCTIONS[key]


def expression_terms(spec: Any) -> tuple[Term, ...]:
    """The terms of a phase that add expressions (all but ``"steps"``)."""
    return tuple(t for t in spec.terms if t.kind != "steps")


def terms_structure(spec: Any) -> tuple[object, ...]:
    """The part of a phase's structure its terms add (empty without terms)."""
    terms = expression_terms(spec)
    if not terms:
        return ()
    return (("terms", tuple(t.key for t in terms), len(spec.bars)),)


def _nodes(scheme: Scheme, X: Any, U: Any, Um: Any, H: Any, col: Any,
           ) -> tuple[tuple[Any, Any, Any], list[tuple[Any, Any, Any]], tuple[Any, Any] | None]:
    """Knots, interior collocation nodes and the midpoint of the quadrature, as blocks.

    Each block is ``(states, torques, steps)`` with one row per node.
    """
    knots = (X, U, ca.vertcat(H, H[-1]))
    inner: list[tuple[Any, Any, Any]] = []
    mid = None
    if col.Xm is not None:
        inner.append((col.Xm, Um, H))
        mid = (col.Xm, Um)
    for c, Z in zip(scheme.interior, col.Z, strict=True):
        inner.append((Z, scheme.torque(c, 1.0, U[:-1, :], U[1:, :], Um), H))
        if abs(c - 0.5) < 1e-12 and Um is not None:
            mid = (Z, Um)
    return knots, inner, mid


def _between(scheme: Scheme, X: Any, U: Any, Um: Any, A: Any, H: Any, col: Any, count: int,
             ) -> list[tuple[Any, Any, Any]]:
    """Blocks of interpolated nodes at fractions ``(j - 1/2) / count`` of every interval.

    States by the scheme's collocation polynomial where it has interior nodes (its
    ``state``), else by the cubic Hermite of the knots; torques by its interpolant.
    """
    nq = X.shape[1] // 2
    q0, q1, v0, v1 = X[:-1, :nq], X[1:, :nq], X[:-1, nq:], X[1:, nq:]
    hx = ca.repmat(H, 1, nq)
    state = getattr(scheme, "state", None)
    out = []
    for j in range(count):
        r = (j + 0.5) / count
        if col.Z and state is not None:
            f = [ca.horzcat(v0, A[:-1, :]),
                 *(ca.horzcat(z[:, nq:], az) for z, az in zip(col.Z, col.Az, strict=True)),
                 ca.horzcat(v1, A[1:, :])]
            x = state(r, ca.repmat(H, 1, 2 * nq), X[:-1, :], f)
        else:
            x = ca.horzcat(cubic_hermite(r, hx, q0, q1, v0, v1),
                           cubic_hermite(r, hx, v0, v1, A[:-1, :], A[1:, :]))
        out.append((x, scheme.torque(r, 1.0, U[:-1, :], U[1:, :], Um), H))
    return out


def add_terms(nlp: NLP, spec: Any, scheme: Scheme, prefix: str, X: ca.SX, U: ca.SX,
              Um: ca.SX | None, H: ca.SX, col: Any, theta: ca.SX, target: ca.SX,
              A: ca.SX) -> None:
    """Write the expression terms of ``spec``.

    ``spec`` is a :class:`~monkeybar_pin.ocp.transcription.dircol.PhaseSpec`.

    Adds the parameters ``{prefix}/origin`` and ``{prefix}/bars``, a constraint block
    ``{prefix}/term/<name>`` per path, catch or peak term (one row per node), an
    epigraph variable of that name per peak term, and the cost terms. Nothing is
    added for a phase without terms.
    """
    terms = expression_terms(spec)
    if not terms:
        return
    robot, nq = spec.robot, spec.robot.nq
    origin = nlp.parameter(f"{prefix}/origin", 2, 1)
    bars = nlp.parameter(f"{prefix}/bars", len(spec.bars), 2)
    knots, inner, mid = _nodes(scheme, X, U, Um, H, col)
    for term in terms:
        f, rows = term_function(term, robot, len(spec.bars))
        if rows == 0:
            continue  # e.g. a clearance from other bars in a phase without any

        def ev(Xs: ca.SX, Us: ca.SX, Hs: ca.SX, f: ca.Function = f) -> ca.SX:
            rows = Xs.shape[0]
            return f.map(rows)(Xs[:, :nq].T, Xs[:, nq:].T, Us.T, Hs.T, theta, origin, bars,
                               target)

        name = f"{prefix}/term/{term.name}"
        if term.kind == "running":
            lk = ev(*knots)
            lm = ev(mid[0], mid[1], H) if mid is not None else None
            total = sum((scheme.quadrature(lk[k], lk[k + 1], None if lm is None else lm[k], H[k])
                         for k in range(X.shape[0] - 1)), ca.SX(0))
            nlp.minimize(term.weight * total)
        elif term.kind == "terminal":
            nlp.minimize(term.weight * ev(X[-1, :], U[-1, :], H[-1]))
        elif term.kind in CATCH_KINDS:
            nlp.constrain(name, ev(X[-1, :], U[-1, :], H[-1]).T)
        elif term.kind == "start":
            nlp.constrain(name, ev(X[0, :], U[0, :], H[0]).T)
        else:
            count = term.between if term.kind == "path" else 0
            extra = _between(scheme, X, U, Um, A, H, col, count)
            g = ca.horzcat(ev(*knots), *(ev(*block) for block in inner + extra)).T
            if term.kind == "path":
                nlp.constrain(name, g)
            else:  # peak: f <= s at every node, minimise s
                s = nlp.variable(name, 1, 1)
                nlp.constrain(name, g - s, -np.inf, 0.0)
                nlp.minimize(term.weight * s)


def _constraint_shape(nlp: NLP, name: str) -> tuple[int, int]:
    for block in nlp.constraints:
        if block.name == name:
            return block.shape
    raise KeyError(name)


def _numeric(spec: Any) -> list[Any]:
    """The numbers of the node functions' last inputs: theta, origin, bars, target."""
    bars = np.asarray(spec.bars, dtype=float).reshape(len(spec.bars), 2)
    return [link_parameters(spec.robot), np.asarray(spec.origin, dtype=float), bars,
            np.asarray(spec.target, dtype=float)]


def _check_start(term: Term, spec: Any, f: ca.Function, bounds: tuple[Any, Any] | None,
                 ) -> None:
    """Refuse a term that is NaN at the first guess, or a path term out of its bounds there.

    The first guess of a phase with a fixed start holds that state with zero torque
    at the nominal step; a path term that depends on neither torque nor step must
    already meet its bounds at the start (it is imposed at the first knot).
    """
    if spec.start is None:
        return
    q0, v0 = spec.start
    h = float(spec.steps[0]) if spec.steps is not None else float(spec.dt_goal or 1.0)
    value = np.asarray(f(q0, v0, np.zeros(spec.robot.nu), h, *_numeric(spec))).ravel()
    if not np.all(np.isfinite(value)):
        raise InvalidParameter(f"term {term.name!r} is not a number at the first guess of "
                               f"phase {spec.index} (its start, zero torque): {value.tolist()}")
    if bounds is None or f.sparsity_jac(2, 0).nnz() or f.sparsity_jac(3, 0).nnz():
        return
    lo, hi = bounds
    worst = float(np.max(np.maximum(lo - value, value - hi)))
    if worst > float(np.max(term.tolerance_for(len(value)))):
        raise InvalidParameter(f"term {term.name!r} is infeasible at the bounds: phase "
                               f"{spec.index} starts fixed at {value.tolist()}, outside "
                               f"[{term.lower}, {term.upper}]")


def term_numbers(nlp: NLP, spec: Any, prefix: str) -> None:
    """Write the numbers of ``spec``'s terms (bounds, origin, other bars) into ``nlp``.

    Raises:
        InvalidParameter: A term whose bounds do not match its outputs, or a path
            term that the fixed start state already violates or makes NaN.
    """
    terms = expression_terms(spec)
    if not terms:
        return
    nlp.set_parameter(f"{prefix}/origin", spec.origin)
    nlp.set_parameter(f"{prefix}/bars", np.asarray(spec.bars, dtype=float))
    if grip_terms(terms):  # a box on the catching point replaces hand = target
        nlp.set_constraint_bounds(f"{prefix}/catch", -np.inf, np.inf)
    for term in terms:
        f, rows = term_function(term, spec.robot, len(spec.bars))
        if rows == 0:
            continue
        if term.kind not in CONSTRAINT_KINDS:
            _check_start(term, spec, f, None)
            continue
        name = f"{prefix}/term/{term.name}"
        lo, hi = term.bounds(rows)
        shape = _constraint_shape(nlp, name)
        nlp.set_constraint_bounds(name, np.broadcast_to(lo, shape), np.broadcast_to(hi, shape))
        _check_start(term, spec, f, (lo, hi) if term.kind in ("path", "start") else None)


def step_bounds(spec: Any) -> tuple[float, float] | None:
    """The ``[lower, upper]`` step bounds [s] of ``spec``'s ``"steps"`` term, or ``None``."""
    for term in spec.terms:
        if term.kind == "steps":
            return float(term.lower), float(term.upper)  # type: ignore[arg-type]
    return None
