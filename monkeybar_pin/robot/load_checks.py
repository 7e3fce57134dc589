"""Checks of :func:`~monkeybar_pin.robot.model.load_robot`'s arguments, and of the units.

Every option is checked for its kind before it is used, so a string given where a
sequence of names belongs, a number where a sequence or mapping of limits belongs,
a repeated joint or a NaN limit raise :class:`~monkeybar_pin.errors.InvalidParameter`
naming the argument, instead of a built-in error deep inside. :func:`check_units`
refuses a robot whose size and mass cannot both be in metres and kilograms.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from monkeybar_pin._fields import shown
from monkeybar_pin.errors import InvalidParameter, UnitsError

_NAME_OPTIONS = ("grip_frame", "free_hand_frame", "shoulder_frame", "grip_joint")

AIR_DENSITY = 1.2
"""Density of air at sea level [kg/m^3]."""

SLENDERNESS = 30.0
"""Largest length-to-thickness ratio of a robot's links, for :data:`MIN_DENSITY`."""

MIN_DENSITY = AIR_DENSITY / SLENDERNESS**2
"""Least mass of a robot per cube of its reach [kg/m^3] (about 1.3e-3).

A robot of reach ``L`` made of links no lighter than air and no more slender than
1 : :data:`SLENDERNESS` fills at least ``L (L / 30)^2 = L^3 / 900`` of space, so
it weighs at least ``1.2 L^3 / 900`` kg. The robots shipped sit 280 to 14,000
times above this (nominal 1 m arms and 3 kg: 0.375 kg/m^3; the 0.2 m
example-robot-data pendulum: 18), a robot of 3 m arms and 3 kg 10 times; the
nominal robot written in millimetres (masses in grams or kilograms) sits 3,500 to
3.5 million times below it.
"""


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _names(key: str, value: Any) -> tuple[str, ...]:
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        example = f"[{value!r}]" if isinstance(value, str) else "['shoulder_joint']"
        raise InvalidParameter(f"{key} must be a sequence of joint names, e.g. {example}, got "
                               f"{type(value).__name__} {shown(value)}")
    names = tuple(value)
    for name in names:
        if not isinstance(name, str) or not name:
            raise InvalidParameter(f"{key} must hold joint names (strings), got "
                                   f"{type(name).__name__} {shown(name)}")
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InvalidParameter(f"{key} names joint(s) {twice} more than once; name each "
                               "actuated joint once")
    if not names:
        raise InvalidParameter(f"{key} is empty; name at least one actuated joint")
    return names


def _limit(key: str, value: Any) -> float:
    if not _is_number(value) or math.isnan(value):
        raise InvalidParameter(f"{key} must be a number > 0 [N m] (inf: unlimited), got "
                               f"{type(value).__name__} {shown(value)}")
    if value <= 0:
        raise InvalidParameter(f"torque limits must be > 0 N m, got {key} = {shown(value)}")
    return float(value)


def _torque_limits(value: Any) -> Mapping[str, float] | tuple[float, ...]:
    if isinstance(value, Mapping):
        for name in value:
            if not isinstance(name, str):
                raise InvalidParameter(f"torque_limits keys must be joint names, got "
                                       f"{shown(name)}")
        return {name: _limit(f"torque_limits[{name!r}]", v) for name, v in value.items()}
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise InvalidParameter(
            "torque_limits must be a sequence of numbers [N m] in the order of the actuated "
            f"joints (e.g. [{value!r}] for one joint) or a mapping joint -> limit, got "
            f"{type(value).__name__} {shown(value)}")
    return tuple(_limit(f"torque_limits[{i}]", v) for i, v in enumerate(value))


def _position_limits(value: Any) -> dict[str, tuple[float, float]]:
    if not isinstance(value, Mapping):
        raise InvalidParameter(
            "position_limits must be a mapping joint name -> (lower, upper) [rad], e.g. "
            f"{{'shoulder_joint': (-2.0, 2.0)}}, got {type(value).__name__} {shown(value)}")
    out = {}
    for name, pair in value.items():
        key = f"position_limits[{name!r}]"
        if not isinstance(name, str):
            raise InvalidParameter(f"position_limits keys must be joint names, got {shown(name)}")
        if isinstance(pair, (str, bytes)) or not isinstance(pair, (Sequence, np.ndarray)) \
                or len(pair) != 2 or not all(_is_number(v) for v in pair):
            raise InvalidParameter(f"{key} must be (lower, upper) [rad], got {shown(pair)}")
        lower, upper = float(pair[0]), float(pair[1])
        if math.isnan(lower) or math.isnan(upper) or not lower < upper:
            raise InvalidParameter(f"{key}: lower {lower!r} must be < upper {upper!r} [rad]")
        out[name] = (lower, upper)
    return out


def check_load_options(options: Mapping[str, Any]) -> dict[str, Any]:
    """The given :func:`load_robot` options (not ``None``), checked and normalised.

    Names stay strings, ``actuated`` becomes a tuple, ``torque_limits`` a tuple or a
    dict of floats, ``position_limits`` a dict of ``(lower, upper)`` floats.

    Raises:
        InvalidParameter: Naming the option: a name that is not a non-empty string; a
            string (or other non-sequence) where a sequence belongs; a joint named
            twice in ``actuated``; a torque limit that is not a number > 0 (NaN
            included); a position range that is not two numbers with lower < upper.
    """
    out: dict[str, Any] = {}
    for key, value in options.items():
        if value is None:
            continue
        if key in _NAME_OPTIONS:
            if not isinstance(value, str) or not value:
                raise InvalidParameter(f"{key} must be a link or joint name (a non-empty "
                                       f"string), got {type(value).__name__} {shown(value)}")
            out[key] = value
        elif key == "actuated":
            out[key] = _names(key, value)
        elif key == "torque_limits":
            out[key] = _torque_limits(value)
        elif key == "position_limits":
            out[key] = _position_limits(value)
        else:  # pragma: no cover - load_robot passes only its own keywords
            raise InvalidParameter(f"unknown load_robot option {key!r}")
    return out


def check_units(name: str, reach: float, mass: float) -> None:
    """Refuse a robot too large for its mass to be in metres and kilograms.

    Args:
        name: Robot name, for the message.
        reach: Largest grip-to-free-hand distance [m].
        mass: Total mass of the moving links [kg].

    Raises:
        UnitsError: ``mass / reach**3`` below :data:`MIN_DENSITY` (see there).
    """
    if reach <= 0.0 or mass / reach**3 >= MIN_DENSITY:
        return
    raise UnitsError(
        f"robot {name!r} reaches {reach:g} m and its moving links weigh {mass:g} kg: "
        f"{mass / reach**3:.2g} kg per cube of its reach, below the {MIN_DENSITY:.2g} kg/m^3 "
        "of any robot made of links no lighter than air and no more slender than 1:30. "
        "Is the URDF in millimetres or centimetres? URDF lengths are in metres and "
        "masses in kilograms: convert the file (lengths / 1000, masses in kg, inertias "
        "in kg m^2)")
