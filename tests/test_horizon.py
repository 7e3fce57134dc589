"""Horizons from the physics: pendulum period, widened phases, swing counts."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from acrobot_oracle import AcrobotParams, gravity, mass_matrix

from monkeybar_pin.ocp.planning.horizon import (
    horizon_scales,
    max_duration,
    pendulum_period,
    swing_count,
    widened,
)
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import load_robot


@pytest.mark.parametrize("masses", [{}, {"shoulder": 3.0, "hand2": 2.0}])
def test_pendulum_period_matches_the_textbook_acrobot(robot, masses) -> None:
    """The locked-elbow period from Pinocchio equals 2 pi sqrt(M_11 / (dG_1/dq_1)) of the
    closed-form acrobot with the same masses (hand 1 sits on the grip axis)."""
    edited = edit_robot(robot, masses=masses) if masses else robot
    p = AcrobotParams(m1=masses.get("shoulder", 1.0), m2=masses.get("hand2", 1.0))
    eps = 1e-6
    stiffness = (gravity([eps, 0.0], p)[0] - gravity([-eps, 0.0], p)[0]) / (2 * eps)
    expected = 2 * math.pi * math.sqrt(mass_matrix([0.0, 0.0], p)[0, 0] / stiffness)
    assert pendulum_period(edited) == pytest.approx(expected, rel=1e-6)


def test_a_robot_drawn_standing_up_swings_about_its_hanging_pose() -> None:
    """double_pendulum_simple stands on its grip at q = 0 (centre of mass above it); its
    period is that of the compound pendulum hanging below the grip, from the URDF's
    numbers: I = sum(I_xx + m d^2) = 0.013693 kg m^2 about the grip, m d = 0.07 kg m."""
    pendulum = load_robot(Path(pin.__file__).parents[4] / "share/example-robot-data/robots/"
                          "double_pendulum_description/urdf/double_pendulum_simple.urdf",
                          actuated=("joint2",))
    inertia = 0.000177083 + 0.2 * 0.05**2 + 0.001015625 + 0.3 * 0.2**2
    expected = 2 * math.pi * math.sqrt(inertia / ((0.2 * 0.05 + 0.3 * 0.2) * 9.81))
    assert pendulum_period(pendulum) == pytest.approx(expected, rel=1e-6)


def test_heavier_far_mass_slows_the_pendulum(robot) -> None:
    """Moving mass outward (heavier hand, same shoulder) lengthens the period."""
    heavy_hand = edit_robot(robot, masses={"hand2": 3.0})
    assert pendulum_period(heavy_hand) > pendulum_period(robot)


def test_widened_phase_keeps_its_step_and_reaches_the_periods(robot) -> None:
    """Widening scales the knots, keeps the nominal step, and the last scale makes the
    largest duration exactly the asked number of pendulum periods."""
    spec = PhaseSpec(robot, (1.5, 0.0), 20, (np.zeros(2), np.zeros(2)))
    scales = horizon_scales(spec, 0.05, 3.0)
    assert scales[0] == pytest.approx(2.0) and list(scales) == sorted(scales)
    last = widened(spec, 0.05, scales[-1])
    assert last.dt_goal == pytest.approx(0.05, rel=0.02)
    assert max_duration(last, last.dt_goal) == pytest.approx(3 * pendulum_period(robot))
    assert widened(spec, 0.05, 1.0) is spec


def test_swing_count_counts_velocity_reversals() -> None:
    """A grip velocity with k sign changes is k + 1 swings; a one-way swing is one."""
    t = np.linspace(0.0, 1.0, 200)
    assert swing_count(np.sin(np.pi * t)) == 1
    assert swing_count(np.sin(3 * np.pi * t + 0.1)) == 4
