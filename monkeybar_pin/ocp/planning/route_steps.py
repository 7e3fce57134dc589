"""Step kinds between two bars of a handhold field: the registry the route search uses.

A step kind says whether a step from one bar to another is feasible, and how the
chain planner is to plan it (:meth:`StepKind.prepare`). ``"swing"`` (a swing within
reach, :class:`SwingStep`) is built in; another kind, such as a flight across a gap
beyond reach, joins :data:`STEP_KINDS` through :func:`register_step`.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Protocol

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.planning.field import HandholdField, step_refusal
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.robot.model import Robot


class StepKind(Protocol):
    """A kind of step between two bars (the registry's entries)."""

    @property
    def name(self) -> str:
        """The kind's name in :data:`STEP_KINDS` (e.g. ``"swing"``)."""

    def refusal(self, robot: Robot, field: HandholdField, i: int, j: int) -> str | None:
        """Why the step from bar ``i`` to bar ``j`` is infeasible, or ``None``."""

    def prepare(self, spec: TraverseSpec) -> TraverseSpec:
        """The plan settings this kind of step is planned with (primitive and route)."""


@dataclass(frozen=True)
class SwingStep:
    """A swing within reach: release the back hand, swing, catch the target bar."""

    name: str = "swing"

    def refusal(self, robot: Robot, field: HandholdField, i: int, j: int) -> str | None:
        """The reach, "above the robot" and clearance checks.

        Those of :mod:`~monkeybar_pin.ocp.planning.field`.
        """
        return step_refusal(robot, field, i, j)

    def prepare(self, spec: TraverseSpec) -> TraverseSpec:
        """A swing is planned as the chain planner plans it."""
        return spec


STEP_KINDS: dict[str, StepKind] = {"swing": SwingStep()}
"""Step kinds by name; another kind (e.g. a flight across a gap) registers here."""


def register_step(kind: StepKind) -> None:
    """Add ``kind`` to :data:`STEP_KINDS` (by its name)."""
    STEP_KINDS[kind.name] = kind


def kinds_of(names: tuple[str, ...]) -> tuple[StepKind, ...]:
    """The registered step kinds named ``names``.

    Raises:
        InvalidParameter: No name, or a name not in :data:`STEP_KINDS`.
    """
    if not names:
        raise InvalidParameter("a route needs at least one step kind, e.g. ('swing',)")
    unknown = [n for n in names if n not in STEP_KINDS]
    if unknown:
        raise InvalidParameter(f"unknown step kind {unknown[0]!r}; known: {tuple(STEP_KINDS)}")
    return tuple(STEP_KINDS[n] for n in names)



def feasible_steps(robot: Robot, field: HandholdField, kinds: tuple[StepKind, ...],
                   ) -> dict[int, list[tuple[int, StepKind]]]:
    """For each bar, the bars a step leaves it for, with the step's kind (first kind wins)."""
    out: dict[int, list[tuple[int, StepKind]]] = {i: [] for i in range(len(field))}
    for i, j in itertools.permutations(range(len(field)), 2):
        for kind in kinds:
            if kind.refusal(robot, field, i, j) is None:
                out[i].append((j, kind))
                break
    return out
