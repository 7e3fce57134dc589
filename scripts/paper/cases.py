"""The cases of the paper's studies: robots, bar layouts, costs and run sizes, as data.

This is the one definition of the traverse cases. Besides the studies, it serves
``tests/`` (``tests/cases.py`` re-exports :func:`traverse_cases`) and
``scripts/benchmark.py`` (``from paper.cases import traverse_cases``), so the
acceptance traverses the planner is held to are the ones the paper's tables use.
It imports only the library.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.ocp.planning.guess import goal_configuration
from monkeybar_pin.ocp.planning.layout import PAPER_MIXED_SPACINGS, BarLayout
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.ocp.transcription.problem import SchemeName, Transcription
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import Robot, nominal_robot

MASS_RATIOS: dict[str, dict[str, float]] = {
    "1:1": {"shoulder": 1.0, "hand1": 1.0, "hand2": 1.0},
    "2:1": {"shoulder": 2.0, "hand1": 1.0, "hand2": 1.0},
    "3:1": {"shoulder": 3.0, "hand1": 1.0, "hand2": 1.0},
    "5:1": {"shoulder": 5.0, "hand1": 1.0, "hand2": 1.0},
    "1:2": {"shoulder": 1.0, "hand1": 2.0, "hand2": 2.0},
}
"""Shoulder:hand mass ratios of Table I (+ 3:1 of the paper's code, 5:1) [kg]."""

EQUAL_SPACINGS = (1.1, 1.3, 1.5, 1.8)
"""Equal bar spacings of Table II (+ 1.3 m of the paper's code) [m]."""

COSTS: dict[str, tuple[Transcription, bool]] = {
    "free time, dt tracking": (Transcription(), False),
    "shared duration": (Transcription(time_mode="shared"), False),
    "min time (continuation)": (Transcription(objective="min_time"), False),
    "min time (cold)": (Transcription(objective="min_time"), True),
    "min effort": (Transcription(objective="effort"), False),
}
"""Cost variants: transcription and whether min-time starts cold from the noise guess."""

SCHEMES: tuple[SchemeName, ...] = ("hermite_simpson", "trapezoidal")
"""The schemes of the cost study (the paper's DIRCOL and its low-order sibling)."""

HEIGHTS = (0.0, 0.2, -0.1, 0.3, 0.0, 0.1)
"""Bar heights of the uneven 6-bar layout [m]."""

ASYMMETRIC = {"masses": {"hand2": 2.0}, "arm_lengths": {"arm2": 0.8}}
"""Asymmetric robot edit: hand 2 of 2 kg on a 0.8 m arm 2."""

BISECTION_GUESSES = (("auto", 0), ("noise", 0), ("noise", 1))
"""Guesses tried in turn at each bisection probe: a probe fails only if all fail."""


def traverse_cases(robot: Robot | None = None) -> dict[str, tuple[Robot, BarLayout]]:
    """The nine 6-bar traverses from a dead hang that the planner is held to.

    Nominal robot at 1.5, 1.1 and 1.8 m, the paper's mixed spacing and uneven
    heights; shoulder:hand mass ratios 3:1, 5:1 and 1:2 at 1.5 m; and an asymmetric
    robot (hand 2 of 2 kg, arm 2 of 0.8 m) at 1.5 m.
    """
    nominal = nominal_robot() if robot is None else robot
    equal = BarLayout.equal(1.5, 6)
    return {
        "spacing_1.5": (nominal, equal),
        "spacing_1.1": (nominal, BarLayout.equal(1.1, 6)),
        "spacing_1.8": (nominal, BarLayout.equal(1.8, 6)),
        "mixed": (nominal, BarLayout.from_spacings(PAPER_MIXED_SPACINGS)),
        "heights": (nominal, BarLayout.from_spacings([1.5] * 5, list(HEIGHTS))),
        "mass_3_to_1": (edit_robot(nominal, masses=MASS_RATIOS["3:1"]), equal),
        "mass_5_to_1": (edit_robot(nominal, masses=MASS_RATIOS["5:1"]), equal),
        "mass_1_to_2": (edit_robot(nominal, masses=MASS_RATIOS["1:2"]), equal),
        "asymmetric": (edit_robot(nominal, **ASYMMETRIC), equal),
    }


@dataclass(frozen=True)
class Config:
    """Sizes of a run (full or quick).

    Attributes:
        n_bars: Bars of the traverses of studies 1, 2 and 4.
        ratios: Mass-ratio labels (keys of :data:`MASS_RATIOS`).
        spacings: Equal spacings [m]; the mixed layout is added when ``mixed``.
        mixed: Include the paper's mixed spacings.
        seeds: Noise seeds per cost, scheme and case.
        cost_spacings: Spacings of the single swings of the cost study [m].
        costs: Cost labels (keys of :data:`COSTS`).
        catch_spacings: Spacings of the rest-vs-impact comparison [m].
        bisection_steps: Halvings of the spacing bracket.
        sweep: Extra spacings probed for the peak-torque curve [m].
        torque_steps: Halvings of the torque-limit bracket (0 skips that study).
        staircase: Staircase layouts to plan (``"up"``, ``"down"``).
    """

    n_bars: int = 6
    ratios: tuple[str, ...] = tuple(MASS_RATIOS)
    spacings: tuple[float, ...] = EQUAL_SPACINGS
    mixed: bool = True
    seeds: int = 50
    cost_spacings: tuple[float, ...] = EQUAL_SPACINGS
    costs: tuple[str, ...] = tuple(COSTS)
    catch_spacings: tuple[float, ...] = (1.1, 1.5, 1.8)
    bisection_steps: int = 7
    sweep: tuple[float, ...] = (1.6, 1.7, 1.8, 1.9, 1.95)
    torque_steps: int = 6
    staircase: tuple[str, ...] = ("up", "down")


FULL = Config()
QUICK = Config(n_bars=4, ratios=("1:1", "5:1"), spacings=(1.1, 1.8), mixed=False, seeds=3,
               cost_spacings=(1.5,), catch_spacings=(1.5,), bisection_steps=1, sweep=(),
               torque_steps=0,
               staircase=("up",))


def spacing_layouts(cfg: Config) -> dict[str, BarLayout]:
    """Table II layouts by label."""
    out = {f"{d} m": BarLayout.equal(d, cfg.n_bars) for d in cfg.spacings}
    if cfg.mixed:
        out["mixed " + "/".join(f"{s}" for s in PAPER_MIXED_SPACINGS)] = \
            BarLayout.from_spacings(PAPER_MIXED_SPACINGS)
    return out


def two_bar_rest(robot: Robot, spacing: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rest state holding the bar at the origin with the free hand on the bar at -spacing."""
    qg = goal_configuration(robot, (spacing, 0.0))
    q0 = np.array([qg[0] + qg[1] + np.pi, -qg[1]])
    return (q0 + np.pi) % (2 * np.pi) - np.pi, np.zeros(2)


def cost_cases(cfg: Config) -> dict[str, PhaseSpec]:
    """Single phases of the cost study: the swing-up to 1.5 m, then swings per spacing."""
    robot = nominal_robot()
    out = {"swing-up 1.5 m": PhaseSpec(robot, (1.5, 0.0), 30, (np.zeros(2), np.zeros(2)))}
    for d in cfg.cost_spacings:
        out[f"swing {d} m"] = PhaseSpec(robot, (d, 0.0), 20, two_bar_rest(robot, d))
    return out
