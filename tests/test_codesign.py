"""Co-design: link parameters optimised with the traverse, checked by re-planning."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from monkeybar_pin.design.codesign import optimize_design
from monkeybar_pin.design.designmap import fit_design_maps
from monkeybar_pin.design.params import apply_design
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.robot.model import load_robot, nominal_robot
from monkeybar_pin.robot.parametric import link_parameters
from monkeybar_pin.robot.rerooting import reroot


def test_design_map_reproduces_edited_urdfs() -> None:
    """The fitted theta(d) of the robot, its reroot and its free root equal the link
    parameters read from URDFs edited at new designs (1e-10)."""
    robot = nominal_robot()
    names, low, high = ["arm1.length", "hand2.mass"], [0.8, 0.5], [1.2, 2.0]
    same = lambda r: r  # noqa: E731
    maps = fit_design_maps(robot, names, low, high,
                           {"a": (same, False), "b": (reroot, False), "bf": (reroot, True)})
    d = ca.SX.sym("d", 2)
    for design in ([0.85, 1.7], [1.13, 0.61]):
        edited = apply_design(robot, dict(zip(names, design, strict=True)))
        for key, (role, free) in {"a": (same, False), "b": (reroot, False),
                                  "bf": (reroot, True)}.items():
            got = np.array(ca.Function("t", [d], [maps[key].expression(d)])(design)).ravel()
            np.testing.assert_allclose(got, link_parameters(role(edited), free), atol=1e-10)


def independent_saving(result, spec: TraverseSpec, path: Path) -> tuple[float, Trajectory]:  # noqa: ANN001
    """The saving of a co-design optimum, measured apart from ``optimize_design``.

    The optimum's URDF is written to ``path`` and loaded; it and the nominal robot
    are each planned from scratch with the same objective (effort) by
    :func:`plan_traverse`, both held to the spec's tolerance.

    Returns:
        ``1 - effort(optimum) / effort(nominal)`` of those two plans, and the
        optimum's plan.
    """
    effort = replace(spec.transcription, objective="effort")
    optimum = load_robot(result.write_urdf(path))
    replanned = plan_traverse(TraverseSpec(optimum, spec.layout, transcription=effort))
    nominal = plan_traverse(TraverseSpec(spec.robot, spec.layout, transcription=effort))
    assert replanned.stats["success"] and nominal.stats["success"]
    return 1.0 - replanned.stats["total_effort"] / nominal.stats["total_effort"], replanned


@pytest.mark.slow
def test_codesign_saving_holds_on_a_replan_of_the_exported_urdf(tmp_path: Path) -> None:
    """Co-design of an arm length and two masses at fixed total mass: the exported
    URDF has the optimum's arm length and the nominal total mass (read by Pinocchio
    from the file), and planned from scratch it needs at least 5 % less effort than
    the nominal robot planned the same way; the saving co-design reports is that
    re-planned saving to 2 percentage points."""
    spec = TraverseSpec(nominal_robot(), BarLayout.equal(1.5, 3))
    result = optimize_design(spec, free={"arm2.length": (0.8, 1.2), "hand2.mass": (0.5, 1.5),
                                         "shoulder.mass": (0.5, 1.5)},
                             objective="effort", constraints={"total_mass": None})
    assert result.status == "Solve_Succeeded"
    saving, replanned = independent_saving(result, spec, tmp_path / "optimum.urdf")
    robot = load_robot(tmp_path / "optimum.urdf")
    assert robot.link_lengths["arm2"] == pytest.approx(result.values["arm2.length"])
    assert pin.computeTotalMass(robot.model) == pytest.approx(
        pin.computeTotalMass(spec.robot.model))
    assert saving >= 0.05, saving
    claimed = 1.0 - result.effort / result.nominal_effort
    assert abs(saving - claimed) <= 0.02, (saving, claimed)


def test_bad_codesign_input_is_rejected() -> None:
    """Inverted bounds, an unknown constraint or one without a free parameter raise."""
    spec = TraverseSpec(nominal_robot(), BarLayout.equal(1.5, 3))
    with pytest.raises(InvalidParameter, match="lower 1.2 > upper 0.8"):
        optimize_design(spec, free={"arm2.length": (1.2, 0.8)})
    with pytest.raises(InvalidParameter, match="unknown constraint"):
        optimize_design(spec, free={"arm2.length": (0.8, 1.2)}, constraints={"volume": 1.0})
    with pytest.raises(InvalidParameter, match="needs a free mass"):
        optimize_design(spec, free={"arm2.length": (0.8, 1.2)}, constraints={"total_mass": 3})
