"""Perturbed plants and the Monte-Carlo robustness report of a tracked traverse.

A :class:`PerturbationSpec` describes the distribution (all seeded): each link
mass and each link inertia scaled by an independent factor drawn uniformly in
``[1 - e, 1 + e]``, each arm length likewise, viscous damping added to every
joint, each initial joint angle (and velocity) offset uniformly within a bound,
and torque and sensing noise. :meth:`PerturbationSpec.sample` draws one
:class:`Perturbation`; its :meth:`Perturbation.plant` is an
:func:`~monkeybar_pin.edit_robot` of the planning model (re-rooted by the
simulator with :func:`~monkeybar_pin.reroot`). :func:`monte_carlo` runs the same
perturbations under TVLQR and open loop and returns a :class:`RobustnessReport`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin._checks import (
    check_fields,
    check_finite,
    check_nonneg,
    check_positive,
    check_relative,
)
from monkeybar_pin._fields import check_types
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.urdf import parse_urdf
from monkeybar_pin.tracking.mpc import MPCController, MPCOptions
from monkeybar_pin.tracking.noise import Noise
from monkeybar_pin.tracking.protocols import Controller
from monkeybar_pin.tracking.results import SimResult
from monkeybar_pin.tracking.simulate import Plant, SimOptions, simulate
from monkeybar_pin.tracking.tvlqr import TrackingWeights, TVLQRController


@dataclass(frozen=True)
class Perturbation:
    """One drawn perturbation.

    Attributes:
        mass_factors: Link mass scale factors by link name.
        inertia_factors: Link inertia scale factors by link name.
        length_factors: Arm length scale factors by link name.
        damping: Viscous damping [N m s/rad] by joint name.
        initial_error: Added to the planned start state ``[q, v]`` [rad, rad/s].
        noise: Torque and sensing noise.
    """

    mass_factors: Mapping[str, float] = field(default_factory=dict)
    inertia_factors: Mapping[str, float] = field(default_factory=dict)
    length_factors: Mapping[str, float] = field(default_factory=dict)
    damping: Mapping[str, float] = field(default_factory=dict)
    initial_error: tuple[float, ...] = ()
    noise: Noise = field(default_factory=Noise)

    def plant(self, source: Robot) -> Plant:
        """The perturbed plant: ``edit_robot(source, ...)`` plus damping."""
        links = parse_urdf(source.urdf).links
        masses = {n: links[n].mass * f for n, f in self.mass_factors.items()}
        inertias = {n: links[n].inertia * f for n, f in self.inertia_factors.items()}
        lengths = {n: source.link_lengths[n] * f for n, f in self.length_factors.items()}
        robot = (edit_robot(source, masses=masses, inertias=inertias, arm_lengths=lengths)
                 if masses or inertias or lengths else source)
        return Plant(robot, dict(self.damping))

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form."""
        return {"mass_factors": dict(self.mass_factors),
                "inertia_factors": dict(self.inertia_factors),
                "length_factors": dict(self.length_factors), "damping": dict(self.damping),
                "initial_error": list(self.initial_error), "noise": vars(self.noise).copy()}


@dataclass(frozen=True)
class PerturbationSpec:
    """Distribution of the plant and measurement errors.

    Attributes:
        mass_error: Relative bound e of each link mass factor, ``U[1 - e, 1 + e]``.
        inertia_error: Relative bound of each link inertia factor.
        length_error: Relative bound of each arm length factor.
        damping: Viscous damping added to every moving joint [N m s/rad].
        initial_error_deg: Bound of each initial joint-angle error, uniform [deg].
        initial_velocity_error: Bound of each initial joint-velocity error [rad/s].
        torque_noise: Standard deviation of the torque noise [N m].
        angle_noise_deg: Standard deviation of the angle measurement noise [deg].
        velocity_noise: Standard deviation of the velocity measurement noise [rad/s].
        noise_dt: Sample period of the noise [s].

    Raises:
        InvalidParameter: A negative bound, or a relative bound >= 1.
    """

    mass_error: float = 0.1
    inertia_error: float = 0.1
    length_error: float = 0.0
    damping: float = 0.0
    initial_error_deg: float = 1.0
    initial_velocity_error: float = 0.0
    torque_noise: float = 0.0
    angle_noise_deg: float = 0.0
    velocity_noise: float = 0.0
    noise_dt: float = 0.01

    def __post_init__(self) -> None:
        check_types(self)
        check_fields(self, vars(self), check_finite, "PerturbationSpec")
        check_fields(self, vars(self), check_nonneg)
        check_fields(self, ("mass_error", "inertia_error", "length_error"), check_relative)
        check_fields(self, ("noise_dt",), check_positive, "PerturbationSpec")

    def sample(self, source: Robot, rng: np.random.Generator) -> Perturbation:
        """Draw one perturbation of ``source`` (draws in a fixed order: reproducible)."""
        links = parse_urdf(source.urdf).links

        def factors(names: list[str], e: float) -> dict[str, float]:
            draws = rng.uniform(1.0 - e, 1.0 + e, len(names))
            return {n: float(f) for n, f in zip(names, draws, strict=True)} if e > 0 else {}

        masses = factors([n for n, lk in links.items() if lk.mass > 0.0], self.mass_error)
        inertias = factors([n for n, lk in links.items() if np.any(lk.inertia != 0.0)],
                           self.inertia_error)
        lengths = factors(list(source.link_lengths), self.length_error)
        nq = source.nq
        dq = rng.uniform(-1.0, 1.0, nq) * np.deg2rad(self.initial_error_deg)
        dv = rng.uniform(-1.0, 1.0, source.nv) * self.initial_velocity_error
        seed = int(rng.integers(2**31))
        joints = [source.model.names[i] for i in range(1, source.model.njoints)]
        damping = {j: self.damping for j in joints} if self.damping > 0 else {}
        noise = Noise(self.torque_noise, float(np.deg2rad(self.angle_noise_deg)),
                      self.velocity_noise, self.noise_dt, seed)
        return Perturbation(masses, inertias, lengths, damping,
                            tuple(float(e) for e in np.r_[dq, dv]), noise)


@dataclass(frozen=True, eq=False)
class ModeStats:
    """Monte-Carlo outcome of one controller.

    Attributes:
        name: The controller (``"tvlqr"``, ``"open_loop"`` or ``"mpc"``).
        caught: ``(trials, catches)`` whether each catch succeeded (False if not reached).
        distance: ``(trials, catches)`` hand-to-bar distance [m]: at the catch if
            caught, else the closest approach of the failed phase; NaN if not reached.
        peak_torque: Largest applied ``|u|`` per trial [N m] (the table gives its
            median / max over the trials).
        results: The simulated runs.
    """

    name: str
    caught: NDArray[np.bool_]
    distance: NDArray[np.float64]
    peak_torque: NDArray[np.float64]
    results: tuple[SimResult, ...] = field(repr=False)

    @classmethod
    def from_results(cls, name: str, results: list[SimResult]) -> ModeStats:
        """Collect the per-catch numbers of ``results``."""
        n = results[0].n_planned
        dist = np.full((len(results), n), np.nan)
        for i, res in enumerate(results):
            for ph in res.phases:
                dist[i, ph.phase] = ph.hand_error if ph.caught else ph.miss_distance
        return cls(name, np.array([r.caught for r in results]), dist,
                   np.array([r.peak_torque for r in results]), tuple(results))

    @property
    def success_rate(self) -> float:
        """Fraction of trials that caught every bar."""
        return float(np.mean(np.all(self.caught, axis=1)))

    @property
    def catch_rates(self) -> NDArray[np.float64]:
        """Success rate of each catch (over all trials)."""
        return np.mean(self.caught, axis=0)

    def distance_quantiles(self, qs: tuple[float, ...] = (0.5, 0.9, 1.0)) -> list[float]:
        """Quantiles of the catch / miss distances of all reached catches [m]."""
        d = self.distance[np.isfinite(self.distance)]
        return [float(np.quantile(d, q)) for q in qs] if d.size else [float("nan")] * len(qs)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable summary."""
        med, p90, top = self.distance_quantiles()
        return {"name": self.name, "success_rate": self.success_rate,
                "catch_rates": self.catch_rates.tolist(),
                "distance_median": med, "distance_p90": p90, "distance_max": top,
                "peak_torque_median": float(np.median(self.peak_torque)),
                "peak_torque_max": float(np.max(self.peak_torque)),
                "caught": self.caught.tolist(),
                "distance": [[None if np.isnan(d) else float(d) for d in row]
                             for row in self.distance],
                "peak_torque": self.peak_torque.tolist()}


@dataclass(frozen=True, eq=False)
class RobustnessReport:
    """Controllers (TVLQR, open loop, MPC) over the same seeded perturbations.

    Attributes:
        modes: Per controller, its :class:`ModeStats`.
        spec: The perturbation distribution.
        perturbations: The drawn perturbations, one per trial.
        options: Simulator settings (capture radius, overrun).
        seed: Monte-Carlo seed.
        wall_time: Time the runs took [s].
    """

    modes: dict[str, ModeStats]
    spec: PerturbationSpec
    perturbations: tuple[Perturbation, ...]
    options: SimOptions
    seed: int
    wall_time: float

    @property
    def trials(self) -> int:
        """Number of trials."""
        return len(self.perturbations)

    def rows(self) -> list[list[str]]:
        """Header and one row per controller of the summary table."""
        n = next(iter(self.modes.values())).caught.shape[1]
        head = (["controller", "all caught"] + [f"catch {k + 1}" for k in range(n)]
                + ["median [mm]", "p90 [mm]", "max [mm]", "peak |u| median / max [N m]"])
        out = [head]
        for m in self.modes.values():
            med, p90, top = (1e3 * d for d in m.distance_quantiles())
            out.append([m.name, f"{100 * m.success_rate:.0f}%"]
                       + [f"{100 * r:.0f}%" for r in m.catch_rates]
                       + [f"{med:.3g}", f"{p90:.3g}", f"{top:.3g}",
                          f"{np.median(m.peak_torque):.1f} / {np.max(m.peak_torque):.1f}"])
        return out

    def table(self) -> str:
        """Plain-text table (distances: at the catch, or closest approach on a miss)."""
        rows = self.rows()
        widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
        return "\n".join("  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True))
                         for r in rows)

    def markdown(self) -> str:
        """The table in Markdown."""
        rows = self.rows()
        lines = ["| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(rows[0])]
        return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows[1:]])

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable summary."""
        return {"trials": self.trials, "seed": self.seed, "wall_time": self.wall_time,
                "spec": vars(self.spec).copy(), "capture_radius": self.options.capture_radius,
                "overrun": self.options.overrun, "sim_options": vars(self.options).copy(),
                "modes": {k: m.to_dict() for k, m in self.modes.items()},
                "perturbations": [p.to_dict() for p in self.perturbations]}


CONTROLLERS = ("tvlqr", "open_loop", "mpc")
"""Controllers :func:`monte_carlo` and :func:`exact_model_runs` run by name."""


def controllers_for(traj: Trajectory, modes: tuple[str, ...], *,
                    weights: TrackingWeights | None = None, model: Robot | None = None,
                    mpc: MPCOptions | None = None) -> dict[str, Controller]:
    """The named controllers of ``traj``: TVLQR, feedforward only, MPC around TVLQR.

    Args:
        traj: The plan.
        modes: Names from :data:`CONTROLLERS`.
        weights: TVLQR weights (also MPC's tracking cost and gains).
        model: The planning model (default ``traj.robot()``).
        mpc: MPC settings (default :func:`mpc_options`).

    Raises:
        InvalidParameter: No mode, or an unknown one.
    """
    unknown = [m for m in modes if m not in CONTROLLERS]
    if unknown or not modes:
        raise InvalidParameter(f"modes must be among {', '.join(CONTROLLERS)}, "
                               f"got {', '.join(modes) or 'none'}")
    source = model or traj.robot()
    out: dict[str, Controller] = {}
    closed: TVLQRController | None = None
    for m in modes:
        if m == "open_loop":
            out[m] = TVLQRController.from_trajectory(traj, weights, model=source,
                                                     open_loop=True)
            continue
        if closed is None:
            closed = TVLQRController.from_trajectory(traj, weights, model=source)
        out[m] = closed if m == "tvlqr" else MPCController(closed, mpc or mpc_options(traj))
    return out


def mpc_options(traj: Trajectory) -> MPCOptions:
    """The MPC settings of the command line and the scores: the plan's catch, no budget.

    Without a wall-clock budget a re-plan is never discarded for being slow, so a run
    gives the same result on a loaded machine.
    """
    return MPCOptions(budget=None, catch=str(traj.scenario.get("catch", "rest")))


def exact_model_runs(traj: Trajectory, options: SimOptions | None = None,
                     modes: tuple[str, ...] = ("tvlqr", "open_loop"), *,
                     weights: TrackingWeights | None = None, mpc: MPCOptions | None = None,
                     wrap: Callable[[Controller], Controller] | None = None,
                     progress: Callable[[str], None] | None = None,
                     ) -> dict[str, SimResult]:
    """Each controller of ``modes`` tracking ``traj`` on its own planning model.

    Args:
        traj: The plan.
        options: Simulator settings.
        modes: Names from :data:`CONTROLLERS`.
        weights: TVLQR weights.
        mpc: MPC settings.
        wrap: Called on each feedback controller before its run (e.g. a state filter).
        progress: Called with the controller's name after each run.
    """
    out = {}
    for m, ctl in controllers_for(traj, modes, weights=weights, mpc=mpc).items():
        used = wrap(ctl) if wrap is not None and m != "open_loop" else ctl
        out[m] = simulate(traj, used, options=options)
        if progress is not None:
            progress(m)
    return out


def monte_carlo(traj: Trajectory, spec: PerturbationSpec | None = None, *, trials: int = 20,
                seed: int = 0, weights: TrackingWeights | None = None,
                options: SimOptions | None = None, modes: tuple[str, ...] = ("tvlqr", "open_loop"),
                model: Robot | None = None,
                wrap: Callable[[Controller], Controller] | None = None,
                mpc: MPCOptions | None = None,
                progress: Callable[[str], None] | None = None) -> RobustnessReport:
    """Track ``traj`` on ``trials`` seeded perturbed plants with each controller.

    Trial ``i`` draws its perturbation from ``numpy.random.default_rng([seed, i])``;
    every controller sees the same perturbations.

    Args:
        traj: The plan.
        spec: Perturbation distribution (default :class:`PerturbationSpec`: +-10 %
            masses and inertias, 1 deg initial angle error).
        trials: Number of trials.
        seed: Monte-Carlo seed.
        weights: TVLQR weights.
        options: Simulator settings (capture radius, tolerances).
        modes: Controllers to run, from :data:`CONTROLLERS` (``"mpc"`` re-plans
            around the TVLQR controller).
        model: The planning model (default ``traj.robot()``).
        wrap: Called on each feedback controller (TVLQR, MPC) before each trial, e.g.
            to put a fresh state filter in front of it (the open loop is not wrapped).
        mpc: MPC settings (default :func:`mpc_options`).
        progress: Called with the controller's name after each simulated run.

    Raises:
        InvalidParameter: ``trials < 1`` or an unknown mode.
    """
    if trials < 1:
        raise InvalidParameter(f"trials must be >= 1, got {trials}")
    t0 = time.perf_counter()
    spec = spec or PerturbationSpec()
    options = options or SimOptions()
    source = model or traj.robot()
    controllers = controllers_for(traj, modes, weights=weights, model=source, mpc=mpc)
    perts = tuple(spec.sample(source, np.random.default_rng([seed, i])) for i in range(trials))
    results: dict[str, list[SimResult]] = {m: [] for m in modes}
    start = controllers[modes[0]].start_state(0)
    for pert in perts:
        plant = pert.plant(source)
        x0 = start + np.asarray(pert.initial_error)
        for m, base in controllers.items():
            ctl = wrap(base) if wrap is not None and m != "open_loop" else base
            results[m].append(simulate(traj, ctl, plant, x0=x0, options=options,
                                       noise=pert.noise))
            if progress is not None:
                progress(m)
    stats = {m: ModeStats.from_results(m, r) for m, r in results.items()}
    return RobustnessReport(stats, spec, perts, options, seed, time.perf_counter() - t0)
