"""Scenario files: a traverse described in TOML, turned into a :class:`TraverseSpec`.

A scenario names the robot (a URDF and parameter edits), the bars, the plan
options, the transcription and the solver options. Every key is checked: an
unknown key, a value of the wrong type or an impossible value raises
:class:`~monkeybar_pin.errors.ScenarioError` naming the key. The format is
described in ``docs/scenario_format.md``; :data:`DEFAULT_SCENARIO` is the same
as ``scenarios/default.toml``.
"""

from __future__ import annotations

import copy
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from monkeybar_pin._fields import FieldInfo, field_table
from monkeybar_pin.errors import InvalidParameter, NameNotFound, ScenarioError
from monkeybar_pin.io.scenario_checks import (
    check_horizon,
    check_limits_exist,
    check_moving,
    check_unused,
)
from monkeybar_pin.io.scenario_field import FIELD_KEYS, field_from_table
from monkeybar_pin.io.scenario_terms import terms_from_list
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.transcription.problem import CostWeights, SolverOptions, Transcription
from monkeybar_pin.robot.model import Robot, load_robot, nominal_robot

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

#: The embedded default scenario (identical to ``scenarios/default.toml``).
DEFAULT_SCENARIO: dict[str, Any] = {
    "bars": {"spacing": 1.5, "count": 6},
    "plan": {"start": "dead_hang", "catch": "rest", "mode": "graph"},
}

_NUM = (int, float)
_ROBOT_TABLES = ("masses", "inertias", "arm_lengths", "efforts")
ROBOT_OPTIONS: dict[str, str] = {
    "grip_frame": "name", "free_hand_frame": "name", "shoulder_frame": "name",
    "grip_joint": "name", "actuated": "names", "torque_limits": "numbers",
    "position_limits": "ranges",
}
"""The ``[robot]`` keys that are :func:`load_robot` options, with the kind of value each
takes: a name, an array of names, an array of numbers, or a table of ``[lower, upper]``
pairs. ``monkeybar plan`` and ``monkeybar robot`` derive their robot options from it."""
_ROBOT_KEYS = ("urdf", *ROBOT_OPTIONS, *_ROBOT_TABLES)
_BARS_KEYS = ("spacing", "count", "spacings", "positions", "heights", *FIELD_KEYS)


def _scalar_fields(cls: type) -> dict[str, FieldInfo]:
    """The fields of ``cls`` that a scenario gives as plain values (not sub-specs)."""
    return {name: info for name, info in field_table(cls).items() if info.nested is None}


_PLAN_KEYS = {k: v for k, v in _scalar_fields(TraverseSpec).items() if k != "terms"}
_TRANSCRIPTION_KEYS = _scalar_fields(Transcription)
_WEIGHT_KEYS = _scalar_fields(CostWeights)
_SOLVER_KEYS = _scalar_fields(SolverOptions)
_TOP_KEYS = ("robot", "bars", "plan", "transcription", "solver", "terms", *_PLAN_KEYS)


def _type_name(types: tuple[type, ...]) -> str:
    names = {int: "an integer", float: "a number", str: "a string", bool: "a boolean",
             dict: "a table", list: "an array"}
    if types == _NUM:
        return "a number"
    return " or ".join(names.get(t, t.__name__) for t in types)


def _check_keys(table: Mapping[str, Any], allowed: tuple[str, ...] | Mapping[str, Any],
                where: str) -> None:
    for key in table:
        if key not in allowed:
            raise ScenarioError(
                f"unknown key {where}{key!r}; allowed keys: {', '.join(allowed)}")


def _typed(value: Any, types: tuple[type, ...] | FieldInfo, key: str) -> Any:
    if isinstance(types, FieldInfo):
        info = types
        if not info.accepts(value) or value is None:
            raise ScenarioError(
                f"{key} must be {info.type_name}, got {type(value).__name__} {value!r}")
        return float(value) if float in info.types and not isinstance(value, bool) else value
    ok = isinstance(value, types) and not (isinstance(value, bool) and bool not in types)
    if not ok:
        raise ScenarioError(
            f"{key} must be {_type_name(types)}, got {type(value).__name__} {value!r}")
    return float(value) if types == _NUM else value


def _table(d: Mapping[str, Any], key: str, where: str = "") -> dict[str, Any]:
    value = d.get(key, {})
    if not isinstance(value, dict):
        raise ScenarioError(f"[{where}{key}] must be a table, got {type(value).__name__}")
    return value


def _numbers(value: Any, key: str) -> list[float]:
    if not isinstance(value, list):
        raise ScenarioError(f"{key} must be an array of numbers, got {value!r}")
    return [_typed(x, _NUM, f"{key}[{i}]") for i, x in enumerate(value)]


def _ranges(value: Any, key: str) -> dict[str, tuple[float, float]]:
    if not isinstance(value, dict):
        raise ScenarioError(f"[{key}] must be a table, got {type(value).__name__}")
    out = {}
    for name, pair in value.items():
        values = _numbers(pair, f"{key}.{name}")
        if len(values) != 2:
            raise ScenarioError(f"{key}.{name} must be [lower, upper] [rad], got {pair!r}")
        out[name] = (values[0], values[1])
    return out


def load_options(table: Mapping[str, Any]) -> dict[str, Any]:
    """The :func:`load_robot` options of a ``[robot]`` table (its :data:`ROBOT_OPTIONS` keys).

    Raises:
        ScenarioError: A value of the wrong kind, naming its key.
    """
    options: dict[str, Any] = {}
    for key, kind in ROBOT_OPTIONS.items():
        if key not in table:
            continue
        value, where = table[key], f"robot.{key}"
        if kind == "name":
            options[key] = _typed(value, (str,), where)
        elif kind == "names":
            if not isinstance(value, list):
                raise ScenarioError(f"{where} must be an array of joint names, got {value!r}")
            options[key] = tuple(_typed(n, (str,), f"{where}[{i}]") for i, n in enumerate(value))
        elif kind == "numbers":
            options[key] = _numbers(value, where)
        else:
            options[key] = _ranges(value, where)
    return options


def _robot(table: dict[str, Any], base_dir: Path) -> Robot:
    _check_keys(table, _ROBOT_KEYS, "robot.")
    options = load_options(table)
    if options and "urdf" not in table:
        raise ScenarioError(f"robot.{next(iter(options))} needs robot.urdf")
    edits: dict[str, dict[str, float]] = {}
    for name in _ROBOT_TABLES:
        sub = _table(table, name, "robot.")
        edits[name] = {k: _typed(v, _NUM, f"robot.{name}.{k}") for k, v in sub.items()}
    limited = sorted(k for k, v in edits["efforts"].items() if v > 0)
    if "torque_limits" in options and limited:
        raise ScenarioError(
            f"robot.efforts sets the torque limit of {limited}, which robot.torque_limits "
            "(or --torque-limits) would override; give each limit once")
    try:
        if "urdf" in table:
            path = Path(_typed(table["urdf"], (str,), "robot.urdf"))
            path = path if path.is_absolute() else base_dir / path
            if not path.is_file():
                raise ScenarioError(f"robot.urdf: URDF file not found: {str(path)!r}")
            robot = load_robot(path, **options)
        else:
            robot = nominal_robot()
        if any(edits.values()):
            from monkeybar_pin.robot.editing import edit_robot

            check_moving(robot, edits)
            robot = edit_robot(robot, **edits)
    except (InvalidParameter, NameNotFound) as err:
        raise ScenarioError(f"[robot]: {err}") from err
    return robot


def _layout(table: dict[str, Any]) -> BarLayout:
    _check_keys(table, _BARS_KEYS, "bars.")
    field = field_from_table(table)
    if field is not None:  # a field: the route replaces this (start, goal) layout
        return field.layout((field.start, field.goal))
    given = [k for k in ("spacing", "spacings", "positions") if k in table]
    if len(given) > 1:
        raise ScenarioError(f"[bars] takes one of spacing, spacings or positions, got {given}")
    if "count" in table and "spacing" not in table:
        raise ScenarioError("bars.count only goes with bars.spacing")
    heights = _numbers(table["heights"], "bars.heights") if "heights" in table else None
    try:
        if "positions" in table:
            if heights is not None:
                raise ScenarioError("bars.heights cannot be combined with bars.positions")
            pos = table["positions"]
            if not isinstance(pos, list) or not all(isinstance(p, list) and len(p) == 2
                                                     for p in pos):
                raise ScenarioError(f"bars.positions must be an array of [x, z] pairs, got {pos!r}")
            return BarLayout(tuple(tuple(_numbers(p, f"bars.positions[{i}]"))  # type: ignore[misc]
                                   for i, p in enumerate(pos)))
        if "spacings" in table:
            return BarLayout.from_spacings(_numbers(table["spacings"], "bars.spacings"), heights)
        spacing = _typed(table.get("spacing", 1.5), _NUM, "bars.spacing")
        count = _typed(table.get("count", 6), (int,), "bars.count")
        return BarLayout.equal(spacing, count, heights)
    except InvalidParameter as err:
        raise ScenarioError(f"[bars]: {err}") from err


def layout_from_table(table: Any, where: str = "[bars]") -> BarLayout:
    """The bar layout of a ``[bars]`` table (no robot is built).

    Raises:
        ScenarioError: Not a table, an unknown key or a bad value, naming ``where``.
    """
    if not isinstance(table, dict):
        raise ScenarioError(f"{where} must be a table, got {type(table).__name__} {table!r:.60}")
    return _layout(table)


def _transcription(table: dict[str, Any]) -> Transcription:
    _check_keys(table, (*_TRANSCRIPTION_KEYS, "weights"), "transcription.")
    weights = _table(table, "weights", "transcription.")
    _check_keys(weights, _WEIGHT_KEYS, "transcription.weights.")
    kw = {k: _typed(v, _TRANSCRIPTION_KEYS[k], f"transcription.{k}")
          for k, v in table.items() if k != "weights"}
    w = {k: _typed(v, _WEIGHT_KEYS[k], f"transcription.weights.{k}") for k, v in weights.items()}
    try:
        return Transcription(weights=CostWeights(**w), **kw)
    except InvalidParameter as err:
        raise ScenarioError(f"[transcription]: {err}") from err


def _solver(table: dict[str, Any]) -> SolverOptions:
    _check_keys(table, _SOLVER_KEYS, "solver.")
    kw = {k: _typed(v, _SOLVER_KEYS[k], f"solver.{k}") for k, v in table.items()}
    try:
        return SolverOptions(**kw)
    except InvalidParameter as err:
        raise ScenarioError(f"[solver]: {err}") from err


def scenario_from_dict(d: Mapping[str, Any],
                       base_dir: str | os.PathLike[str] | None = None, *,
                       catches: Sequence[str] | None = None) -> TraverseSpec:
    """Build a traverse from a scenario dictionary (the parsed TOML).

    Missing sections and keys take the defaults of :data:`DEFAULT_SCENARIO` and of
    the dataclasses (:class:`TraverseSpec`, :class:`Transcription`...).

    Args:
        d: The scenario; plan keys may sit at the top level or in ``[plan]``.
        base_dir: Directory that a relative ``robot.urdf`` is resolved against
            (default: the current directory).
        catches: The catch kinds the plan options must make sense for (a sweep's);
            default: the scenario's own catch.

    Returns:
        The traverse specification.

    Raises:
        ScenarioError: Unknown key, wrong type or impossible value, or a plan option
            the plan would ignore (``max_impulse`` without an impact catch,
            ``graph_seed`` in sequential mode).
        MonkeybarError: Other project errors (e.g. a malformed URDF) pass through.
    """
    if not isinstance(d, Mapping):
        raise ScenarioError(f"a scenario must be a table, got {type(d).__name__}")
    _check_keys(d, _TOP_KEYS, "")
    plan = _table(d, "plan")
    _check_keys(plan, _PLAN_KEYS, "plan.")
    for key in _PLAN_KEYS:
        if key in d and key in plan:
            raise ScenarioError(f"{key!r} is given both at the top level and in [plan]")
    merged = {**DEFAULT_SCENARIO["plan"], **{k: d[k] for k in _PLAN_KEYS if k in d}, **plan}
    kw = {key: _typed(value, _PLAN_KEYS[key], f"plan.{key}") for key, value in merged.items()}
    check_unused(kw, tuple(catches) if catches else (kw.get("catch", "rest"),))
    base = Path(base_dir) if base_dir is not None else Path.cwd()
    robot = _robot(_table(d, "robot"), base)
    layout = _layout(_table(d, "bars") or dict(DEFAULT_SCENARIO["bars"]))
    transcription = _transcription(_table(d, "transcription"))
    check_limits_exist(robot, transcription)
    check_horizon(robot, transcription, kw)
    terms = terms_from_list(d["terms"], robot) if "terms" in d else ()
    try:
        return TraverseSpec(robot, layout, transcription=transcription,
                            solver=_solver(_table(d, "solver")), terms=terms, **kw)
    except InvalidParameter as err:
        raise ScenarioError(f"[{'terms' if 'term ' in str(err) else 'plan'}]: {err}") from err
    except TypeError as err:  # pragma: no cover - guarded by the key checks above
        raise ScenarioError(str(err)) from err


def read_scenario(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Parse a scenario TOML file into a dictionary (no validation).

    Raises:
        ScenarioError: The file is missing, unreadable or not valid TOML.
    """
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError as err:
        raise ScenarioError(f"scenario file not found: {str(p)!r}") from err
    except OSError as err:
        raise ScenarioError(f"cannot read scenario file {str(p)!r}: {err}") from err
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"scenario file {str(p)!r} is not valid TOML: {err}") from err


def default_scenario() -> dict[str, Any]:
    """A fresh copy of :data:`DEFAULT_SCENARIO`."""
    return copy.deepcopy(DEFAULT_SCENARIO)


def load_scenario(path: str | os.PathLike[str]) -> TraverseSpec:
    """Load a scenario TOML file; a relative ``robot.urdf`` is relative to the file.

    Raises:
        ScenarioError: Missing file, invalid TOML, unknown key, wrong type or
            impossible value.
    """
    return scenario_from_dict(read_scenario(path), Path(path).resolve().parent)


__all__ = ["DEFAULT_SCENARIO", "ROBOT_OPTIONS", "default_scenario", "layout_from_table",
           "load_options",
           "load_scenario", "read_scenario", "scenario_from_dict"]
