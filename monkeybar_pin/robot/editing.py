"""Swap link and joint parameters of a URDF, returning a new robot or URDF text.

Edits go through yourdfpy and never touch the source file. What survives a
round trip: links, inertials, visuals, collisions, materials and joints with
their origin, axis, limits, dynamics, mimic, calibration and safety controller.
What is dropped: XML comments, ``<gazebo>``, ``<transmission>`` and any tag
yourdfpy does not know. Fixed joints gain a default ``<axis>``, numbers are
rewritten as floats, and ``<dynamics>`` damping and friction come back as numbers
(yourdfpy reads them as strings). See ``docs/conventions.md``.
"""

from __future__ import annotations

import io
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin._fields import shown
from monkeybar_pin.errors import InvalidParameter, JointNotFound, LinkNotFound
from monkeybar_pin.robot.model import Robot, load_robot
from monkeybar_pin.robot.urdf import parse_urdf, read_source

if TYPE_CHECKING:
    import yourdfpy


def _load(urdf_text: str) -> yourdfpy.URDF:
    """The yourdfpy model of ``urdf_text`` (no meshes, no scene graph).

    yourdfpy, and the trimesh it imports, load here on first use rather than with
    the package: they take about half a second and only URDF edits need them.
    """
    import yourdfpy  # heavy optional dependency: only editing and re-rooting use it

    urdf = yourdfpy.URDF.load(
        io.BytesIO(urdf_text.encode("utf-8")),
        build_scene_graph=False,
        build_collision_scene_graph=False,
        load_meshes=False,
        load_collision_meshes=False,
        filename_handler=yourdfpy.filename_handler_null,  # mesh file names written verbatim
    )
    for joint in urdf.robot.joints:  # yourdfpy reads <dynamics> attributes as strings
        if joint.dynamics is not None:
            for key in ("damping", "friction"):
                value = getattr(joint.dynamics, key)
                setattr(joint.dynamics, key, None if value is None else float(value))
    return urdf


def _number(what: str, value: Any, unit: str, *, positive: bool) -> float:
    """``value`` as a finite float, > 0 (``positive``) or >= 0, else :class:`InvalidParameter`.

    Booleans and text are not numbers (``True`` is not 1 kg).
    """
    bound = "> 0" if positive else ">= 0"
    try:
        number = math.nan if isinstance(value, (bool, np.bool_, str, bytes)) else float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and (number > 0.0 if positive else number >= 0.0)):
        raise InvalidParameter(f"{what} must be {bound} {unit} and finite, got {shown(value)}")
    return number


def _inertia_matrix(link: str, value: float | ArrayLike) -> NDArray[np.float64]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = np.full(2, math.nan)
    if arr.ndim == 0:
        return _number(f"inertia of link {link!r}", value, "kg m^2", positive=True) * np.eye(3)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)) or not np.allclose(arr, arr.T):
        raise InvalidParameter(
            f"inertia of link {link!r} must be a scalar or a symmetric 3x3 matrix of finite numbers"
        )
    return arr


def _scale_along(origin: NDArray[np.float64] | None, u: NDArray[np.float64], s: float) -> None:
    if origin is not None:
        t = origin[:3, 3]
        origin[:3, 3] = t + (s - 1.0) * (t @ u) * u


def _set_length(urdf: Any, link: Any, length: float) -> None:
    length = _number(f"arm length of link {link.name!r}", length, "m", positive=True)
    children = [j for j in urdf.robot.joints if j.parent == link.name]
    offsets = [j.origin[:3, 3] for j in children if j.origin is not None]
    old = max((float(np.linalg.norm(t)) for t in offsets), default=0.0)
    if old == 0.0:
        raise InvalidParameter(
            f"link {link.name!r} has no child joint away from its origin; it has no length to scale"
        )
    u = max(offsets, key=np.linalg.norm) / old
    s = length / old
    for joint in children:
        _scale_along(joint.origin, u, s)
    if link.inertial is not None:
        _scale_along(link.inertial.origin, u, s)
    for shape in [*link.visuals, *link.collisions]:
        _scale_along(shape.origin, u, s)
        cyl = shape.geometry.cylinder if shape.geometry is not None else None
        rot = np.eye(3) if shape.origin is None else shape.origin[:3, :3]
        if cyl is not None and abs(abs(rot[:, 2] @ u) - 1.0) < 1e-9:
            cyl.length = float(cyl.length) * s


def edit_urdf(
    urdf_text: str,
    *,
    masses: Mapping[str, float] | None = None,
    inertias: Mapping[str, float | ArrayLike] | None = None,
    arm_lengths: Mapping[str, float] | None = None,
    efforts: Mapping[str, float] | None = None,
) -> str:
    """Return URDF text with link and joint parameters replaced.

    Args:
        urdf_text: The URDF to edit (left unchanged).
        masses: New mass [kg] by link name (an ``<inertial>`` is added if missing).
        inertias: New rotational inertia by link name: a scalar ``J`` [kg m^2]
            sets ``ixx = iyy = izz = J`` (so ``J`` about the plane normal, whatever
            the axis), or a symmetric 3x3 matrix in the inertial frame.
        arm_lengths: New length [m] by link name: the distance from the link
            origin to its farthest child joint. The child joint origins, the COM
            and the visual/collision origins are scaled along the arm, and so is
            the length of cylinders aligned with it.
        efforts: New ``<limit effort>`` [N m] by joint name (0 makes it passive).

    Returns:
        The edited URDF text (comments and unknown tags dropped, see module doc).

    Raises:
        LinkNotFound: Unknown link name.
        JointNotFound: Unknown (or fixed) joint name in ``efforts``.
        InvalidParameter: Negative mass or effort, non-positive length or inertia.
    """
    import yourdfpy  # loaded by _load; see its docstring

    urdf = _load(urdf_text)
    links = {lk.name: lk for lk in urdf.robot.links}
    joints = {j.name: j for j in urdf.robot.joints}
    for table in (masses, inertias, arm_lengths):
        for name in table or {}:
            if name not in links:
                raise LinkNotFound(name, links)
    for name in efforts or {}:
        if name not in joints or joints[name].limit is None:
            raise JointNotFound(name, [n for n, j in joints.items() if j.limit is not None])
    for name, mass in (masses or {}).items():
        mass = _number(f"mass of link {name!r}", mass, "kg", positive=False)
        if links[name].inertial is None:
            links[name].inertial = yourdfpy.Inertial(
                origin=np.eye(4), mass=0.0, inertia=np.zeros((3, 3))
            )
        links[name].inertial.mass = mass
    for name, value in (inertias or {}).items():
        matrix = _inertia_matrix(name, value)
        if links[name].inertial is None:
            links[name].inertial = yourdfpy.Inertial(origin=np.eye(4), mass=0.0, inertia=matrix)
        links[name].inertial.inertia = matrix
    for name, length in (arm_lengths or {}).items():
        _set_length(urdf, links[name], length)
    for name, effort in (efforts or {}).items():
        joints[name].limit.effort = _number(f"effort of joint {name!r}", effort, "N m",
                                            positive=False)
    return urdf.write_xml_string().decode("utf-8")


def edit_robot(
    robot: Robot | str | os.PathLike[str],
    *,
    masses: Mapping[str, float] | None = None,
    inertias: Mapping[str, float | ArrayLike] | None = None,
    arm_lengths: Mapping[str, float] | None = None,
    efforts: Mapping[str, float] | None = None,
    **load_kwargs: Any,
) -> Robot:
    """Return a new robot with edited parameters (see :func:`edit_urdf`).

    Args:
        robot: A :class:`Robot` (its URDF text and load options are reused), a
            URDF path or URDF text. Nothing is written to disk.
        masses: See :func:`edit_urdf`.
        inertias: See :func:`edit_urdf`.
        arm_lengths: See :func:`edit_urdf`.
        efforts: See :func:`edit_urdf`.
        **load_kwargs: Passed to :func:`load_robot`, over the robot's own options.

    Returns:
        The edited, validated robot.
    """
    if isinstance(robot, Robot):
        text, options = robot.urdf, {**robot.load_options, **load_kwargs}
    else:
        text, options = read_source(robot), load_kwargs
    edited = edit_urdf(
        text, masses=masses, inertias=inertias, arm_lengths=arm_lengths, efforts=efforts
    )
    return load_robot(edited, **options)


def without_grip(urdf_text: str, grip_joint: str) -> str:
    """Remove the bar side so the grip joint's child link becomes the URDF root.

    The grip joint, the root link and every link or joint not carried by the grip
    joint are removed; the rest of the text is kept as is. Used for the model
    with a free planar root (flight phases, or a robot holding no bar).

    Raises:
        JointNotFound: ``grip_joint`` is not a joint of the URDF.
        MalformedURDF: The URDF is malformed.
    """
    tree = parse_urdf(urdf_text)
    if grip_joint not in tree.joints:
        raise JointNotFound(grip_joint, tree.joints)
    keep = set(tree.subtree_links(tree.joints[grip_joint].child))
    root = ET.fromstring(urdf_text)
    for elem in list(root):
        if elem.tag == "link" and elem.get("name") not in keep:
            root.remove(elem)
        elif elem.tag == "joint":
            child = elem.find("child")
            if child is None or child.get("link") not in keep or elem.get("name") == grip_joint:
                root.remove(elem)
    return ET.tostring(root, encoding="unicode")
