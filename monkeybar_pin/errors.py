"""One exception hierarchy for every error monkeybar_pin raises on purpose.

Each class carries the data a caller needs to act on it, and its message says
what to do next. Catch :class:`MonkeybarError` to handle all of them.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any


class MonkeybarError(Exception):
    """Base class of all monkeybar_pin errors."""


class InvalidParameter(MonkeybarError, ValueError):
    """A problem parameter is out of its valid range or of the wrong type."""


# --- robot description -----------------------------------------------------


class RobotDescriptionError(MonkeybarError):
    """The robot description (URDF) cannot be used as a brachiator."""


class URDFNotFound(RobotDescriptionError, FileNotFoundError):
    """The URDF file does not exist."""

    def __init__(self, path: str) -> None:
        self.path = path
        super().__init__(
            f"URDF file not found: {path!r}. Pass an existing path, or the URDF "
            "text itself (a string starting with '<')."
        )


class MalformedURDF(RobotDescriptionError):
    """The URDF is not well-formed XML or is not a valid URDF."""


class ModelStructureError(RobotDescriptionError):
    """The kinematic structure is not that of a planar brachiator.

    Raised for: no actuated joint, joint axes that do not share one plane of
    motion, no passive grip joint or more than one, unsupported joint types.
    """


class InertiaError(RobotDescriptionError):
    """A link's inertial parameters are not physical.

    Raised for: a negative mass, a moving body with no mass at all, or a
    rotational inertia that is not positive definite.
    """


class UnitsError(RobotDescriptionError):
    """The robot's size and mass cannot both be in metres and kilograms.

    Raised for a URDF written in millimetres or centimetres (see
    ``monkeybar_pin.robot.load_checks.MIN_DENSITY``).
    """


class NameNotFound(MonkeybarError, KeyError):
    """A link, joint or frame name is not in the robot.

    Attributes:
        kind: "link", "joint" or "frame".
        name: The name that was asked for.
        available: The names that exist.
    """

    def __init__(self, kind: str, name: str, available: Iterable[str]) -> None:
        self.kind = kind
        self.name = name
        self.available = tuple(available)
        super().__init__(
            f"unknown {kind} {name!r}; available {kind}s: {', '.join(self.available)}"
        )

    def __str__(self) -> str:  # KeyError would repr() the message
        return str(self.args[0])


class LinkNotFound(NameNotFound):
    """A link name is not in the robot."""

    def __init__(self, name: str, available: Iterable[str]) -> None:
        super().__init__("link", name, available)


class JointNotFound(NameNotFound):
    """A joint name is not in the robot."""

    def __init__(self, name: str, available: Iterable[str]) -> None:
        super().__init__("joint", name, available)


class FrameNotFound(NameNotFound):
    """A frame name is not in the robot."""

    def __init__(self, name: str, available: Iterable[str]) -> None:
        super().__init__("frame", name, available)


# --- symbolic bridge ------------------------------------------------------


class BridgeError(MonkeybarError):
    """The compiled Pinocchio->CasADi bridge is missing or failed."""


# --- planning ---------------------------------------------------------------


def _metres(value: float) -> str:
    """A length for a message: four decimals, or four digits when it is huge."""
    return f"{value:.4f}" if abs(value) < 1e6 else f"{value:.4g}"


class UnreachableBar(MonkeybarError):
    """A target bar is out of the robot's reach: too far, or too close to fold onto.

    Attributes:
        index: Index of the step (phase) whose target bar is out of reach.
        distance: Distance from the gripping hand to the target bar [m].
        reach: Largest hand-to-hand distance of the robot [m].
        inner: Smallest hand-to-hand distance of the robot [m] (unequal arms cannot
            fold the hands together), or 0.
    """

    def __init__(self, index: int, distance: float, reach: float, inner: float = 0.0) -> None:
        self.index = index
        self.distance = distance
        self.reach = reach
        self.inner = inner
        if distance < 0.5 * (inner + reach):  # nearer the inner limit than the outer one
            advice = (f"but the robot's hands are at least {_metres(inner)} m apart (inner "
                      "reach); the bar is too close: move it farther away or make the arms "
                      "closer in length")
        else:
            advice = (f"but the robot reaches at most {_metres(reach)} m; the bar is too far: "
                      "move it closer, lengthen the arms or let the robot fly across it "
                      "(allow_flight, --allow-flight)")
        super().__init__(
            f"bar of step {index} is {_metres(distance)} m from the gripping hand {advice}")


class ProblemTooLarge(MonkeybarError):
    """The plan's NLP would be larger than the documented limit (``docs/usage.md``).

    Attributes:
        variables: Estimated decision variables of the largest NLP.
        limit: The largest allowed.
    """

    def __init__(self, variables: int, limit: int, phases: int, knots: int, mode: str) -> None:
        self.variables = variables
        self.limit = limit
        super().__init__(
            f"the plan would build an NLP of about {variables:,} decision variables "
            f"({phases} phases, up to {knots} knots each, {mode} mode); the limit is "
            f"{limit:,}: use fewer bars or knots per phase"
            + (", or mode = 'sequential' (one phase per NLP)" if mode == "graph" else ""))


FAILED_ITERATE_FILE = "failed_iterate.npy"
"""File (in the output directory) where ``monkeybar plan`` saves a failed plan's last iterate."""


class PlanningFailed(MonkeybarError):
    """IPOPT did not return a solution; nothing is returned as success.

    Attributes:
        status: IPOPT's return status string.
        stats: The solver statistics dictionary.
        best_iterate: The last iterate (decision vector) IPOPT reached.
        step: Index of the failed phase, or ``None`` (a single solve).
        bars: ``(i, j)``: the failed phase swings from bar i to bar j, or ``None``.
        reason: The diagnosed physical reason (``"torque"``, ``"reach"``, ``"time"``,
            ``"joint_limits"``) or ``None``.
        diagnosis: One line explaining it (e.g. the torque the step needs).
        tried: What the planner tried for the step, one entry per attempt.
        phase: The failed phase's spec (with its start state), or ``None``.
        trajectory: The best plan reached, for inspection, when the solves converged
            but its re-integration missed the tolerance (``reason="verification"``),
            else ``None``.
    """

    def __init__(self, status: str, stats: dict[str, Any], best_iterate: Any, *,
                 step: int | None = None, bars: tuple[int, int] | None = None,
                 reason: str | None = None, diagnosis: str | None = None,
                 tried: tuple[str, ...] = (), phase: Any = None,
                 trajectory: Any = None) -> None:
        self.status = status
        self.stats = stats
        self.best_iterate = best_iterate
        self.step = step
        self.bars = bars
        self.reason = reason
        self.diagnosis = diagnosis
        self.tried = tried
        self.phase = phase
        self.trajectory = trajectory
        where = ""
        if step is not None:
            where = f"step {step}" + (f" (bar {bars[0]} -> {bars[1]})" if bars else "") + ": "
        shown = "; ".join(tried[:4]) + ("; ..." if len(tried) > 4 else "")
        tries = f" after {len(tried)} attempts ({shown})" if tried else ""
        iters = stats.get("iter_count")
        shown_iters = "?" if iters is None else iters
        solver = f"IPOPT failed with status {status!r} (last solve: {shown_iters} iterations)"
        kept = (f" The last iterate is .best_iterate (monkeybar plan saves it as "
                f"OUT.failed/{FAILED_ITERATE_FILE}, beside the output folder OUT)."
                if best_iterate is not None else "")
        if reason == "verification":  # the solves converged; the re-integration did not pass
            text = (f"the plan is not verified: {diagnosis or status}{tries}. The plan is "
                    "kept for inspection (.trajectory; monkeybar plan writes it as "
                    "OUT.failed/trajectory.npz)")
            super().__init__(text)
            return
        if diagnosis:  # the physical reason first; the solver's status only if it ran
            ran = f" ({solver})" if iters is not None else ""
            text = f"{where}cannot be planned: {diagnosis}{ran}{tries}."
        else:
            text = (f"{where}{solver}{tries}. Try another initial guess, more iterations "
                    "(max_iter) or looser bounds.")
        super().__init__(text + kept)


class ScenarioError(MonkeybarError):
    """A scenario file has unknown keys, wrong types or impossible values."""
