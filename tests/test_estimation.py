"""EKF state estimate: converges on the exact model, reduces the noise, resets per phase."""

from __future__ import annotations

import numpy as np
import pytest

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.tracking.estimation import EKF, Filtered, FilterOptions
from monkeybar_pin.tracking.noise import Noise
from monkeybar_pin.tracking.simulate import SimOptions, simulate_phase


def _run(robot, options: FilterOptions, noise: Noise, disturbance: float = 0.0):  # noqa: ANN001, ANN202
    """A free swing measured with ``noise``; estimates and true states at the samples."""
    ekf = EKF(robot, options)
    x0 = np.r_[0.8, -0.5, 0.0, 0.0]
    log: list[tuple[float, np.ndarray, np.ndarray]] = []

    def control(s: float, y: np.ndarray) -> np.ndarray:
        if not log:
            ekf.reset(x0)
        else:
            ekf.predict(np.zeros(robot.nu))
        log.append((s, ekf.update(y), np.array(y)))
        return np.zeros(robot.nu)

    out = simulate_phase(robot, x0, control, 1.5, options=SimOptions(control_dt=options.period),
                         noise=noise)
    t = np.array([s for s, _, _ in log])
    truth = np.array([np.interp(t, out.time, out.x[:, j]) for j in range(4)]).T
    return t, np.array([e for _, e, _ in log]), np.array([y for _, _, y in log]), truth


def test_prediction_is_the_model(robot) -> None:  # noqa: ANN001
    """Without noise the filtered estimate follows the simulated plant to 1e-6; the
    prediction alone, 40 periods without a measurement, ends where the plant's
    adaptive integration (1e-11 tolerances) does, to 1e-7 (forward Euler at the same
    period misses by about 1e-2)."""
    opts = FilterOptions(period=0.005, angle_std=1e-3, velocity_std=1e-2, accel_std=0.0)
    t, est, _, truth = _run(robot, opts, Noise())
    assert np.max(np.abs(est - truth)) < 1e-6
    x0 = np.r_[0.8, -0.5, 0.0, 0.0]
    ekf = EKF(robot, opts)
    ekf.reset(x0)
    for _ in range(40):
        ekf.predict(np.zeros(robot.nu))
    plant = simulate_phase(robot, x0, lambda s, y: np.zeros(robot.nu), 40 * 0.005,
                           options=SimOptions(control_dt=0.005, rtol=1e-11, atol=1e-11))
    assert plant.time[-1] == pytest.approx(0.2)
    assert np.max(np.abs(ekf.x - plant.x[-1])) < 1e-7


@pytest.mark.parametrize("disturbance", [0.0, 2.0])
def test_filter_reduces_the_measurement_noise(robot, disturbance) -> None:  # noqa: ANN001
    """With 1 deg and 0.2 rad/s noise the estimate errs at most half as much as the sensor."""
    opts = FilterOptions(period=0.005, accel_std=1.0, disturbance_std=disturbance)
    noise = Noise(0.0, np.deg2rad(1.0), 0.2, 0.005, seed=3)
    t, est, meas, truth = _run(robot, opts, noise)
    late = t > 0.3
    err, raw = est[late] - truth[late], meas[late] - truth[late]
    assert np.sqrt(np.mean(err[:, :2] ** 2)) < 0.5 * np.sqrt(np.mean(raw[:, :2] ** 2))
    assert np.sqrt(np.mean(err[:, 2:] ** 2)) < 0.5 * np.sqrt(np.mean(raw[:, 2:] ** 2))


def test_angles_alone_give_the_velocity(robot) -> None:  # noqa: ANN001
    """Measuring the angles only (1 deg noise), the velocity estimate errs less than a
    0.2 rad/s rate sensor and the velocities of the measurement are not used."""
    opts = FilterOptions(period=0.005, accel_std=0.2, measure_velocity=False)
    noise = Noise(0.0, np.deg2rad(1.0), 0.2, 0.005, seed=3)
    t, est, meas, truth = _run(robot, opts, noise)
    late = t > 0.3
    err, raw = est[late] - truth[late], meas[late] - truth[late]
    assert np.sqrt(np.mean(err[:, 2:] ** 2)) < 0.5 * np.sqrt(np.mean(raw[:, 2:] ** 2))
    assert np.sqrt(np.mean(err[:, :2] ** 2)) < 0.5 * np.sqrt(np.mean(raw[:, :2] ** 2))
    a, b = EKF(robot, opts), EKF(robot, opts)
    for ekf, rate in ((a, 0.0), (b, 50.0)):
        ekf.reset(truth[0])
        ekf.update(np.r_[truth[0][:2] + 0.01, rate, -rate])
    assert np.allclose(a.x, b.x) and np.allclose(a.P, b.P)


def test_filter_resets_at_each_phase(robot) -> None:  # noqa: ANN001
    """A new phase (or the phase clock restarting) restarts the estimate from its start state."""

    class Inner:
        n_phases = 2

        def start_state(self, p: int = 0) -> np.ndarray:
            return np.full(4, 0.1 * (p + 1))

        def control(self, p: int, s: float, x: np.ndarray) -> np.ndarray:
            self.seen = np.array(x)
            return np.zeros(1)

    inner = Inner()
    filt = Filtered(inner, (robot, robot), FilterOptions(period=0.005, angle_std=1.0,
                                                         velocity_std=10.0))
    filt.control(0, 0.0, np.zeros(4))
    assert np.allclose(inner.seen, 0.1, atol=0.01)  # a poor sensor: the prior dominates
    filt.control(0, 0.005, np.zeros(4))
    filt.control(1, 0.0, np.zeros(4))
    assert np.allclose(inner.seen, 0.2, atol=0.02)
    assert filt.n_phases == 2 and np.allclose(filt.start_state(1), 0.2)


def test_options_are_validated() -> None:
    """Non-positive noise levels or period are refused."""
    with pytest.raises(InvalidParameter):
        FilterOptions(period=0.0)
    with pytest.raises(InvalidParameter):
        FilterOptions(angle_std=-1.0)
    with pytest.raises(InvalidParameter):
        FilterOptions(initial_std=(0.0, 1.0))
