"""Flight phases of ricochetal brachiation: both hands free, a floating planar chain.

A flight phase uses the free planar root model of the robot that has just released
its bar (``dynamics_of(robot, free_root=True)``, or its parametric twin with the link
parameters as NLP parameters): ``q_f = [x, z, q]`` with ``(x, z)`` the released
hand's position relative to the release bar in plane coordinates [m] and ``q`` the
robot's own joint angles [rad]. No force but gravity acts on the chain, so its
centre of mass is ballistic; the joint torques (``S tau``, the grip row passive)
only shape the posture. The phase ends when the free hand reaches the target bar
(an equality constraint), where :class:`~monkeybar_pin.ocp.transcription.flight_edges.FlightCatch`
applies the inelastic impact of the catch.

:func:`add_flight` writes a flight into an :class:`~monkeybar_pin.ocp.transcription.nlp.NLP` with
the phase's own collocation scheme and :func:`extract_flight` reads its arrays out of a
solution; :mod:`~monkeybar_pin.ocp.result.flight_result` makes them a verified
:class:`~monkeybar_pin.ocp.result.flight_result.FlightResult`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.transcription.nlp import NLP
from monkeybar_pin.ocp.transcription.phase_bounds import torque_bounds
from monkeybar_pin.ocp.transcription.problem import Transcription
from monkeybar_pin.ocp.transcription.schemes import Scheme, get_scheme
from monkeybar_pin.robot.dynamics import free_actuation, gravity
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.parametric import (
    expand_theta,
    nonzero_parameters,
    parametric_dynamics_of,
    theta_mask,
    topology_key,
)


def flight_knots(robot: Robot, dt: float) -> int:
    """Knots of a flight from the robot's scales: its fall time over its reach.

    ``T = sqrt(2 reach / g)`` [s] (0.64 s for a 2 m reach) at the nominal step ``dt``
    [s], at least 5 knots.
    """
    return max(5, int(round(math.sqrt(2.0 * robot.reach / gravity(robot)) / dt)) + 1)


@dataclass(frozen=True, eq=False)
class FlightSpec:
    """One flight: the robot that released a bar flies until its free hand meets a target.

    Attributes:
        robot: The robot rooted at the hand that released (its free-root model flies).
        target: Target bar relative to the release bar, plane coordinates (x, z) [m].
        knots: Number of knots N; >= 3.
        index: Phase index in the traverse (error messages).
        dt_goal: Nominal step [s] (``None``: the transcription's).
        steps: Nominal step per interval [s] of a refined mesh, or ``None``.
        origin: The release bar in the layout (x, z) [m].
    """

    robot: Robot
    target: tuple[float, float]
    knots: int = 12
    index: int = 0
    dt_goal: float | None = None
    steps: tuple[float, ...] | None = None
    origin: tuple[float, float] = (0.0, 0.0)

    kind = "flight"

    def __post_init__(self) -> None:
        if int(self.knots) < 3:
            raise InvalidParameter(f"a flight needs at least 3 knots, got {self.knots}")
        t = np.asarray(self.target, dtype=float).ravel()
        if t.shape != (2,) or not np.all(np.isfinite(t)):
            raise InvalidParameter(f"flight target must be (x, z) [m], got {self.target!r}")
        object.__setattr__(self, "target", (float(t[0]), float(t[1])))
        if self.steps is not None and len(self.steps) != self.knots - 1:
            raise InvalidParameter(f"steps must be {self.knots - 1} time steps [s]")

    @property
    def nq(self) -> int:
        """Free-root configuration size (the robot's joints plus x, z)."""
        return self.robot.nq + 2

    @property
    def nv(self) -> int:
        """Free-root velocity size."""
        return self.robot.nv + 2


@dataclass
class FlightBlock:
    """The symbols of one flight inside an NLP (as a swing's ``PhaseBlock``).

    Attributes:
        spec: The flight.
        scheme: Its collocation scheme.
        prefix: Name prefix of its blocks.
        X: Free-root states ``[q_f, v_f]``, N x 2 (nq + 2).
        U: Knot torques, N x nu [N m].
        Um: Midpoint torques or ``None``.
        H: Steps, (N - 1) x 1 [s].
        A: Free-root accelerations at the knots, N x (nv + 2).
        Z: Interior node states (Lobatto), else empty.
        Az: Their accelerations.
        effort: ``int |tau|^2 dt`` [N^2 m^2 s].
    """

    spec: FlightSpec
    scheme: Scheme
    prefix: str
    X: ca.SX
    U: ca.SX
    Um: ca.SX | None
    H: ca.SX
    A: ca.SX
    Z: tuple[ca.SX, ...] = ()
    Az: tuple[ca.SX, ...] = ()
    effort: ca.SX = field(default_factory=lambda: ca.SX(0))


def flight_structure(spec: FlightSpec, tr: Transcription) -> tuple[object, ...]:
    """Everything a flight's expressions depend on (not its numbers)."""
    mask = "".join("1" if m else "0" for m in theta_mask(spec.robot, free_root=True))
    return ("flight", topology_key(spec.robot, True), mask, spec.robot.free_hand_frame,
            spec.knots, tr.scheme, tr.time_mode, tr.objective)


def flight_nominal_steps(spec: FlightSpec, tr: Transcription) -> NDArray[np.float64]:
    """Nominal step of each interval [s]: ``steps``, else ``dt_goal``."""
    if spec.steps is not None:
        return np.asarray(spec.steps, dtype=float)
    dt = tr.step if spec.dt_goal is None else spec.dt_goal
    return np.full(spec.knots - 1, float(dt))


def flight_numbers(nlp: NLP, spec: FlightSpec, tr: Transcription, prefix: str) -> None:
    """Write the numbers of ``spec`` (parameters, bounds, default guess) into its blocks."""
    robot = spec.robot
    steps = flight_nominal_steps(spec, tr)
    dt = tr.step if spec.dt_goal is None else spec.dt_goal
    nlp.set_parameter(f"{prefix}/theta", nonzero_parameters(robot, free_root=True))
    nlp.set_parameter(f"{prefix}/target", spec.target)
    nlp.set_parameter(f"{prefix}/dt_goal", dt)
    nlp.set_parameter(f"{prefix}/steps", steps)
    nlp.set_parameter(f"{prefix}/weights", tr.weights.values())
    limits = torque_bounds(np.asarray(robot.torque_limits, dtype=float))
    nlp.set_bounds(f"{prefix}/x", -np.inf, np.inf, 0.0)
    nlp.set_bounds(f"{prefix}/u", -limits, limits, 0.0)
    if get_scheme(tr.scheme_name).uses_midpoint:
        nlp.set_bounds(f"{prefix}/um", -limits, limits, 0.0)
    nlp.set_bounds(f"{prefix}/h", steps / 2, 2 * steps, steps)


def add_flight(nlp: NLP, spec: FlightSpec, tr: Transcription, prefix: str) -> FlightBlock:
    """Write one flight into ``nlp``: free-root DIRCOL, catch at the target, cost.

    The dynamics are the explicit free-root ABA of the bridge (whatever
    ``tr.dynamics``); the steps are one per interval (whatever ``tr.time_mode``).
    The cost is the torque term of the phase's objective (``quadratic``: ``R_tau``
    times the effort over ``dt_goal`` plus the step drift; ``effort``: the effort plus
    the drift; ``min_time``: the duration plus ``R_tau`` times the effort): joint
    angles of a floating chain have no hanging pose to be weighted against.
    """
    robot = spec.robot
    sym = parametric_dynamics_of(robot, free_root=True)
    scheme = get_scheme(tr.scheme_name)
    nqf, nu, n = spec.nq, robot.nu, spec.knots
    Sf = ca.DM(free_actuation(robot))
    key = flight_structure(spec, tr)
    nlp.structure.append(key)
    marks = nlp.marks()
    mask = theta_mask(robot, free_root=True)
    theta = expand_theta(nlp.parameter(f"{prefix}/theta", sum(mask), 1), mask)
    p_target = nlp.parameter(f"{prefix}/target", 2, 1)
    p_dt = nlp.parameter(f"{prefix}/dt_goal", 1, 1)
    p_steps = nlp.parameter(f"{prefix}/steps", n - 1, 1)
    p_w = nlp.parameter(f"{prefix}/weights", 6, 1)
    X = nlp.variable(f"{prefix}/x", n, 2 * nqf)
    U = nlp.variable(f"{prefix}/u", n, nu)
    Um = nlp.variable(f"{prefix}/um", n - 1, nu) if scheme.uses_midpoint else None
    H = nlp.variable(f"{prefix}/h", n - 1, 1)

    def accel(name: str, rows: int, Xs: ca.SX, Us: ca.SX) -> ca.SX:
        return sym.ddq.map(rows)(Xs[:, :nqf].T, Xs[:, nqf:].T, Sf @ Us.T, theta).T

    A = accel("a", n, X, U)
    F = ca.horzcat(X[:, nqf:], A)
    col = scheme.collocate(nlp, prefix, X, U, Um, F, ca.repmat(H, 1, 2 * nqf), accel)
    nlp.constrain(f"{prefix}/defect", col.defects)
    hand = ca.mtimes(ca.DM(np.vstack([robot.plane.horizontal, robot.plane.vertical])),
                     sym.frame(robot.free_hand_frame).p(X[-1, :nqf].T, theta))
    nlp.constrain(f"{prefix}/catch", hand - p_target)
    usq = ca.sum2(U * U)
    umsq = ca.sum2(Um * Um) if Um is not None else None
    effort = ca.SX(0)
    for k in range(n - 1):
        effort += scheme.quadrature(usq[k], usq[k + 1], None if umsq is None else umsq[k], H[k])
    w_tau, w_dt = p_w[2], p_w[3]
    drift = 0.5 * w_dt * ca.sumsqr(H - p_steps)
    if tr.objective == "min_time":
        nlp.minimize(ca.sum1(H) + w_tau * effort)
    elif tr.objective == "effort":
        nlp.minimize(effort + drift)
    else:
        nlp.minimize(0.5 * w_tau * effort / p_dt + drift)
    nlp.close_segment(key, marks)
    flight_numbers(nlp, spec, tr, prefix)
    return FlightBlock(spec, scheme, prefix, X, U, Um, H, A, col.Z, col.Az, effort)


def extract_flight(nlp: NLP, block: FlightBlock, w: NDArray[np.float64]) -> dict[str, Any]:
    """Numeric arrays of a flight out of a solution vector ``w``."""
    nqf = block.spec.nq
    outs = [block.X, block.U, block.H, block.A]
    if block.Um is not None:
        outs.append(block.Um)
    outs += [ca.horzcat(z, a) for z, a in zip(block.Z, block.Az, strict=True)]
    prob = nlp.problem()
    vals = [np.array(v) for v in ca.Function("extract", [prob["x"], prob["p"]], outs)(
        w, nlp.bounds()["p"])]
    X, U, H, A = vals[:4]
    h = H.ravel()
    first = 5 if block.Um is not None else 4
    return {"q": X[:, :nqf], "v": X[:, nqf:], "tau": U, "h": h, "a": A,
            "tau_mid": vals[4] if block.Um is not None else None,
            "stages": np.stack(vals[first:], axis=1) if block.Z else None,
            "time": np.concatenate([[0.0], np.cumsum(h)])}
