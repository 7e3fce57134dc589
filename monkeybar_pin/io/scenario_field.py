"""The ``[bars]`` keys of a handhold field: ``points``, ``start_bar`` and ``goal_bar``.

A scenario whose ``[bars]`` table gives ``points`` (bars anywhere in the plane,
``[[x, z], ...]`` [m]) is a field: ``monkeybar plan`` chooses a route over it
(:func:`monkeybar_pin.ocp.planning.route.plan_route`) from ``start_bar`` (default 0) to
``goal_bar`` (default the last bar), instead of taking every bar in order.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from monkeybar_pin.errors import InvalidParameter, ScenarioError
from monkeybar_pin.ocp.planning.field import HandholdField

FIELD_KEYS = ("points", "start_bar", "goal_bar")
"""The ``[bars]`` keys of a field."""
_OTHER_BAR_KEYS = ("spacing", "count", "spacings", "positions", "heights")


def _point(value: Any, i: int) -> tuple[float, float]:
    ok = (isinstance(value, list) and len(value) == 2
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value))
    if not ok:
        raise ScenarioError(f"bars.points[{i}] must be an [x, z] pair of numbers [m], "
                            f"got {value!r}")
    return float(value[0]), float(value[1])


def _bar_index(table: Mapping[str, Any], key: str, default: int) -> int:
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError(f"bars.{key} must be an integer (a bar index), got {value!r}")
    return value


def field_from_table(table: Mapping[str, Any]) -> HandholdField | None:
    """The field of a ``[bars]`` table, or ``None`` when it gives no ``points``.

    Raises:
        ScenarioError: ``start_bar``/``goal_bar`` without ``points``, ``points`` with
            another way of giving the bars, a point that is not an [x, z] pair, an
            index that is not a bar, two bars at one position or start = goal.
    """
    if "points" not in table:
        extra = [k for k in FIELD_KEYS if k in table]
        if extra:
            raise ScenarioError(f"bars.{extra[0]} only goes with bars.points (a field)")
        return None
    others = [k for k in _OTHER_BAR_KEYS if k in table]
    if others:
        raise ScenarioError(f"bars.points cannot be combined with bars.{others[0]} "
                            "(a field gives every bar as a point)")
    pts = table["points"]
    if not isinstance(pts, list) or len(pts) < 2:
        raise ScenarioError(f"bars.points must be an array of at least two [x, z] pairs, "
                            f"got {pts!r:.80}")
    points = tuple(_point(p, i) for i, p in enumerate(pts))
    start = _bar_index(table, "start_bar", 0)
    goal = _bar_index(table, "goal_bar", len(points) - 1)
    if goal < 0 or start < 0:
        raise ScenarioError("bars.start_bar and bars.goal_bar are bar indices >= 0")
    try:
        return HandholdField(points, start, goal)
    except InvalidParameter as err:
        raise ScenarioError(f"[bars]: {err}") from err


def field_of(d: Mapping[str, Any]) -> HandholdField | None:
    """The field of a scenario dictionary, or ``None`` (a chain of bars)."""
    bars = d.get("bars")
    return field_from_table(bars) if isinstance(bars, Mapping) else None
