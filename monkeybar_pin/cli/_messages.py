"""Package messages as the command line shows them: flags instead of Python syntax.

The package's errors and warnings speak to Python callers (``pass grip_joint=...``,
``.best_iterate``). :func:`for_command_line` rewrites those phrases into the options
of the ``monkeybar`` command (``--grip-joint NAME``, the file ``monkeybar plan``
writes), and :func:`show_warning` prints a warning as one line, without the source
file and code line Python adds.
"""

from __future__ import annotations

import re
import sys
from typing import Any, TextIO

from monkeybar_pin.io.scenario import ROBOT_OPTIONS

_METAVARS = {"name": "NAME", "names": "J1,J2", "numbers": "X1,X2", "ranges": "JOINT=LO,HI"}
_KEYWORDS = {**{k: _METAVARS[kind] for k, kind in ROBOT_OPTIONS.items()},
             "max_iter": "N", "max_impulse": "X"}
_ASSIGN = re.compile(r"\b(" + "|".join(_KEYWORDS) + r")=(\(\.\.\.\)|\.\.\.|\([^)]*\))")
_BARE = re.compile(r"\((" + "|".join(_KEYWORDS) + r")\)")
_SCENARIO_KEY = re.compile(r"\brobot\.(" + "|".join(["urdf", *ROBOT_OPTIONS]) + r")\b")
_ITERATE = re.compile(r"The last iterate is \.best_iterate \(monkeybar plan saves it as "
                      r"([^,]+), beside the output folder OUT\)\.")
_KEPT_PLAN = re.compile(r"\(\.trajectory; monkeybar plan writes it as ([^)]+)\)")


def flag(name: str) -> str:
    """The option of a keyword argument: ``grip_joint`` -> ``--grip-joint``."""
    return "--" + name.replace("_", "-")


def _option(match: re.Match[str]) -> str:
    name = match[1]
    key = f" ([robot] {name} in a scenario)" if name in ROBOT_OPTIONS else ""
    return f"{flag(name)} {_KEYWORDS[name]}{key}"


def for_command_line(message: str) -> str:
    """``message`` with keyword-argument syntax replaced by the command's options.

    ``pass grip_joint=...`` becomes ``pass --grip-joint NAME ([robot] grip_joint in a
    scenario)``, ``actuated=(...)`` ``--actuated J1,J2 (...)``, ``(max_iter)``
    ``(--max-iter)``, scenario keys ``robot.<key>`` are followed by their options
    ``(on the command line: --urdf, ...)``, and the ``.best_iterate`` sentence names
    the file that ``monkeybar plan`` writes.
    """
    text = _ASSIGN.sub(_option, message)
    text = _BARE.sub(lambda m: f"({flag(m[1])})", text)
    keys = list(dict.fromkeys(_SCENARIO_KEY.findall(text)))
    if keys:
        text += f" (on the command line: {', '.join(flag(k) for k in keys)})"
    text = _KEPT_PLAN.sub(r"(written to \1, beside the output folder OUT)", text)
    return _ITERATE.sub(r"The last iterate is saved as \1, beside the output folder OUT.", text)


def one_line(message: str) -> str:
    """``message`` on one line (newlines and runs of spaces collapsed)."""
    return " ".join(str(message).split())


def show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                 file: TextIO | None = None, line: str | None = None) -> None:
    """``warnings.showwarning`` for the command: ``monkeybar: warning: <text>``, one line."""
    stream: Any = file if file is not None else sys.stderr
    try:
        stream.write(f"monkeybar: warning: {one_line(for_command_line(str(message)))}\n")
    except (AttributeError, OSError):  # no stream to write to (as warnings itself does)
        pass
