"""Defaults from the robot's own scales: step, scheme and weights."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from urdf_builders import serial_chain

from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.horizon import pendulum_period
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.scales import (
    DEFAULT_WEIGHTS,
    REFERENCE_TORQUE,
    preferred,
    resolved,
    robot_scales,
)
from monkeybar_pin.ocp.transcription.problem import CostWeights, Transcription
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import load_robot

ZOO = Path(__file__).resolve().parents[1] / "robots" / "zoo"


@pytest.mark.parametrize("x,expected", [(0.0498, 0.05), (0.026, 0.02), (0.0834, 0.1),
                                        (0.0316, 0.02), (0.0317, 0.05), (3.3, 5.0),
                                        (0.0014, 0.001)])
def test_preferred_rounds_to_the_nearest_of_the_1_2_5_series(x: float, expected: float) -> None:
    assert preferred(x) == pytest.approx(expected)


def test_the_paper_robot_gets_the_historical_defaults(robot) -> None:
    """2.69 s period and 25 N m: 50 ms steps, Hermite-Simpson, the paper's weights
    exactly, for the robot and for the heavier-shoulder variants of Table I."""
    for r in (robot, edit_robot(robot, masses={"shoulder": 3.0}),
              edit_robot(robot, masses={"shoulder": 1.0, "hand1": 2.0, "hand2": 2.0})):
        tr = TraverseSpec(r, BarLayout.equal(1.5, 3)).transcription
        assert tr.dt_goal == 0.05 and tr.scheme == "hermite_simpson"
        assert tr.weights == DEFAULT_WEIGHTS


def test_the_step_follows_the_pendulum_period() -> None:
    """A chain of shorter arms swings faster and gets a shorter step: the period over
    54 (or a quarter of the fastest motion) to the preferred number."""
    big = load_robot(serial_chain(2, 1.0, 1.0, 25.0))
    small = load_robot(serial_chain(2, 0.1, 1.0, 25.0))
    assert pendulum_period(small) < 0.5 * pendulum_period(big)
    for r in (big, small):
        s = robot_scales(r)
        assert s.step == preferred(min(pendulum_period(r) / 54, s.motion_time / 4))
    assert robot_scales(small).step < robot_scales(big).step


def test_weights_follow_the_torque_scale_and_explicit_ones_are_kept() -> None:
    """A 3 N m robot's torque weight is (25 / 3)^2 times the paper's; its velocity and
    step-drift weights follow its 20 ms step; a weight given is used as given, and the
    others still come from the robot."""
    small = load_robot(ZOO / "small.urdf")
    scales = robot_scales(small)
    assert scales.torque == 3.0 and scales.step == 0.02
    w = resolved(Transcription(), small).weights
    assert w.tau == pytest.approx(0.01 * (REFERENCE_TORQUE / 3.0) ** 2)
    assert w.v == pytest.approx(0.1 * (0.02 / 0.05) ** 2)
    assert w.dt == pytest.approx(100.0 * (0.05 / 0.02) ** 2)
    given = resolved(Transcription(dt_goal=0.01, weights=CostWeights(tau=5.0)), small)
    assert given.dt_goal == 0.01 and given.weights.tau == 5.0
    assert given.weights.v == pytest.approx(w.v)  # from the robot's step, not the plan's


def test_a_robot_without_torque_limits_takes_its_gravity_torque() -> None:
    """No finite limit: the torque scale is the gravity torque its motor holds with the
    links beyond it a quarter turn out (m g l for a point mass at the tip)."""
    free = load_robot(serial_chain(2, 0.5, 1.0, 0.0).replace(
        '<limit effort="0.0"', '<limit effort="0"'), actuated=("shoulder_joint",))
    scales = robot_scales(free)
    assert math.isinf(free.torque_limits[0])
    assert scales.torque == pytest.approx(scales.gravity_torque)
    assert scales.gravity_torque == pytest.approx(1.0 * 9.81 * 0.5, rel=1e-3)


def test_a_fast_light_link_gets_the_lobatto_scheme() -> None:
    """The zoo's 4-link robot: its lightest motor turns its link in under 4 steps, so
    the scheme is Lobatto; the 0.3 m two-link robot keeps Hermite-Simpson."""
    quad, small = load_robot(ZOO / "quad.urdf"), load_robot(ZOO / "small.urdf")
    assert robot_scales(quad).motion_time / robot_scales(quad).step < 4
    assert robot_scales(quad).scheme == "lobatto5"
    assert robot_scales(small).scheme == "hermite_simpson"
