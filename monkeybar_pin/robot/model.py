"""The robot model: a URDF turned into a validated, fixed-base planar brachiator.

:func:`load_robot` reads a URDF (path or text), checks that it describes a planar
two-hand swinging robot (one passive grip joint on the root link, actuated joints
elsewhere, all axes parallel and horizontal, physical inertias), builds the numeric
Pinocchio model and identifies the hands. See ``docs/conventions.md``.
"""

from __future__ import annotations

import functools
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin.errors import FrameNotFound, MalformedURDF, URDFNotFound
from monkeybar_pin.robot.identify import (
    chain_to,
    check_hands,
    check_moving_mass,
    check_serial,
    default_free_hand,
    default_grip_frame,
    identify_joints,
    plane_of_motion,
    torque_limits_of,
)
from monkeybar_pin.robot.load_checks import check_load_options, check_units
from monkeybar_pin.robot.tip import source_dir, with_hand_tip, with_resolved_meshes
from monkeybar_pin.robot.urdf import (
    UrdfTree,
    check_inertias,
    normalize_urdf,
    parse_urdf,
    read_source,
    with_position_limits,
)

_EZ = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Plane:
    """The vertical plane of motion.

    Attributes:
        normal: Unit vector of the joint axes in world (sign of the grip joint axis).
        horizontal: Unit vector ``cross(e_z, normal)``: the direction toward which
            a positive grip angle swings the hanging hand.
        vertical: ``(0, 0, 1)``; gravity is ``-vertical``.
        origin: World position of the grip joint [m]; plane coordinates are
            measured from it.
    """

    normal: NDArray[np.float64]
    horizontal: NDArray[np.float64]
    vertical: NDArray[np.float64]
    origin: NDArray[np.float64]

    @classmethod
    def from_normal(cls, normal: ArrayLike, origin: ArrayLike = (0.0, 0.0, 0.0)) -> Plane:
        """The plane with horizontal joint axis ``normal`` through ``origin`` [m]."""
        n = np.asarray(normal, dtype=float)
        n = n / np.linalg.norm(n)
        return cls(n, np.cross(_EZ, n) + 0.0, _EZ.copy(), np.asarray(origin, dtype=float))

    def to_world(self, xz: ArrayLike) -> NDArray[np.float64]:
        """Plane coordinates ``(x, z)`` [m] -> 3D world point [m]."""
        x, z = np.asarray(xz, dtype=float)
        return self.origin + x * self.horizontal + z * self.vertical

    def to_plane(self, p: ArrayLike) -> NDArray[np.float64]:
        """3D world point [m] -> plane coordinates ``(x, z)`` [m] (drops the normal part)."""
        d = np.asarray(p, dtype=float) - self.origin
        return np.array([d @ self.horizontal, d @ self.vertical])


@dataclass(frozen=True, eq=False)
class Robot:
    """A validated planar brachiator with its numeric Pinocchio model.

    Its symbolic (CasADi) dynamics come from
    :func:`monkeybar_pin.robot.dynamics.dynamics_of`.

    Attributes:
        urdf: The URDF text the robot was built from.
        name: Robot name (the URDF ``<robot name>``).
        model: Numeric fixed-base Pinocchio model (root link welded to the world).
        plane: Plane of motion.
        grip_joint: The passive joint attached to the root link (the bar).
        actuated_joints: Actuated joint names, in Pinocchio's velocity order.
        torque_limits: Torque limit per actuated joint [N m].
        actuation: ``nv x nu`` selection matrix ``S``, with ``tau = S u``.
        grip_frame: Frame of the hand holding the bar.
        free_hand_frame: Frame of the swinging hand (tip of the chain).
        shoulder_frame: Frame at the shoulder (first actuated joint), if any.
        chain_joints: Moving joints from the grip to the free hand.
        load_options: The keyword overrides given to :func:`load_robot` (reused
            by :func:`monkeybar_pin.robot.editing.edit_robot`).
    """

    urdf: str
    name: str
    model: pinocchio.Model
    plane: Plane
    grip_joint: str
    actuated_joints: tuple[str, ...]
    torque_limits: NDArray[np.float64]
    actuation: NDArray[np.float64]
    grip_frame: str
    free_hand_frame: str
    shoulder_frame: str | None
    chain_joints: tuple[str, ...]
    load_options: Mapping[str, Any] = field(default_factory=dict, repr=False)

    def __repr__(self) -> str:
        """One line: name, joints, actuation and hands (not the URDF text)."""
        limits = ", ".join(f"{j}: {u:g} N m" for j, u in zip(
            self.actuated_joints, np.asarray(self.torque_limits).tolist(), strict=True))
        return (f"Robot({self.name!r}, nq={self.nq}, grip_joint={self.grip_joint!r}, "
                f"actuated={{{limits}}}, grip_frame={self.grip_frame!r}, "
                f"free_hand_frame={self.free_hand_frame!r}, reach={self.reach:.4g} m)")

    @property
    def nq(self) -> int:
        """Configuration dimension."""
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        """Velocity dimension."""
        return int(self.model.nv)

    @property
    def nu(self) -> int:
        """Number of actuated joints (control dimension)."""
        return len(self.actuated_joints)

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Names of all BODY frames, i.e. the URDF link names."""
        return tuple(f.name for f in self.model.frames if f.type == pinocchio.FrameType.BODY)

    def data(self) -> pinocchio.Data:
        """A new Pinocchio data object for :attr:`model`."""
        return self.model.createData()

    def frame_id(self, name: str) -> int:
        """Pinocchio index of the BODY frame ``name``.

        Raises:
            FrameNotFound: No such frame.
        """
        if name not in self.frame_names:
            raise FrameNotFound(name, self.frame_names)
        return int(self.model.getFrameId(name, pinocchio.FrameType.BODY))

    def frame_positions(self, q: ArrayLike | None = None) -> dict[str, NDArray[np.float64]]:
        """World position [m] of every BODY frame at ``q`` [rad] (default: dead hang)."""
        q = np.zeros(self.nq) if q is None else np.asarray(q, dtype=float)
        data = self.data()
        pinocchio.framesForwardKinematics(self.model, data, q)
        return {n: data.oMf[self.frame_id(n)].translation.copy() for n in self.frame_names}

    @functools.cached_property
    def _chain_points(self) -> list[NDArray[np.float64]]:
        """Plane points [m] at dead hang: grip frame, each chain joint, free hand."""
        pos = self.frame_positions()
        data = self.data()
        pinocchio.forwardKinematics(self.model, data, np.zeros(self.nq))
        joints = [data.oMi[self.model.getJointId(j)].translation for j in self.chain_joints[1:]]
        pts = [pos[self.grip_frame], *joints, pos[self.free_hand_frame]]
        return [self.plane.to_plane(p) for p in pts]

    @property
    def link_lengths(self) -> dict[str, float]:
        """In-plane length [m] of each moving chain link (joint to next joint or hand).

        Keyed by the child link of each chain joint (e.g. ``arm1``, ``arm2``).
        """
        pts = self._chain_points
        children = [self._tree.joints[j].child for j in self.chain_joints]
        segments = zip(children, pts, pts[1:], strict=False)
        return {c: float(np.linalg.norm(b - a)) for c, a, b in segments}

    @property
    def reach(self) -> float:
        """Largest distance [m] from the grip frame to the free-hand frame (arms straight)."""
        return float(sum(self.link_lengths.values()))

    @functools.cached_property
    def _tree(self) -> UrdfTree:
        return parse_urdf(self.urdf)

    @property
    def masses(self) -> dict[str, float]:
        """Mass [kg] of every URDF link, as written in the URDF."""
        return {name: lk.mass for name, lk in self._tree.links.items()}

    @property
    def body_masses(self) -> dict[str, float]:
        """Mass [kg] of each moving Pinocchio body (fixed links merged), by joint name."""
        return {
            self.model.names[i]: float(self.model.inertias[i].mass)
            for i in range(1, self.model.njoints)
        }


def robots_dir() -> Path:
    """Directory holding the bundled URDFs (installed copy first, then source checkout).

    Raises:
        URDFNotFound: Neither location exists.
    """
    package = Path(__file__).resolve().parents[1]
    for candidate in (package / "robots", package.parent / "robots"):
        if (candidate / "brachiator.urdf").is_file():
            return candidate
    raise URDFNotFound(str(package / "robots" / "brachiator.urdf"))


def nominal_robot() -> Robot:
    """The nominal symmetric brachiator (``robots/brachiator.urdf``): 2 x 1 m arms."""
    return load_robot(robots_dir() / "brachiator.urdf")


def acromonk_robot() -> Robot:
    """The AcroMonk brachiator (``robots/acromonk.urdf``), a real two-link robot.

    Derived from the DFKI RIC Underactuated Lab's published URDF (BSD-3-Clause,
    ``robots/LICENSE.acromonk``) by ``scripts/derive_acromonk.py``: 0.315 m arms,
    1.04 + 0.50 + 0.10 kg, elbow torque limit 3 N m, motion in the world y-z plane.
    Its bars are 0.34 m apart.
    """
    return load_robot(robots_dir() / "acromonk.urdf")


RICMONK_OPTIONS: dict[str, Any] = {
    "grip_joint": "virtul_joint_hook_1",
    "torque_limits": (6.0, 6.0),
    "position_limits": {"virtul_joint_hook_1": (-2.0943951023931953, 2.0943951023931953),
                        "Joint1": (-0.9, 0.9),
                        "Joint3": (-2.8797932657906435, 2.8797932657906435)},
}
"""RicMonk's load options: the hook is passive (the file gives it effort 16), its QDD
motors' 6 N m and the joint limits of its published direct-collocation plans."""


def ricmonk_robot() -> Robot:
    """RicMonk (``robots/ricmonk.urdf``), a real three-link arm-tail-arm brachiator.

    The DFKI RIC Underactuated Lab's URDF as shipped (BSD-3-Clause,
    ``robots/LICENSE.ricmonk``, ``robots/PROVENANCE.ricmonk.txt``), loaded with
    :data:`RICMONK_OPTIONS` only: an undeclared ``world`` root welded to the
    ladder frame, the passive hook ``virtul_joint_hook_1``, actuated ``Joint1``
    (arm 1 to tail) and ``Joint3`` (tail to arm 2), two 0.315 m arms, a 2.6 kg
    tail on the shoulder axis. Its bars are 0.34 m apart; its motors' safe speed is
    12 rad/s (``Transcription(max_speed=12)``).
    """
    return load_robot(robots_dir() / "ricmonk.urdf", **RICMONK_OPTIONS)


def _build_model(text: str) -> pinocchio.Model:
    try:
        return pinocchio.buildModelFromXML(text)
    except (ValueError, RuntimeError) as err:
        raise MalformedURDF(f"Pinocchio cannot build the URDF: {err}") from err


def _selection_matrix(model: pinocchio.Model, actuated: Sequence[str]) -> NDArray[np.float64]:
    """``nv x nu`` matrix ``S`` with ``tau = S u``: a 1 at each actuated joint's velocity."""
    actuation = np.zeros((model.nv, len(actuated)))
    for k, name in enumerate(actuated):
        actuation[model.joints[model.getJointId(name)].idx_v, k] = 1.0
    return actuation


def _hand_frames(tree: UrdfTree, grip: str, plane: Plane, grip_frame: str | None,
                 free_hand_frame: str | None) -> tuple[str, str]:
    """The grip and free-hand frames: the given ones (checked) or the defaults.

    Raises:
        FrameNotFound: A given frame is not a link of the URDF.
    """
    links = tuple(tree.links)
    for frame in (grip_frame, free_hand_frame):
        if frame is not None and frame not in links:
            raise FrameNotFound(frame, links)
    return (grip_frame or default_grip_frame(tree, grip),
            free_hand_frame or default_free_hand(tree, grip, plane))


def _shoulder_frame(tree: UrdfTree, grip_frame: str, chain: Sequence[str],
                    actuated: Sequence[str], given: str | None) -> str | None:
    """The given frame, a ``*shoulder*`` link (not the grip frame), else the first actuated link.

    The first actuated chain link is a tail, for an arm-tail-arm robot.

    Raises:
        FrameNotFound: ``given`` is not a link of the URDF.
    """
    if given is not None:
        if given not in tree.links:
            raise FrameNotFound(given, tuple(tree.links))
        return given
    shoulders = [n for n in tree.links if "shoulder" in n.lower() and n != grip_frame]
    on_chain = [tree.joints[j].child for j in chain if j in actuated]
    return shoulders[0] if shoulders else (on_chain[0] if on_chain else None)


def load_robot(
    source: str | os.PathLike[str],
    *,
    grip_frame: str | None = None,
    free_hand_frame: str | None = None,
    shoulder_frame: str | None = None,
    grip_joint: str | None = None,
    actuated: Sequence[str] | None = None,
    torque_limits: Mapping[str, float] | Sequence[float] | None = None,
    position_limits: Mapping[str, tuple[float, float]] | None = None,
) -> Robot:
    """Load and validate a planar brachiator from a URDF.

    Args:
        source: Path to a URDF file, or the URDF text (a string starting with ``<``).
        grip_frame: Frame of the hand on the bar; default: the grip joint's child
            link, or a fixed child link named ``*hand*`` sitting on the grip axis.
        free_hand_frame: Frame of the swinging hand; default: the leaf link farthest
            from the grip joint at dead hang (among leaves named ``*hand*``,
            ``*hook*`` or ``*grip*`` if there are any); a last link ending at its
            joint gets a tip link at its far end (``monkeybar_pin.robot.tip``, warned).
        shoulder_frame: Frame recorded as the shoulder (or tail) in traverses and
            used to pick the hanging goal pose; default: a link named
            ``*shoulder*``, else the child link of the first actuated chain joint.
        grip_joint: Name of the passive grip joint, passive whatever its URDF
            effort; default: the one revolute joint that is not actuated.
        actuated: Actuated joint names, overriding the URDF rule (``effort > 0``);
            for third-party URDFs whose efforts are all 0.
        torque_limits: Torque limits [N m] of the actuated joints (by name, or in
            the order of ``actuated``); default: the URDF efforts (``inf`` if 0).
        position_limits: ``(lower, upper)`` [rad] by joint name, replacing the URDF's
            ``<limit>`` range (written into :attr:`Robot.urdf`, so a re-rooted
            robot keeps them); enforced by ``Transcription(joint_limits=True)``.

    The file is read as shipped: a root link the file never declares (``world``),
    fixed joints above the grip joint, ``continuous`` joints (unbounded revolute),
    transmissions, ``<gazebo>`` and other tags, and fixed sensor links are accepted
    (:func:`~monkeybar_pin.robot.urdf.normalize_urdf`; :attr:`Robot.urdf` is the
    normalised text).

    Returns:
        The validated robot.

    Raises:
        URDFNotFound: ``source`` is neither URDF text nor an existing file.
        MalformedURDF: The XML or the URDF is malformed.
        ModelStructureError: Not a planar brachiator (see :class:`ModelStructureError`).
        InertiaError: Non-physical masses or inertias, or nothing to move.
        JointNotFound: An override names an unknown joint.
        FrameNotFound: A frame option names no link of the URDF.
        InvalidParameter: An option of the wrong kind, naming it (``load_checks``).
        UnitsError: A URDF in millimetres (``load_checks.MIN_DENSITY``).
    """
    options = check_load_options({k: v for k, v in locals().items() if k != "source"})
    text = with_resolved_meshes(with_position_limits(normalize_urdf(read_source(source)),
                                                     options.get("position_limits", {})),
                                source_dir(source))  # meshes found wherever it is drawn
    tree = parse_urdf(text)
    check_inertias(tree)
    grip, act = identify_joints(tree, grip_joint, options.get("actuated"))
    plane = Plane.from_normal(*plane_of_motion(tree, grip))
    text, tree, note = ((text, tree, None) if free_hand_frame is not None
                        else with_hand_tip(text, tree, grip, plane, source))
    model = _build_model(text)
    check_moving_mass(tree, grip, model)
    act = tuple(sorted(act, key=lambda n: model.joints[model.getJointId(n)].idx_v))
    grip_frame, free_hand_frame = _hand_frames(tree, grip, plane, grip_frame, free_hand_frame)
    check_hands(tree, grip, grip_frame, free_hand_frame, shoulder_frame)
    check_serial(tree, grip, chain := chain_to(tree, grip, free_hand_frame))
    robot = Robot(
        urdf=text, name=tree.name, model=model, plane=plane, grip_joint=grip,
        actuated_joints=act, torque_limits=torque_limits_of(tree, act, options.get(
            "torque_limits")), actuation=_selection_matrix(model, act),
        grip_frame=grip_frame, free_hand_frame=free_hand_frame,
        shoulder_frame=_shoulder_frame(tree, grip_frame, chain, act, shoulder_frame),
        chain_joints=chain, load_options=options)
    check_units(robot.name, robot.reach, sum(robot.body_masses.values()))
    if note is not None:  # once the robot is valid: a refused file gets one error line
        warnings.warn(note, stacklevel=2)
    return robot
