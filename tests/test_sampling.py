"""Sampled control in the simulator: zero-order hold, sensor delay, torque lag."""

from __future__ import annotations

import numpy as np
import pytest

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.tracking.simulate import SimOptions, simulate_phase


def _record(robot: Robot, options: SimOptions, torque: float = 0.0,
            ) -> tuple[list[tuple[float, np.ndarray]], object]:
    seen: list[tuple[float, np.ndarray]] = []

    def control(s: float, x: np.ndarray) -> np.ndarray:
        seen.append((s, np.array(x)))
        return np.full(robot.nu, torque if s >= 0.05 else 0.0)

    x0 = np.r_[0.6, -0.4, 0.0, 0.0]
    return seen, simulate_phase(robot, x0, control, 0.4, options=options)


def test_delay_shifts_the_measurement_by_the_stated_time(robot) -> None:  # noqa: ANN001
    """With delay d, the sample at s sees the state of s - d (the start state before d)."""
    dt, d = 0.005, 0.015
    plain, _ = _record(robot, SimOptions(control_dt=dt))
    late, _ = _record(robot, SimOptions(control_dt=dt, delay=d))
    assert [s for s, _ in late] == pytest.approx([s for s, _ in plain])
    shift = round(d / dt)
    for k, (s, x) in enumerate(late):
        expected = plain[k - shift][1] if k >= shift else plain[0][1]
        assert np.max(np.abs(x - expected)) < 1e-7, s
    assert np.max(np.abs(late[-1][1] - plain[-1][1])) > 1e-3  # the delay is visible


def test_zero_order_hold_calls_once_per_sample(robot) -> None:  # noqa: ANN001
    """The controller is called at k control_dt only and its torque is held in between."""
    seen, out = _record(robot, SimOptions(control_dt=0.01), torque=3.0)
    assert np.allclose(np.diff([s for s, _ in seen]), 0.01)
    later = out.time > 0.05 + 1e-9
    assert np.allclose(out.u[later, 0], 3.0)
    assert np.allclose(out.u[out.time < 0.05 - 1e-9, 0], 0.0)


def test_torque_lag_is_a_first_order_response(robot) -> None:  # noqa: ANN001
    """A torque step reaches 1 - exp(-t / lag) of its value after t, sample by sample."""
    dt, lag = 0.005, 0.02
    _, out = _record(robot, SimOptions(control_dt=dt, torque_lag=lag), torque=4.0)
    for k in range(1, 8):
        t = 0.05 + (k - 1) * dt
        i = np.flatnonzero(np.isclose(out.time, t, atol=1e-12))[-1]
        expected = 4.0 * (1.0 - np.exp(-dt / lag) ** k)
        assert out.u[i, 0] == pytest.approx(expected, rel=1e-9)


def test_delay_and_lag_need_sampled_control() -> None:
    """A delay or lag without control_dt, or a negative one, is refused."""
    with pytest.raises(InvalidParameter, match="control_dt"):
        SimOptions(delay=0.01)
    with pytest.raises(InvalidParameter):
        SimOptions(control_dt=0.005, torque_lag=-1.0)
