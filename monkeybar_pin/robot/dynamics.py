"""Rigid-body dynamics of a robot, from its URDF through Pinocchio.

Nothing here is derived by hand: the functions are Pinocchio's own algorithms
(CRBA, nonLinearEffects, computeGeneralizedGravity, ABA, frame kinematics)
instantiated on ``casadi::SX`` by the compiled bridge (see docs/bridge.md) and
returned as named ``casadi.Function`` objects.

Two variants exist for every robot:

* fixed: the URDF root link (the bar) welded to the world, ``q = [theta1, theta2, ...]``;
* free planar root: the grip joint and bar link removed, and the first arm given a
  planar joint (translation along the plane's horizontal and vertical axes, then
  rotation about its normal), ``q = [x, z, theta1, theta2, ...]``. Impact maps use it;
  :func:`free_root_model` is the same model in numeric Pinocchio (viewer, checks).
  :func:`free_actuation`, :func:`next_link`, :func:`gravity` and :func:`weight` are the
  numeric quantities of a robot that flights and their checks use.

:func:`dynamics_of` is the memoised accessor (one generation per robot object and
variant); :func:`symbolic_dynamics` builds anew on every call (the bridge's disk
cache still applies).
"""

from __future__ import annotations

import warnings
import weakref
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio
from numpy.typing import NDArray

from monkeybar_pin.errors import FrameNotFound
from monkeybar_pin.robot import bridge as _bridge
from monkeybar_pin.robot.editing import without_grip
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.urdf import parse_urdf, rpy_matrix


@dataclass(frozen=True)
class FrameFunctions:
    """Symbolic kinematics of one frame, all in world coordinates.

    Attributes:
        p: ``p(q) -> p``, frame origin position [m], 3x1.
        pdot: ``pdot(q, v) -> pdot``, frame origin linear velocity [m/s], 3x1.
        J: ``J(q) -> J``, linear Jacobian (world-aligned) [m/rad], 3 x nv.
    """

    p: ca.Function
    pdot: ca.Function
    J: ca.Function


class FrameLookup:
    """The ``frame(name)`` accessor of a set of dynamics functions with ``frames``."""

    frames: Mapping[str, FrameFunctions]

    def frame(self, name: str) -> FrameFunctions:
        """Kinematics of the frame ``name``.

        Raises:
            FrameNotFound: If the robot has no such frame.
        """
        try:
            return self.frames[name]
        except KeyError:
            raise FrameNotFound(name, sorted(self.frames)) from None


@dataclass(frozen=True)
class SymbolicDynamics(FrameLookup):
    """Equations of motion ``M(q) a + b(q, v) = tau`` as CasADi functions.

    Attributes:
        nq: Configuration size.
        nv: Velocity size (equal to nq: all joints are revolute or prismatic).
        M: ``M(q) -> M``, joint-space mass matrix [kg m^2], symmetric.
        b: ``b(q, v) -> b``, Coriolis, centrifugal and gravity torques [N m].
        g: ``g(q) -> g``, gravity torques [N m].
        ddq: ``ddq(q, v, tau) -> ddq``, forward dynamics (ABA) [rad/s^2].
        frames: Kinematics of every frame by name.
        free_root: Whether the robot has the free planar root.
    """

    nq: int
    nv: int
    M: ca.Function
    b: ca.Function
    g: ca.Function
    ddq: ca.Function
    frames: Mapping[str, FrameFunctions]
    free_root: bool


def planar_root_axes(robot: Robot) -> np.ndarray:
    """The nine numbers describing the free planar root of ``robot``.

    Returns:
        ``[horizontal, vertical, normal]`` of the robot's plane of motion, stacked.
    """
    plane = robot.plane
    return np.concatenate([plane.horizontal, plane.vertical, plane.normal])


def _grip_child_rotation(robot: Robot) -> np.ndarray:
    """World rotation of the grip joint's child link frame at dead hang (3x3)."""
    child = parse_urdf(robot.urdf).joints[robot.grip_joint].child
    data = robot.data()
    pinocchio.framesForwardKinematics(robot.model, data, np.zeros(robot.nq))
    return np.asarray(data.oMf[robot.frame_id(child)].rotation)


def _turn_origin(elem: ET.Element, rotation: np.ndarray) -> None:
    """Pre-multiply the ``<origin>`` of ``elem`` (identity if absent) by ``rotation``."""
    origin = elem.find("origin")
    if origin is None:
        origin = ET.SubElement(elem, "origin")
    xyz = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
    rpy = np.array([float(v) for v in origin.get("rpy", "0 0 0").split()])
    pose = rotation @ rpy_matrix(rpy)
    origin.set("xyz", " ".join(repr(float(v)) for v in rotation @ xyz))
    origin.set("rpy", " ".join(repr(float(v)) for v in pinocchio.rpy.matrixToRpy(pose)))


def _free_root_urdf(robot: Robot) -> str:
    """The URDF of ``robot`` without its bar side (the grip joint's child is the root).

    The new root link is re-expressed in a world-aligned frame (its inertial, visuals,
    collisions and child joint origins turned by the world rotation of its frame at
    dead hang), so the free planar root at ``theta1 = 0`` is the fixed robot at
    ``q = 0``, whatever rotation the grip joint's origin carries.
    """
    text = without_grip(robot.urdf, robot.grip_joint)
    rotation = _grip_child_rotation(robot)
    if np.allclose(rotation, np.eye(3), atol=1e-12):
        return text
    tree, root = parse_urdf(text), ET.fromstring(text)
    for elem in root:
        if elem.tag == "link" and elem.get("name") == tree.root:
            for part in [*elem.findall("inertial"), *elem.findall("visual"),
                         *elem.findall("collision")]:
                _turn_origin(part, rotation)
        parent = elem.find("parent")
        if elem.tag == "joint" and parent is not None and parent.get("link") == tree.root:
            _turn_origin(elem, rotation)
    return ET.tostring(root, encoding="unicode")


def _planar_root_joint(robot: Robot) -> pinocchio.JointModelComposite:
    """Prismatic along the plane's horizontal, then its vertical, revolute about its normal."""
    plane = robot.plane
    root = pinocchio.JointModelComposite()
    root.addJoint(pinocchio.JointModelPrismaticUnaligned(plane.horizontal))
    root.addJoint(pinocchio.JointModelPrismaticUnaligned(plane.vertical))
    root.addJoint(pinocchio.JointModelRevoluteUnaligned(plane.normal))
    return root


def free_root_model(robot: Robot) -> pinocchio.Model:
    """Numeric Pinocchio model of ``robot`` with the free planar root the bridge uses.

    The root joint (prismatic along ``plane.horizontal``, prismatic along
    ``plane.vertical``, revolute about ``plane.normal``) carries the URDF without
    its grip joint and bar link, so the coordinates are those of
    ``dynamics_of(robot, free_root=True)`` and of
    :attr:`monkeybar_pin.Trajectory.q_world`.

    Args:
        robot: The robot, as loaded by :func:`monkeybar_pin.load_robot`.

    Returns:
        A new model with ``q = [x, z, theta1, theta2, ...]`` [m, m, rad, ...],
        positions relative to ``plane.origin``.
    """
    return pinocchio.buildModelFromXML(_free_root_urdf(robot), _planar_root_joint(robot))


def free_actuation(robot: Robot) -> NDArray[np.float64]:
    """``S_f`` [(nv + 2) x nu]: the robot's actuation with two unactuated root rows."""
    return np.vstack([np.zeros((2, robot.nu)), np.asarray(robot.actuation, dtype=float)])


def next_link(robot: Robot) -> str:
    """The link after the grip's link: its frame sits on the second chain joint."""
    return parse_urdf(robot.urdf).joints[robot.chain_joints[1]].child


def gravity(robot: Robot) -> float:
    """The magnitude of the gravity of ``robot``'s model [m/s^2]."""
    return float(np.linalg.norm(robot.model.gravity.linear))


def weight(robot: Robot) -> float:
    """The robot's weight [N]: its total mass times its model's gravity."""
    return float(sum(robot.masses.values())) * gravity(robot)


def free_root_visuals(robot: Robot, model: pinocchio.Model) -> pinocchio.GeometryModel:
    """The URDF's visual geometry, attached to ``model = free_root_model(robot)``.

    Args:
        robot: The robot.
        model: Its :func:`free_root_model`.

    A URDF shipped without its mesh files (a CAD export copied on its own) is drawn
    with simple shapes instead: each mesh becomes a sphere of
    :data:`FALLBACK_RADIUS` at the visual's origin, with one warning.

    Returns:
        A new visual geometry model.
    """
    text = _free_root_urdf(robot)
    try:
        return pinocchio.buildGeomFromUrdfString(model, text, pinocchio.GeometryType.VISUAL)
    except ValueError as err:
        if "could not be found" not in str(err):
            raise
        warnings.warn(f"{err} Drawing robot {robot.name!r} with simple shapes instead of its "
                      "meshes.", stacklevel=2)
    return pinocchio.buildGeomFromUrdfString(model, without_meshes(text),
                                             pinocchio.GeometryType.VISUAL)


FALLBACK_RADIUS = 0.02  # [m] sphere drawn for a mesh whose file is missing


def without_meshes(text: str) -> str:
    """``text`` with every ``<mesh>`` geometry replaced by a sphere of :data:`FALLBACK_RADIUS`."""
    root = ET.fromstring(text)
    for geometry in root.iter("geometry"):
        for mesh in geometry.findall("mesh"):
            geometry.remove(mesh)
            ET.SubElement(geometry, "sphere", {"radius": repr(FALLBACK_RADIUS)})
    return ET.tostring(root, encoding="unicode")
def bridge_inputs(robot: Robot, free_root: bool = False,
                  ) -> tuple[str, list[str], list[float] | None]:
    """The URDF text, frame names and planar root axes the bridge is run with.

    Args:
        robot: The robot.
        free_root: The free planar root variant instead of the welded bar.

    Returns:
        ``(urdf, frames, planar_root)``; ``planar_root`` is ``None`` for the welded bar.
    """
    if not free_root:
        return robot.urdf, list(robot.frame_names), None
    urdf = _free_root_urdf(robot)
    # Only the links carried by the grip joint remain (not the bar, nor anything
    # else welded to it).
    kept = set(parse_urdf(urdf).links)
    return urdf, [n for n in robot.frame_names if n in kept], planar_root_axes(robot).tolist()


def symbolic_dynamics(robot: Robot, *, free_root: bool = False) -> SymbolicDynamics:
    """Generate (or load from cache) the symbolic dynamics of ``robot``.

    Args:
        robot: The robot, as loaded by :func:`monkeybar_pin.load_robot`.
        free_root: Give the robot a free planar root instead of the welded bar.

    Returns:
        The symbolic dynamics.

    Raises:
        BridgeError: If the compiled bridge is missing or fails.
    """
    urdf, frames, root = bridge_inputs(robot, free_root)
    funcs = _bridge.generate(urdf, frames, root)
    nq = funcs["M"].size1_in(0)
    return SymbolicDynamics(
        nq=nq,
        nv=funcs["M"].size1_out(0),
        M=funcs["M"],
        b=funcs["b"],
        g=funcs["g"],
        ddq=funcs["ddq"],
        frames={
            name: FrameFunctions(funcs[f"p_{name}"], funcs[f"pdot_{name}"], funcs[f"J_{name}"])
            for name in frames
        },
        free_root=free_root,
    )


_MEMO: weakref.WeakKeyDictionary[Robot, dict[bool, SymbolicDynamics]] = (
    weakref.WeakKeyDictionary()
)


def dynamics_of(robot: Robot, free_root: bool = False) -> SymbolicDynamics:
    """The symbolic dynamics of ``robot``, generated once per robot object and variant.

    Memoised by robot identity (a :class:`Robot` compares by identity); the entry
    goes when the robot is garbage-collected.

    Args:
        robot: The robot, as loaded by :func:`monkeybar_pin.load_robot`.
        free_root: The free planar root variant instead of the welded bar.

    Returns:
        The symbolic dynamics (see :func:`symbolic_dynamics`).

    Raises:
        BridgeError: If the compiled bridge is missing or fails.
    """
    variants = _MEMO.setdefault(robot, {})
    if free_root not in variants:
        variants[free_root] = symbolic_dynamics(robot, free_root=free_root)
    return variants[free_root]
