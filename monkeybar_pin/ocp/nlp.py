"""A small builder for sparse NLPs on CasADi SX symbols.

Decision variables, constraints and cost terms are added by name; :meth:`NLP.problem`
returns the ``casadi.nlpsol`` problem dictionary, and the stored bounds and initial
guess complete the call. The builder is inspectable: every block keeps its name, its
slice of the decision vector or constraint vector, and its bounds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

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

    def variable(self, name: str, rows: int, cols: int = 1, lb: ArrayLike = -np.inf,
                 ub: ArrayLike = np.inf, guess: ArrayLike = 0.0) -> ca.SX:
        """Add a ``rows x cols`` decision variable with bounds and initial guess."""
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

    def set_guess(self, name: str, values: ArrayLike) -> None:
        """Overwrite the initial guess of variable block ``name``."""
        for i, block in enumerate(self.variables):
            if block.name == name:
                arr = np.asarray(values, dtype=float)
                if arr.size == block.shape[0] * block.shape[1]:
                    arr = arr.reshape(block.shape)
                self._w0[i] = np.broadcast_to(arr, block.shape).ravel().copy()
                return
        raise KeyError(name)

    def set_bounds(self, name: str, lb: ArrayLike, ub: ArrayLike) -> None:
        """Overwrite the bounds of variable block ``name`` (scalars broadcast)."""
        for i, block in enumerate(self.variables):
            if block.name == name:
                for store, value in ((self._lbw, lb), (self._ubw, ub)):
                    arr = np.broadcast_to(np.asarray(value, dtype=float), block.shape)
                    store[i] = arr.ravel().copy()
                return
        raise KeyError(name)

    def set_parameter(self, name: str, value: ArrayLike) -> None:
        """Overwrite the value of parameter block ``name`` (same structure, same solver)."""
        i = [b.name for b in self.parameters].index(name)
        self._p0[i] = _shaped(value, self.parameters[i].shape)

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
