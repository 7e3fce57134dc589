"""Design parameters of a robot: named link parameters, read, applied and exported.

A design parameter is named ``<link>.<field>``, with field ``mass`` [kg],
``length`` [m] (distance from the link origin to its farthest child joint, as
:func:`~monkeybar_pin.robot.editing.edit_urdf` scales it) or ``inertia`` [kg m^2]
(``ixx = iyy = izz``; read back as the inertia about the plane normal). Values are
applied through ``edit_robot`` (yourdfpy), so a design is always a real URDF.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from monkeybar_pin.errors import InvalidParameter, LinkNotFound
from monkeybar_pin.robot.editing import edit_robot, edit_urdf
from monkeybar_pin.robot.identify import fixed_to_root
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.urdf import parse_urdf

FIELDS: dict[str, str] = {"mass": "masses", "length": "arm_lengths", "inertia": "inertias"}
"""Design fields and the :func:`~monkeybar_pin.robot.editing.edit_robot` table of each."""

UNITS: dict[str, str] = {"mass": "kg", "length": "m", "inertia": "kg m^2"}


@dataclass(frozen=True)
class DesignParameter:
    """One link parameter of a design.

    Attributes:
        link: URDF link name.
        field: ``"mass"``, ``"length"`` or ``"inertia"``.
    """

    link: str
    field: str

    def __post_init__(self) -> None:
        if self.field not in FIELDS:
            raise InvalidParameter(
                f"unknown parameter {self.name!r}: the field must be one of {tuple(FIELDS)} "
                "(name parameters <link>.<field>, e.g. 'arm2.length')")

    @property
    def name(self) -> str:
        """``<link>.<field>``."""
        return f"{self.link}.{self.field}"

    @classmethod
    def parse(cls, name: str, robot: Robot) -> DesignParameter:
        """The parameter called ``name`` of ``robot``, checked.

        Raises:
            InvalidParameter: Not ``<link>.<field>``, unknown field, a link welded to
                the root (the bar: nothing of it moves), or a length of a link without a
                child joint.
            LinkNotFound: Unknown link.
        """
        link, dot, field = str(name).rpartition(".")
        if not dot or not link:
            raise InvalidParameter(
                f"parameter {name!r} must be named <link>.<field> with field one of "
                f"{tuple(FIELDS)}, e.g. 'arm2.length'")
        param = cls(link, field)
        tree = parse_urdf(robot.urdf)
        if link not in tree.links:
            raise LinkNotFound(link, tree.links)
        if fixed_to_root(tree, link):
            moving = [n for n in tree.links if not fixed_to_root(tree, n)]
            raise InvalidParameter(
                f"link {link!r} is welded to the root (the bar the robot hangs from), so its "
                f"{field} moves nothing and {name!r} cannot be a design parameter; choose a "
                f"moving link: {', '.join(moving)}")
        param.value_of(robot)  # a length needs a child joint
        return param

    def check(self, value: float) -> float:
        """``value`` as a float, if physical for this field.

        Raises:
            InvalidParameter: Not a real number (booleans and text are not), not
                finite, a negative mass, or a length or inertia <= 0.
        """
        if isinstance(value, (bool, np.bool_, str, bytes)) or not isinstance(value, numbers.Real):
            raise InvalidParameter(f"{self.name} must be a number [{UNITS[self.field]}], got "
                                   f"{type(value).__name__} {value!r}")
        v = float(value)
        if not math.isfinite(v):
            raise InvalidParameter(f"{self.name} must be finite, got {value!r}")
        if self.field == "mass" and v < 0.0:
            raise InvalidParameter(f"{self.name} must be >= 0 kg (a mass), got {v}")
        if self.field != "mass" and v <= 0.0:
            raise InvalidParameter(f"{self.name} must be > 0 {UNITS[self.field]}, got {v}")
        return v

    def value_of(self, robot: Robot) -> float:
        """This parameter's value in ``robot``'s URDF [kg, m or kg m^2].

        Raises:
            InvalidParameter: A length of a link that has no child joint.
        """
        tree = parse_urdf(robot.urdf)
        if self.field == "mass":
            return float(tree.links[self.link].mass)
        if self.field == "inertia":
            n = robot.plane.normal  # the links' frames are aligned with the world at q = 0
            return float(n @ tree.links[self.link].inertia @ n)
        offsets = [float(np.linalg.norm(j.origin[:3, 3])) for j in tree.joints.values()
                   if j.parent == self.link]
        if not offsets or max(offsets) == 0.0:
            raise InvalidParameter(
                f"link {self.link!r} has no child joint away from its origin, so it has no "
                f"length; {self.name} cannot be a design parameter")
        return max(offsets)


def parse_parameters(robot: Robot, names: Iterable[str]) -> tuple[DesignParameter, ...]:
    """Parse and check several parameter names (no duplicates).

    Raises:
        InvalidParameter: A bad or repeated name.
        LinkNotFound: An unknown link.
    """
    params = tuple(DesignParameter.parse(n, robot) for n in names)
    seen = [p.name for p in params]
    if len(set(seen)) != len(seen):
        raise InvalidParameter(f"a design parameter is given twice: {seen}")
    return params


def _tables(robot: Robot, values: Mapping[str, float]) -> dict[str, dict[str, float]]:
    tables: dict[str, dict[str, float]] = {t: {} for t in FIELDS.values()}
    for name, value in values.items():
        param = DesignParameter.parse(name, robot)
        tables[FIELDS[param.field]][param.link] = param.check(value)
    return tables


def apply_design(robot: Robot, values: Mapping[str, float]) -> Robot:
    """``robot`` with the design ``values`` (by parameter name) written into its URDF.

    Raises:
        InvalidParameter: A bad name or an unphysical value.
        LinkNotFound: An unknown link.
    """
    return edit_robot(robot, **_tables(robot, values))  # type: ignore[arg-type]


def design_urdf(robot: Robot, values: Mapping[str, float]) -> str:
    """The URDF text of ``robot`` with the design ``values`` (see :func:`apply_design`)."""
    return edit_urdf(robot.urdf, **_tables(robot, values))  # type: ignore[arg-type]


def export_urdf(robot: Robot, values: Mapping[str, float],
                path: str | os.PathLike[str]) -> Path:
    """Write the edited URDF of a design to ``path`` (atomically); returns the path."""
    return write_text(path, design_urdf(robot, values))


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` atomically (a temp file renamed onto it)."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, out)
    return out


def current_design(robot: Robot, names: Iterable[str]) -> dict[str, float]:
    """The values of the parameters ``names`` in ``robot`` (by name)."""
    return {p.name: p.value_of(robot) for p in parse_parameters(robot, names)}
