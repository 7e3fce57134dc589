"""The verification's DOP853 (ocp/dop853.py) is SciPy's solve_ivp(method="DOP853"),
step for step: the same end states, on plain ODEs and on a robot interval through
numeric Pinocchio, without importing scipy.integrate."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from monkeybar_pin.ocp.dop853 import integrate
from monkeybar_pin.ocp.path_check import _rhs
from monkeybar_pin.robot.model import nominal_robot


def _scipy(f, t_end, y0, rtol=1e-10, atol=1e-10):
    return solve_ivp(f, (0.0, t_end), y0, method="DOP853", rtol=rtol, atol=atol).y[:, -1]


def _van_der_pol(mu):
    return lambda t, y: np.array([y[1], mu * (1 - y[0] ** 2) * y[1] - y[0]])


@pytest.mark.parametrize("f,t_end,y0,tol", [
    (_van_der_pol(1.0), 3.0, np.array([2.0, 0.0]), 1e-10),
    (_van_der_pol(30.0), 0.8, np.array([2.0, 0.0]), 1e-8),  # stiff-ish: steps are rejected
    (lambda t, y: -y + np.sin(5 * t), 0.05, np.array([1.0, -2.0, 0.5]), 1e-10),
    (lambda t, y: np.zeros_like(y), 0.1, np.array([1.0, 2.0]), 1e-10),  # zero error
    (lambda t, y: np.zeros_like(y), 0.0, np.array([1.0, 2.0]), 1e-10),  # empty interval
])
def test_same_end_state_as_scipy(f, t_end, y0, tol) -> None:
    ours = integrate(f, t_end, y0, rtol=tol, atol=tol)
    assert np.max(np.abs(ours - _scipy(f, t_end, y0, tol, tol))) <= 1e-13


def test_a_robot_interval_as_scipy() -> None:
    """A 50 ms interval of the nominal robot under a quadratic torque, on pinocchio.aba:
    the state error the verification reports is the same to round-off."""
    robot = nominal_robot()
    data = robot.model.createData()
    rng = np.random.default_rng(3)
    x0 = np.concatenate([rng.uniform(-1, 1, robot.nq), rng.uniform(-2, 2, robot.nv)])
    u0, um, u1 = (rng.uniform(-5, 5, robot.nu) for _ in range(3))

    def tau(s: float) -> np.ndarray:
        r = s / 0.05
        return 2 * (r - 0.5) * (r - 1) * u0 - 4 * r * (r - 1) * um + 2 * r * (r - 0.5) * u1

    f = _rhs(robot, data, tau)
    ours, ref = integrate(f, 0.05, x0), _scipy(f, 0.05, x0)
    assert np.max(np.abs(ours - ref)) <= 1e-13
    assert np.max(np.abs(ours - x0)) > 1e-3  # the robot moved: the check is not vacuous


def test_nonfinite_rhs_stops_where_scipy_does() -> None:
    """A right-hand side that becomes NaN: the step size collapses and the state reached
    is returned (a large error for the verification), as solve_ivp returns it."""
    def f(t, y):
        return np.array([np.nan if t > 0.01 else 1.0])

    ours = integrate(f, 0.05, np.array([0.0]))
    assert np.array_equal(ours, _scipy(f, 0.05, np.array([0.0])), equal_nan=True)


def test_verification_imports_no_scipy_integrate() -> None:
    """verify_phase re-integrates without scipy.integrate (0.4 to 0.9 s to import)."""
    code = ("import sys, numpy as np; from monkeybar_pin.ocp.verify import verify_phase; "
            "from monkeybar_pin.robot.model import nominal_robot; r = nominal_robot(); "
            "q = np.zeros((3, r.nq)); "
            "rep = verify_phase(r, 'hermite_simpson', q, q, np.zeros((3, r.nu)), [0.05, 0.05], "
            "[1.0, 0.0], np.zeros((2, r.nu))); "
            "print(rep.max_state_error < 1e-9, 'scipy.integrate' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["True", "False"]
