"""Re-integration reports the error it finds, and the verdict judges it by the tolerance.

The error is checked against a constructed phase whose knots are an accurate
integration of the dynamics with known offsets added, so the expected per-interval
error is the offset itself (not another call of the code under test).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from monkeybar_pin.ocp.result.verify import VerificationReport, judge, verify_phase

TORQUE = 2.0
"""Constant shoulder torque of the constructed phase [N m]."""
OFFSETS = (0.0, 3e-4, 0.0, 2e-3)
"""State offset added to each knot after the first [rad or rad/s]: the expected errors."""


def _constructed(robot) -> tuple[np.ndarray, ...]:  # noqa: ANN001
    """Knots 0.05 s apart on the free swing under a constant torque, each knot the
    accurate integration (1e-12) from the previous one plus its :data:`OFFSETS` entry
    in one component."""
    model, data = robot.model, robot.model.createData()
    tau = robot.actuation @ np.array([TORQUE])

    def f(_: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[2:], pin.aba(model, data, x[:2], x[2:], tau)])

    h = np.full(len(OFFSETS), 0.05)
    xs = [np.array([0.4, -0.3, 0.0, 0.0])]
    for k, off in enumerate(OFFSETS):
        end = solve_ivp(f, (0.0, h[k]), xs[-1], method="DOP853", rtol=1e-12,
                        atol=1e-12).y[:, -1]
        end[k % 4] += off
        xs.append(end)
    x = np.array(xs)
    u = np.full((len(xs), 1), TORQUE)
    return x[:, :2], x[:, 2:], u, h, u[:-1]


@pytest.mark.parametrize("scheme", ["hermite_simpson", "trapezoidal", "lobatto5"])
def test_reported_errors_are_the_constructed_offsets(robot, scheme: str) -> None:  # noqa: ANN001
    """Each interval's reported error is its constructed offset to 1e-9, whatever the
    scheme (the torque is constant, so every interpolant is exact); the maximum is the
    largest offset."""
    q, v, tau, h, mid = _constructed(robot)
    rep = verify_phase(robot, scheme, q, v, tau, h, (1.5, 0.0),
                       None if scheme == "trapezoidal" else mid)
    np.testing.assert_allclose(rep.interval_errors, OFFSETS, atol=1e-9)
    assert rep.max_state_error == pytest.approx(max(OFFSETS), abs=1e-9)
    assert rep.torque_margin == pytest.approx(robot.torque_limits[0] - TORQUE)


def _report(errors: tuple[float, ...], hand: float = 0.0) -> VerificationReport:
    return VerificationReport(errors, max(errors), hand, 1.0)


def test_verdict_is_decided_by_the_tolerance() -> None:
    """A plan is verified when every phase is at most the tolerance (equality passes);
    above it, the verdict names the worst phase and interval; a hand off its bar by
    more than 1e-6 per metre of reach also fails; a plan without phases is not
    verified."""
    reports = [_report((1e-4, 2e-4)), _report((5e-4, 9e-4, 3e-4))]
    ok = judge(reports, 9e-4, 2.0, [(0, 1), (1, 2)])
    assert ok.verified and ok.message == "" and ok.worst_phase == 1 and ok.worst_interval == 1
    bad = judge(reports, 8e-4, 2.0, [(0, 1), (1, 2)])
    assert not bad.verified and bad.worst_error == 9e-4
    assert "phase 1 (bar 1 -> 2)" in bad.message and "interval 1" in bad.message
    assert "above the tolerance 0.0008" in bad.message
    hand = judge([_report((1e-4,), hand=3e-6)], 1e-3, 2.0)
    assert not hand.verified and hand.hand_tolerance == pytest.approx(2e-6)
    assert judge([_report((1e-4,), hand=1.5e-6)], 1e-3, 2.0).verified
    assert not judge([], 1e-3, 2.0).verified
    nan = judge([_report((float("nan"),))], 1e-3, 2.0)
    assert not nan.verified
