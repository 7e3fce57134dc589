"""Structural checks of a URDF tree: grip and actuated joints, plane, masses, hands."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pinocchio
from numpy.typing import NDArray

from monkeybar_pin.errors import (
    InertiaError,
    InvalidParameter,
    JointNotFound,
    ModelStructureError,
)
from monkeybar_pin.robot.urdf import UrdfTree

_SUPPORTED = ("revolute", "fixed")
_AXIS_TOL = 1e-9
_HAND_WORDS = ("hand", "hook", "grip")
_TYPE_HINTS = {
    "prismatic": "a brachiator's joints rotate: make it fixed, or model the slide as a "
                 "revolute joint",
    "floating": "the bar holds the robot: remove the floating joint and root the URDF at "
                "the bar (or at a 'world' link welded to it)",
    "planar": "the bar holds the robot: remove the planar joint and root the URDF at the bar",
    "continuous": "load the URDF through load_robot, which reads continuous joints as "
                  "unbounded revolute joints",
}


def _check_types(tree: UrdfTree) -> None:
    for j in tree.joints.values():
        if j.type not in _SUPPORTED:
            hint = _TYPE_HINTS.get(j.type, "use revolute, continuous or fixed")
            raise ModelStructureError(
                f"joint {j.name!r} has type {j.type!r}; only revolute (or continuous) and "
                f"fixed joints are supported: {hint}"
            )


def fixed_to_root(tree: UrdfTree, link: str) -> bool:
    """Whether ``link`` is the root link or welded to it through fixed joints only."""
    by_child = {j.child: j for j in tree.joints.values()}
    while link != tree.root:
        joint = by_child[link]
        if joint.type != "fixed":
            return False
        link = joint.parent
    return True


def identify_joints(
    tree: UrdfTree, grip_joint: str | None, actuated: Sequence[str] | None
) -> tuple[str, tuple[str, ...]]:
    """Find the passive grip joint and the actuated joints.

    Without overrides a revolute joint is actuated if its ``<limit effort>`` is > 0
    and passive if it is 0. ``grip_joint`` makes a joint passive whatever its effort
    (a hook joint whose URDF gives it the motor's effort). The grip joint hangs from
    the root link, or from a link welded to it by fixed joints (a ``world`` root,
    then the ladder's frame).

    Returns:
        ``(grip_joint, actuated_joints)``, actuated in file order.

    Raises:
        ModelStructureError: Unsupported joint type, no actuated joint, no passive
            joint or more than one, a grip joint not welded to the root link, or an
            actuated joint not carried by the grip joint.
        JointNotFound: An override names an unknown joint.
    """
    _check_types(tree)
    names = tuple(tree.joints)
    revolute = [j.name for j in tree.joints.values() if j.type == "revolute"]
    for name in [*(actuated or ()), *([grip_joint] if grip_joint else [])]:
        if name not in names:
            raise JointNotFound(name, names)
        if name not in revolute:
            raise ModelStructureError(f"joint {name!r} is fixed; it cannot grip or be actuated")
    if actuated is not None and grip_joint in actuated:
        raise ModelStructureError(f"joint {grip_joint!r} is named both as grip_joint (passive) "
                                  "and in actuated")
    if grip_joint is not None and not fixed_to_root(tree, tree.joints[grip_joint].parent):
        raise ModelStructureError(
            f"grip_joint {grip_joint!r} must hang from the root link {tree.root!r} (the bar) "
            f"or a link welded to it, not from the moving link "
            f"{tree.joints[grip_joint].parent!r}; name the joint between the bar and the "
            "first arm")
    if actuated is None:
        act = [n for n in revolute if (tree.joints[n].effort or 0.0) > 0.0 and n != grip_joint]
    else:
        act = list(actuated)
    if not act:
        raise ModelStructureError(
            "no actuated joint: give the shoulder joint <limit effort> > 0 (its torque "
            "limit [N m]), or pass actuated=(...)"
        )
    passive = [n for n in revolute if n not in act]
    on_bar = [n for n in act if fixed_to_root(tree, tree.joints[n].parent)]
    if actuated is not None and on_bar:
        raise ModelStructureError(
            f"actuated names {on_bar[0]!r}, the joint on the bar: the grip joint is passive "
            "(the hand hangs freely on the bar); actuate the joints between the links")
    if not passive:
        raise ModelStructureError(
            'no passive grip joint: the joint on the bar must have <limit effort="0">, '
            "or name it with grip_joint=... (passive whatever its effort)"
        )
    if len(passive) > 1:
        raise ModelStructureError(
            f"more than one passive joint {passive}: only the grip joint may have "
            "effort 0; give the others an effort > 0 or pass actuated=(...)"
        )
    grip = passive[0]
    if grip_joint is not None and grip_joint != grip:
        raise ModelStructureError(
            f"grip joint {grip_joint!r} is actuated; the passive joint is {grip!r}"
        )
    if not fixed_to_root(tree, tree.joints[grip].parent):
        raise ModelStructureError(
            f"passive joint {grip!r} must hang from the root link {tree.root!r} (the bar) "
            f"or a link welded to it by fixed joints, not from the moving link "
            f"{tree.joints[grip].parent!r}; pass grip_joint=... to name the hook joint"
        )
    carried = set(tree.subtree_links(tree.joints[grip].child))
    for name in act:
        if tree.joints[name].parent not in carried:
            raise ModelStructureError(
                f"actuated joint {name!r} is not carried by the grip joint {grip!r}"
            )
    return grip, tuple(act)


def plane_of_motion(tree: UrdfTree, grip: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """World normal of the plane of motion and world position of the grip joint.

    Raises:
        ModelStructureError: Joint axes not all parallel (either sign), or a
            grip axis that is not horizontal (the plane must contain the vertical).
    """
    poses = tree.link_poses()

    def world_axis(name: str) -> NDArray[np.float64]:
        j = tree.joints[name]
        return (poses[j.parent] @ j.origin)[:3, :3] @ j.axis

    normal = world_axis(grip)
    if abs(normal[2]) > _AXIS_TOL:
        raise ModelStructureError(
            f"grip joint {grip!r} axis {np.round(normal, 6).tolist()} (world) is not "
            "horizontal: the plane of motion must contain the vertical (gravity)"
        )
    for j in tree.joints.values():
        axis = world_axis(j.name)
        if j.type == "revolute" and np.linalg.norm(np.cross(axis, normal)) > _AXIS_TOL:
            raise ModelStructureError(
                f"joint {j.name!r} axis {np.round(axis, 6).tolist()} is not parallel to the "
                f"grip axis {np.round(normal, 6).tolist()} (world): the motion is not planar"
            )
    grip_j = tree.joints[grip]
    return normal, (poses[grip_j.parent] @ grip_j.origin)[:3, 3]


def torque_limits_of(
    tree: UrdfTree,
    actuated: Sequence[str],
    overrides: Mapping[str, float] | Sequence[float] | None,
) -> NDArray[np.float64]:
    """Torque limit [N m] per actuated joint: override, else URDF effort, else ``inf``.

    Raises:
        InvalidParameter: Wrong number of limits, or a non-positive limit.
        JointNotFound: An override keyed by a joint that is not actuated.
    """
    limits = {n: (tree.joints[n].effort or np.inf) for n in actuated}
    if isinstance(overrides, Mapping):
        for name, value in overrides.items():
            if name not in limits:
                raise JointNotFound(name, actuated)
            limits[name] = float(value)
    elif overrides is not None:
        values = [float(v) for v in overrides]
        if len(values) != len(actuated):
            raise InvalidParameter(
                f"torque_limits has {len(values)} values for {len(actuated)} actuated "
                f"joints {list(actuated)}"
            )
        limits = dict(zip(actuated, values, strict=True))
    out = np.array([limits[n] for n in actuated], dtype=float)
    if np.any(out <= 0.0):
        raise InvalidParameter(f"torque limits must be > 0 N m, got {out.tolist()}")
    return out


def check_moving_mass(tree: UrdfTree, grip: str, model: pinocchio.Model) -> None:
    """Check that every moving body, and the robot as a whole, has something to move.

    Raises:
        InertiaError: No mass on any moving link, a moving body with neither mass
            nor inertia, or a singular mass matrix at dead hang.
    """
    moving = tree.subtree_links(tree.joints[grip].child)
    if not any(tree.links[n].mass > 0.0 for n in moving):
        raise InertiaError(
            f"the moving links {moving} carry no mass at all; give the hands or the "
            "shoulder a positive mass"
        )
    for j in tree.joints.values():
        if j.type == "fixed":
            continue
        body = tree.subtree_links(j.child, cross_moving=False)
        if all(tree.links[n].mass == 0.0 and not np.any(tree.links[n].inertia) for n in body):
            raise InertiaError(
                f"the body moved by joint {j.name!r} (links {body}) has no mass and no "
                "inertia; give one of its links a mass or an inertia"
            )
    mass_matrix = pinocchio.crba(model, model.createData(), pinocchio.neutral(model))
    if np.linalg.eigvalsh(0.5 * (mass_matrix + mass_matrix.T))[0] <= 1e-12:
        raise InertiaError(
            "the mass matrix at dead hang is singular: some joint moves no mass or "
            "inertia about its axis"
        )


def default_grip_frame(tree: UrdfTree, grip: str) -> str:
    """The grip joint's child link, or a fixed ``*hand*`` (``*hook*``, ``*grip*``) child on it.

    The child must sit on the grip axis.
    """
    child = tree.joints[grip].child
    for j in tree.child_joints(child):
        at_joint = np.linalg.norm(j.origin[:3, 3]) < 1e-9
        named = any(word in j.child.lower() for word in _HAND_WORDS)
        if j.type == "fixed" and at_joint and named:
            return j.child
    return child


def default_free_hand(tree: UrdfTree, grip: str, plane: Any) -> str:
    """The leaf link farthest (in the plane) from the grip joint at dead hang.

    Only leaves moved by every joint (:func:`end_links`) count, when there are any.
    Among them, leaves named ``*hand*``, ``*hook*`` or ``*grip*`` are preferred, so a sensor link
    sticking out further does not pass for the hand.

    Raises:
        ModelStructureError: Several leaves are equally far.
    """
    poses = tree.link_poses()
    leaves = [n for n in tree.subtree_links(tree.joints[grip].child) if not tree.child_joints(n)]
    ends = end_links(tree, grip)  # a leaf on the grip hand or the shoulder is no free hand
    leaves = [n for n in leaves if n in ends] or leaves
    named = [n for n in leaves if any(word in n.lower() for word in _HAND_WORDS)]
    leaves = named or leaves
    dist = {n: float(np.linalg.norm(plane.to_plane(poses[n][:3, 3]))) for n in leaves}
    best = max(dist.values())
    farthest = [n for n in leaves if dist[n] > best - 1e-9]
    if len(farthest) != 1:
        raise ModelStructureError(
            f"cannot tell the free hand: leaf links {farthest} are equally far from the "
            "grip; pass free_hand_frame=..."
        )
    return farthest[0]


def _moving_path(tree: UrdfTree, link: str) -> set[str]:
    by_child = {j.child: j for j in tree.joints.values()}
    out = set()
    while link in by_child:
        joint = by_child[link]
        if joint.type != "fixed":
            out.add(joint.name)
        link = joint.parent
    return out


def end_links(tree: UrdfTree, grip: str) -> list[str]:
    """Links moved by every moving joint (the far end of a serial chain), in file order."""
    moving = {j.name for j in tree.joints.values() if j.type != "fixed"}
    return [n for n in tree.subtree_links(tree.joints[grip].child)
            if _moving_path(tree, n) >= moving]


def _moved_by(path: set[str]) -> str:
    return f"moved only by {sorted(path)}" if path else "moved by no joint (welded to the bar)"


def check_hands(tree: UrdfTree, grip: str, grip_frame: str, free_hand_frame: str,
                shoulder_frame: str | None = None) -> None:
    """Check the role frames: grip on the grip axis, free hand at the chain's end.

    Raises:
        ModelStructureError: A grip frame not moved by the grip joint alone or off its
            axis (it would halve the reach); a free-hand frame that is not moved by
            every joint of a serial robot (the grip hand, the shoulder...); a given
            shoulder frame that nothing moves, or that is one of the hands.
    """
    poses = tree.link_poses()
    joint = tree.joints[grip]
    frame = poses[joint.parent] @ joint.origin
    axis = frame[:3, :3] @ joint.axis
    path = _moving_path(tree, grip_frame)
    offset = poses[grip_frame][:3, 3] - frame[:3, 3]
    off_axis = float(np.linalg.norm(offset - (offset @ axis) * axis))
    if path != {grip} or off_axis > 1e-6:
        where = (f"is {_moved_by(path)}" if path != {grip}
                 else f"is {off_axis:.4g} m from its axis")
        raise ModelStructureError(
            f"grip_frame {grip_frame!r} {where}: the hand on the bar must sit on the axis "
            f"of the grip joint {grip!r}, on the link it moves ({joint.child!r} or a link "
            "welded to it at the joint)")
    ends = end_links(tree, grip)
    if ends and free_hand_frame not in ends:
        moved = _moved_by(_moving_path(tree, free_hand_frame))
        raise ModelStructureError(
            f"free_hand_frame {free_hand_frame!r} is {moved}: "
            f"the swinging hand must be moved by every joint; links at the end of the chain: "
            f"{', '.join(ends)}")
    if shoulder_frame in tree.links and (not _moving_path(tree, shoulder_frame)
                                       or shoulder_frame in (grip_frame, free_hand_frame)):
        what = ("is one of the hands" if shoulder_frame in (grip_frame, free_hand_frame)
                else "is moved by no joint (welded to the bar)")
        raise ModelStructureError(
            f"shoulder_frame {shoulder_frame!r} {what}: name a link of the robot between "
            "its hands (the shoulder, or the tail)")


def chain_to(tree: UrdfTree, grip: str, tip: str) -> tuple[str, ...]:
    """Moving joints from the grip joint to the link ``tip``, grip first.

    Raises:
        ModelStructureError: ``tip`` is not carried by the grip joint.
    """
    by_child = {j.child: j for j in tree.joints.values()}
    path, link = [], tip
    while link != tree.joints[grip].child:
        if link not in by_child or link == tree.root:
            raise ModelStructureError(f"frame {tip!r} is not moved by the grip joint {grip!r}")
        joint = by_child[link]
        if joint.type != "fixed":
            path.append(joint.name)
        link = joint.parent
    return (grip, *reversed(path))


def check_serial(tree: UrdfTree, grip: str, chain: Sequence[str]) -> None:
    """Check that every moving joint lies on the chain from the grip to the free hand.

    Raises:
        ModelStructureError: A moving joint off that chain (a branching tree).
    """
    moving = [j.name for j in tree.joints.values() if j.type != "fixed"]
    off = [n for n in moving if n not in chain]
    if off:
        raise ModelStructureError(
            f"joints {off} are off the chain {list(chain)} from the grip joint {grip!r} "
            "to the free hand: branching trees are not supported; make them fixed, or "
            "remove the branch")
