"""Co-design: link parameters optimised with the traverse, checked by re-planning."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from monkeybar_pin.design.codesign import optimize_design
from monkeybar_pin.design.designmap import fit_design_maps
from monkeybar_pin.design.params import apply_design
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.graph import TraverseSpec
from monkeybar_pin.ocp.layout import BarLayout
from monkeybar_pin.ocp.planner import plan_traverse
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


@pytest.mark.slow
def test_codesign_replans_from_exported_urdf(tmp_path: Path) -> None:
    """Co-design of an arm length and two masses at fixed total mass lowers the effort
    below the nominal robot's, keeps the total mass, and a plan from scratch on the
    exported URDF reproduces the optimised effort within 1%."""
    spec = TraverseSpec(nominal_robot(), BarLayout.equal(1.5, 3))
    result = optimize_design(spec, free={"arm2.length": (0.8, 1.2), "hand2.mass": (0.5, 1.5),
                                         "shoulder.mass": (0.5, 1.5)},
                             objective="effort", constraints={"total_mass": None})
    assert result.status == "Solve_Succeeded"
    assert result.effort < result.nominal_effort
    assert result.values["hand2.mass"] + result.values["shoulder.mass"] == pytest.approx(2.0)
    path = result.write_urdf(tmp_path / "optimum.urdf")
    robot = load_robot(path)
    assert robot.link_lengths["arm2"] == pytest.approx(result.values["arm2.length"])
    effort_objective = replace(spec.transcription, objective="effort")
    replanned = plan_traverse(TraverseSpec(robot, spec.layout, transcription=effort_objective))
    assert abs(replanned.stats["total_effort"] - result.effort) <= 0.01 * result.effort


def test_bad_codesign_input_is_rejected() -> None:
    """Inverted bounds, an unknown constraint or one without a free parameter raise."""
    spec = TraverseSpec(nominal_robot(), BarLayout.equal(1.5, 3))
    with pytest.raises(InvalidParameter, match="lower 1.2 > upper 0.8"):
        optimize_design(spec, free={"arm2.length": (1.2, 0.8)})
    with pytest.raises(InvalidParameter, match="unknown constraint"):
        optimize_design(spec, free={"arm2.length": (0.8, 1.2)}, constraints={"volume": 1.0})
    with pytest.raises(InvalidParameter, match="needs a free mass"):
        optimize_design(spec, free={"arm2.length": (0.8, 1.2)}, constraints={"total_mass": 3})
