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

from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import partial

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin._checks import check_fields, check_finite, check_nonneg, check_positive
from monkeybar_pin._fields import check_types
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription.edges import CATCH_EDGES
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.tracking.flight_track import flight_plant, kinds, reset
from monkeybar_pin.tracking.noise import Noise
from monkeybar_pin.tracking.plant import Plant
from monkeybar_pin.tracking.protocols import Control, Controller, Recoverer
from monkeybar_pin.tracking.results import PhaseOutcome, SimResult
from monkeybar_pin.tracking.sampling import SampledLoop
from monkeybar_pin.tracking.tvlqr import damping_vector, wrap_angle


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
        control_dt: Zero-order-hold control period [s]; 0 evaluates the controller
            continuously (at every integrator stage).
        delay: Sensor delay [s]: each sample sees the state this long before it
            (needs ``control_dt > 0``).
        torque_lag: Time constant of a first-order torque response [s] (needs
            ``control_dt > 0``).
    """

    capture_radius: float = 0.02
    overrun: float = 0.3
    method: str = "DOP853"
    rtol: float = 1e-9
    atol: float = 1e-9
    max_step: float = 0.02
    control_dt: float = 0.0
    delay: float = 0.0
    torque_lag: float = 0.0

    def __post_init__(self) -> None:
        check_types(self)
        check_fields(self, ("capture_radius", "overrun", "rtol", "atol"), check_finite,
                     "SimOptions")
        catch = "capture_radius must be > 0 m and overrun >= 0 s"
        check_fields(self, ("capture_radius",), check_positive, message=catch)
        check_fields(self, ("overrun",), check_nonneg, message=catch)
        check_fields(self, ("rtol", "atol", "max_step"), check_positive,
                     message="rtol, atol and max_step must be > 0")
        check_fields(self, ("control_dt", "delay", "torque_lag"), check_nonneg)
        if self.control_dt == 0.0 and max(self.delay, self.torque_lag) > 0.0:
            raise InvalidParameter("a sensor delay or torque lag needs sampled control: "
                                   "set control_dt > 0 s")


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


Event = Callable[[float, NDArray[np.float64]], float]


def _catch_events(hand: _Hand, r: float) -> dict[str, Event]:
    """Terminal ``solve_ivp`` events of a catch attempt, by the reason they report.

    ``closest_approach``: inside the radius ``r`` [m], the hand stops approaching;
    ``late``: the hand enters the radius; ``passed_bar``: outside the radius, the
    hand crosses the line through the bar across the swing direction.
    """
    direction = hand.target / max(float(np.linalg.norm(hand.target)), 1e-12)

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
    return {"closest_approach": closest, "late": entry, "passed_bar": passing}


@dataclass(frozen=True)
class _Ending:
    """How the integration of a phase stopped: caught or not, why, and when [s]."""

    caught: bool
    reason: str
    time: float
    scheduled_error: float


class _PhaseRun:
    """One phase of the plant under a controller: dynamics, catch events, integration."""

    def __init__(self, robot: Robot, control: Control, duration: float,
                 target: ArrayLike | None, damping: NDArray[np.float64] | None,
                 options: SimOptions, noise: Noise) -> None:
        self.robot, self.control, self.damping, self.opt = robot, control, damping, options
        self.data = robot.model.createData()
        self.limits = np.asarray(robot.torque_limits, dtype=float)
        self.T = float(duration)
        self.end = self.T + (options.overrun if target is not None else 0.0)
        self.hand = _Hand(robot, np.zeros(2) if target is None else np.asarray(target,
                                                                               dtype=float))
        self.draws = noise.draw(self.end, robot.nu, robot.nq)
        self.events = (_catch_events(self.hand, options.capture_radius)
                       if target is not None else None)
        self.loop = (SampledLoop(control, self.limits, options.control_dt, options.delay,
                                 options.torque_lag, self.draws)
                     if options.control_dt > 0.0 else None)

    def applied(self, s: float, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Torques [N m] the plant gets at ``s`` [s]: measured, saturated, noisy."""
        i = self.draws.row(s)
        if self.loop is not None:
            u = self.loop.held(s)
        else:
            xm = x + self.draws.sense[i] if self.draws.sense is not None else x
            u = np.clip(self.control(s, xm), -self.limits, self.limits)
        return u + self.draws.torque[i] if self.draws.torque is not None else u

    def rhs(self, s: float, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """``xdot = [v, aba(q, v, S u - damping v)]``."""
        nq = self.robot.nq
        tau = self.robot.actuation @ self.applied(s, x)
        if self.damping is not None:
            tau = tau - self.damping * x[nq:]
        return np.concatenate([x[nq:], pin.aba(self.robot.model, self.data, x[:nq], x[nq:],
                                               tau)])

    def cuts(self, breaks: ArrayLike) -> NDArray[np.float64]:
        """Segment ends [s]: the breaks, the noise periods, T and the end of the run."""
        grid = self.loop.grid(self.end) if self.loop is not None else ()
        cuts = np.unique(np.r_[0.0, np.asarray(breaks, dtype=float), self.draws.grid, grid,
                               self.T, self.end])
        return cuts[(cuts >= 0.0) & (cuts <= self.end)]

    def integrate(self, x0: ArrayLike, breaks: ArrayLike, index: int,
                  ) -> tuple[list[float], list[NDArray[np.float64]], _Ending]:
        """Integrate segment by segment until a catch, a miss or the end of the run.

        Raises:
            InvalidParameter: The integrator failed.
        """
        ts, xs = [0.0], [np.asarray(x0, dtype=float).copy()]
        x = xs[0]
        events = self.events
        ending = _Ending(False, "no_target" if events is None else "overrun", self.end,
                         float("nan"))
        cuts = self.cuts(breaks)
        loop = self.loop
        if loop is not None:
            loop.start(x)
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            if loop is not None:
                loop.sample(a, x)
            active = None if events is None else (
                [events["closest_approach"]] if b <= self.T
                else [events["late"], events["passed_bar"]])
            from scipy.integrate import solve_ivp  # 0.4 s to import: loaded on first use

            sol = solve_ivp(self.rhs, (a, b), x, method=self.opt.method, rtol=self.opt.rtol,
                            atol=self.opt.atol, max_step=self.opt.max_step, events=active,
                            dense_output=loop is not None and loop.needs_history)
            if sol.status == -1:
                raise InvalidParameter(f"integration failed in phase {index} at s = "
                                       f"{a:.4f} s: {sol.message}")
            if loop is not None:
                loop.record(a, sol.sol)
            ts.extend(sol.t[1:])
            xs.extend(sol.y.T[1:])
            x = sol.y[:, -1]
            if sol.status == 1:
                assert events is not None and active is not None
                which = [k for k, te in enumerate(sol.t_events) if len(te)][0]
                reason = next(k for k, ev in events.items() if ev is active[which])
                return ts, xs, _Ending(reason != "passed_bar", reason,
                                       float(sol.t_events[which][0]), ending.scheduled_error)
            if events is not None and b == self.T:
                scheduled = self.hand.distance(x)
                ending = _Ending(False, ending.reason, ending.time, scheduled)
                if scheduled < self.opt.capture_radius:
                    return ts, xs, _Ending(True, "scheduled", self.T, scheduled)
        return ts, xs, ending

    def outcome(self, index: int, ts: list[float], xs: list[NDArray[np.float64]],
                ending: _Ending) -> PhaseOutcome:
        """The phase outcome, with torques and hand distances along the steps."""
        time, X = np.array(ts), np.array(xs)
        U = np.array([self.applied(s, xk) for s, xk in zip(time, X, strict=True)])
        targeted = self.events is not None
        dist = (np.array([self.hand.distance(xk) for xk in X]) if targeted
                else np.full(len(time), np.nan))
        hand_error = float(dist[-1]) if ending.caught else float("nan")
        scheduled_error = (float(dist[-1]) if np.isnan(ending.scheduled_error)
                           else ending.scheduled_error)
        return PhaseOutcome(index, ending.caught, ending.reason, ending.time, self.T,
                            hand_error, scheduled_error,
                            float(np.nanmin(dist)) if targeted else float("nan"),
                            float(np.abs(U).max()) if U.size else 0.0, time, X, U, dist)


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

    Raises:
        InvalidParameter: The integrator failed.
    """
    run = _PhaseRun(robot, control, duration, target, damping, options or SimOptions(),
                    noise or Noise())
    ts, xs, ending = run.integrate(x0, breaks, index)
    return run.outcome(index, ts, xs, ending)


def simulate(traj: Trajectory, controller: Controller, plant: Plant | None = None, *,
             x0: ArrayLike | None = None, options: SimOptions | None = None,
             noise: Noise | None = None, catch: str | None = None,
             recovery: Recoverer | None = None) -> SimResult:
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
        recovery: On a miss, asked for a new swing to the same bar from the state
            at the miss (the grip is kept), up to ``recovery.attempts`` times, each
            from the miss of the one before (``attempt`` 0, 1, ...).

    Returns:
        The outcome of every phase run (the run stops at the first unrecovered
        miss); the missed attempts that were retried in ``SimResult.missed``.

    Raises:
        InvalidParameter: The controller and the plan disagree on the phases, or an
            unknown ``catch``.
    """
    catch = catch or str(traj.scenario.get("catch", "rest"))
    if catch not in CATCH_EDGES:
        raise InvalidParameter(f"catch must be {' or '.join(map(repr, CATCH_EDGES))}, "
                               f"got {catch!r}")
    edge_cls = CATCH_EDGES[catch]
    if controller.n_phases != traj.n_phases:
        raise InvalidParameter(f"controller has {controller.n_phases} phases, the plan "
                               f"{traj.n_phases}")
    plant = plant or Plant.of(traj)
    noise = noise or Noise()
    x = np.asarray(controller.start_state(0) if x0 is None else x0, dtype=float).copy()
    outcomes, starts, t_global = [], [], float(traj.time[0])
    missed: list[PhaseOutcome] = []
    kind = kinds(traj) if traj.flight_root.size else ("swing",) * traj.n_phases
    for p in range(traj.n_phases):
        robot = plant.rooted(traj.grip_hand[p])
        robot, damping = flight_plant(robot, damping_vector(robot, dict(plant.damping)), kind[p])
        s = traj.phase_slice(p)
        knots = traj.time[s] - traj.time[s.start]
        grip, target = (int(i) for i in traj.phase_bars[p])
        def control(t: float, xm: NDArray[np.float64], p: int = p) -> NDArray[np.float64]:
            return controller.control(p, t, xm)

        run = partial(simulate_phase, robot, target=None if kind[p] == "release" else
                      traj.bars[target] - traj.bars[grip], index=p, damping=damping,
                      options=options)
        out = run(x, control, float(knots[-1]), breaks=knots,
                  noise=replace(noise, seed=noise.seed + p))
        if kind[p] == "release":  # runs to its scheduled time and lets go
            out = replace(out, caught=True, reason="released")
        for k in range(recovery.attempts if recovery is not None and kind[p] == "swing" else 0):
            retry = None if out.caught or recovery is None else recovery.retry(
                p, traj.grip_hand[p], out.x[-1], traj.bars[target] - traj.bars[grip], k)
            if retry is None:
                break
            missed.append(out)
            t_global += out.end_time
            out = run(out.x[-1], retry[0], retry[1], breaks=retry[2],
                      noise=replace(noise, seed=noise.seed + p + 1000 * (k + 1)))
        outcomes.append(out)
        starts.append(t_global)
        t_global += out.end_time
        if not out.caught:
            break
        if p + 1 < traj.n_phases:  # the catch, the release or the catch from flight
            nxt = plant.rooted(traj.grip_hand[p + 1])
            x = reset(plant.rooted(traj.grip_hand[p]), nxt, kind[p], out.x[-1], edge_cls)
            if kind[p] != "release":
                x[: nxt.nq] = wrap_angle(x[: nxt.nq])
    return SimResult(tuple(outcomes), traj.n_phases, tuple(starts), tuple(missed))

