"""A traverse spec written back as a scenario file (``docs/scenario_format.md``).

The inverse of :func:`monkeybar_pin.io.scenario.scenario_from_dict` for the fields a
plan depends on: the robot's load options, the bars, and the plain fields of
``[plan]``, ``[transcription]``, ``[transcription.weights]`` and ``[solver]``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from monkeybar_pin._fields import field_table
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.transcription.problem import CostWeights, SolverOptions, Transcription


def toml_value(value: Any) -> str:
    """``value`` (bool, number, string or a list of them) as a TOML value."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(float(value)) if isinstance(value, float) else str(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {type(value).__name__}")


def scalars(obj: Any, cls: type) -> dict[str, Any]:
    """The plain (TOML-able, not None, not nested) fields of a spec."""
    out = {}
    for name, info in field_table(cls).items():
        value = getattr(obj, name)
        if (info.nested is None and value is not None and not isinstance(value, dict)
                and value != ()):  # an empty sequence (no user terms) is the default
            out[name] = value
    return out


def spec_toml(spec: TraverseSpec, urdf: str) -> list[str]:
    """The scenario lines that plan ``spec`` with the robot read from the file ``urdf``."""
    lines: list[str] = []
    lines += ["[robot]", f"urdf = {toml_value(urdf)}"]
    for key, value in spec.robot.load_options.items():
        if isinstance(value, Mapping):
            pairs = ", ".join(f"{k} = {toml_value(list(v))}" for k, v in value.items())
            lines.append(f"{key} = {{ {pairs} }}")
        else:
            shown = list(value) if isinstance(value, tuple) else value
            lines.append(f"{key} = {toml_value(shown)}")
    lines += ["", "[bars]", "positions = " + toml_value([list(map(float, b))
                                                            for b in spec.layout.bars])]
    lines += ["", "[plan]"] + [f"{k} = {toml_value(v)}"
                               for k, v in scalars(spec, TraverseSpec).items()]
    tr = spec.transcription
    lines += ["", "[transcription]"] + [f"{k} = {toml_value(v)}"
                                        for k, v in scalars(tr, Transcription).items()]
    lines += ["", "[transcription.weights]"] + [
        f"{k} = {toml_value(v)}" for k, v in scalars(tr.weights, CostWeights).items()]
    lines += ["", "[solver]"] + [f"{k} = {toml_value(v)}"
                                 for k, v in scalars(spec.solver, SolverOptions).items()]
    return lines
