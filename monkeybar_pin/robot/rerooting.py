"""The robot rooted at its other hand, and the coordinate map between the two rootings.

At a catch the free hand grips the next bar and the other hand lets go. The next
phase uses the model rooted at the new grip hand: :func:`reroot` derives it from the
same URDF by reversing the kinematic chain (editing the XML itself, with no URDF or
mesh library), so there is one robot description and nothing is derived by hand.
:class:`RootSwap` is the affine map ``q_B = E q_A + e0``, ``v_B = E v_A`` between the
coordinates of the two rootings, identified numerically from the two Pinocchio models.
See ``docs/conventions.md``.
"""

from __future__ import annotations

import copy
import functools
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
import pinocchio
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin.errors import InvalidParameter, ModelStructureError
from monkeybar_pin.robot.dynamics import dynamics_of
from monkeybar_pin.robot.model import Robot, load_robot
from monkeybar_pin.robot.urdf import parse_urdf, rpy_matrix

_TOL = 1e-9
_CASADI = (ca.SX, ca.MX, ca.DM)


def _wrap(angle: ArrayLike) -> NDArray[np.float64]:
    """Angles [rad] wrapped to ``(-pi, pi]``."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi)


def _rpy(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """URDF roll-pitch-yaw [rad] of a rotation matrix, ``R = Rz(y) Ry(p) Rx(r)``."""
    cos_pitch = float(np.hypot(R[2, 1], R[2, 2]))
    pitch = float(np.arctan2(-R[2, 0], cos_pitch))  # exact near +-pi/2, unlike arcsin
    if cos_pitch > 1e-9:
        return np.array([np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])])
    return np.array([np.arctan2(-R[1, 2], R[1, 1]), pitch, 0.0])  # gimbal lock: yaw 0


def _numbers(values: ArrayLike) -> str:
    return " ".join(repr(float(v) + 0.0) for v in np.asarray(values, dtype=float))


def _set_origin(elem: ET.Element, pose: NDArray[np.float64]) -> None:
    """Give ``elem`` the ``<origin>`` of the 4x4 ``pose`` (first child, replacing any)."""
    for old in elem.findall("origin"):
        elem.remove(old)
    origin = ET.Element("origin", {"xyz": _numbers(pose[:3, 3]), "rpy": _numbers(_rpy(pose))})
    elem.insert(0, origin)


def _origin_of(elem: ET.Element) -> NDArray[np.float64]:
    """The 4x4 pose of ``elem``'s ``<origin>`` (identity without one)."""
    origin = elem.find("origin")
    pose = np.eye(4)
    if origin is not None:
        pose[:3, :3] = rpy_matrix(np.array([float(v) for v in
                                            (origin.get("rpy") or "0 0 0").split()]))
        pose[:3, 3] = [float(v) for v in (origin.get("xyz") or "0 0 0").split()]
    return pose


def _swapped_limits(joint: ET.Element) -> ET.Element:
    """``joint`` (reversed) with its position range mirrored: ``[-upper, -lower]``."""
    limit = joint.find("limit")
    if limit is not None and limit.get("lower") is not None and limit.get("upper") is not None:
        lower, upper = float(limit.get("lower", "0")), float(limit.get("upper", "0"))
        limit.set("lower", repr(-upper + 0.0))
        limit.set("upper", repr(-lower + 0.0))
    return joint


def _marker(name: str, parent: str, pose: NDArray[np.floating]) -> ET.Element:
    """A fixed joint placing the massless link ``name`` at ``pose`` in ``parent``."""
    marker = ET.Element("joint", {"name": f"{name}_fixed", "type": "fixed"})
    _set_origin(marker, np.asarray(pose, dtype=float))
    ET.SubElement(marker, "parent", {"link": parent})
    ET.SubElement(marker, "child", {"link": name})
    return marker


def _reroot_text(text: str, grip_joint: str, grip_frame: str, free_hand: str) -> tuple[str, str]:
    """URDF text rooted at ``free_hand``, and the name of the new free-hand frame.

    Edits the XML alone (ElementTree): every element of a kept link or joint is
    copied, with new origins, axes, parent and child links, and swapped limits for
    reversed joints. Materials are kept; transmissions and other robot-level tags,
    which name joints of the old rooting, are not.
    """
    tree = parse_urdf(text)
    source = ET.fromstring(text)
    old_joints = {e.get("name"): e for e in source.findall("joint")}
    old_links = {e.get("name"): e for e in source.findall("link")}
    poses = tree.link_poses()
    grip = tree.joints[grip_joint]

    def world_axis(name: str) -> NDArray[np.float64]:
        j = tree.joints[name]
        return (poses[j.parent] @ j.origin)[:3, :3] @ j.axis

    normal = world_axis(grip_joint)
    flip = np.eye(4)
    flip[:3, :3] = 2.0 * np.outer(normal, normal) - np.eye(3)  # half turn about the normal
    by_child = {j.child: j for j in tree.joints.values()}
    path, link = [], free_hand
    while link != grip.child:
        path.append(by_child[link])
        link = by_child[link].parent
    keep = tree.subtree_links(grip.child)
    # New link frame = old frame @ corr: the child of a reversed revolute joint sits on its axis.
    corr = {name: np.eye(4) for name in keep}
    for j in path:
        if j.type == "revolute":
            corr[j.parent] = j.origin
    shift = np.eye(4)
    shift[:3, 3] = -(flip @ poses[free_hand])[:3, 3]
    zero = {n: shift @ flip @ poses[n] @ corr[n] for n in keep}  # new dead hang, world
    zero[tree.root] = np.eye(4)

    def joint(old: str, parent: str, child: str, axis_world: NDArray[np.float64]) -> ET.Element:
        new = copy.deepcopy(old_joints[old])
        for tag, name in (("parent", parent), ("child", child)):
            found = new.find(tag)
            elem = found if found is not None else ET.SubElement(new, tag)
            elem.attrib = {"link": name}
        _set_origin(new, np.linalg.inv(zero[parent]) @ zero[child])
        if new.get("type") != "fixed":
            axis = new.find("axis")
            axis = axis if axis is not None else ET.SubElement(new, "axis")
            axis.attrib = {"xyz": _numbers(zero[child][:3, :3].T @ flip[:3, :3] @ axis_world)}
        return new

    reversed_names = {j.name for j in path}
    joints = [joint(grip_joint, tree.root, free_hand, normal)]
    for j in path:
        joints.append(_swapped_limits(joint(j.name, j.child, j.parent, world_axis(j.name))))
    for j in tree.joints.values():
        if j.name not in reversed_names and j.name != grip_joint and j.child in keep:
            joints.append(joint(j.name, j.parent, j.child, world_axis(j.name)))
    links = [copy.deepcopy(old_links.get(tree.root, ET.Element("link", {"name": tree.root})))]
    for name in keep:
        lk = copy.deepcopy(old_links[name])
        inv = np.linalg.inv(corr[name])
        for part in [*lk.findall("inertial"), *lk.findall("visual"), *lk.findall("collision")]:
            _set_origin(part, inv @ _origin_of(part))
        links.append(lk)
    new_free = grip_frame
    if not np.allclose(corr[grip_frame], np.eye(4), atol=_TOL):  # old grip point left its link
        new_free = f"{grip_frame}_grip_point"
        links.append(ET.Element("link", {"name": new_free}))
        joints.append(_marker(new_free, grip_frame, np.linalg.inv(corr[grip_frame])))
    robot = ET.Element("robot", {"name": source.get("name", "")})
    robot.extend(copy.deepcopy(m) for m in source.findall("material"))
    robot.extend(links)
    robot.extend(joints)
    return ET.tostring(robot, encoding="unicode"), new_free


@functools.lru_cache(maxsize=64)
def _reroot_cached(
    text: str, grip_joint: str, grip_frame: str, free_hand: str,
    limits: tuple[tuple[str, float], ...],
) -> Robot:
    new_text, new_free = _reroot_text(text, grip_joint, grip_frame, free_hand)
    return load_robot(new_text, grip_joint=grip_joint, grip_frame=free_hand,
                      free_hand_frame=new_free, actuated=tuple(n for n, _ in limits),
                      torque_limits=dict(limits))


def reroot(robot: Robot) -> Robot:
    """The same robot rooted at its other hand (the one that catches the next bar).

    The chain from the grip joint to ``robot.free_hand_frame`` is reversed: joint
    origins are inverted, the child of each reversed revolute joint gets a frame on
    that joint's axis (its inertial, visuals and collisions are re-expressed in it),
    and the URDF root link (the bar) and the grip joint move to the old free hand.
    Link and joint names are kept. Conventions are kept: dead hang is ``q = 0``, the
    same plane normal, and each joint axis keeps its world direction (so a reversed
    relative angle changes sign). The new grip frame is the old free hand and the new
    free hand is the old grip frame (or ``<grip_frame>_grip_point``, a massless marker
    at the old grip point, if the old grip frame is a link whose frame had to move).
    Actuated joints keep their torque limits. Cached by URDF text.

    Args:
        robot: The robot gripping with its ``grip_frame``.

    Returns:
        The robot gripping with ``robot.free_hand_frame``; the new bar link sits at
        the world origin.

    Raises:
        ModelStructureError: The rerooted URDF is not a valid brachiator.
    """
    limits = tuple(zip(robot.actuated_joints, map(float, robot.torque_limits), strict=True))
    return _reroot_cached(robot.urdf, robot.grip_joint, robot.grip_frame,
                          robot.free_hand_frame, limits)


def rooted_at(robot: Robot, grip_frame: str) -> Robot:
    """``robot`` or its re-rooted twin, whichever grips the bar with ``grip_frame``.

    Raises:
        InvalidParameter: Neither hand of ``robot`` is called ``grip_frame``.
    """
    if grip_frame == robot.grip_frame:
        return robot
    if grip_frame == robot.free_hand_frame:
        return reroot(robot)
    raise InvalidParameter(f"robot {robot.name!r} has no hand {grip_frame!r}; its hands are "
                           f"{robot.grip_frame!r} and {robot.free_hand_frame!r}")


def _chain_points(robot: Robot, q: ArrayLike) -> NDArray[np.float64]:
    """Plane points [m] relative to the grip: grip frame, each chain joint, free hand."""
    data = robot.data()
    pinocchio.framesForwardKinematics(robot.model, data, np.asarray(q, dtype=float))
    joints = [data.oMi[robot.model.getJointId(j)].translation for j in robot.chain_joints[1:]]
    hands = [data.oMf[robot.frame_id(f)].translation for f in (robot.grip_frame,
                                                              robot.free_hand_frame)]
    return np.array([robot.plane.to_plane(p) for p in [hands[0], *joints, hands[1]]])


def _chain_links(robot: Robot) -> list[str]:
    """Names of the links moved by each chain joint (the joint's child links), sorted."""
    tree = parse_urdf(robot.urdf)
    return sorted(tree.joints[j].child for j in robot.chain_joints)


def _link_angles(robot: Robot, q: ArrayLike, links: list[str]) -> NDArray[np.float64]:
    """World rotation angle [rad] of each link frame about the plane normal, at ``q``.

    Measured as the angle turning the plane's horizontal into the link frame's image of
    it, so a chain of any link lengths (zero included: a tail on the shoulder axis)
    has angles affine in ``q``.
    """
    data = robot.data()
    pinocchio.framesForwardKinematics(robot.model, data, np.asarray(q, dtype=float))
    n, h = robot.plane.normal, robot.plane.horizontal
    out = []
    for name in links:
        r = data.oMf[robot.frame_id(name)].rotation @ h
        out.append(np.arctan2(n @ np.cross(h, r), h @ r))
    return np.array(out)


def _affine_angles(robot: Robot, links: list[str]) -> NDArray[np.float64]:
    """``P`` with link angles ``= P q + const`` (mod 2 pi)."""
    if len(robot.chain_joints) != robot.nq:
        raise ModelStructureError(
            f"robot {robot.name!r} has joints off the grip-to-hand chain; a root swap "
            "needs a single serial chain"
        )
    c = _link_angles(robot, np.zeros(robot.nq), links)
    P = np.column_stack([_wrap(_link_angles(robot, 0.5 * e, links) - c) / 0.5
                         for e in np.eye(robot.nq)])
    return P


@dataclass(frozen=True)
class RootSwap:
    """Affine map from the coordinates of robot A to those of robot B at a catch.

    ``q_B = E q_A + e0`` and ``v_B = E v_A``, where B grips with A's free hand.
    Planar revolute chains have link orientations affine in ``q``, so the map is
    exact; :meth:`between` identifies it from the two Pinocchio models.

    Attributes:
        E: ``nq x nq`` integer-valued matrix.
        e0: Offset [rad], wrapped to ``(-pi, pi]``.
        source: Robot A (gripping before the catch).
        target: Robot B (gripping after the catch).
    """

    E: NDArray[np.float64]
    e0: NDArray[np.float64]
    source: Robot = field(repr=False)
    target: Robot = field(repr=False)

    @classmethod
    def between(cls, source: Robot, target: Robot, *, seed: int = 0) -> RootSwap:
        """Identify the swap from ``source`` to ``target`` (e.g. ``reroot(source)``).

        Each moving link's world angle about the plane normal is affine in ``q`` in
        both models, and a catch keeps every link where it is: in B's coordinates
        (rooted with its dead hang a half turn from A's) each angle is A's plus pi. The
        fit is checked at random configurations: all chain points (hands and joints)
        must coincide.

        Raises:
            ModelStructureError: The chains do not match or the map is not affine.
        """
        links = _chain_links(source)
        if not set(links) <= set(target.frame_names):
            raise ModelStructureError(
                f"robots {source.name!r} and {target.name!r} do not share one serial chain"
            )
        Pa, Pb = _affine_angles(source, links), _affine_angles(target, links)
        if Pa.shape != Pb.shape or abs(np.linalg.det(Pb)) < _TOL:
            raise ModelStructureError(
                f"robots {source.name!r} and {target.name!r} do not share one serial chain"
            )
        E = np.linalg.solve(Pb, Pa)
        if np.abs(E - np.round(E)).max() > 1e-7:
            raise ModelStructureError(f"root swap matrix is not integer-valued: {E}")
        # Same pose: each link of B is A's link turned by a fixed body rotation, and B's
        # dead hang is A's turned a half turn, so Pb q_B = Pa q_A + pi (mod 2 pi).
        e0 = _wrap(np.linalg.solve(Pb, np.full(source.nq, np.pi)))
        swap = cls(np.round(E) + 0.0, e0, source, target)
        rng = np.random.default_rng(seed)
        for q in rng.uniform(-np.pi, np.pi, (5, source.nq)):
            before = _chain_points(source, q)
            after = _chain_points(target, swap.apply(q, np.zeros(source.nv))[0])
            err = np.abs(after[::-1] + before[-1] - before).max()
            if err > 1e-8:
                raise ModelStructureError(
                    f"{target.name!r} is not {source.name!r} rooted at its free hand "
                    f"(hands and joints differ by {err:.3g} m after the swap); build the "
                    "target with monkeybar_pin.reroot"
                )
        return swap

    @classmethod
    def of(cls, source: Robot) -> RootSwap:
        """The swap from ``source`` to ``reroot(source)``."""
        return cls.between(source, reroot(source))

    def apply(self, q: Any, v: Any) -> tuple[Any, Any]:
        """Map a state of A to B: ``(E q + e0, E v)``.

        Args:
            q: Joint angles of A [rad] (numpy, or casadi SX/MX/DM).
            v: Joint velocities of A [rad/s] (same kind).

        Returns:
            ``(q_B, v_B)``, numpy arrays or casadi expressions like the inputs.
        """
        if isinstance(q, _CASADI) or isinstance(v, _CASADI):
            E = ca.DM(self.E)
            return ca.mtimes(E, q) + ca.DM(self.e0), ca.mtimes(E, v)
        return self.E @ np.asarray(q, dtype=float) + self.e0, self.E @ np.asarray(v, dtype=float)

    def world_offset(self, q: Any) -> Any:
        """Position of the new grip hand relative to the old grip point, in the plane.

        So bar ``k+1`` is at bar ``k`` plus this offset (plane coordinates).

        Args:
            q: Joint angles of A [rad] at the catch (numpy, or casadi).

        Returns:
            ``(x, z)`` offset [m]: numpy array, or a 2x1 casadi expression.
        """
        plane, hand = self.source.plane, self.source.free_hand_frame
        if isinstance(q, _CASADI):
            p: Any = dynamics_of(self.source).frame(hand).p(q) - ca.DM(plane.origin)
            return ca.vertcat(ca.dot(ca.DM(plane.horizontal), p), ca.dot(ca.DM(plane.vertical), p))
        return plane.to_plane(self.source.frame_positions(q)[hand])

    def inverse(self) -> RootSwap:
        """The swap from B back to A (``q_A = E^{-1} (q_B - e0)``)."""
        Ei = np.round(np.linalg.inv(self.E)) + 0.0
        return RootSwap(Ei, _wrap(-Ei @ self.e0), self.target, self.source)



def joint_names(robot: Robot) -> tuple[str, ...]:
    """Names of ``robot``'s moving joints in the order of its coordinates ``q``."""
    m = robot.model
    return tuple(m.names[j] for j in sorted(range(1, m.njoints), key=lambda j: m.joints[j].idx_q))


def to_source(source: Robot, rooted: Robot,
              ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(A, a0, T)`` mapping a state and torque of ``rooted`` to ``source``'s coordinates.

    ``q_src = A q + a0`` [rad], ``v_src = A v`` [rad/s] and ``u_src = T u`` [N m],
    where ``rooted`` is ``source`` or its :func:`reroot` (``T = S_src^T E^T S``, by
    virtual work, ``E`` the swap from source to rooted).
    """
    if rooted is source:
        return np.eye(source.nq), np.zeros(source.nq), np.eye(source.nu)
    forward = RootSwap.between(source, rooted)  # q_rooted = E q_src + e0
    back = forward.inverse()
    return back.E, back.e0, source.actuation.T @ forward.E.T @ rooted.actuation
