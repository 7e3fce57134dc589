"""The tree check of a URDF's joints: one parent per link and no loop, checked in linear time.

A loop of joints (a child that is also an ancestor) would make every walk up or
down the tree run forever, so :func:`check_tree` runs before any such walk.
"""

from __future__ import annotations

from collections.abc import Sequence

from monkeybar_pin.errors import MalformedURDF


def check_tree(names: Sequence[str], joints: Sequence[tuple[str, str, str]]) -> None:
    """Check that the joints form a tree: one parent per link, no loop.

    Args:
        names: Link names.
        joints: ``(name, parent link, child link)`` of each joint.

    Raises:
        MalformedURDF: A link that is the child of two joints, a joint that is its own
            parent, or a loop of joints (a child that is also an ancestor).
    """
    parent_of: dict[str, tuple[str, str, str]] = {}
    for j in joints:
        name, parent, child = j
        if parent == child:
            raise MalformedURDF(f"joint {name!r} has link {child!r} as both parent and "
                                "child; a URDF is a tree")
        if child in parent_of:
            raise MalformedURDF(
                f"link {child!r} is the child of two joints ({parent_of[child][0]!r} "
                f"and {name!r}); a URDF is a tree, each link has one parent joint")
        parent_of[child] = j
    done: set[str] = set()
    for start in names:  # walk up from every link: the walk must end at a root
        path: list[str] = []
        seen: set[str] = set()
        link = start
        while link in parent_of and link not in done:
            if link in seen:
                loop = path[path.index(link):] + [link]
                raise MalformedURDF(
                    "the joints form a loop (a child that is also an ancestor): "
                    + " -> ".join(repr(n) for n in reversed(loop))
                    + "; a URDF is a tree: remove one joint of the loop")
            path.append(link)
            seen.add(link)
            link = parent_of[link][1]
        done.update(path)
