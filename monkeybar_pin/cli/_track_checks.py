"""What ``monkeybar track`` checks before anything is written or simulated.

Counts, seeds and sample periods in range, controllers known, a capture radius
bounded by the bar spacing, and no option that the chosen run would ignore:
``--robustness`` runs its own perturbation sweeps, and ``--levels`` and
``--sweeps`` mean nothing without it.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

import numpy as np

from monkeybar_pin.errors import InvalidParameter, ScenarioError
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.tracking.perturb import PerturbationSpec
from monkeybar_pin.tracking.simulate import SimOptions

CAPTURE_FRACTION = 0.1
"""Largest capture radius as a fraction of the smallest distance between neighbouring bars.

Within a tenth of the way to the next bar the hand is at its bar; a larger radius
would call a catch for a hand that is well on its way to another bar (or nowhere
near any, as a 5 m radius at 1.5 m spacing)."""

MAX_TRIALS = 10_000
"""Largest ``--trials`` (and ``--levels``): about 0.1 to 1 s of simulation each."""
MIN_PERIOD = 1e-4
"""Shortest control or noise sample period [s] (10 kHz): finer would only slow the
simulation down by orders of magnitude."""

_ROBUSTNESS_ONLY = ("levels", "sweeps")
_BOTH_RUNS = ("controller",)
"""Options both runs honour: the controllers to run (``--controller``)."""
_ROBUSTNESS_USES = ("sim.control_dt",)
"""Options of the Monte-Carlo run that ``--robustness`` honours (the controllers'
sample period); its perturbations are its own sweeps."""


def given_options(args: argparse.Namespace) -> list[str]:
    """Destinations of the options given with a value other than their default."""
    defaults = getattr(args, "track_defaults", {})
    return [dest for dest, default in defaults.items()
            if dest != "help" and getattr(args, dest, default) != default]


def _flag(dest: str) -> str:
    return "--" + dest.split(".")[-1].replace("_", "-")


def check_args(args: argparse.Namespace, traj: Trajectory) -> None:
    """Refuse, before anything is written, what ``track`` cannot honour.

    Raises:
        ScenarioError: A count or seed out of range (counts up to :data:`MAX_TRIALS`),
            a sample period below :data:`MIN_PERIOD`, an unknown controller, an option
            the chosen run would ignore (perturbation, filter and simulation options
            with ``--robustness``, except ``--control-dt``; ``--levels`` and
            ``--sweeps`` without it), a capture radius above
            :data:`CAPTURE_FRACTION` of the bar spacing, or a bad perturbation or
            simulation option.
    """
    for name, low in (("trials", 1), ("seed", 0), ("levels", 1)):
        if getattr(args, name) < low:
            raise ScenarioError(f"--{name} must be an integer >= {low}, got {getattr(args, name)}")
    for name in ("trials", "levels"):
        if getattr(args, name) > MAX_TRIALS:
            raise ScenarioError(f"--{name} {getattr(args, name):,} is above the limit of "
                                f"{MAX_TRIALS:,}")
    for dest in ("sim.control_dt", "perturb.noise_dt"):
        value = getattr(args, dest, None)
        if value is not None and 0 < value < MIN_PERIOD:
            zero = " or 0 (continuous)" if dest.startswith("sim.") else ""
            raise ScenarioError(f"{_flag(dest)} {value:g} s is below {MIN_PERIOD:g} s (10 kHz); "
                                f"give a longer sample period{zero}")
    given = given_options(args)
    if args.robustness:
        ignored = [d for d in given if (d.startswith(("perturb.", "sim.")) or d == "filter")
                   and d not in _ROBUSTNESS_USES]
        if ignored:
            raise ScenarioError(
                f"--robustness runs its own perturbation sweeps and ignores "
                f"{', '.join(_flag(d) for d in ignored)}; drop them, or drop --robustness "
                "for a Monte-Carlo run with them")
    else:
        only = [d for d in given if d in _ROBUSTNESS_ONLY]
        if only:
            raise ScenarioError(f"{', '.join(_flag(d) for d in only)} only apply to "
                                "--robustness; add --robustness or drop them")
    try:
        spec_of(args, PerturbationSpec, "perturb.")
        options = spec_of(args, SimOptions, "sim.")
    except InvalidParameter as err:
        raise ScenarioError(str(err)) from err
    gaps = np.linalg.norm(np.diff(np.asarray(traj.bars, dtype=float), axis=0), axis=1)
    bound = CAPTURE_FRACTION * float(gaps.min()) if gaps.size else np.inf
    if options.capture_radius > bound:
        raise ScenarioError(
            f"--capture-radius {options.capture_radius:g} m is more than a tenth of the "
            f"smallest bar spacing ({gaps.min():g} m): at most {bound:.4g} m, or a hand far "
            "from the bar counts as a catch")


def spec_of(args: argparse.Namespace, cls: type, prefix: str) -> Any:
    """The ``cls`` built from the options whose destinations start with ``prefix``."""
    given = {k[len(prefix):]: v for k, v in vars(args).items() if k.startswith(prefix)}
    names = {f.name for f in dataclasses.fields(cls)}
    return cls(**{k: v for k, v in given.items() if k in names})
