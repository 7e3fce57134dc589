"""All intervals of a phase re-integrated in one run equal each interval integrated alone.

The reference is each interval integrated by itself from its knot by SciPy's DOP853, far tighter
(1e-12) than the check's own tolerance, on numeric Pinocchio, with the scheme's
torque interpolant written out here; a 3-link robot and each scheme's interpolant
are covered, and an interval from a knot that is not finite does not spoil the others.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from monkeybar_pin.ocp.result.ode import IntegrationFailed, dopri5
from monkeybar_pin.ocp.result.reintegrate import reintegrate
from monkeybar_pin.ocp.transcription.schemes import get_scheme
from monkeybar_pin.robot.model import load_robot, nominal_robot

ROBOTS = Path(__file__).parents[1] / "robots"


def _knots(robot, n: int, seed: int) -> tuple[np.ndarray, ...]:  # noqa: ANN001
    rng = np.random.default_rng(seed)
    x = np.hstack([rng.uniform(-1.5, 1.5, (n, robot.nq)), rng.uniform(-2.0, 2.0, (n, robot.nv))])
    nu = robot.actuation.shape[1]
    tau = rng.uniform(-3.0, 3.0, (n, nu))
    tau_mid = rng.uniform(-3.0, 3.0, (n - 1, nu))
    h = rng.uniform(0.02, 0.08, n - 1)
    return x, tau, tau_mid, h


def _alone(robot, x, tau, tau_mid, h, scheme: str,  # noqa: ANN001
           share: float = 1.0) -> np.ndarray:
    """Each interval's state at ``share`` of its step (default: its end), integrated alone
    at 1e-12 with the interpolant written out."""
    model, data, nq = robot.model, robot.model.createData(), robot.nq
    ends = []
    for k in range(len(h)):
        def u(s: float, k: int = k) -> np.ndarray:
            r = s / h[k]
            if scheme == "trapezoidal":
                return tau[k] + (tau[k + 1] - tau[k]) * r
            return (2 * (r - 0.5) * (r - 1) * tau[k] - 4 * r * (r - 1) * tau_mid[k]
                    + 2 * r * (r - 0.5) * tau[k + 1])

        def f(s: float, y: np.ndarray) -> np.ndarray:
            return np.concatenate([y[nq:], pin.aba(model, data, y[:nq], y[nq:],
                                                   robot.actuation @ u(s))])

        ends.append(solve_ivp(f, (0.0, share * h[k]), x[k], method="DOP853", rtol=1e-12,
                              atol=1e-12).y[:, -1])
    return np.array(ends)


@pytest.mark.parametrize("scheme", ["trapezoidal", "hermite_simpson", "lobatto5"])
@pytest.mark.parametrize("urdf", [None, "zoo/trio.urdf"])
def test_joint_run_equals_each_interval_alone(urdf: str | None, scheme: str) -> None:
    robot = nominal_robot() if urdf is None else load_robot(ROBOTS / urdf)
    x, tau, tau_mid, h = _knots(robot, 12, seed=3)
    um = None if scheme == "trapezoidal" else tau_mid
    run = reintegrate(robot.model, np.asarray(robot.actuation, dtype=float), get_scheme(scheme),
                      x, tau, h, um, dense=True)
    expected = _alone(robot, x, tau, tau_mid, h, scheme)
    np.testing.assert_allclose(run.ends, expected, atol=1e-8, rtol=0)
    np.testing.assert_allclose(run.errors(x), np.max(np.abs(expected - x[1:]), axis=1),
                               atol=1e-8, rtol=0)
    assert run.state is not None  # the dense solution starts at the knot and ends at the end
    # between the integrator's steps the cubic Hermite interpolant (fourth order) holds
    # the state to about 1e-8 here, far below anything a path term is checked to
    inside = _alone(robot, x, tau, tau_mid, h, scheme, share=0.37)
    for k in (0, 5, 10):
        states = run.state(k, np.array([0.0, 0.37 * h[k], h[k]]))
        np.testing.assert_allclose(states[[0, 2]], [x[k], expected[k]], atol=1e-8, rtol=0)
        np.testing.assert_allclose(states[1], inside[k], atol=1e-7, rtol=0)


def test_a_knot_that_is_not_finite_leaves_the_others_exact() -> None:
    robot = nominal_robot()
    x, tau, _, h = _knots(robot, 8, seed=5)
    x[3] = np.nan  # interval 3 cannot be integrated
    run = reintegrate(robot.model, np.asarray(robot.actuation, dtype=float),
                      get_scheme("trapezoidal"), x, tau, h, None)
    good = [k for k in range(len(h)) if k not in (2, 3)]  # 2 ends at the NaN knot
    x_good = x.copy()
    x_good[3] = 0.0
    expected = _alone(robot, x_good, tau, tau, h, "trapezoidal")
    np.testing.assert_allclose(run.ends[good], expected[good], atol=1e-8, rtol=0)
    errors = run.errors(x)
    assert all(np.isfinite(errors[k]) for k in good) and errors[3] == np.inf
    assert max(errors) == np.inf  # a phase with such a knot is never verified


def test_dopri5_meets_its_tolerance_on_a_closed_form() -> None:
    """A 20 rad/s oscillator over [0, 1]: cos and sin to 1e-8 at the end and in between."""
    w = 20.0
    sol = dopri5(lambda r, y: np.array([y[1], -w**2 * y[0]]), np.array([1.0, 0.0]),
                 rtol=1e-10, atol=1e-10)
    def exact(r: np.ndarray) -> np.ndarray:
        return np.stack([np.cos(w * r), -w * np.sin(w * r)], axis=-1)

    np.testing.assert_allclose(sol.y[-1], exact(np.array(1.0)), atol=1e-8 * w, rtol=0)
    r = np.linspace(0.0, 1.0, 97)
    np.testing.assert_allclose(sol(r), exact(r), atol=1e-7 * w, rtol=0)
    assert sol.r[0] == 0.0 and sol.r[-1] == 1.0 and np.all(np.diff(sol.r) > 0)
    # ten times looser: fewer steps and a larger, still bounded error
    loose = dopri5(lambda r, y: np.array([y[1], -w**2 * y[0]]), np.array([1.0, 0.0]),
                   rtol=1e-6, atol=1e-6)
    assert len(loose.r) < len(sol.r)
    assert 1e-9 < np.max(np.abs(loose.y[-1] - exact(np.array(1.0)))) < 1e-3


def test_dopri5_gives_up_on_a_solution_that_blows_up() -> None:
    """``y' = y^2`` from 2 leaves the finite numbers at r = 0.5."""
    with pytest.raises(IntegrationFailed):
        dopri5(lambda r, y: y**2, np.array([2.0]), rtol=1e-10, atol=1e-10)
