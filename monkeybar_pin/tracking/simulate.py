"""Hybrid simulation of a traverse: continuous swings, catch detection, reset.

Each phase integrates the plant rooted at its grip hand (numeric ``pinocchio.aba``,
SciPy's adaptive DOP853 by default) under a controller, with torques saturated at
the plant's URDF limits and optional joint damping, torque noise and sensing noise.
The gripper of the free hand closes (a catch) when the hand is within the capture
radius of the target bar and either

* the scheduled catch time ``T`` (the plan's phase duration) has come, or
* before ``T``, the hand stops approaching the bar (closest approach), or
* after ``T``, the hand enters the radius (a late catch).

The run ends as a miss if the hand passes the bar after ``T`` (crosses the line
through the bar across the swing direction, outside the radius) or if no catch
happens by ``T + overrun``. A catch applies the plan's reset edge on the plant:
by default the rest reset (:class:`~monkeybar_pin.RestCatch`, the gripper stops
the robot: the coordinates go through the plant's :class:`~monkeybar_pin.RootSwap`,
the hand snaps onto the bar, the velocity becomes zero), or the inelastic impact
(:class:`~monkeybar_pin.ImpactCatch`) for impact plans. The next phase starts with
the controller's clock re-indexed to zero.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from monkeybar_pin.ocp.edges import ImpactCatch, RestCatch
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.robot.model import Robot, load_robot
from monkeybar_pin.robot.rerooting import RootSwap, rooted_at
from monkeybar_pin.ocp.trajectory import Trajectory
from monkeybar_pin.tracking.tvlqr import damping_vector, wrap_angle

Control = Callable[[float, NDArray[np.float64]], NDArray[np.float64]]


class Controller(Protocol):
    """What the simulator needs from a controller (e.g. ``tvlqr.TVLQRController``)."""

    @property
    def n_phases(self) -> int:  # noqa: D102
        ...

    def control(self, p: int, s: float, x: ArrayLike) -> NDArray[np.float64]:  # noqa: D102
        ...

    def start_state(self, p: int = 0) -> NDArray[np.float64]:  # noqa: D102
        ...


@dataclass(frozen=True)
class SimOptions:
    """Simulator settings.

    Attributes:
        capture_radius: Catch when the free hand is this close to the bar [m].
        overrun: Time after the scheduled catch before a miss is declared [s].
        method: ``scipy.integrate.solve_ivp`` method.
        rtol: Relative tolerance of the integrator.
        atol: Absolute tolerance of the integrator [rad, rad/s].
        max_step: Largest integrator step [s] (keeps the catch events resolved).
    """

    capture_radius: float = 0.02
    overrun: float = 0.3
    method: str = "DOP853"
    rtol: float = 1e-9
    atol: float = 1e-9
    max_step: float = 0.02

    def __post_init__(self) -> None:
        if not self.capture_radius > 0.0 or not self.overrun >= 0.0:
            raise InvalidParameter("capture_radius must be > 0 m and overrun >= 0 s")
        if not (self.rtol > 0.0 and self.atol > 0.0 and self.max_step > 0.0):
            raise InvalidParameter("rtol, atol and max_step must be > 0")


@dataclass(frozen=True)
class Noise:
    """Seeded noise, piecewise constant over periods of ``dt``.

    Attributes:
        torque: Standard deviation of the torque noise [N m].
        angle: Standard deviation of the measured joint angles [rad].
        velocity: Standard deviation of the measured joint velocities [rad/s].
        dt: Sample period of the noise (and so of the integration segments) [s].
        seed: Seed of the noise sequence.
    """

    torque: float = 0.0
    angle: float = 0.0
    velocity: float = 0.0
    dt: float = 0.01
    seed: int = 0

    def __post_init__(self) -> None:
        if min(self.torque, self.angle, self.velocity) < 0.0 or not self.dt > 0.0:
            raise InvalidParameter("noise standard deviations must be >= 0 and dt > 0 s")

    @property
    def active(self) -> bool:
        """Whether any noise is on."""
        return max(self.torque, self.angle, self.velocity) > 0.0


@dataclass(frozen=True, eq=False)
class Plant:
    """The simulated robot: possibly not the planning model.

    Attributes:
        robot: The plant in the source rooting (URDF root = the first grip hand).
        damping: Viscous joint damping [N m s/rad] by joint name (kept by rerooting).
    """

    robot: Robot
    damping: Mapping[str, float] = field(default_factory=dict)

    @classmethod
    def of(cls, traj: Trajectory) -> Plant:
        """The exact planning model of ``traj``."""
        return cls(load_robot(traj.urdf))

    def rooted(self, grip_frame: str) -> Robot:
        """The plant rooted at the hand ``grip_frame``.

        Raises:
            InvalidParameter: Neither hand of the plant is called ``grip_frame``.
        """
        return rooted_at(self.robot, grip_frame)


@dataclass(frozen=True, eq=False)
class PhaseOutcome:
    """What happened in one simulated phase.

    Attributes:
        phase: Phase index.
        caught: Whether the free hand caught the target bar.
        reason: ``"scheduled"``, ``"closest_approach"``, ``"late"`` (catches),
            ``"passed_bar"``, ``"overrun"`` (misses) or ``"no_target"``.
        end_time: Phase time of the catch or of the end of the run [s].
        scheduled_time: The plan's catch time T of this phase [s].
        hand_error: Hand-to-bar distance at the catch [m] (NaN on a miss).
        scheduled_error: Hand-to-bar distance at T [m] (at the catch if it came earlier).
        miss_distance: Smallest hand-to-bar distance over the phase [m].
        peak_torque: Largest ``|u|`` applied (after saturation) [N m].
        time: Phase times of the integrator steps [s].
        x: States at those times (n, nx).
        u: Applied torques at those times (n, nu) [N m].
        distance: Hand-to-bar distance at those times [m].
    """

    phase: int
    caught: bool
    reason: str
    end_time: float
    scheduled_time: float
    hand_error: float
    scheduled_error: float
    miss_distance: float
    peak_torque: float
    time: NDArray[np.float64] = field(repr=False)
    x: NDArray[np.float64] = field(repr=False)
    u: NDArray[np.float64] = field(repr=False)
    distance: NDArray[np.float64] = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """Summary numbers (no time series), JSON-serialisable."""
        return {k: getattr(self, k) for k in ("phase", "caught", "reason", "end_time",
                                              "scheduled_time", "hand_error",
                                              "scheduled_error", "miss_distance",
                                              "peak_torque")}


@dataclass(frozen=True, eq=False)
class SimResult:
    """A simulated traverse.

    Attributes:
        phases: One :class:`PhaseOutcome` per phase that was run (the run stops at a miss).
        n_planned: Number of phases in the plan.
        start_times: Global start time of each phase run [s].
    """

    phases: tuple[PhaseOutcome, ...]
    n_planned: int
    start_times: tuple[float, ...]

    @property
    def caught(self) -> tuple[bool, ...]:
        """Per planned catch: whether it succeeded (False when never attempted)."""
        done = [ph.caught for ph in self.phases]
        return tuple(done + [False] * (self.n_planned - len(done)))

    @property
    def success(self) -> bool:
        """Whether every bar was caught."""
        return all(self.caught)

    @property
    def peak_torque(self) -> float:
        """Largest applied ``|u|`` over the run [N m]."""
        return max(ph.peak_torque for ph in self.phases)

    def summary(self) -> str:
        """One line: catches made and the hand error at each catch [mm]."""
        errors = " ".join(f"{1e3 * ph.hand_error:.3f}" if ph.caught else "miss"
                          for ph in self.phases)
        return (f"{sum(self.caught)}/{self.n_planned} catches, "
                f"hand error at each catch [mm]: {errors}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable summary."""
        return {"success": self.success, "caught": list(self.caught),
                "peak_torque": self.peak_torque, "start_times": list(self.start_times),
                "phases": [ph.to_dict() for ph in self.phases]}


class _Hand:
    """Free-hand position, velocity and distance to the target (plane coordinates)."""

    def __init__(self, robot: Robot, target: NDArray[np.float64]) -> None:
        self.robot, self.target = robot, np.asarray(target, dtype=float)
        self.data = robot.model.createData()
        self.fid = robot.frame_id(robot.free_hand_frame)
        self.rows = np.vstack([robot.plane.horizontal, robot.plane.vertical])

    def state(self, x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Hand minus target [m] and hand velocity [m/s], in the plane."""
        nq = self.robot.nq
        model, data = self.robot.model, self.data
        pin.forwardKinematics(model, data, x[:nq], x[nq:])
        pin.updateFramePlacement(model, data, self.fid)
        p = self.rows @ (data.oMf[self.fid].translation - self.robot.plane.origin)
        w = pin.getFrameVelocity(model, data, self.fid, pin.LOCAL_WORLD_ALIGNED).linear
        return p - self.target, self.rows @ w

    def distance(self, x: NDArray[np.float64]) -> float:
        return float(np.linalg.norm(self.state(x)[0]))


def energy(robot: Robot, x: ArrayLike) -> float:
    """Kinetic plus potential energy [J] of the rooted model at ``x = [q, v]``."""
    x = np.asarray(x, dtype=float)
    data = robot.model.createData()
    q, v = x[: robot.nq], x[robot.nq:]
    return float(pin.computeKineticEnergy(robot.model, data, q, v)
                 + pin.computePotentialEnergy(robot.model, data, q))


def simulate_phase(robot: Robot, x0: ArrayLike, control: Control, duration: float,
                   target: ArrayLike | None = None, *, index: int = 0,
                   damping: NDArray[np.float64] | None = None,
                   options: SimOptions | None = None, noise: Noise | None = None,
                   breaks: ArrayLike = ()) -> PhaseOutcome:
    """Simulate one phase from ``x0`` until the catch, a miss, or the end.

    Args:
        robot: The plant rooted at the grip hand.
        x0: Start state ``[q, v]`` [rad, rad/s].
        control: ``u = control(s, x_measured)`` [N m], ``s`` the phase time [s].
        duration: Scheduled catch time T [s].
        target: Target bar relative to the grip bar, plane ``(x, z)`` [m]; None runs
            to T with no catch (e.g. energy checks).
        index: Phase index (for the outcome).
        damping: Viscous damping per velocity coordinate [N m s/rad].
        options: Simulator settings.
        noise: Torque and sensing noise (seeded).
        breaks: Extra phase times [s] where the integration restarts (the
            controller's kinks, e.g. the plan's knots).

    Returns:
        The phase outcome with the integrator's steps as time series.
    """
    opt = options or SimOptions()
    noise = noise or Noise()
    nq = robot.nq
    data = robot.model.createData()
    limits = np.asarray(robot.torque_limits, dtype=float)
    T = float(duration)
    end = T + (opt.overrun if target is not None else 0.0)
    hand = _Hand(robot, np.zeros(2) if target is None else np.asarray(target, dtype=float))
    rng = np.random.default_rng(noise.seed)
    n_noise = int(np.ceil(end / noise.dt)) + 1 if noise.active else 0
    tau_noise = rng.normal(0.0, noise.torque, (n_noise, robot.nu)) if n_noise else None
    sense = (rng.normal(0.0, 1.0, (n_noise, 2 * nq)) * np.r_[[noise.angle] * nq,
                                                            [noise.velocity] * nq]
             if n_noise else None)
    grid = np.arange(n_noise) * noise.dt if n_noise else np.array([])
    cuts = np.unique(np.r_[0.0, np.asarray(breaks, dtype=float), grid, T, end])
    cuts = cuts[(cuts >= 0.0) & (cuts <= end)]
    direction = hand.target / max(float(np.linalg.norm(hand.target)), 1e-12)
    r = opt.capture_radius

    def applied(s: float, x: NDArray[np.float64]) -> NDArray[np.float64]:
        i = min(int(s / noise.dt), n_noise - 1) if n_noise else 0
        xm = x + sense[i] if sense is not None else x
        u = np.clip(control(s, xm), -limits, limits)
        return u + tau_noise[i] if tau_noise is not None else u

    def rhs(s: float, x: NDArray[np.float64]) -> NDArray[np.float64]:
        tau = robot.actuation @ applied(s, x)
        if damping is not None:
            tau = tau - damping * x[nq:]
        return np.concatenate([x[nq:], pin.aba(robot.model, data, x[:nq], x[nq:], tau)])

    def closest(s: float, x: NDArray[np.float64]) -> float:
        d, w = hand.state(x)
        return float(d @ w) if d @ d < r * r else -1.0

    def entry(s: float, x: NDArray[np.float64]) -> float:
        return hand.distance(x) - r

    def passing(s: float, x: NDArray[np.float64]) -> float:
        d, _ = hand.state(x)
        return float(d @ direction) if d @ d >= r * r else -1.0

    for ev, sign in ((closest, 1.0), (entry, -1.0), (passing, 1.0)):
        ev.terminal, ev.direction = True, sign  # type: ignore[attr-defined]
    ts, xs = [0.0], [np.asarray(x0, dtype=float).copy()]
    x = xs[0]
    reason, caught, t_end = "no_target" if target is None else "overrun", False, end
    scheduled_error = float("nan")
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        if target is None:
            events = None
        else:
            events = [closest] if b <= T else [entry, passing]
        sol = solve_ivp(rhs, (a, b), x, method=opt.method, rtol=opt.rtol, atol=opt.atol,
                        max_step=opt.max_step, events=events)
        if sol.status == -1:
            raise InvalidParameter(f"integration failed in phase {index} at s = {a:.4f} s: "
                                   f"{sol.message}")
        ts.extend(sol.t[1:])
        xs.extend(sol.y.T[1:])
        x = sol.y[:, -1]
        if sol.status == 1:
            which = [k for k, te in enumerate(sol.t_events) if len(te)][0]
            t_end = float(sol.t_events[which][0])
            caught = events[which] is not passing  # type: ignore[index]
            reason = {closest: "closest_approach", entry: "late",
                      passing: "passed_bar"}[events[which]]  # type: ignore[index]
            break
        if target is not None and b == T:
            scheduled_error = hand.distance(x)
            if scheduled_error < r:
                caught, reason, t_end = True, "scheduled", T
                break
    else:
        t_end = end
    time, X = np.array(ts), np.array(xs)
    U = np.array([applied(s, xk) for s, xk in zip(time, X, strict=True)])
    dist = np.array([hand.distance(xk) for xk in X]) if target is not None else np.full(
        len(time), np.nan)
    hand_error = float(dist[-1]) if caught else float("nan")
    if np.isnan(scheduled_error):
        scheduled_error = float(dist[-1])
    return PhaseOutcome(index, caught, reason, t_end, T, hand_error, scheduled_error,
                        float(np.nanmin(dist)) if target is not None else float("nan"),
                        float(np.abs(U).max()) if U.size else 0.0, time, X, U, dist)


def simulate(traj: Trajectory, controller: Controller, plant: Plant | None = None, *,
             x0: ArrayLike | None = None, options: SimOptions | None = None,
             noise: Noise | None = None, catch: str | None = None) -> SimResult:
    """Run the whole traverse of ``traj`` on ``plant`` under ``controller``.

    Args:
        traj: The plan (bars, grip hands, catch times).
        controller: Gives the torques; phase ``p`` is called with the time since the
            catch that started it.
        plant: The simulated robot (default: the exact planning model).
        x0: Initial state (default: the plan's start).
        options: Simulator settings.
        noise: Torque and sensing noise; each phase draws from ``seed + phase``.
        catch: Reset edge at a catch, ``"rest"`` (:class:`~monkeybar_pin.RestCatch`:
            the gripper stops the robot) or ``"impact"``
            (:class:`~monkeybar_pin.ImpactCatch` on the plant); default: the plan's.

    Returns:
        The outcome of every phase run (the run stops at the first miss).

    Raises:
        InvalidParameter: The controller and the plan disagree on the phases, or an
            unknown ``catch``.
    """
    catch = catch or str(traj.scenario.get("catch", "rest"))
    if catch not in ("rest", "impact"):
        raise InvalidParameter(f"catch must be 'rest' or 'impact', got {catch!r}")
    edge_cls = RestCatch if catch == "rest" else ImpactCatch
    if controller.n_phases != traj.n_phases:
        raise InvalidParameter(f"controller has {controller.n_phases} phases, the plan "
                               f"{traj.n_phases}")
    plant = plant or Plant.of(traj)
    noise = noise or Noise()
    x = np.asarray(controller.start_state(0) if x0 is None else x0, dtype=float).copy()
    outcomes, starts, t_global = [], [], float(traj.time[0])
    for p in range(traj.n_phases):
        robot = plant.rooted(traj.grip_hand[p])
        s = traj.phase_slice(p)
        knots = traj.time[s] - traj.time[s.start]
        grip, target = (int(i) for i in traj.phase_bars[p])
        def control(t: float, xm: NDArray[np.float64], p: int = p) -> NDArray[np.float64]:
            return controller.control(p, t, xm)

        out = simulate_phase(
            robot, x, control, float(knots[-1]),
            traj.bars[target] - traj.bars[grip], index=p,
            damping=damping_vector(robot, dict(plant.damping)), options=options,
            noise=Noise(noise.torque, noise.angle, noise.velocity, noise.dt, noise.seed + p),
            breaks=knots)
        outcomes.append(out)
        starts.append(t_global)
        t_global += out.end_time
        if not out.caught:
            break
        if p + 1 < traj.n_phases:
            nxt = plant.rooted(traj.grip_hand[p + 1])
            x = edge_cls(robot, nxt, RootSwap.between(robot, nxt)).apply(out.x[-1])
            x[: nxt.nq] = wrap_angle(x[: nxt.nq])
    return SimResult(tuple(outcomes), traj.n_phases, tuple(starts))
