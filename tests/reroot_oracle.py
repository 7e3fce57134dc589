"""The former yourdfpy implementation of re-rooting, kept as a test oracle.

``monkeybar_pin.robot.rerooting._reroot_text`` now edits the URDF XML directly; the
tests check that it gives the same robot as this version.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.robot.editing import _load
from monkeybar_pin.robot.urdf import parse_urdf

_TOL = 1e-9


def reroot_text_yourdfpy(text: str, grip_joint: str, grip_frame: str,
                         free_hand: str) -> tuple[str, str]:
    """URDF text rooted at ``free_hand``, and the name of the new free-hand frame."""
    import yourdfpy  # heavy optional dependency, loaded on first use (see editing._load)

    tree = parse_urdf(text)
    urdf = _load(text)
    old_joints = {j.name: j for j in urdf.robot.joints}
    old_links = {lk.name: lk for lk in urdf.robot.links}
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

    def joint(old: str, parent: str, child: str, axis_world: NDArray[np.float64]) -> Any:
        new = copy.deepcopy(old_joints[old])
        new.parent, new.child = parent, child
        new.origin = np.linalg.inv(zero[parent]) @ zero[child]
        if new.type != "fixed":
            new.axis = zero[child][:3, :3].T @ flip[:3, :3] @ axis_world
        return new

    reversed_names = {j.name for j in path}
    joints = [joint(grip_joint, tree.root, free_hand, normal)]
    for j in path:
        new = joint(j.name, j.child, j.parent, world_axis(j.name))
        if new.limit is not None and new.limit.lower is not None and new.limit.upper is not None:
            new.limit.lower, new.limit.upper = -new.limit.upper, -new.limit.lower
        joints.append(new)
    for j in tree.joints.values():
        if j.name not in reversed_names and j.name != grip_joint and j.child in keep:
            joints.append(joint(j.name, j.parent, j.child, world_axis(j.name)))
    links = [old_links[tree.root]]
    for name in keep:
        lk = copy.deepcopy(old_links[name])
        inv = np.linalg.inv(corr[name])
        for part in [lk.inertial, *lk.visuals, *lk.collisions]:
            if part is not None:
                part.origin = inv @ (np.eye(4) if part.origin is None else part.origin)
        links.append(lk)
    new_free = grip_frame
    if not np.allclose(corr[grip_frame], np.eye(4), atol=_TOL):  # old grip point left its link
        new_free = f"{grip_frame}_grip_point"
        links.append(yourdfpy.Link(name=new_free))
        marker = yourdfpy.Joint(name=f"{new_free}_fixed", type="fixed", parent=grip_frame,
                                child=new_free, origin=np.linalg.inv(corr[grip_frame]))
        joints.append(marker)
    robot = yourdfpy.Robot(name=urdf.robot.name, links=links, joints=joints,
                           materials=urdf.robot.materials)
    out = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False,
                        filename_handler=yourdfpy.filename_handler_null)  # meshes verbatim
    return out.write_xml_string().decode("utf-8"), new_free


