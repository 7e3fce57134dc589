"""A small builder for sparse NLPs on CasADi SX symbols.

Decision variables, constraints and cost terms are added by name; :meth:`NLP.problem`
returns the ``casadi.nlpsol`` problem dictionary, and the stored bounds and initial
guess complete the call. The builder is inspectable: every block keeps its name, its
slice of the decision vector or constraint vector, and its bounds.
"""

from __future__ import annotations

import copy
from collections import OrderedDict
from collections.abc import Hashable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray


@dataclass(frozen=True)
class Block:
    """A named contiguous block of the decision or constraint vector.

    Attributes:
        name: Block name, e.g. ``"phase0/x"`` or ``"phase0/defect"``.
        start: First index in the vector.
        shape: Shape of the block (row-major flattening).
    """

    name: str
    start: int
    shape: tuple[int, int]

    @property
    def stop(self) -> int:
        """One past the last index."""
        return self.start + self.shape[0] * self.shape[1]

    def take(self, vector: ArrayLike) -> NDArray[np.float64]:
        """This block's values out of a full vector, reshaped (row-major)."""
        return np.asarray(vector, dtype=float).ravel()[self.start:self.stop].reshape(self.shape)


def _shaped(value: ArrayLike, shape: tuple[int, int]) -> NDArray[np.float64]:
    """``value`` as a row-major flat array of ``shape`` (exact size or broadcast)."""
    arr = np.asarray(value, dtype=float)
    if arr.size == shape[0] * shape[1]:
        arr = arr.reshape(shape)
    return np.broadcast_to(arr, shape).ravel().copy()


def _index(blocks: list[Block], name: str) -> int:
    for i, block in enumerate(blocks):
        if block.name == name:
            return i
    raise KeyError(name)


@dataclass(frozen=True)
class Segment:
    """A self-contained stretch of an NLP: one phase, written by one call.

    Its variables, parameters, constraints and cost terms are contiguous runs of the
    NLP's lists (``[start, stop)`` list positions), and its expressions use only its
    own variables and parameters; :mod:`~monkeybar_pin.ocp.transcription.hessian` reuses second
    derivatives per segment ``key``.

    Attributes:
        key: Everything the segment's expressions depend on (not its numbers).
        w: Positions of its variable blocks.
        p: Positions of its parameter blocks.
        g: Positions of its constraint blocks.
        cost: Positions of its cost terms.
    """

    key: Hashable
    w: tuple[int, int]
    p: tuple[int, int]
    g: tuple[int, int]
    cost: tuple[int, int]


def _flat(expr: ca.SX) -> ca.SX:
    """Row-major flattening (CasADi's ``vec`` is column-major)."""
    return ca.vec(expr.T)


@dataclass
class NLP:
    """Mutable NLP under construction; call :meth:`problem` when done."""

    variables: list[Block] = field(default_factory=list)
    constraints: list[Block] = field(default_factory=list)
    parameters: list[Block] = field(default_factory=list)
    structure: list[object] = field(default_factory=list)
    segments: list[Segment] = field(default_factory=list)
    _p: list[ca.SX] = field(default_factory=list)
    _p0: list[NDArray[np.float64]] = field(default_factory=list)
    _np: int = 0
    _w: list[ca.SX] = field(default_factory=list)
    _lbw: list[NDArray[np.float64]] = field(default_factory=list)
    _ubw: list[NDArray[np.float64]] = field(default_factory=list)
    _w0: list[NDArray[np.float64]] = field(default_factory=list)
    _g: list[ca.SX] = field(default_factory=list)
    _lbg: list[NDArray[np.float64]] = field(default_factory=list)
    _ubg: list[NDArray[np.float64]] = field(default_factory=list)
    _cost: list[ca.SX] = field(default_factory=list)
    _nw: int = 0
    _ng: int = 0
    memo: dict[Any, Any] = field(default_factory=dict, repr=False)
    """Objects derived from the symbols only (shared by :meth:`renumbered` copies)."""

    def variable(self, name: str, rows: int, cols: int = 1, lb: ArrayLike = -np.inf,
                 ub: ArrayLike = np.inf, guess: ArrayLike = 0.0) -> ca.SX:
        """Add a ``rows x cols`` decision variable with bounds and initial guess."""
        self.memo = {}  # a grown copy no longer matches its template's functions
        sym = ca.SX.sym(name, rows, cols)
        n = rows * cols
        shape = (rows, cols)
        self.variables.append(Block(name, self._nw, shape))
        self._w.append(_flat(sym))
        self._lbw.append(np.broadcast_to(np.asarray(lb, dtype=float), shape).ravel().copy())
        self._ubw.append(np.broadcast_to(np.asarray(ub, dtype=float), shape).ravel().copy())
        self._w0.append(np.broadcast_to(np.asarray(guess, dtype=float), shape).ravel().copy())
        self._nw += n
        return sym

    def parameter(self, name: str, rows: int, cols: int = 1, value: ArrayLike = 0.0) -> ca.SX:
        """Add a ``rows x cols`` parameter: a number the solver is built without.

        Problems that differ only in parameter values (and bounds) share one built
        solver; see :attr:`structure`.
        """
        self.memo = {}  # a grown copy no longer matches its template's functions
        sym = ca.SX.sym(name, rows, cols)
        shape = (rows, cols)
        self.parameters.append(Block(name, self._np, shape))
        self._p.append(_flat(sym))
        self._p0.append(_shaped(value, shape))
        self._np += rows * cols
        return sym

    def constrain(self, name: str, expr: ca.SX, lb: ArrayLike = 0.0,
                  ub: ArrayLike = 0.0) -> None:
        """Add ``lb <= expr <= ub`` (element-wise; scalars broadcast)."""
        self.memo = {}  # a grown copy no longer matches its template's functions
        expr = ca.SX(expr)
        shape = (expr.size1(), expr.size2())
        self.constraints.append(Block(name, self._ng, shape))
        self._g.append(_flat(expr))
        self._lbg.append(np.broadcast_to(np.asarray(lb, dtype=float), shape).ravel().copy())
        self._ubg.append(np.broadcast_to(np.asarray(ub, dtype=float), shape).ravel().copy())
        self._ng += shape[0] * shape[1]

    def minimize(self, expr: ca.SX) -> None:
        """Add a scalar term to the objective."""
        self._cost.append(ca.SX(expr))

    def marks(self) -> tuple[int, int, int, int]:
        """Current lengths of the variable, parameter, constraint and cost lists."""
        return len(self._w), len(self._p), len(self._g), len(self._cost)

    def close_segment(self, key: Hashable, marks: tuple[int, int, int, int]) -> None:
        """Record everything added since :meth:`marks` returned ``marks`` as one segment."""
        now = self.marks()
        self.segments.append(Segment(key, *((a, b) for a, b in zip(marks, now, strict=True))))

    def parts(self) -> tuple[list[ca.SX], list[ca.SX], list[ca.SX], list[ca.SX]]:
        """The variable, parameter, constraint and cost expressions, as lists of blocks."""
        return self._w, self._p, self._g, self._cost

    def set_guess(self, name: str, values: ArrayLike) -> None:
        """Overwrite the initial guess of variable block ``name``."""
        i = _index(self.variables, name)
        self._w0[i] = _shaped(values, self.variables[i].shape)

    def set_bounds(self, name: str, lb: ArrayLike = -np.inf, ub: ArrayLike = np.inf,
                   guess: ArrayLike | None = None) -> None:
        """Overwrite the bounds (and optionally the guess) of variable block ``name``."""
        i = _index(self.variables, name)
        shape = self.variables[i].shape
        self._lbw[i], self._ubw[i] = _shaped(lb, shape), _shaped(ub, shape)
        if guess is not None:
            self._w0[i] = _shaped(guess, shape)

    def set_parameter(self, name: str, value: ArrayLike) -> None:
        """Overwrite the value of parameter block ``name``."""
        i = _index(self.parameters, name)
        self._p0[i] = _shaped(value, self.parameters[i].shape)

    def parameter_value(self, name: str) -> NDArray[np.float64]:
        """The current value of parameter block ``name`` (flat)."""
        return self._p0[_index(self.parameters, name)].copy()

    def set_constraint_bounds(self, name: str, lb: ArrayLike = 0.0, ub: ArrayLike = 0.0) -> None:
        """Overwrite the bounds of constraint block ``name``."""
        i = _index(self.constraints, name)
        shape = self.constraints[i].shape
        self._lbg[i], self._ubg[i] = _shaped(lb, shape), _shaped(ub, shape)

    def renumbered(self) -> NLP:
        """A copy sharing the symbols, with its own bounds, guess and parameter values.

        The setters replace whole arrays and every list is copied, so numbers set on
        (or blocks added to) the copy never reach the original, nor the other way
        round; :attr:`memo` stays shared.
        """
        out = copy.copy(self)
        for name in ("variables", "constraints", "parameters", "structure", "segments", "_p",
                     "_p0", "_w", "_lbw", "_ubw", "_w0", "_g", "_lbg", "_ubg", "_cost"):
            setattr(out, name, list(getattr(self, name)))
        return out

    def block(self, name: str) -> Block:
        """The variable block called ``name``."""
        for block in self.variables:
            if block.name == name:
                return block
        raise KeyError(name)

    @property
    def n_variables(self) -> int:
        """Number of scalar decision variables."""
        return self._nw

    @property
    def n_constraints(self) -> int:
        """Number of scalar constraints."""
        return self._ng

    def problem(self) -> dict[str, ca.SX]:
        """The ``{"x", "f", "g"}`` dictionary for ``casadi.nlpsol``."""
        f = ca.sum1(ca.vertcat(*self._cost)) if self._cost else ca.SX(0)
        return {"x": ca.vertcat(*self._w), "f": f, "g": ca.vertcat(*self._g),
                "p": ca.vertcat(*self._p) if self._p else ca.SX(0, 1)}

    def bounds(self) -> dict[str, NDArray[np.float64]]:
        """``lbx, ubx, lbg, ubg``, the initial guess ``x0`` and parameter values ``p``."""
        cat = lambda parts: np.concatenate(parts) if parts else np.zeros(0)  # noqa: E731
        return {"x0": cat(self._w0), "lbx": cat(self._lbw), "ubx": cat(self._ubw),
                "lbg": cat(self._lbg), "ubg": cat(self._ubg), "p": cat(self._p0)}

    def violation(self, g: ArrayLike, x: ArrayLike) -> float:
        """Largest violation of constraint and variable bounds at a point."""
        b = self.bounds()
        g = np.asarray(g, dtype=float).ravel()
        x = np.asarray(x, dtype=float).ravel()
        parts = [np.maximum(b["lbg"] - g, 0), np.maximum(g - b["ubg"], 0),
                 np.maximum(b["lbx"] - x, 0), np.maximum(x - b["ubx"], 0)]
        return float(max((p.max() for p in parts if p.size), default=0.0))


class Templates:
    """Built NLPs by structure, handed out as :meth:`NLP.renumbered` copies.

    Building the expressions of an NLP costs far more than its numbers; a caller
    that can name the structure before building (and rewrite every number of a
    copy) keeps one NLP per structure here. Least recently used entries go first.
    """

    def __init__(self, size: int = 64) -> None:
        self._items: OrderedDict[Hashable, tuple[NLP, Any]] = OrderedDict()
        self._size = size

    def get(self, key: Hashable) -> tuple[NLP, Any] | None:
        """A fresh copy of the NLP stored under ``key`` and its companion, or ``None``."""
        if key not in self._items:
            return None
        self._items.move_to_end(key)
        nlp, extra = self._items[key]
        return nlp.renumbered(), extra

    def put(self, key: Hashable, nlp: NLP, extra: Any) -> None:
        """Store a copy of the complete ``nlp`` (and ``extra``) under ``key``."""
        self._items[key] = (nlp.renumbered(), extra)
        while len(self._items) > self._size:
            self._items.popitem(last=False)

    def clear(self) -> None:
        """Forget every stored NLP."""
        self._items.clear()
