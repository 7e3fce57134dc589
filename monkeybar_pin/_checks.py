"""Validation of numeric parameters: one rule per helper, one message per rule.

Each ``check_*`` helper takes the owner (a class name, or ``""``), the parameter's
name and its value, and raises :class:`~monkeybar_pin.errors.InvalidParameter`
naming ``owner.name`` (or ``name``) and the value. :func:`check_fields` applies one
rule to several fields of a frozen dataclass. The bottom layer: imports only
:mod:`monkeybar_pin.errors` and :mod:`monkeybar_pin._fields`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any

from monkeybar_pin._fields import shown
from monkeybar_pin.errors import InvalidParameter

Check = Callable[[str, str, Any], None]
"""A rule: ``check(owner, name, value)`` raises :class:`InvalidParameter` or returns."""


def _label(owner: str, name: str) -> str:
    return f"{owner}.{name}" if owner else name


def check_nonneg(owner: str, name: str, value: Any) -> None:
    """``value >= 0`` (NaN fails, ``inf`` passes).

    Raises:
        InvalidParameter: ``"<owner.name> must be >= 0, got <value>"``.
    """
    if not value >= 0.0:
        raise InvalidParameter(f"{_label(owner, name)} must be >= 0, got {shown(value)}")


def check_positive(owner: str, name: str, value: Any) -> None:
    """``value > 0`` (NaN fails, ``inf`` passes).

    Raises:
        InvalidParameter: ``"<owner.name> must be > 0, got <value>"``.
    """
    if not value > 0.0:
        raise InvalidParameter(f"{_label(owner, name)} must be > 0, got {shown(value)}")


def check_finite(owner: str, name: str, value: Any) -> None:
    """``value`` is a finite number (NaN and ``inf`` fail).

    Raises:
        InvalidParameter: ``"<owner.name> must be a finite number, got <value>"``.
    """
    if not (isinstance(value, (int, float)) and math.isfinite(value)):
        raise InvalidParameter(f"{_label(owner, name)} must be a finite number, got {shown(value)}")


def check_finite_nonneg(owner: str, name: str, value: Any) -> None:
    """``value`` is an ``int`` or ``float``, finite and >= 0.

    Raises:
        InvalidParameter: ``"<owner.name> must be a finite number >= 0, got <value!r>"``.
    """
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
        raise InvalidParameter(
            f"{_label(owner, name)} must be a finite number >= 0, got {shown(value)}")


def check_relative(owner: str, name: str, value: Any) -> None:
    """``value < 1``: a relative error bound (check its sign with :func:`check_nonneg`).

    Raises:
        InvalidParameter: ``"<owner.name> must be < 1 (a relative error), got <value>"``.
    """
    if value >= 1.0:
        raise InvalidParameter(
            f"{_label(owner, name)} must be < 1 (a relative error), got {shown(value)}")


def check_fields(obj: object, names: Iterable[str], check: Check, owner: str = "", *,
                 message: str | None = None) -> None:
    """Apply ``check`` to the fields ``names`` of ``obj``, in order.

    Args:
        obj: The object (usually a frozen dataclass in its ``__post_init__``).
        names: Field names.
        check: The rule, e.g. :func:`check_nonneg`.
        owner: Prefix of the names in the messages (e.g. the class name), or ``""``.
        message: One message for any failing field, instead of the rule's own.

    Raises:
        InvalidParameter: The first field that breaks the rule.
    """
    for name in names:
        try:
            check(owner, name, getattr(obj, name))
        except InvalidParameter as err:
            if message is None:
                raise
            raise InvalidParameter(message) from err
