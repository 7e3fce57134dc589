"""IPOPT's own option list, as IPOPT documents it, and a check of user options against it.

The list is read once per process from the IPOPT library that CasADi loads: a
one-variable problem is solved with ``print_options_documentation`` (doxygen mode,
advanced options included) and the printed documentation is parsed for each
option's name, type (real, integer, string), valid range and valid string values.
So the check follows the installed IPOPT version, and a bad ``[solver.ipopt]``
entry fails when the :class:`~monkeybar_pin.ocp.transcription.problem.SolverOptions` is built,
naming the option, instead of as a CasADi error at solve time.
"""

from __future__ import annotations

import contextlib
import difflib
import io
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from typing import Any, Literal

import casadi as ca

from monkeybar_pin._fields import shown
from monkeybar_pin.errors import InvalidParameter

_HIDDEN = {"sb": ("yes", "no")}
"""Options IPOPT registers but leaves out of its documentation (``sb``: no banner)."""
_ANCHOR = re.compile(r"\\anchor OPT_(\w+)")
_KIND = re.compile(r"this (real|integer|string) option")
_BOUND = r"([-+]?(?:inf|\d[\w.+-]*))"
_RANGE = re.compile(
    rf"option is (?:{_BOUND} (<|&le;) )?(\w+)(?: (<|&le;) {_BOUND})? and its default")
_VALUE = re.compile(r"^ - (\S+?):", re.MULTILINE)


@dataclass(frozen=True)
class IpoptOption:
    """One IPOPT option.

    Attributes:
        name: Option name.
        kind: ``"real"``, ``"integer"`` or ``"string"``.
        lower: Lower bound (``-inf`` if none).
        upper: Upper bound (``inf`` if none).
        lower_strict: Whether the lower bound itself is excluded.
        upper_strict: Whether the upper bound itself is excluded.
        values: Valid values of a string option; ``()`` if any text is accepted.
    """

    name: str
    kind: Literal["real", "integer", "string"]
    lower: float = -math.inf
    upper: float = math.inf
    lower_strict: bool = False
    upper_strict: bool = False
    values: tuple[str, ...] = ()

    def describe(self) -> str:
        """The accepted values, e.g. ``"an integer with 0 <= print_level <= 12"``."""
        if self.kind == "string":
            return ("one of " + ", ".join(repr(v) for v in self.values) if self.values
                    else "a string")
        parts = []
        if self.lower > -math.inf:
            parts.append(f"{self.lower:g} {'<' if self.lower_strict else '<='} ")
        parts.append(self.name)
        if self.upper < math.inf:
            parts.append(f" {'<' if self.upper_strict else '<='} {self.upper:g}")
        kind = "a number" if self.kind == "real" else "an integer"
        return kind if len(parts) == 1 else f"{kind} with {''.join(parts)}"

    def check(self, value: Any) -> Any:
        """``value`` as IPOPT takes it (an ``int`` for a real option becomes a ``float``).

        Raises:
            InvalidParameter: A value of the wrong type or out of the option's range.
        """
        bad = InvalidParameter(f"IPOPT option {self.name!r} must be {self.describe()}, got "
                               f"{type(value).__name__} {shown(value)}")
        if self.kind == "string":
            if not isinstance(value, str) or (self.values and value.lower() not in self.values):
                raise bad
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise bad
        if self.kind == "integer" and not isinstance(value, int):
            raise bad
        if math.isnan(value) or value < self.lower or value > self.upper or (
                self.lower_strict and value == self.lower) or (
                self.upper_strict and value == self.upper):
            raise bad
        return float(value) if self.kind == "real" else int(value)


def _number(text: str | None, default: float) -> float:
    return default if text is None else float(text)


def parse_documentation(text: str) -> dict[str, IpoptOption]:
    """The options in IPOPT's doxygen-mode option documentation ``text``."""
    options: dict[str, IpoptOption] = {}
    starts = [m for m in _ANCHOR.finditer(text)]
    for m, nxt in zip(starts, [*starts[1:], None], strict=True):
        name, chunk = m.group(1), text[m.end():nxt.start() if nxt else len(text)]
        kind = _KIND.search(chunk)
        if kind is None:
            continue
        if kind.group(1) == "string":
            values = tuple(v.lower() for v in _VALUE.findall(chunk))
            options[name] = IpoptOption(name, "string", values=() if "*" in values else values)
            continue
        rng = _RANGE.search(chunk)
        lo, lo_op, hi_op, hi = (rng.group(1), rng.group(2), rng.group(4), rng.group(5)) if (
            rng and rng.group(3) == name) else (None, None, None, None)
        options[name] = IpoptOption(name, kind.group(1),  # type: ignore[arg-type]
                                    _number(lo, -math.inf), _number(hi, math.inf),
                                    lo_op == "<", hi_op == "<")
    return options


@cache
def ipopt_options() -> dict[str, IpoptOption]:
    """Every option of the IPOPT that CasADi loads, by name (read once per process).

    Returns:
        The options; empty if IPOPT printed no documentation (then nothing is checked
        here and IPOPT itself reports a bad option at solve time).
    """
    x = ca.SX.sym("x")
    settings: dict[str, Any] = {
        "print_options_documentation": "yes", "print_options_mode": "doxygen",
        "print_advanced_options": "yes", "print_level": 3, "sb": "yes", "max_iter": 0}
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):  # CasADi prints IPOPT's output through Python
        solver = ca.nlpsol("ipopt_options", "ipopt", {"x": x, "f": x**2},
                           {"ipopt": settings, "print_time": False, "error_on_fail": False})
        solver(x0=1.0)
    options = parse_documentation(buf.getvalue())
    if options:
        options |= {k: IpoptOption(k, "string", values=v) for k, v in _HIDDEN.items()}
    return options


def check_ipopt_options(owner: str, given: Mapping[str, Any]) -> dict[str, Any]:
    """``given`` checked against IPOPT's option list, values as IPOPT takes them.

    Args:
        owner: Prefix of the messages (e.g. ``"SolverOptions.ipopt"``).
        given: Option name -> value.

    Raises:
        InvalidParameter: Not a mapping, an unknown option (with the closest known
            names) or a value of the wrong type or out of range, naming the option.
    """
    if not isinstance(given, Mapping):
        raise InvalidParameter(f"{owner} must be a table of IPOPT options, got "
                               f"{type(given).__name__} {shown(given)}")
    known = ipopt_options()
    out: dict[str, Any] = {}
    for name, value in given.items():
        if not known:
            out[name] = value
            continue
        option = known.get(name) if isinstance(name, str) else None
        if option is None:
            close = difflib.get_close_matches(str(name), known, n=3)
            hint = f"; did you mean {' or '.join(map(repr, close))}?" if close else ""
            raise InvalidParameter(f"{owner}: unknown IPOPT option {name!r}{hint} "
                                   "(IPOPT's options: print_options_documentation)")
        try:
            out[name] = option.check(value)
        except InvalidParameter as err:
            raise InvalidParameter(f"{owner}: {err}") from None
    return out
