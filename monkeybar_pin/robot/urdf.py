"""Minimal URDF reader used to validate a robot before Pinocchio builds it.

Only what the brachiator checks need is read: the kinematic tree (joint types,
origins, axes, limits) and each link's inertial block. Geometry, transmissions,
``<gazebo>`` and any other tag are ignored. :func:`normalize_urdf` turns a file as
shipped into the text Pinocchio and the bridge build: an undeclared root link
(``world``) is declared, and ``continuous`` joints become unbounded revolute joints.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.errors import (
    InertiaError,
    InvalidParameter,
    MalformedURDF,
    ModelStructureError,
    URDFNotFound,
)
from monkeybar_pin.robot.urdf_tree import check_tree

UNBOUNDED = 1e6  # [rad] position limit written for a continuous joint


@dataclass(frozen=True)
class JointInfo:
    """One URDF ``<joint>``.

    Attributes:
        name: Joint name.
        type: URDF joint type ("revolute", "fixed", ...).
        parent: Parent link name.
        child: Child link name.
        origin: Pose of the joint frame in the parent link frame (4x4).
        axis: Joint axis in the joint frame (unit 3-vector).
        effort: ``<limit effort>`` [N m], or None without a ``<limit>``.
    """

    name: str
    type: str
    parent: str
    child: str
    origin: NDArray[np.float64]
    axis: NDArray[np.float64]
    effort: float | None


@dataclass(frozen=True)
class LinkInfo:
    """One URDF ``<link>``'s inertial data.

    Attributes:
        name: Link name.
        mass: Mass [kg] (0 without ``<inertial>``).
        inertia: Rotational inertia about the COM, in the inertial frame [kg m^2].
        com: Centre of mass in the link frame [m] (the ``<inertial>`` origin).
    """

    name: str
    mass: float
    inertia: NDArray[np.float64]
    com: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))


@dataclass(frozen=True)
class UrdfTree:
    """The kinematic tree of a URDF.

    Attributes:
        name: Robot name.
        links: Links by name, in file order.
        joints: Joints by name, in file order.
        root: Name of the root link (the one that is no joint's child); it may be
            a link the file names as a parent without declaring it (``world``).
    """

    name: str
    links: dict[str, LinkInfo]
    joints: dict[str, JointInfo]
    root: str

    def child_joints(self, link: str) -> list[JointInfo]:
        """Joints whose parent is ``link``, in file order."""
        return [j for j in self.joints.values() if j.parent == link]

    def subtree_links(self, link: str, *, cross_moving: bool = True) -> list[str]:
        """``link`` and its descendants (stopping at non-fixed joints if asked)."""
        out, stack = [], [link]
        while stack:
            name = stack.pop()
            out.append(name)
            for j in self.child_joints(name):
                if cross_moving or j.type == "fixed":
                    stack.append(j.child)
        return out

    def link_poses(self) -> dict[str, NDArray[np.float64]]:
        """World pose (4x4) of every link frame with all joint angles zero."""
        poses = {self.root: np.eye(4)}
        stack = [self.root]
        while stack:
            name = stack.pop()
            for j in self.child_joints(name):
                poses[j.child] = poses[name] @ j.origin
                stack.append(j.child)
        return poses


def _floats(text: str | None, n: int, what: str) -> NDArray[np.float64]:
    if text is None:
        return np.zeros(n)
    try:
        values = np.array([float(v) for v in text.split()], dtype=float)
    except ValueError as err:
        raise MalformedURDF(f"{what}: cannot read numbers from {text!r}") from err
    if not np.all(np.isfinite(values)):
        raise MalformedURDF(f"{what}: {text!r} has a non-finite number; give finite numbers")
    if values.shape != (n,):
        raise MalformedURDF(f"{what}: expected {n} numbers, got {text!r}")
    return values


def rpy_matrix(rpy: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation matrix of URDF roll-pitch-yaw angles [rad]: R = Rz(y) Ry(p) Rx(r)."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy), np.sin(rpy)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _origin(elem: ET.Element | None, what: str) -> NDArray[np.float64]:
    pose = np.eye(4)
    if elem is not None:
        pose[:3, :3] = rpy_matrix(_floats(elem.get("rpy"), 3, f"{what} rpy"))
        pose[:3, 3] = _floats(elem.get("xyz"), 3, f"{what} xyz")
    return pose


def _attr(elem: ET.Element | None, key: str, what: str, default: float | None = None) -> float:
    """A finite number attribute (``default`` if given and the attribute is absent)."""
    text = None if elem is None else elem.get(key)
    if text is None:
        if default is not None:
            return default
        raise MalformedURDF(f"{what}: missing attribute {key!r}")
    try:
        value = float(text)
    except ValueError as err:
        raise MalformedURDF(f"{what}: {key}={text!r} is not a number") from err
    if not np.isfinite(value):
        raise MalformedURDF(f"{what}: {key}={text!r} is not a finite number; give a finite "
                            "value (Pinocchio would silently drop it)")
    return value


def _link(elem: ET.Element) -> LinkInfo:
    name = elem.get("name", "")
    inertial = elem.find("inertial")
    if inertial is None:
        return LinkInfo(name, 0.0, np.zeros((3, 3)))
    mass = _attr(inertial.find("mass"), "value", f"link {name!r} <mass>")
    com = _origin(inertial.find("origin"), f"link {name!r} <inertial> origin")[:3, 3]
    ine = inertial.find("inertia")
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    xx, xy, xz, yy, yz, zz = (_attr(ine, k, f"link {name!r} <inertia>", 0.0) for k in keys)
    inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    return LinkInfo(name, mass, inertia, com)


def _joint(elem: ET.Element) -> JointInfo:
    name = elem.get("name", "")
    parent, child = elem.find("parent"), elem.find("child")
    if parent is None or child is None or not parent.get("link") or not child.get("link"):
        raise MalformedURDF(f"joint {name!r} needs <parent link=...> and <child link=...>")
    axis_elem = elem.find("axis")
    axis_text = "1 0 0" if axis_elem is None else axis_elem.get("xyz", "1 0 0")
    axis = _floats(axis_text, 3, f"joint {name!r} axis")
    if np.linalg.norm(axis) == 0.0:
        if elem.get("type") != "fixed":
            raise MalformedURDF(f"joint {name!r} has a zero axis")
        axis = np.array([1.0, 0.0, 0.0])  # a fixed joint's axis is unused (CAD exports write 0 0 0)
    limit = elem.find("limit")
    if limit is None and elem.get("type") in ("revolute", "prismatic"):
        raise MalformedURDF(f"joint {name!r} is {elem.get('type')} but has no <limit>")
    what = f"joint {name!r} <limit>"
    effort = None if limit is None else _attr(limit, "effort", what, 0.0)
    if limit is not None:
        lower, upper, velocity = (_attr(limit, key, what, 0.0)
                                  for key in ("lower", "upper", "velocity"))
        if velocity < 0.0:
            raise MalformedURDF(f"{what}: velocity={velocity:g} rad/s is negative; give >= 0 "
                                "(0: no limit)")
        if elem.get("type") == "revolute" and lower > upper:
            raise MalformedURDF(f"{what}: lower={lower:g} > upper={upper:g} [rad] is an empty "
                                "range; give lower <= upper (or override it with "
                                "position_limits)")
    mimic = elem.find("mimic")
    if mimic is not None and elem.get("type") != "fixed":
        raise ModelStructureError(
            f"joint {name!r} is a <mimic> joint (of {mimic.get('joint')!r}): mimic joints are "
            "not supported, and reading it as an independent joint would add a motor the "
            "robot does not have; make it fixed, or remove the <mimic> tag to drive it")
    for key in ("damping", "friction"):
        if _attr(elem.find("dynamics"), key, f"joint {name!r} <dynamics>", 0.0) < 0.0:
            raise MalformedURDF(f"joint {name!r} <dynamics>: {key} is negative; give >= 0")
    if effort is not None and effort < 0.0:
        raise MalformedURDF(f"{what}: effort={effort:g} N m is negative; give >= 0 (0: passive)")
    return JointInfo(
        name=name,
        type=elem.get("type", ""),
        parent=parent.get("link", ""),
        child=child.get("link", ""),
        origin=_origin(elem.find("origin"), f"joint {name!r} origin"),
        axis=axis / np.linalg.norm(axis),
        effort=effort,
    )


def read_source(source: str | os.PathLike[str]) -> str:
    """URDF text of ``source``: the text itself (starts with ``<``) or a file's content.

    Raises:
        InvalidParameter: ``source`` is neither a string nor a path.
        URDFNotFound: ``source`` is not URDF text and no such file exists.
        MalformedURDF: The file is not UTF-8 text (e.g. a binary file).
    """
    if not isinstance(source, (str, os.PathLike)):
        raise InvalidParameter(f"a URDF source must be a path or URDF text (str), got "
                               f"{type(source).__name__} {source!r:.60}")
    if isinstance(source, str) and source.lstrip().startswith("<"):
        return source.lstrip()
    path = Path(source)
    if not path.is_file():
        raise URDFNotFound(str(path))
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise MalformedURDF(f"{str(path)!r} is not a URDF text file (not UTF-8 at byte "
                            f"{err.start}); give the robot's .urdf XML file") from err


def _undeclared_root(names: list[str], joints: list[JointInfo]) -> str | None:
    """The one parent link that is never declared nor a child (e.g. ``world``), if any.

    Raises:
        MalformedURDF: A joint names an unknown child, or more than one unknown parent.
    """
    unknown = sorted({j.parent for j in joints if j.parent not in names})
    children = {j.child for j in joints}
    for j in joints:
        if j.child not in names:
            raise MalformedURDF(f"joint {j.name!r} refers to unknown link {j.child!r}")
    if len(unknown) > 1 or (unknown and unknown[0] in children):
        raise MalformedURDF(f"joints refer to unknown links {unknown}; declare them with "
                            "<link name=...>")
    return unknown[0] if unknown else None


def parse_urdf(text: str) -> UrdfTree:
    """Parse URDF text into a :class:`UrdfTree`.

    A root link that joints name as their parent but the file never declares
    (a ``world`` link, as in many ROS and Drake files) is accepted as a massless link.

    Raises:
        MalformedURDF: Not well-formed XML, no ``<robot>`` root, unnamed or
            duplicate links or joints, joints referring to unknown links, a link with
            two parents, a loop of joints, not one root, a revolute range with
            lower > upper.
        ModelStructureError: A moving ``<mimic>`` joint.
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as err:
        raise MalformedURDF(f"URDF is not well-formed XML: {err}") from err
    if root.tag != "robot":
        raise MalformedURDF(f"URDF root element is <{root.tag}>, expected <robot>")
    links = [_link(e) for e in root.findall("link")]
    joints = [_joint(e) for e in root.findall("joint")]
    names = [lk.name for lk in links]
    if not names or "" in names or len(set(names)) != len(names):
        raise MalformedURDF("URDF links must exist and have unique, non-empty names")
    joint_names = [j.name for j in joints]
    if "" in joint_names or len(set(joint_names)) != len(joint_names):
        twice = sorted({n for n in joint_names if joint_names.count(n) > 1})
        raise MalformedURDF(f"URDF joints must have unique, non-empty names, got {twice or ['']}")
    implicit = _undeclared_root(names, joints)
    if implicit is not None:
        links.insert(0, LinkInfo(implicit, 0.0, np.zeros((3, 3))))
        names.insert(0, implicit)
    check_tree(names, [(j.name, j.parent, j.child) for j in joints])
    roots = sorted(set(names) - {j.child for j in joints})
    if len(roots) != 1:
        raise MalformedURDF(f"URDF must have exactly one root link, found {roots}")
    return UrdfTree(
        name=root.get("name", "robot"),
        links={lk.name: lk for lk in links},
        joints={j.name: j for j in joints},
        root=roots[0],
    )


def normalize_urdf(text: str) -> str:
    """The URDF text Pinocchio builds: ``text`` itself unless a file as shipped needs more.

    An undeclared root link (``world``) is declared as an empty ``<link>``, and a
    ``continuous`` joint becomes a ``revolute`` joint with position limits
    +-:data:`UNBOUNDED` rad, keeping its effort and velocity (so its angle is one
    coordinate, as for every other joint). Everything else, transmissions and
    ``<gazebo>`` included, is kept.

    Raises:
        MalformedURDF: As :func:`parse_urdf`.
    """
    tree = parse_urdf(text)
    root = ET.fromstring(text)
    declared = {e.get("name") for e in root.findall("link")}
    continuous = [e for e in root.findall("joint") if e.get("type") == "continuous"]
    if tree.root in declared and not continuous:
        return text
    if tree.root not in declared:
        root.insert(0, ET.Element("link", {"name": tree.root}))
    for elem in continuous:
        elem.set("type", "revolute")
        limit = elem.find("limit")
        if limit is None:
            limit = ET.SubElement(elem, "limit", {"effort": "0", "velocity": "0"})
        limit.set("lower", repr(-UNBOUNDED))
        limit.set("upper", repr(UNBOUNDED))
    return ET.tostring(root, encoding="unicode")


def with_position_limits(text: str, limits: Mapping[str, tuple[float, float]]) -> str:
    """``text`` with the ``<limit lower upper>`` [rad] of the named joints replaced.

    Raises:
        MalformedURDF: A named joint is not a revolute joint of the URDF, or a range
            is empty.
    """
    if not limits:
        return text
    root = ET.fromstring(text)
    joints = {e.get("name"): e for e in root.findall("joint")}
    for name, (lower, upper) in limits.items():
        elem = joints.get(name)
        if elem is None or elem.get("type") != "revolute" or elem.find("limit") is None:
            raise MalformedURDF(f"position_limits names {name!r}, which is not a revolute "
                                f"joint of the URDF (joints: {', '.join(map(str, joints))})")
        if not float(lower) < float(upper):
            raise MalformedURDF(f"position_limits of {name!r}: lower {lower} must be < "
                                f"upper {upper} [rad]")
        limit = elem.find("limit")
        assert limit is not None
        limit.set("lower", repr(float(lower)))
        limit.set("upper", repr(float(upper)))
    return ET.tostring(root, encoding="unicode")


def check_inertias(tree: UrdfTree, *, tol: float = 1e-12) -> None:
    """Check each link's mass and rotational inertia.

    A link's inertia may be exactly zero (a point mass, or a massless frame);
    otherwise it must be symmetric positive definite and satisfy the triangle
    inequalities of its principal moments.

    Raises:
        InertiaError: A negative mass, or a non-physical inertia.
    """
    for lk in tree.links.values():
        if lk.mass < 0.0:
            raise InertiaError(
                f"link {lk.name!r} has a negative mass ({lk.mass} kg); masses must be >= 0"
            )
        if not np.any(lk.inertia):
            continue
        eig = np.linalg.eigvalsh(lk.inertia)
        if eig[0] <= tol:
            raise InertiaError(
                f"link {lk.name!r} inertia is not positive definite (principal moments "
                f"{np.round(eig, 9).tolist()} kg m^2); give positive moments, or all "
                "zeros for a point mass"
            )
        if eig[2] > eig[0] + eig[1] + tol:
            raise InertiaError(
                f"link {lk.name!r} inertia violates the triangle inequality (principal "
                f"moments {np.round(eig, 9).tolist()} kg m^2)"
            )
