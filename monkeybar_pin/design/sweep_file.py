"""Sweep files: a plan scenario (TOML, docs/scenario_format.md) plus a ``[sweep]`` table.

::

    [robot]                  # the base robot, as in a scenario
    [bars]                   # the default layout
    spacing = 1.5
    count = 4
    [plan]                   # plan options of every case

    [sweep]
    kind = "grid"            # "grid", "list" or "random"
    samples = 200            # random only
    seed = 0                 # random only
    catch = ["rest"]         # optional: catch kinds swept
    layouts = [{spacing = 1.5, count = 4}, {spacings = [1.3, 1.7, 1.5]}]  # optional
    [sweep.parameters]
    "arm1.length" = [0.8, 1.0, 1.2]    # values (grid, list) or [low, high] (random)
    "shoulder.mass" = [1.0, 3.0]
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from monkeybar_pin.design.sweep import MAX_CASES, SweepSpec
from monkeybar_pin.errors import InvalidParameter, NameNotFound, ScenarioError
from monkeybar_pin.io.scenario import layout_from_table, read_scenario, scenario_from_dict

SWEEP_KEYS = ("kind", "samples", "seed", "catch", "layouts", "parameters")


def _list(value: Any, key: str) -> list[Any]:
    if not isinstance(value, list):
        raise ScenarioError(f"sweep.{key} must be an array, got {value!r}")
    return value


def sweep_from_dict(d: Mapping[str, Any], base_dir: str | os.PathLike[str] | None = None,
                    ) -> SweepSpec:
    """Build a sweep from a parsed sweep file.

    Raises:
        ScenarioError: A missing ``[sweep]`` table, an unknown key or a bad value
            (unknown link or field, bounds with lower > upper, a negative mass, an
            empty grid...), with the offending key in the message.
    """
    if not isinstance(d, Mapping) or not isinstance(d.get("sweep"), Mapping):
        raise ScenarioError("a sweep file needs a [sweep] table with [sweep.parameters]")
    table = dict(d["sweep"])
    unknown = sorted(set(table) - set(SWEEP_KEYS))
    if unknown:
        raise ScenarioError(f"unknown key(s) {unknown} in [sweep]; allowed: {list(SWEEP_KEYS)}")
    params = table.get("parameters")
    if not isinstance(params, Mapping) or not params:
        raise ScenarioError("[sweep.parameters] must name at least one parameter, "
                            "e.g. \"arm2.length\" = [0.8, 1.0]")
    scenario = {k: v for k, v in d.items() if k != "sweep"}
    swept = table.get("catch", [])
    catches = tuple(c for c in swept if isinstance(c, str)) if isinstance(swept, list) else ()
    base = scenario_from_dict(scenario, base_dir, catches=catches or None)
    given = _list(table.get("layouts", []), "layouts")
    if len(given) > MAX_CASES:
        raise ScenarioError(f"sweep.layouts has {len(given):,} layouts, above the limit of "
                            f"{MAX_CASES:,} cases")
    layouts = tuple(layout_from_table(lay, f"sweep.layouts[{i}]")
                    for i, lay in enumerate(given))
    catches = tuple(_list(table.get("catch", []), "catch"))
    try:
        values = {str(k): tuple(_list(v, f"parameters.{k}")) for k, v in params.items()}
        return SweepSpec(base, values, kind=table.get("kind", "grid"), layouts=layouts,
                         catches=catches, samples=table.get("samples", 0),
                         seed=table.get("seed", 0))
    except (InvalidParameter, NameNotFound) as err:
        raise ScenarioError(f"[sweep]: {err}") from err


def load_sweep(path: str | os.PathLike[str]) -> SweepSpec:
    """Load a sweep file; a relative ``robot.urdf`` is relative to the file.

    Raises:
        ScenarioError: Missing file, invalid TOML or a bad sweep (see
            :func:`sweep_from_dict`).
    """
    return sweep_from_dict(read_scenario(path), Path(path).resolve().parent)
