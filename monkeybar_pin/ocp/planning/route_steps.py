"""Step kinds between two bars of a handhold field: the registry the route search uses.

A step kind says whether a step from one bar to another is feasible, and how the
chain planner is to plan it (:meth:`StepKind.prepare`). Two are built in:
``"swing"`` (a swing within reach, :class:`SwingStep`) and ``"flight"`` (a release,
a flight and a catch across a gap beyond the reach, :class:`FlightStep`); another
kind joins :data:`STEP_KINDS` through :func:`register_step`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from typing import Protocol

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.planning.field import HandholdField, hang_depth, step_refusal
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.transcription.dircol import _REACH_MARGIN
from monkeybar_pin.robot.model import Robot


class StepKind(Protocol):
    """A kind of step between two bars (the registry's entries)."""

    @property
    def name(self) -> str:
        """The kind's name in :data:`STEP_KINDS` (e.g. ``"swing"``)."""

    @property
    def flies(self) -> bool:
        """Whether the step is a release, a flight and a catch (else a swing)."""

    def refusal(self, robot: Robot, field: HandholdField, i: int, j: int) -> str | None:
        """Why the step from bar ``i`` to bar ``j`` is infeasible, or ``None``."""

    def prepare(self, spec: TraverseSpec) -> TraverseSpec:
        """The plan settings this kind of step is planned with (primitive and route)."""


@dataclass(frozen=True)
class SwingStep:
    """A swing within reach: release the back hand, swing, catch the target bar."""

    name: str = "swing"
    flies: bool = False

    def refusal(self, robot: Robot, field: HandholdField, i: int, j: int) -> str | None:
        """The reach, "above the robot" and clearance checks.

        Those of :mod:`~monkeybar_pin.ocp.planning.field`.
        """
        return step_refusal(robot, field, i, j)

    def prepare(self, spec: TraverseSpec) -> TraverseSpec:
        """A swing is planned as the chain planner plans it."""
        return spec


FLIGHT_RANGE = 1.5
"""Longest flight step the search tries, in reaches (a pruning bound: a flight that
cannot be planned or verified is refused as an edge anyway)."""


@dataclass(frozen=True)
class FlightStep:
    """A ricochetal step: swing, release, fly and catch a bar beyond the reach.

    Feasible for a bar farther than the reach (where the chain planner flies,
    :func:`~monkeybar_pin.ocp.planning.flight_plan.flight_gaps`), at most
    :data:`FLIGHT_RANGE` reaches away and above the robot. Flights keep no
    clearance from other bars.
    """

    name: str = "flight"
    flies: bool = True

    def refusal(self, robot: Robot, field: HandholdField, i: int, j: int) -> str | None:
        """Why a flight from bar ``i`` to bar ``j`` is not tried, or ``None``."""
        offset = field.array[j] - field.array[i]
        distance = float(math.hypot(*offset))
        if distance <= robot.reach - _REACH_MARGIN:
            return f"{distance:.3f} m is within the reach {robot.reach:.3f} m (a swing)"
        if distance > FLIGHT_RANGE * robot.reach:
            return f"{distance:.3f} m is beyond {FLIGHT_RANGE:g} x the reach {robot.reach:.3f} m"
        if float(offset[1]) <= -hang_depth(robot):
            return f"it is {-float(offset[1]):.3f} m below the gripping bar, not above the robot"
        return None

    def prepare(self, spec: TraverseSpec) -> TraverseSpec:
        """A route with a flight is planned with :attr:`TraverseSpec.allow_flight`."""
        return replace(spec, allow_flight=True)


STEP_KINDS: dict[str, StepKind] = {"swing": SwingStep(), "flight": FlightStep()}
"""Step kinds by name; another kind registers here (:func:`register_step`)."""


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
