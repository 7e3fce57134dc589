"""The ``[[terms]]`` tables of a scenario file: built-in user terms by type.

Each table names a ``type`` (a key of :data:`TERM_TYPES`) and the keyword arguments
of its factory in :mod:`monkeybar_pin.ocp.transcription.builtin_terms`; arrays become tuples. A
``smoothing`` left out of ``work`` and ``cost_of_transport`` comes from the robot
(:func:`~monkeybar_pin.ocp.transcription.builtin_terms.work_smoothing`).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from typing import Any

from monkeybar_pin.errors import InvalidParameter, ScenarioError
from monkeybar_pin.ocp.transcription import builtin_terms as bt
from monkeybar_pin.ocp.transcription.terms import Term
from monkeybar_pin.robot.model import Robot

TERM_TYPES: dict[str, Callable[..., Term]] = {
    "obstacle": bt.obstacle_circle,
    "wall": bt.obstacle_segment,
    "floor": bt.floor,
    "power_cap": bt.power_cap,
    "work": bt.mechanical_work,
    "cost_of_transport": bt.cost_of_transport,
    "peak_torque": bt.peak_torque,
    "catch_speed": bt.catch_speed,
    "catch_posture": bt.catch_posture,
    "catch_box": bt.catch_box,
    "joint_weights": bt.joint_weights,
    "clearance": bt.frame_clearance,
    "steps": bt.step_range,
}
"""Scenario ``type`` -> factory of the built-in term (``docs/terms.md``)."""


def _value(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_value(v) for v in value)
    return value


def term_from_table(table: Mapping[str, Any], robot: Robot, where: str) -> Term:
    """One ``[[terms]]`` table as a :class:`Term`.

    Raises:
        ScenarioError: Unknown type or key, a missing argument or an impossible value,
            in one line naming ``where`` (e.g. ``terms[2] (obstacle)``).
    """
    if not isinstance(table, Mapping):
        raise ScenarioError(f"{where} must be a table, got {type(table).__name__}")
    kind = table.get("type")
    if kind not in TERM_TYPES:
        raise ScenarioError(f"{where}.type must be one of {', '.join(TERM_TYPES)}, got {kind!r}")
    factory = TERM_TYPES[kind]
    params = inspect.signature(factory).parameters
    where = f"{where} ({kind})"
    kw = {k: _value(v) for k, v in table.items() if k != "type"}
    for key in kw:
        if key not in params:
            raise ScenarioError(f"unknown key {key!r} in {where}; allowed keys: type, "
                                + ", ".join(params))
    if "smoothing" in params and "smoothing" not in kw:
        kw["smoothing"] = bt.work_smoothing(robot)
    missing = [n for n, p in params.items() if p.default is inspect.Parameter.empty
               and n not in kw]
    if missing:
        raise ScenarioError(f"{where} needs {', '.join(missing)}")
    try:
        return factory(**kw)
    except (InvalidParameter, TypeError, ValueError) as err:
        raise ScenarioError(f"{where}: {err}") from err


def terms_from_list(value: Any, robot: Robot) -> tuple[Term, ...]:
    """The ``terms`` array of tables of a scenario, as terms (unique names made from types).

    A term without a ``name`` is named after its type, numbered when a type repeats.

    Raises:
        ScenarioError: As :func:`term_from_table`.
    """
    if not isinstance(value, list):
        raise ScenarioError(f"terms must be an array of tables ([[terms]]), got {value!r}")
    out: list[Term] = []
    for i, table in enumerate(value):
        term = term_from_table(table, robot, f"terms[{i}]")
        if "name" not in table and any(t.name == term.name for t in out):
            from dataclasses import replace

            term = replace(term, name=f"{term.name}_{i}")
        out.append(term)
    return tuple(out)
