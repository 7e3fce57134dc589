"""Shared pieces of the ``monkeybar`` commands: exit codes, the parser, field options."""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from monkeybar_pin._fields import FieldInfo, field_table, jsonable
from monkeybar_pin.errors import MonkeybarError, ScenarioError
from monkeybar_pin.io.outputs import write_text_atomic
from monkeybar_pin.ocp.trajectory import Trajectory

EXIT_OK, EXIT_UNVERIFIED, EXIT_BAD_INPUT, EXIT_FAILED = 0, 1, 2, 3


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


def option_name(field: str) -> str:
    """The command-line option of a dataclass field (``swing_knots`` -> ``--swing-knots``)."""
    return "--" + field.replace("_", "-")


def add_field_options(parser: argparse.ArgumentParser | Any, cls: type,
                      names: Iterable[str] | None = None, *, defaults: bool = False,
                      choices: dict[str, tuple[Any, ...]] | None = None,
                      dest_prefix: str = "") -> list[str]:
    """Add one option per scalar field of the dataclass ``cls``, typed and documented.

    Args:
        parser: Parser or argument group.
        cls: The dataclass (a frozen spec).
        names: Fields to expose (default: every field with a scalar value).
        defaults: Use the dataclass defaults (else ``None``: "not given").
        choices: Allowed values of fields that are not ``Literal`` (e.g. registries).
        dest_prefix: Prefix of the ``argparse`` destinations.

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
        parser.add_argument(option_name(name), **kw)
        added.append(name)
    return added


def _help(info: FieldInfo, defaults: bool) -> str:
    text = (info.doc or info.name.replace("_", " ")).replace("``", "").replace("%", "%%")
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
