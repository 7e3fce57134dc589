"""Symbolic dynamics with the link parameters as an input: one generation per topology.

The bridge (run with ``--parametric 1``, see docs/bridge.md) writes Pinocchio's
M, b, g, ABA and frame kinematics with a last input ``theta`` holding the robot's
link parameters. ``theta`` is laid out as (Pinocchio joint order, fixed links merged
into the body of their joint):

* per moving body (joint ``i = 1 .. njoints - 1``): mass [kg], centre of mass in the
  joint frame (x, y, z) [m], rotational inertia about the centre of mass in the joint
  frame (xx, xy, yy, xz, yz, zz) [kg m^2];
* per joint: translation of its placement in the parent joint frame (x, y, z) [m];
* per link frame: translation of its placement in its parent joint frame [m].

Everything else (joint types and axes, placement rotations, frame parents, the plane
and the actuation) is the robot's *topology*: :func:`topology_key` hashes it, and
:func:`parametric_dynamics_of` generates once per key, so every variant of a robot
(other masses, inertias or arm lengths, through ``edit_robot`` or its URDF) shares
the functions; :func:`link_parameters` gives a variant's ``theta`` from its numeric
Pinocchio model, so the parametric functions reproduce it exactly.
"""

from __future__ import annotations

import hashlib
import weakref
from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.robot import bridge as _bridge
from monkeybar_pin.robot.dynamics import (
    FrameFunctions,
    FrameLookup,
    SymbolicDynamics,
    bridge_inputs,
    free_root_model,
)
from monkeybar_pin.robot.model import Robot

BODY_FIELDS = ("mass", "com_x", "com_y", "com_z", "ixx", "ixy", "iyy", "ixz", "iyz", "izz")
"""Names of the ten parameters of one moving body, in ``theta`` order."""


@dataclass(frozen=True)
class ParametricDynamics(FrameLookup):
    """``M(q, theta) a + b(q, v, theta) = tau`` as CasADi functions of the link parameters.

    Attributes:
        nq: Configuration size.
        nv: Velocity size.
        n_theta: Size of ``theta``.
        names: Label of each entry of ``theta`` (``<joint>.mass``, ``<joint>.com_x``,
            ..., ``<joint>.origin_x``, ..., ``<frame>.frame_x``, ...).
        M: ``M(q, theta) -> M`` [kg m^2].
        b: ``b(q, v, theta) -> b`` [N m].
        g: ``g(q, theta) -> g`` [N m].
        ddq: ``ddq(q, v, tau, theta) -> ddq`` [rad/s^2].
        frames: Per frame, ``p(q, theta)``, ``pdot(q, v, theta)``, ``J(q, theta)``.
        free_root: Whether this is the free planar root variant.
    """

    nq: int
    nv: int
    n_theta: int
    names: tuple[str, ...]
    M: ca.Function
    b: ca.Function
    g: ca.Function
    ddq: ca.Function
    frames: Mapping[str, FrameFunctions]
    free_root: bool

    def at(self, theta: ArrayLike) -> SymbolicDynamics:
        """The dynamics of the robot with link parameters ``theta`` (numbers fixed in).

        Raises:
            InvalidParameter: ``theta`` does not have :attr:`n_theta` entries.
        """
        values = np.asarray(theta, dtype=float).ravel()
        if values.shape != (self.n_theta,):
            raise InvalidParameter(f"theta must have {self.n_theta} entries, got {values.size}")
        th = ca.DM(values)

        def bind(f: ca.Function) -> ca.Function:
            ins = [ca.SX.sym(f.name_in(i), f.sparsity_in(i)) for i in range(f.n_in() - 1)]
            return ca.Function(f.name().removesuffix("_p"), ins, [f(*ins, th)],
                               [f.name_in(i) for i in range(len(ins))], [f.name_out(0)])

        return SymbolicDynamics(
            nq=self.nq, nv=self.nv, M=bind(self.M), b=bind(self.b), g=bind(self.g),
            ddq=bind(self.ddq), free_root=self.free_root,
            frames={n: FrameFunctions(bind(f.p), bind(f.pdot), bind(f.J))
                    for n, f in self.frames.items()})


def _model(robot: Robot, free_root: bool) -> pinocchio.Model:
    return free_root_model(robot) if free_root else robot.model


def _rounded(values: object) -> tuple[float, ...]:
    return tuple((np.round(np.asarray(values, dtype=float).ravel(), 9) + 0.0).tolist())


_KEYS: weakref.WeakKeyDictionary[Robot, dict[bool, str]] = weakref.WeakKeyDictionary()


def topology_key(robot: Robot, free_root: bool = False) -> str:
    """Hash of everything in the dynamics that is not a link parameter.

    Joint types, parents and world axes, placement rotations, frame parents and
    rotations, the plane (with its origin), the actuation matrix and the hands: two
    robots with one key have the same parametric functions.

    Args:
        robot: The robot.
        free_root: The free planar root variant instead of the welded bar.

    Returns:
        A hex digest.
    """
    memo = _KEYS.setdefault(robot, {})
    if free_root not in memo:
        model = _model(robot, free_root)
        data = model.createData()
        pinocchio.computeJointJacobians(model, data, pinocchio.neutral(model))
        _, frames, _ = bridge_inputs(robot, free_root)
        parts: list[object] = [free_root, model.nq, model.nv, robot.grip_frame,
                               robot.free_hand_frame, _rounded(data.J[3:]),
                               _rounded(robot.actuation)]
        plane = robot.plane
        parts += [_rounded(np.concatenate([plane.normal, plane.horizontal, plane.origin]))]
        for i in range(1, model.njoints):
            parts += [model.joints[i].shortname(), int(model.parents[i]),
                      _rounded(model.jointPlacements[i].rotation)]
        for name in frames:
            frame = model.frames[model.getFrameId(name, pinocchio.FrameType.BODY)]
            parts += [name, int(frame.parentJoint), _rounded(frame.placement.rotation)]
        memo[free_root] = hashlib.sha256(repr(parts).encode()).hexdigest()[:24]
    return memo[free_root]


def parameter_names(robot: Robot, free_root: bool = False) -> tuple[str, ...]:
    """Label of each entry of :func:`link_parameters` (see the module docstring)."""
    model = _model(robot, free_root)
    _, frames, _ = bridge_inputs(robot, free_root)
    joints = [model.names[i] for i in range(1, model.njoints)]
    names = [f"{j}.{f}" for j in joints for f in BODY_FIELDS]
    names += [f"{j}.origin_{a}" for j in joints for a in "xyz"]
    names += [f"{f}.frame_{a}" for f in frames for a in "xyz"]
    return tuple(names)


def body_parameters(inertia: pinocchio.Inertia) -> NDArray[np.float64]:
    """The ten ``theta`` entries of one body: mass, centre of mass, inertia about it."""
    rot = np.asarray(inertia.inertia)
    return np.array([inertia.mass, *inertia.lever,
                     rot[0, 0], rot[0, 1], rot[1, 1], rot[0, 2], rot[1, 2], rot[2, 2]])


def link_parameters(robot: Robot, free_root: bool = False) -> NDArray[np.float64]:
    """The numeric ``theta`` of ``robot``, read from its Pinocchio model.

    Args:
        robot: The robot.
        free_root: The free planar root variant instead of the welded bar.

    Returns:
        ``theta`` [kg, m, kg m^2, m], laid out as in the module docstring.
    """
    model = _model(robot, free_root)
    _, frames, _ = bridge_inputs(robot, free_root)
    bodies = [body_parameters(model.inertias[i]) for i in range(1, model.njoints)]
    origins = [model.jointPlacements[i].translation for i in range(1, model.njoints)]
    marks = [model.frames[model.getFrameId(n, pinocchio.FrameType.BODY)].placement.translation
             for n in frames]
    return np.concatenate([*bodies, *origins, *marks]).astype(float)


def theta_mask(robot: Robot, free_root: bool = False) -> tuple[bool, ...]:
    """Which entries of :func:`link_parameters` are not zero.

    The zero ones (for a planar robot most centre-of-mass and inertia entries off the
    plane) are structural zeros of an NLP: left out of its parameters and folded into
    its expressions, so the expressions stay as small as with numbers. A variant with
    another pattern has another NLP structure.
    """
    return tuple(bool(x != 0.0) for x in link_parameters(robot, free_root))


def nonzero_parameters(robot: Robot, free_root: bool = False) -> NDArray[np.float64]:
    """The entries of :func:`link_parameters` that :func:`theta_mask` keeps."""
    theta = link_parameters(robot, free_root)
    return theta[np.asarray(theta_mask(robot, free_root), dtype=bool)]


def expand_theta(reduced: ca.SX, mask: tuple[bool, ...]) -> ca.SX:
    """The full ``theta`` from its kept entries ``reduced`` and zeros elsewhere."""
    parts, k = [], 0
    for keep in mask:
        parts.append(reduced[k] if keep else ca.SX(0.0))
        k += int(keep)
    return ca.vertcat(*parts) if parts else ca.SX(0, 1)


_BY_KEY: dict[str, ParametricDynamics] = {}


def parametric_dynamics_of(robot: Robot, free_root: bool = False) -> ParametricDynamics:
    """The parametric dynamics of ``robot``'s topology, generated once per topology.

    Args:
        robot: Any robot of the topology (its URDF is what the bridge is run on).
        free_root: The free planar root variant instead of the welded bar.

    Returns:
        The parametric functions; evaluate them at ``link_parameters(robot)``.

    Raises:
        BridgeError: If the compiled bridge is missing or fails.
    """
    key = topology_key(robot, free_root)
    if key not in _BY_KEY:
        urdf, frames, root = bridge_inputs(robot, free_root)
        funcs = _bridge.generate(urdf, frames, root, parametric=True)
        _BY_KEY[key] = ParametricDynamics(
            nq=funcs["M_p"].size1_in(0), nv=funcs["M_p"].size1_out(0),
            n_theta=funcs["M_p"].size1_in(1), names=parameter_names(robot, free_root),
            M=funcs["M_p"], b=funcs["b_p"], g=funcs["g_p"], ddq=funcs["ddq_p"],
            frames={n: FrameFunctions(funcs[f"p_{n}_p"], funcs[f"pdot_{n}_p"], funcs[f"J_{n}_p"])
                    for n in frames},
            free_root=free_root)
    return _BY_KEY[key]
