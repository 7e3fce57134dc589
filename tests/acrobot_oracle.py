"""Textbook acrobot equations of motion, used only as an independent test oracle.

Point masses ``m1`` at distance ``l1`` (the shoulder) and ``m2`` at ``l1 + l2``
(the free hand) along the chain, plus rod inertias ``J1``, ``J2`` that add only
rotational kinetic energy. Angles: ``q1`` absolute from the downward vertical,
``q2`` relative to arm 1; positive angles swing the hand toward +x. Gravity -z.
The derivation is in ``docs/textbook_acrobot.md``. The library never imports this.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray


@dataclass(frozen=True)
class AcrobotParams:
    """Parameters of the textbook acrobot.

    Attributes:
        m1: Shoulder point mass [kg].
        m2: Free-hand point mass [kg].
        l1: Arm 1 length, grip to shoulder [m].
        l2: Arm 2 length, shoulder to free hand [m].
        J1: Arm 1 rotational inertia [kg m^2].
        J2: Arm 2 rotational inertia [kg m^2].
        g: Gravitational acceleration [m/s^2].
    """

    m1: float = 1.0
    m2: float = 1.0
    l1: float = 1.0
    l2: float = 1.0
    J1: float = 0.2
    J2: float = 0.2
    g: float = 9.81


def mass_matrix(q: ArrayLike, p: AcrobotParams) -> NDArray[np.float64]:
    """Joint-space inertia matrix M(q) [kg m^2]."""
    c2 = np.cos(np.asarray(q, dtype=float)[1])
    m11 = p.m1 * p.l1**2 + p.m2 * (p.l1**2 + p.l2**2 + 2 * p.l1 * p.l2 * c2) + p.J1 + p.J2
    m12 = p.m2 * (p.l2**2 + p.l1 * p.l2 * c2) + p.J2
    m22 = p.m2 * p.l2**2 + p.J2
    return np.array([[m11, m12], [m12, m22]])


def coriolis(q: ArrayLike, v: ArrayLike, p: AcrobotParams) -> NDArray[np.float64]:
    """Coriolis and centrifugal torques C(q, v) v [N m]."""
    q1d, q2d = np.asarray(v, dtype=float)
    h = p.m2 * p.l1 * p.l2 * np.sin(np.asarray(q, dtype=float)[1])
    return np.array([-h * (2 * q1d * q2d + q2d**2), h * q1d**2])


def gravity(q: ArrayLike, p: AcrobotParams) -> NDArray[np.float64]:
    """Gravity torques G(q) = dV/dq [N m]."""
    q1, q2 = np.asarray(q, dtype=float)
    s1, s12 = np.sin(q1), np.sin(q1 + q2)
    return np.array(
        [(p.m1 + p.m2) * p.g * p.l1 * s1 + p.m2 * p.g * p.l2 * s12, p.m2 * p.g * p.l2 * s12]
    )


def nonlinear_effects(q: ArrayLike, v: ArrayLike, p: AcrobotParams) -> NDArray[np.float64]:
    """b(q, v) = C(q, v) v + G(q) [N m], so that M qdd + b = tau."""
    return coriolis(q, v, p) + gravity(q, p)
