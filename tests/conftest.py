"""Shared fixtures: the nominal robot and the start states of the paper's swings."""

from __future__ import annotations

import numpy as np
import pytest

from monkeybar_pin.robot.model import Robot, nominal_robot


def hanging_from_two_bars(robot: Robot, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Rest state holding the bar at the origin with the free hand on the bar behind.

    The robot (symmetric) hangs between bars ``spacing`` apart; the free hand is on
    the bar at ``-spacing``, so the next swing goes to ``+spacing``.
    """
    from monkeybar_pin.ocp.planning.guess import goal_configuration

    qg = goal_configuration(robot, (spacing, 0.0))
    q0 = np.array([qg[0] + qg[1] + np.pi, -qg[1]])
    return (q0 + np.pi) % (2 * np.pi) - np.pi, np.zeros(2)


@pytest.fixture(scope="session")
def robot() -> Robot:
    """The nominal robot."""
    return nominal_robot()
