"""Link parameters as exact functions of design parameters, identified from edited URDFs.

For co-design the link parameters ``theta`` of every rooting (the robot, its reroot,
and their free planar root models) must be expressions of the design vector ``d``.
Nothing is derived by hand: :func:`fit_design_maps` edits the URDF at sample designs
(through ``edit_robot`` and ``reroot``), reads each variant's ``theta`` from its
Pinocchio model, and fits it. Pinocchio's dynamic parameters of a body (mass, first
moment ``m c``, inertia about the joint origin) and the placement translations are
polynomials of degree <= 3 in masses, inertias and lengths (sums over the merged
links of mass times affine-in-length offsets, squared); they are fitted exactly by
least squares on monomials and checked at fresh designs. ``theta`` (mass, centre of
mass, inertia about it) follows from them by the exact conversion.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.design.params import apply_design
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.parametric import link_parameters, parameter_names

DEGREE = 3
FIT_TOL = 1e-8
"""Largest relative error of the fitted map at the check designs."""

Role = Callable[[Robot], Robot]


def _exponents(k: int) -> list[tuple[int, ...]]:
    return [e for e in itertools.product(range(DEGREE + 1), repeat=k) if sum(e) <= DEGREE]


def _monomials(z: NDArray[np.float64], exps: list[tuple[int, ...]]) -> NDArray[np.float64]:
    return np.array([[np.prod(row ** np.array(e)) for e in exps] for row in z])


def _dynamic(theta: NDArray[np.float64], bodies: int) -> NDArray[np.float64]:
    """``theta`` with each body's (m, c, I_c) replaced by (m, m c, I_o): polynomial in d."""
    out = theta.copy()
    for b in range(bodies):
        k = 10 * b
        m, c = theta[k], theta[k + 1:k + 4]
        xx, xy, yy, xz, yz, zz = theta[k + 4:k + 10]
        Io = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]) + m * (c @ c * np.eye(3)
                                                                         - np.outer(c, c))
        out[k + 1:k + 4] = m * c
        out[k + 4:k + 10] = [Io[0, 0], Io[0, 1], Io[1, 1], Io[0, 2], Io[1, 2], Io[2, 2]]
    return out


def _theta_of(pi: ca.SX, bodies: int) -> ca.SX:
    """The inverse of :func:`_dynamic` on symbols (a massless body keeps c = 0)."""
    parts = []
    for b in range(bodies):
        k = 10 * b
        m, h = pi[k], pi[k + 1:k + 4]
        c = ca.if_else(m > 0, h / ca.fmax(m, 1e-300), ca.DM.zeros(3))
        Io = ca.vertcat(ca.horzcat(pi[k + 4], pi[k + 5], pi[k + 7]),
                        ca.horzcat(pi[k + 5], pi[k + 6], pi[k + 8]),
                        ca.horzcat(pi[k + 7], pi[k + 8], pi[k + 9]))
        Ic = Io - m * (ca.dot(c, c) * ca.DM.eye(3) - ca.mtimes(c, c.T))
        parts += [m, c, Ic[0, 0], Ic[0, 1], Ic[1, 1], Ic[0, 2], Ic[1, 2], Ic[2, 2]]
    return ca.vertcat(*parts, pi[10 * bodies:])


@dataclass(frozen=True)
class DesignMap:
    """``theta(d)`` of one rooting of a robot, exact over the design box.

    Attributes:
        names: Design parameters, in the order of ``d``.
        low: Lower bounds of ``d``.
        high: Upper bounds of ``d``.
        coefficients: Fitted coefficients, (monomials x n_theta), on scaled ``d``.
        bodies: Moving bodies of the rooting.
        fit_error: Largest relative error at the check designs.
        pattern: Entries of ``theta`` that are not zero at some sample design.
    """

    names: tuple[str, ...]
    low: NDArray[np.float64]
    high: NDArray[np.float64]
    coefficients: NDArray[np.float64]
    bodies: int
    fit_error: float
    pattern: tuple[bool, ...] = ()

    def _scaled(self, d: ca.SX | NDArray[np.float64]) -> ca.SX | NDArray[np.float64]:
        mid, half = (self.high + self.low) / 2, np.maximum((self.high - self.low) / 2, 1e-12)
        return (d - mid) / half

    def expression(self, d: ca.SX) -> ca.SX:
        """``theta`` as an expression of the design symbols ``d`` (k x 1)."""
        z = self._scaled(d)
        terms = []
        for e in _exponents(len(self.names)):
            term = ca.SX(1.0)
            for i, p in enumerate(e):
                if p:
                    term = term * z[i] ** p
            terms.append(term)
        pi = ca.mtimes(ca.DM(self.coefficients).T, ca.vertcat(*terms))
        return _theta_of(pi, self.bodies)


def fit_design_maps(robot: Robot, names: Sequence[str], low: Sequence[float],
                    high: Sequence[float], roles: Mapping[str, tuple[Role, bool]],
                    seed: int = 0) -> dict[str, DesignMap]:
    """Fit ``theta(d)`` of ``role(apply_design(robot, d))`` over the box [low, high].

    Args:
        robot: The base robot.
        names: Design parameters.
        low: Lower bounds.
        high: Upper bounds.
        roles: By key, the rooting of an edited robot (identity, or ``reroot``) and
            whether to use its free planar root model; each is fitted on the same
            edited robots.
        seed: Seed of the sample designs.

    Returns:
        The map of every role, by key.

    Raises:
        InvalidParameter: The link parameters are not a polynomial of degree <= 3 of
            the design (to :data:`FIT_TOL`), e.g. a parameter that changes topology.
    """
    lo, hi = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    k = len(names)
    exps = _exponents(k)
    n_fit = len(exps) + 8
    d_all = lo + (hi - lo) * np.random.default_rng(seed).uniform(0.0, 1.0, (n_fit + 4, k))
    variants = [apply_design(robot, dict(zip(names, d, strict=True))) for d in d_all]
    d_sym = ca.SX.sym("d", k)
    out = {}
    for key, (role, free_root) in roles.items():
        thetas = np.array([link_parameters(role(v), free_root=free_root) for v in variants])
        bodies = sum(n.endswith(".mass") for n in parameter_names(role(robot), free_root))
        pis = np.array([_dynamic(t, bodies) for t in thetas])
        blank = DesignMap(tuple(names), lo, hi, np.zeros((len(exps), thetas.shape[1])), bodies,
                          0.0)
        A = _monomials(np.asarray(blank._scaled(d_all)), exps)
        coef, *_ = np.linalg.lstsq(A[:n_fit], pis[:n_fit], rcond=None)
        fitted = replace(blank, coefficients=coef)
        fn = ca.Function("theta_of_d", [d_sym], [fitted.expression(d_sym)])
        check = np.array([np.array(fn(x)).ravel() for x in d_all[n_fit:]])
        scale = np.maximum(np.abs(thetas[n_fit:]), 1.0)
        err = float(np.max(np.abs(check - thetas[n_fit:]) / scale))
        if not err < FIT_TOL:
            raise InvalidParameter(
                f"the link parameters are not a polynomial of degree <= {DEGREE} of "
                f"{list(names)} (fit error {err:.1e}); co-design supports masses, inertias "
                "and lengths")
        out[key] = replace(fitted, fit_error=err,
                           pattern=tuple(bool(x) for x in np.any(thetas != 0.0, axis=0)))
    return out
