"""Shared pieces of the ``monkeybar`` commands: exit codes, the parser, field options."""

from __future__ import annotations

import argparse
import json
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from monkeybar_pin._fields import FieldInfo, arg_docs, field_table, jsonable
from monkeybar_pin.errors import MonkeybarError, ScenarioError
from monkeybar_pin.io.outputs import write_text_atomic
from monkeybar_pin.io.scenario import ROBOT_OPTIONS
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.robot.model import load_robot

EXIT_OK, EXIT_UNVERIFIED, EXIT_BAD_INPUT, EXIT_FAILED = 0, 1, 2, 3
TRACK_HELP = ("track a saved plan with TVLQR, MPC or open loop in a hybrid simulation with "
              "model error (Monte Carlo)")
"""The ``track`` subcommand's help line (also where its options are not built)."""


class UsageError(Exception):
    """argparse error, raised instead of exiting so main() can map it to exit 2."""


class Parser(argparse.ArgumentParser):
    """An argument parser that raises :class:`UsageError` instead of exiting."""

    def error(self, message: str) -> None:  # type: ignore[override]
        """Raise the usage error (exit code 2 in :func:`monkeybar_pin.cli.main`)."""
        raise UsageError(f"{self.prog}: {message}")


def floats(text: str) -> list[float]:
    """Comma-separated numbers (an argparse type)."""
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError as err:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers, got {text!r}") from err


def names(text: str) -> list[str]:
    """Comma-separated names (an argparse type)."""
    out = [x.strip() for x in text.split(",") if x.strip()]
    if not out:
        raise argparse.ArgumentTypeError(f"expected comma-separated names, got {text!r}")
    return out


def joint_range(text: str) -> tuple[str, list[float]]:
    """``NAME=LOWER,UPPER`` [rad] (an argparse type)."""
    name, sep, values = text.partition("=")
    bounds = floats(values) if sep else []
    if not name.strip() or len(bounds) != 2:
        raise argparse.ArgumentTypeError(f"expected JOINT=LOWER,UPPER [rad], got {text!r}")
    return name.strip(), bounds


_ROBOT_ARGS: dict[str, tuple[Any, str, str]] = {  # kind -> (type, metavar, how to write it)
    "name": (str, "NAME", ""),
    "names": (names, "J1,J2", " (comma-separated)"),
    "numbers": (floats, "X1,X2", " (comma-separated)"),
    "ranges": (joint_range, "JOINT=LO,HI", " (JOINT=LOWER,UPPER, repeatable)"),
}


def add_robot_options(parser: argparse.ArgumentParser | Any) -> None:
    """One option per :data:`~monkeybar_pin.io.scenario.ROBOT_OPTIONS` key of ``[robot]``.

    Help texts are :func:`~monkeybar_pin.robot.model.load_robot`'s argument docs.
    """
    docs = arg_docs(load_robot)
    for key, kind in ROBOT_OPTIONS.items():
        kind_type, metavar, how = _ROBOT_ARGS[kind]
        text = _plain(docs.get(key, key.replace("_", " ")) + how)
        parser.add_argument(option_name(key), dest=f"robot.{key}", type=kind_type,
                            metavar=metavar, help=text,
                            action="append" if kind == "ranges" else "store")


def robot_options(args: argparse.Namespace) -> dict[str, Any]:
    """The ``[robot]`` entries given by :func:`add_robot_options` options (as TOML values).

    Raises:
        ScenarioError: A joint's range given twice.
    """
    out: dict[str, Any] = {}
    for key, kind in ROBOT_OPTIONS.items():
        value = getattr(args, f"robot.{key}")
        if value is not None and kind == "ranges":
            joints = [name for name, _ in value]
            twice = sorted({n for n in joints if joints.count(n) > 1})
            if twice:
                raise ScenarioError(f"{option_name(key)} gives the range of {twice} more than "
                                    "once; give each joint once")
        if value is not None:
            out[key] = dict(value) if kind == "ranges" else value
    return out


def option_name(field: str) -> str:
    """The command-line option of a dataclass field (``swing_knots`` -> ``--swing-knots``)."""
    return "--" + field.replace("_", "-")


def add_field_options(parser: argparse.ArgumentParser | Any, cls: type,
                      names: Iterable[str] | None = None, *, defaults: bool = False,
                      choices: dict[str, tuple[Any, ...]] | None = None,
                      dest_prefix: str = "", option_prefix: str = "") -> list[str]:
    """Add one option per scalar field of the dataclass ``cls``, typed and documented.

    Args:
        parser: Parser or argument group.
        cls: The dataclass (a frozen spec).
        names: Fields to expose (default: every field with a scalar value).
        defaults: Use the dataclass defaults (else ``None``: "not given").
        choices: Allowed values of fields that are not ``Literal`` (e.g. registries).
        dest_prefix: Prefix of the ``argparse`` destinations.
        option_prefix: Prefix of the option names (``"weight_"``: ``--weight-tau``).

    Returns:
        The field names added.
    """
    table = field_table(cls)
    added = []
    for name in names if names is not None else table:
        info = table[name]
        if info.nested is not None or dict in info.types:
            continue
        kw: dict[str, Any] = {"dest": dest_prefix + name, "help": _help(info, defaults)}
        if info.types == (bool,):
            kw["action"] = argparse.BooleanOptionalAction
        else:
            kw["type"] = float if float in info.types else info.types[0]
            kw["metavar"] = name.upper()
            allowed = info.choices or (choices or {}).get(name, ())
            if allowed:
                kw["choices"] = allowed
        kw["default"] = info.default if defaults else None
        parser.add_argument(option_name(option_prefix + name), **kw)
        added.append(name)
    return added


_ROLE = re.compile(r":\w+:`~?([^`]*?)([^`.]+)`")


def _plain(doc: str) -> str:
    """A docstring's text as argparse help: no reST roles nor literals, ``%`` escaped."""
    return _ROLE.sub(r"\2", doc).replace("``", "").replace("%", "%%")


def _help(info: FieldInfo, defaults: bool) -> str:
    text = _plain(info.doc or info.name.replace("_", " "))
    return f"{text} (default: %(default)s)" if defaults else text


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as indented JSON (numpy values and NaN made JSON-friendly), atomically."""
    write_text_atomic(path, json.dumps(jsonable(data), indent=2) + "\n")


def load_trajectory(path: str) -> Trajectory:
    """Load a saved trajectory for a command.

    Raises:
        ScenarioError: The file is missing or cannot be read as a trajectory.
    """
    if not Path(path).is_file():
        raise ScenarioError(f"trajectory file not found: {path!r}")
    try:
        return Trajectory.load(path)
    except (OSError, ValueError, KeyError) as err:
        if isinstance(err, MonkeybarError):
            raise
        raise ScenarioError(f"cannot read trajectory {path!r}: {err}") from err
