"""Standard robustness scores: one perturbation at a time, 21 levels, pass at >= 90 %.

Following the acrobot robustness leaderboard's method, a controller is scored on a
planned traverse for each :data:`SWEEPS` perturbation at :attr:`ScoreOptions.levels`
levels from none to the sweep's maximum. A level passes when every catch succeeds in
at least :attr:`ScoreOptions.threshold` of its seeded trials (deterministic sweeps run
one trial); the score of a sweep is the fraction of its levels passed and the overall
score their mean. Trials of a level stop as soon as it can no longer pass. Every run
has sampled control (``control_dt``); TVLQR and MPC see the state through the
:class:`~monkeybar_pin.tracking.estimation.EKF`, tuned to the level's sensor noise
(angles only when the sensors are noisy), and with sensor noise their gains are the
lower :data:`NOISE_WEIGHTS` ones (the controller designed for its sensor). With
``recover=True`` a missed catch is re-planned (:class:`~monkeybar_pin.tracking.recovery.Recovery`,
behind the level's filter: :func:`recovery_for`); a run counts as passed only without a
miss, and the recovered runs are counted apart.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from monkeybar_pin._checks import check_fields, check_positive
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.tracking.estimation import Filtered, FilterOptions
from monkeybar_pin.tracking.mpc import MPCController, MPCOptions
from monkeybar_pin.tracking.perturb import PerturbationSpec, mpc_options
from monkeybar_pin.tracking.protocols import Controller
from monkeybar_pin.tracking.recovery import Recovery
from monkeybar_pin.tracking.results import SimResult
from monkeybar_pin.tracking.simulate import SimOptions, simulate
from monkeybar_pin.tracking.tvlqr import LOW_FINAL_WEIGHTS, TVLQRController

NOISE_WEIGHTS = LOW_FINAL_WEIGHTS
"""TVLQR weights for noisy sensors: the default final weights make gains of ~2e4 N m/rad
in the last tens of milliseconds, which turn the estimate's error into saturated torque."""


@dataclass(frozen=True)
class Sweep:
    """One perturbation swept from 0 to ``maximum``.

    Attributes:
        name: Key in the scores.
        label: What is varied.
        unit: Unit of the level values.
        maximum: The most severe level.
        random: Whether a level needs several seeded trials.
    """

    name: str
    label: str
    unit: str
    maximum: float
    random: bool

    def setup(self, value: float, control_dt: float) -> tuple[PerturbationSpec, dict[str, Any]]:
        """The perturbation and the simulator settings of one level ``value``."""
        none = PerturbationSpec(mass_error=0.0, inertia_error=0.0, initial_error_deg=0.0)
        specs = {
            "model_error": {"mass_error": value, "inertia_error": value,
                            "length_error": value / 25.0},
            "velocity_noise": {"velocity_noise": value, "angle_noise_deg": 5.0 * value,
                               "noise_dt": control_dt},
            "torque_noise": {"torque_noise": value, "noise_dt": control_dt},
            "initial_error": {"initial_error_deg": value}}
        sims = {"torque_lag": {"torque_lag": value}, "delay": {"delay": value}}
        return replace(none, **specs.get(self.name, {})), sims.get(self.name, {})


SWEEPS = (
    Sweep("model_error", "mass and inertia U[1 -+ e], lengths U[1 -+ e/25]", "", 0.5, True),
    Sweep("velocity_noise", "velocity noise std (angle noise 5 deg per rad/s)", "rad/s", 0.4,
          True),
    Sweep("torque_noise", "torque noise std", "N m", 5.0, True),
    Sweep("torque_lag", "first-order torque response time constant", "s", 0.05, False),
    Sweep("delay", "measurement delay", "s", 0.02, False),
    Sweep("initial_error", "initial joint-angle error bound", "deg", 10.0, True),
)
CONTROLLERS = ("open_loop", "tvlqr", "mpc")


@dataclass(frozen=True)
class ScoreOptions:
    """Settings of a robustness scoring.

    Attributes:
        levels: Levels per sweep (0 to the maximum; 1: level 0 alone).
        trials: Seeded trials per level of a random sweep.
        threshold: Fraction of trials that must catch every bar for a level to pass.
        control_dt: Sample period of the controllers [s].
        seed: Seed of the trials.
        recover: Re-plan missed catches and count the recovered runs.
        sweeps: Names of the sweeps to run (default all).
    """

    levels: int = 21
    trials: int = 10
    threshold: float = 0.9
    control_dt: float = 0.005
    seed: int = 0
    recover: bool = True
    sweeps: tuple[str, ...] = tuple(s.name for s in SWEEPS)

    def __post_init__(self) -> None:
        check_fields(self, ("control_dt", "threshold"), check_positive)
        if self.levels < 1 or self.trials < 1 or self.threshold > 1.0:
            raise InvalidParameter("ScoreOptions needs levels >= 1, trials >= 1 and "
                                   "0 < threshold <= 1")
        unknown = set(self.sweeps) - {s.name for s in SWEEPS}
        if unknown:
            raise InvalidParameter(f"unknown sweeps {sorted(unknown)}; choose from "
                                   f"{[s.name for s in SWEEPS]}")


@dataclass
class SweepResult:
    """One controller on one sweep.

    Attributes:
        values: Level values.
        success: Fraction of the level's trials run that caught every bar without a miss.
        passed: Whether each level passed.
        missed: Runs with a missed catch (over all levels).
        recovered: Of those, runs that the recovery swing completed.
        misses: ``(level value, trial)`` of every run with a missed catch (to re-run
            it with recovery: :func:`recover_misses`).
    """

    values: list[float]
    success: list[float] = field(default_factory=list)
    passed: list[bool] = field(default_factory=list)
    missed: int = 0
    recovered: int = 0
    misses: list[tuple[float, int]] = field(default_factory=list)

    @property
    def score(self) -> float:
        """Fraction of levels passed."""
        return float(np.mean(self.passed)) if self.passed else 0.0


@dataclass
class RobustnessScores:
    """Scores of several controllers on one plan.

    Attributes:
        sweeps: ``results[controller][sweep]``.
        options: The scoring settings.
        wall_time: Time the runs took [s].
    """

    results: dict[str, dict[str, SweepResult]]
    options: ScoreOptions
    wall_time: float = 0.0

    def overall(self, controller: str) -> float:
        """Mean score over the sweeps of ``controller``."""
        return float(np.mean([r.score for r in self.results[controller].values()]))

    def rows(self) -> list[list[str]]:
        """Header and one row per controller: the score of each sweep and overall."""
        names = list(self.options.sweeps)
        out = [["controller", *names, "overall"]]
        for c, res in self.results.items():
            out.append([c, *(f"{res[n].score:.3f}" for n in names), f"{self.overall(c):.3f}"])
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form."""
        return {"options": {k: (list(v) if isinstance(v, tuple) else v)
                            for k, v in vars(self.options).items()},
                "wall_time": self.wall_time,
                "overall": {c: self.overall(c) for c in self.results},
                "results": {c: {n: {**vars(r), "score": r.score} for n, r in res.items()}
                            for c, res in self.results.items()}}


Factory = Callable[[PerturbationSpec], Controller]


def controller_factories(traj: Trajectory, names: tuple[str, ...], model: Robot,
                         control_dt: float, mpc: MPCOptions | None = None,
                         ) -> dict[str, Factory]:
    """Per controller name, a maker of the controller of one level.

    The filter and the gains are tuned to the level's sensor noise.
    """
    unknown = set(names) - set(CONTROLLERS)
    if unknown:
        raise InvalidParameter(f"unknown controllers {sorted(unknown)}; choose from "
                               f"{CONTROLLERS}")
    tvlqr = {noisy: TVLQRController.from_trajectory(
        traj, NOISE_WEIGHTS if noisy else None, model=model) for noisy in (False, True)}
    robots = tuple(ph.robot for ph in tvlqr[False].phases)
    inner: dict[tuple[str, bool], Controller] = {}
    for noisy, ctl in tvlqr.items():
        inner["tvlqr", noisy] = ctl
        if "mpc" in names:
            inner["mpc", noisy] = MPCController(ctl, mpc or mpc_options(traj))
    open_loop = TVLQRController.from_trajectory(traj, model=model, open_loop=True)

    def make(name: str) -> Factory:
        if name == "open_loop":
            return lambda spec: open_loop
        return lambda spec: Filtered(inner[name, noisy_sensor(spec)], robots,
                                     filter_for(spec, control_dt))
    return {n: make(n) for n in names}


def noisy_sensor(spec: PerturbationSpec) -> bool:
    """Whether a level measures the state with noise."""
    return spec.velocity_noise > 0 or spec.angle_noise_deg > 0


def filter_for(spec: PerturbationSpec, period: float) -> FilterOptions:
    """The EKF noise model for a level's sensor noise (floored where there is none).

    With noisy sensors the filter measures the angles only and trusts the model
    (``accel_std = 0.2`` rad/s^2): the rates are the noisy sensor, and the velocity
    the model infers from 200 Hz angles errs less. Without noise it follows the
    measurement (``accel_std = 20``).
    """
    noisy = noisy_sensor(spec)
    return FilterOptions(period=period,
                         angle_std=max(float(np.deg2rad(spec.angle_noise_deg)), 1e-4),
                         velocity_std=max(spec.velocity_noise, 1e-3),
                         accel_std=0.2 if noisy else 20.0, measure_velocity=not noisy)


def recovery_for(model: Robot, spec: PerturbationSpec, period: float) -> Recovery:
    """The recovery of a level: the default :class:`Recovery` behind the level's filter."""
    fo = filter_for(spec, period)
    return Recovery(model, wrap=lambda ctl, robots: Filtered(ctl, robots, fo))


def _trial(traj: Trajectory, make: Factory, sweep: Sweep, value: float, trial: int,
           model: Robot, options: ScoreOptions, recover: bool) -> SimResult:
    """One seeded trial of the level ``value`` of ``sweep`` (with recovery if asked)."""
    spec, sim = sweep.setup(value, options.control_dt)
    sim_options = replace(SimOptions(control_dt=options.control_dt, rtol=1e-7, atol=1e-7),
                          **sim)
    pert = spec.sample(model, np.random.default_rng([options.seed, trial]))
    ctl = make(spec)
    x0 = ctl.start_state(0) + np.asarray(pert.initial_error)
    recovery = recovery_for(model, spec, options.control_dt) if recover else None
    return simulate(traj, ctl, pert.plant(model), x0=x0, options=sim_options,
                    noise=pert.noise, recovery=recovery)


def _level(traj: Trajectory, make: Factory, sweep: Sweep, value: float, model: Robot,
           options: ScoreOptions, recover: bool, out: SweepResult) -> None:
    """Run the trials of one level into ``out`` (stops once the level cannot pass)."""
    trials = options.trials if sweep.random else 1
    allowed = int(np.floor((1.0 - options.threshold) * trials + 1e-9))
    done, good = 0, 0
    for i in range(trials):
        res = _trial(traj, make, sweep, value, i, model, options, recover)
        clean = res.success and not res.missed
        done, good = done + 1, good + clean
        if not clean:
            out.missed += 1
            out.recovered += int(res.success)
            out.misses.append((value, i))
        if done - good > allowed:
            break
    out.success.append(good / done)
    out.passed.append(done == trials and good >= options.threshold * trials - 1e-9)


def recover_misses(traj: Trajectory, controller: str, sweep: str,
                   misses: list[tuple[float, int]], options: ScoreOptions, *,
                   model: Robot | None = None, mpc: MPCOptions | None = None) -> int:
    """Re-run the missed trials of a scoring with recovery; the number completed.

    The trials are those of ``SweepResult.misses`` (scored with ``recover=False``,
    which leaves the misses the same: a level stops at the same runs either way).

    Raises:
        InvalidParameter: Unknown controller or sweep.
    """
    model = model or traj.robot()
    found = [s for s in SWEEPS if s.name == sweep]
    if not found:
        raise InvalidParameter(f"unknown sweep {sweep!r}; choose from "
                               f"{[s.name for s in SWEEPS]}")
    make = controller_factories(traj, (controller,), model, options.control_dt,
                                mpc)[controller]
    return sum(int(_trial(traj, make, found[0], value, trial, model, options, True).success)
               for value, trial in misses)


def score(traj: Trajectory, controllers: tuple[str, ...] = CONTROLLERS,
          options: ScoreOptions | None = None, *, model: Robot | None = None,
          mpc: MPCOptions | None = None,
          progress: Callable[[str], None] | None = None,
          tick: Callable[[], None] | None = None) -> RobustnessScores:
    """Robustness scores of ``controllers`` on ``traj``.

    Args:
        traj: The plan.
        controllers: Names from :data:`CONTROLLERS`.
        options: Levels, trials, threshold, sample period, seed, recovery.
        model: The planning model (default ``traj.robot()``: the URDF with its load options).
        mpc: MPC settings (default: no wall-clock budget, for reproducible scores).
        progress: Called with one line per finished sweep.
        tick: Called after each level (``len(controllers) * len(sweeps) * levels``
            calls in all; for a progress bar).

    Raises:
        InvalidParameter: Unknown controllers or sweeps.
    """
    t0 = time.perf_counter()
    options = options or ScoreOptions()
    model = model or traj.robot()
    makers = controller_factories(traj, controllers, model, options.control_dt, mpc)
    sweeps = [s for s in SWEEPS if s.name in options.sweeps]
    results: dict[str, dict[str, SweepResult]] = {}
    for name, make in makers.items():
        results[name] = {}
        recover = options.recover and name != "open_loop"
        for sweep in sweeps:
            values = np.linspace(0.0, sweep.maximum, options.levels).tolist()
            out = SweepResult(values)
            for value in values:
                _level(traj, make, sweep, value, model, options, recover, out)
                if tick is not None:
                    tick()
            results[name][sweep.name] = out
            if progress is not None:
                progress(f"{name} {sweep.name}: score {out.score:.3f} "
                         f"({time.perf_counter() - t0:.0f} s)")
    return RobustnessScores(results, options, time.perf_counter() - t0)
