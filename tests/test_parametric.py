"""Parametric dynamics (link parameters as an input) against numeric Pinocchio."""

from __future__ import annotations

import numpy as np
import pytest
from test_dynamics import _compare

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.robot.dynamics import free_root_model
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import Robot, acromonk_robot, nominal_robot
from monkeybar_pin.robot.parametric import (
    link_parameters,
    parameter_names,
    parametric_dynamics_of,
    topology_key,
)
from monkeybar_pin.robot.rerooting import reroot


def _edited() -> dict[str, Robot]:
    nominal = nominal_robot()
    return {
        "shoulder_3.7kg": edit_robot(nominal, masses={"shoulder": 3.7}),
        "hands_and_arms": edit_robot(nominal, masses={"hand1": 0.4, "arm2": 1.6},
                                     inertias={"arm1": 0.3}),
        "arms_1.3_0.7": edit_robot(nominal, arm_lengths={"arm1": 1.3, "arm2": 0.7}),
        "asymmetric": edit_robot(nominal, arm_lengths={"arm2": 0.8},
                                 masses={"arm1": 1.4, "hand2": 0.2}),
    }


EDITED = _edited()


@pytest.mark.parametrize("name", sorted(EDITED))
def test_template_functions_match_edited_urdf(name: str) -> None:
    """Functions generated once for the nominal robot, evaluated at an edited URDF's
    link parameters, equal numeric Pinocchio on that URDF to 1e-10 (M, b, g, ABA, frames)."""
    nominal, variant = nominal_robot(), EDITED[name]
    assert topology_key(variant) == topology_key(nominal)
    par = parametric_dynamics_of(nominal)
    assert par is parametric_dynamics_of(variant)  # one generation per topology
    assert not np.allclose(link_parameters(variant), link_parameters(nominal))
    _compare(par.at(link_parameters(variant)), variant.model, seed=11)


@pytest.mark.parametrize("name", sorted(EDITED))
def test_free_root_template_matches_edited_urdf(name: str) -> None:
    """The free planar-root parametric functions reproduce each edited URDF's free model."""
    variant = EDITED[name]
    par = parametric_dynamics_of(nominal_robot(), free_root=True)
    _compare(par.at(link_parameters(variant, free_root=True)), free_root_model(variant), seed=12)


def test_reroot_of_asymmetric_robot_is_exact() -> None:
    """The reroot of an asymmetric variant, through the reroot of the nominal robot's
    functions, equals numeric Pinocchio on the rerooted URDF (fixed and free root)."""
    variant = reroot(EDITED["asymmetric"])
    template = reroot(nominal_robot())
    assert topology_key(variant) == topology_key(template)
    assert topology_key(variant) != topology_key(nominal_robot())
    _compare(parametric_dynamics_of(template).at(link_parameters(variant)), variant.model,
             seed=13)
    free = parametric_dynamics_of(template, free_root=True)
    _compare(free.at(link_parameters(variant, free_root=True)), free_root_model(variant), seed=14)


def test_real_robot_reproduces_itself() -> None:
    """AcroMonk (CAD inertias with products, offsets along the axis) is its own template."""
    robot = acromonk_robot()
    _compare(parametric_dynamics_of(robot).at(link_parameters(robot)), robot.model, seed=15)


def test_parameter_layout_names_mass_and_lengths() -> None:
    """theta holds each body's mass and each arm's joint offset where its names say."""
    robot = EDITED["arms_1.3_0.7"]
    names, theta = parameter_names(robot), link_parameters(robot)
    assert len(names) == theta.size == parametric_dynamics_of(robot).n_theta
    value = dict(zip(names, theta, strict=True))
    assert value["shoulder_joint.mass"] == pytest.approx(robot.body_masses["shoulder_joint"])
    offset = [value[f"shoulder_joint.origin_{a}"] for a in "xyz"]
    assert np.linalg.norm(offset) == pytest.approx(1.3)


def test_wrong_theta_size_is_rejected() -> None:
    """Binding a theta of the wrong size raises InvalidParameter naming the size."""
    with pytest.raises(InvalidParameter, match="theta must have"):
        parametric_dynamics_of(nominal_robot()).at(np.zeros(3))
