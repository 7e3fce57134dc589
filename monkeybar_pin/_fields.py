"""Field tables of the frozen problem dataclasses, read from their type hints and docstrings.

Scenario keys, the command line's options and the JSON summaries of a spec are all
derived from the dataclass fields here, so a new field appears in all of them at
once and none can drift from the class.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import re
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from typing import Any, Literal, TypeVar, Union, get_args, get_origin, get_type_hints

import numpy as np

from monkeybar_pin.errors import InvalidParameter

T = TypeVar("T")


@dataclass(frozen=True)
class FieldInfo:
    """What a dataclass field accepts.

    Attributes:
        name: Field name.
        types: Python types a value may have (``float`` accepts ``int`` too).
        choices: Allowed values of a ``Literal`` field, else ``()``.
        optional: Whether ``None`` is accepted.
        nested: The dataclass type of a nested spec field, else ``None``.
        doc: The field's line(s) from the class docstring's ``Attributes:`` section.
        default: The default value (``dataclasses.MISSING`` if required).
    """

    name: str
    types: tuple[type, ...]
    choices: tuple[Any, ...]
    optional: bool
    nested: type | None
    doc: str
    default: Any

    def accepts(self, value: Any) -> bool:
        """Whether ``value`` has an accepted type (booleans are not numbers)."""
        if value is None:
            return self.optional
        if isinstance(value, bool) and bool not in self.types:
            return False
        return isinstance(value, self.types)

    @property
    def type_name(self) -> str:
        """A phrase naming the accepted type, for error messages."""
        names = {int: "an integer", float: "a number", str: "a string", bool: "a boolean",
                 dict: "a table", list: "an array", tuple: "an array"}
        kinds = [names.get(t, f"a {t.__name__}") for t in self.types
                 if not (t is int and float in self.types)]
        return " or ".join(dict.fromkeys(kinds))

    def admits(self, value: Any) -> bool:
        """Whether a constructor argument has an accepted type.

        Looser than :meth:`accepts` (which checks the plain values of a TOML file):
        numpy numbers count as numbers, a numpy array or any sequence as an array and
        any mapping as a table. Booleans are still not numbers.
        """
        if value is None:
            return self.optional
        if isinstance(value, (bool, np.bool_)):
            return bool in self.types
        if float in self.types and isinstance(value, numbers.Real):
            return True
        if int in self.types and isinstance(value, numbers.Integral):
            return True
        if tuple in self.types and isinstance(value, (list, tuple, np.ndarray)):
            return True
        if dict in self.types and isinstance(value, Mapping):
            return True
        return isinstance(value, self.types)


_DOC_LINE = re.compile(r"^(\s+)(\w+):\s?(.*)$")


@cache
def field_docs(cls: type) -> dict[str, str]:
    """Each field's description from the Google-style ``Attributes:`` section of ``cls``."""
    return section_docs(cls.__doc__ or "", "Attributes:")


@cache
def arg_docs(func: Any) -> dict[str, str]:
    """Each argument's description from the Google-style ``Args:`` section of ``func``."""
    return section_docs(func.__doc__ or "", "Args:")


def section_docs(doc: str, header: str) -> dict[str, str]:
    """Each entry's description (lines joined) of the docstring section ``header``."""
    lines = doc.splitlines()
    try:
        start = next(i for i, line in enumerate(lines) if line.strip() == header)
    except StopIteration:
        return {}
    out: dict[str, list[str]] = {}
    indent: int | None = None
    current = None
    for line in lines[start + 1:]:
        if not line.strip():
            if current is not None and indent is not None:
                continue
            break
        m = _DOC_LINE.match(line)
        if m and (indent is None or len(m.group(1)) == indent):
            indent = len(m.group(1))
            current = m.group(2)
            out[current] = [m.group(3).strip()]
        elif current is not None and indent is not None and len(line) - len(line.lstrip()) > indent:
            out[current].append(line.strip())
        else:
            break
    return {k: " ".join(v) for k, v in out.items()}


def _unpack(hint: Any) -> tuple[tuple[type, ...], tuple[Any, ...], bool, type | None]:
    origin = get_origin(hint)
    if origin in (Union, types.UnionType):
        parts = [a for a in get_args(hint) if a is not type(None)]
        kinds: list[type] = []
        choices: list[Any] = []
        nested = None
        for part in parts:
            t, c, _, n = _unpack(part)
            kinds += t
            choices += c
            nested = nested or n
        return tuple(kinds), tuple(choices), len(parts) < len(get_args(hint)), nested
    if origin is Literal:
        args = get_args(hint)
        return tuple(dict.fromkeys(type(a) for a in args)), args, False, None
    if hint is float:
        return (float, int), (), False, None
    if origin in (Mapping, dict, typing.Mapping) or hint in (dict, Mapping):
        return (dict,), (), False, None
    if origin in (tuple, list) or hint in (tuple, list):
        return (list, tuple), (), False, None
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return (hint,), (), False, hint
    if isinstance(hint, type):
        return (hint,), (), False, None
    return (object,), (), False, None


@cache
def field_table(cls: type) -> dict[str, FieldInfo]:
    """The fields of the dataclass ``cls``, in declaration order."""
    hints = get_type_hints(cls)
    docs = field_docs(cls)
    table = {}
    for f in dataclasses.fields(cls):
        kinds, choices, optional, nested = _unpack(hints[f.name])
        default = (f.default if f.default is not dataclasses.MISSING else
                   f.default_factory() if f.default_factory is not dataclasses.MISSING
                   else dataclasses.MISSING)
        table[f.name] = FieldInfo(f.name, kinds, choices, optional, nested,
                                  docs.get(f.name, ""), default)
    return table


def check_choice(owner: str, info: FieldInfo, value: Any) -> str | None:
    """An error message if ``value`` is not one of the field's ``Literal`` choices."""
    if info.choices and value not in info.choices:
        return f"{owner}.{info.name} must be one of {info.choices}, got {shown(value)}"
    return None


def check_types(obj: Any) -> None:
    """Check every field of the dataclass instance ``obj`` against its type hint.

    Called first in the ``__post_init__`` of the frozen specs, so a wrong type fails
    at construction with the field's name instead of deep inside a solve.

    Raises:
        InvalidParameter: ``"<Class>.<field> must be <type>, got <type> <value>"``, or
            a ``Literal`` field's value that is not one of its choices.
    """
    cls: type = type(obj)
    owner = cls.__name__
    for info in field_table(cls).values():
        value = getattr(obj, info.name)
        if not info.admits(value):
            expected = info.type_name + (" or None" if info.optional else "")
            raise InvalidParameter(f"{owner}.{info.name} must be {expected}, got "
                                   f"{type(value).__name__} {shown(value)}")
        message = check_choice(owner, info, value)
        if message is not None:
            raise InvalidParameter(message)


def _plain(value: Any) -> Any:
    if isinstance(value, (np.generic, np.ndarray)):
        return value.tolist()
    if isinstance(value, list):
        return [_plain(v) for v in value]
    if isinstance(value, tuple):
        return tuple(_plain(v) for v in value)
    return value


def shown(value: Any, limit: int = 80) -> str:
    """``repr`` of a value for a message, numpy scalars and arrays shown as plain numbers.

    ``np.float64(nan)`` is shown ``nan``; a long text is cut to ``limit`` characters.
    """
    text = repr(_plain(value))
    return text if len(text) <= limit else text[:limit - 3] + "..."


def jsonable(value: Any) -> Any:
    """``value`` with numpy scalars and arrays, tuples and mappings made JSON-friendly.

    Non-finite floats become ``None`` (JSON has no NaN).
    """
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return spec_dict(value)
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


def spec_dict(obj: Any) -> dict[str, Any]:
    """The fields of a frozen spec as a JSON-friendly dictionary (nested specs nested)."""
    return {f.name: jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}


def lookup(registry: Mapping[str, T], name: str, what: str, choices: Any = None) -> T:
    """``registry[name]``, or :class:`InvalidParameter` naming the allowed keys.

    Args:
        registry: A name -> object registry (schemes, catch edges).
        name: The key asked for.
        what: What the registry holds, for the message (e.g. ``"collocation scheme"``).
        choices: How to list the allowed keys (default: a tuple of them).
    """
    try:
        return registry[name]
    except (KeyError, TypeError):
        allowed = tuple(registry) if choices is None else choices
        raise InvalidParameter(f"unknown {what} {name!r}; choose one of {allowed}") from None
