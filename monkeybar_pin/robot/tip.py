"""The free hand of a chain whose last link has no tip link: a point on that link.

CAD exports often end the chain at the last joint (example-robot-data's
``double_pendulum.urdf``): the last link's frame sits on its joint axis, and no link
frame marks the hand. :func:`with_hand_tip` then adds a massless fixed link
``<link>_tip`` at the far end of the last link, on its *link axis*: the in-plane
line from the joint through the link's centre of mass. Along that axis the hand is

1. at the farthest point of the link's collision geometry (its visual geometry if
   it has none): boxes, cylinders and spheres exactly, meshes by their vertices
   (read with trimesh; file names resolved by :func:`resolve_mesh`, the rule the
   viewer's meshes follow too);
2. else (no geometry, or no mesh file found) at twice the distance of the centre of
   mass: the end of a uniform rod.

A link whose centre of mass lies on its joint axis gives no direction; it is left
as it is (a traverse then refuses the robot, naming the fix). One warning (from
:func:`~monkeybar_pin.robot.model.load_robot`) says which rule placed the hand, and where.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.robot.identify import chain_to, default_free_hand
from monkeybar_pin.robot.urdf import UrdfTree, parse_urdf, rpy_matrix

_TOL = 1e-9


def _floats(text: str | None, default: tuple[float, ...]) -> NDArray[np.float64]:
    return np.array([float(v) for v in text.split()] if text else default, dtype=float)


def resolve_mesh(filename: str, base_dir: Path) -> Path | None:
    """The mesh file a URDF ``<mesh filename>`` names, if it exists.

    Tried in order: the path itself if absolute (``file://`` stripped); then, for
    ``base_dir`` and each of its parents ``D``, ``D / rest`` and ``D / package /
    rest`` for ``package://package/rest`` (a package found above the URDF, as
    example-robot-data installs them), or ``D / path`` for a relative path.

    Args:
        filename: The ``filename`` attribute.
        base_dir: Directory of the URDF file (the current directory for URDF text).

    Returns:
        The absolute path of the first existing candidate, or None.
    """
    name = filename.strip()
    for prefix in ("file://", "model://"):
        if name.startswith(prefix):
            name = name[len(prefix):]
    if name.startswith("package://"):
        package, _, rest = name[len("package://"):].partition("/")
        tails = [Path(rest), Path(package) / rest] if rest else []
    else:
        path = Path(name)
        if path.is_absolute():
            return path if path.is_file() else None
        tails = [path]
    base = base_dir.resolve()
    for folder in (base, *base.parents):
        for tail in tails:
            candidate = folder / tail
            if candidate.is_file():
                return candidate
    return None


def with_resolved_meshes(text: str, base_dir: Path) -> str:
    """``text`` with every ``<mesh filename>`` that :func:`resolve_mesh` finds made absolute.

    Unresolved names are kept as written (the viewer draws them as simple shapes).
    The text is returned unchanged if it has no mesh to rewrite.
    """
    if "<mesh" not in text:
        return text
    root = ET.fromstring(text)
    changed = False
    for mesh in root.iter("mesh"):
        found = resolve_mesh(mesh.get("filename", ""), base_dir)
        if found is not None and mesh.get("filename") != str(found):
            mesh.set("filename", str(found))
            changed = True
    return ET.tostring(root, encoding="unicode") if changed else text


def source_dir(source: str | os.PathLike[str]) -> Path:
    """Directory meshes of ``source`` are found from: the file's, or the current one for text."""
    from_file = not (isinstance(source, str) and source.lstrip().startswith("<"))
    return Path(source).resolve().parent if from_file else Path.cwd()


def _mesh_vertices(elem: ET.Element, base_dir: Path) -> NDArray[np.float64] | None:
    """Vertices [m] of a ``<mesh>`` in its geometry frame (scaled), or None if unreadable."""
    path = resolve_mesh(elem.get("filename", ""), base_dir)
    if path is None:
        return None
    import trimesh  # a heavy dependency: only a tip-less last link with a mesh needs it

    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception:  # trimesh's loaders raise many types; the rod rule takes over
        return None
    vertices = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=float)
    return vertices * _floats(elem.get("scale"), (1.0, 1.0, 1.0)) if len(vertices) else None


def _support(geometry: ET.Element, u: NDArray[np.float64], base_dir: Path) -> float | None:
    """Largest ``p . u`` [m] over the points ``p`` of one shape, in its own frame."""
    shape = next(iter(geometry), None)
    if shape is None:
        return None
    if shape.tag == "box":
        return float(np.abs(u) @ _floats(shape.get("size"), (0.0, 0.0, 0.0))) / 2
    if shape.tag == "sphere":
        return float(shape.get("radius", "0"))
    if shape.tag == "cylinder":  # axis along z
        radius, length = float(shape.get("radius", "0")), float(shape.get("length", "0"))
        return length / 2 * abs(u[2]) + radius * float(np.hypot(u[0], u[1]))
    if shape.tag == "mesh":
        vertices = _mesh_vertices(shape, base_dir)
        return None if vertices is None else float(np.max(vertices @ u))
    return None


def geometry_reach(link: ET.Element, u: NDArray[np.float64],
                   base_dir: Path) -> tuple[float, str] | None:
    """Farthest extent [m] of a link's collision (else visual) geometry along ``u``.

    Args:
        link: The ``<link>`` element.
        u: Unit direction in the link frame.
        base_dir: Directory of the URDF file, for relative and ``package://`` meshes.

    Returns:
        ``(max p . u, tag)`` over the geometry's points ``p`` (link frame), with the
        tag used ("collision" or "visual"), or None if the link has no geometry
        that can be read.
    """
    for tag in ("collision", "visual"):
        reaches = []
        for part in link.findall(tag):
            geometry = part.find("geometry")
            origin = part.find("origin")
            if geometry is None:
                continue
            rotation = rpy_matrix(_floats(None if origin is None else origin.get("rpy"),
                                          (0.0, 0.0, 0.0)))
            offset = _floats(None if origin is None else origin.get("xyz"), (0.0, 0.0, 0.0))
            reach = _support(geometry, rotation.T @ u, base_dir)
            if reach is not None:
                reaches.append(float(offset @ u) + reach)
        if reaches:
            return max(reaches), tag
    return None


def _unique(name: str, taken: set[str]) -> str:
    while name in taken:
        name += "_"
    return name


def with_hand_tip(text: str, tree: UrdfTree, grip: str, plane: Any,
                  source: str | os.PathLike[str]) -> tuple[str, UrdfTree, str | None]:
    """The URDF text and tree with a tip link on a tip-less last link, and the warning.

    Args:
        text: Normalised URDF text.
        tree: Its parsed tree.
        grip: The grip joint.
        plane: The plane of motion.
        source: What :func:`~monkeybar_pin.robot.model.load_robot` was given: a path
            (meshes are found next to it) or the URDF text (next to the current
            directory).

    Returns:
        ``(text, tree, note)``: as given and ``None`` if :func:`add_hand_tip` adds
        nothing, else the new text and tree and the warning to give.
    """
    tipped, note = add_hand_tip(text, tree, grip, plane, source_dir(source))
    return (text, tree, None) if note is None else (tipped, parse_urdf(tipped), note)


def add_hand_tip(text: str, tree: UrdfTree, grip: str, plane: Any,
                 base_dir: Path) -> tuple[str, str | None]:
    """``text`` with a fixed tip link at the free hand, if the chain's last link has none.

    Args:
        text: Normalised URDF text of ``tree``.
        tree: Its parsed tree.
        grip: The grip joint.
        plane: The plane of motion (:class:`~monkeybar_pin.robot.model.Plane`).
        base_dir: Directory of the URDF file (mesh paths are relative to it).

    Returns:
        ``(text, None)`` if the default free hand lies off the last joint's axis (or
        its link's centre of mass lies on that axis); else the text with a link
        ``<link>_tip`` (no mass) fixed to the last link at the point the module's
        rule gives, and the warning to give, naming the rule and the distance [m].
    """
    hand = default_free_hand(tree, grip, plane)
    chain = chain_to(tree, grip, hand)
    joint = tree.joints[chain[-1]]
    if len(chain) < 2 or joint.child != hand:
        return text, None
    com = tree.links[hand].com
    along = com - (com @ joint.axis) * joint.axis  # the link axis, normal to the joint axis
    if np.linalg.norm(along) < _TOL:
        return text, None
    u = along / np.linalg.norm(along)
    root = ET.fromstring(text)
    link = next(e for e in root.findall("link") if e.get("name") == hand)
    found = geometry_reach(link, u, base_dir)
    if found is not None and found[0] > _TOL:
        reach, rule = found[0], f"the far end of its {found[1]} geometry"
    else:
        reach = 2.0 * float(np.linalg.norm(along))
        rule = ("twice its centre of mass distance, a uniform rod's end (it has no geometry "
                "that could be read)")
    taken = set(tree.links) | set(tree.joints)
    tip = _unique(f"{hand}_tip", taken)
    xyz = " ".join(repr(float(c)) for c in reach * u)
    root.append(ET.Element("link", {"name": tip}))
    fixed = ET.SubElement(root, "joint", {"name": _unique(f"{tip}_fixed", taken), "type": "fixed"})
    ET.SubElement(fixed, "origin", {"xyz": xyz, "rpy": "0 0 0"})
    ET.SubElement(fixed, "parent", {"link": hand})
    ET.SubElement(fixed, "child", {"link": tip})
    note = (f"robot {tree.name!r}: link {hand!r} has no tip link past joint {joint.name!r}; "
            f"its free hand {tip!r} is put {reach:.4f} m from the joint along the line "
            f"through the link's centre of mass, at {rule}. Add a fixed tip link to the "
            "URDF, or pass free_hand_frame=..., to place the hand yourself.")
    return ET.tostring(root, encoding="unicode"), note
