"""AcroMonk, a real brachiator: its URDF loads, and its published plan obeys our model.

``robots/acromonk.urdf`` is derived from the DFKI RIC Underactuated Lab's AcroMonk
(BSD-3-Clause, ``robots/LICENSE.acromonk``); ``tests/data/acromonk_bf_collocation.csv``
holds the rows of their published back-forward swing (a Drake Hermite-Simpson
solution, 20 knots) at its collocation points, where that plan satisfies its
dynamics. See ``scripts/derive_acromonk.py``.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from monkeybar_pin import BarLayout, acromonk_robot, edit_robot, load_scenario, plan_traverse
from monkeybar_pin.robot.model import Robot

ROWS = Path(__file__).parent / "data" / "acromonk_bf_collocation.csv"
SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "acromonk.toml"
SPACING = 0.34  # [m], AcroMonk's ladder


@pytest.fixture(scope="module")
def acromonk() -> Robot:
    return acromonk_robot()


def _published() -> dict[str, np.ndarray]:
    d = np.loadtxt(ROWS, delimiter=",", skiprows=2)
    return {"t": d[:, 0], "q": d[:, [1, 5]], "v": d[:, [2, 6]], "a": d[:, [3, 7]],
            "tau": d[:, 9]}


def _acceleration_mismatch(robot: Robot) -> float:
    """Largest |a_published - aba(q, v, tau)| over the collocation rows [rad/s^2]."""
    data, rows = robot.model.createData(), _published()
    return max(float(np.abs(a - pin.aba(robot.model, data, q, v, np.array([0.0, u]))).max())
               for q, v, a, u in zip(rows["q"], rows["v"], rows["a"], rows["tau"], strict=True))


def test_loads_as_a_brachiator(acromonk) -> None:
    """The CAD export is identified like the nominal robot: passive hook, actuated
    elbow with AcroMonk's 3 N m, motion in the world y-z plane, two 0.315 m arms."""
    assert acromonk.grip_joint == "virtul_joint_hook_1"
    assert acromonk.actuated_joints == ("joint_1",)
    np.testing.assert_allclose(acromonk.torque_limits, [3.0])
    np.testing.assert_allclose(np.abs(acromonk.plane.normal), [1.0, 0.0, 0.0])
    assert (acromonk.grip_frame, acromonk.free_hand_frame) == ("hand1", "hand2")
    np.testing.assert_allclose(list(acromonk.link_lengths.values()), [np.hypot(0.31401, 0.02)] * 2)
    # The bar frame (5.9 kg) is welded to the world; the moving links:
    moving = pin.computeTotalMass(acromonk.model)
    assert moving == pytest.approx(1.0419 + 0.49759 + 0.1009 + 0.032575)


def test_published_plan_satisfies_our_dynamics(acromonk) -> None:
    """At the collocation points of AcroMonk's own plan, Pinocchio's forward dynamics of
    the URDF give the plan's accelerations to 0.15 rad/s^2 (the rows lie up to 0.5 ms
    off the points; accelerations reach 74 rad/s^2). A 5 % heavier arm misses by more
    than 1 rad/s^2, so the check resolves the model."""
    assert len(_published()["t"]) == 39
    assert _acceleration_mismatch(acromonk) < 0.15
    heavier = edit_robot(acromonk, masses={"hook_1": 1.05 * 1.0419})
    assert _acceleration_mismatch(heavier) > 1.0


@pytest.mark.parametrize("catch", ["rest", "impact"])
def test_traverse_of_the_acromonk_ladder(catch: str) -> None:
    """The shipped scenario (Lobatto, AcroMonk's own torque weight), shortened to three
    swings along the 0.34 m ladder from hanging on two bars: every catch on its bar,
    within the 3 N m limit, and the plan verified below 1e-3 (after refinement)."""
    spec = replace(load_scenario(SCENARIO), layout=BarLayout.equal(SPACING, 5), catch=catch)
    traj = plan_traverse(spec)
    ver = traj.verification
    assert traj.stats["success"] and traj.n_phases == 3
    assert ver["verified"] and ver["max_state_error"] <= ver["tolerance"] == 1e-3
    assert ver["max_hand_error"] < 1e-6
    assert ver["min_torque_margin"] > -1e-6
    assert np.abs(traj.tau).max() <= 3.0 + 1e-6
    if catch == "impact":  # the catches happen with velocity
        assert max(np.abs(traj.v[traj.phase_slice(p).stop - 1]).max() for p in range(2)) > 0.1
