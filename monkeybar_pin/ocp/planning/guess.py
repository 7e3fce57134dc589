"""Initial guesses for DIRCOL phases: noise (the paper), straight line, warm start."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.transcription.dircol import PhaseBlock
from monkeybar_pin.ocp.transcription.nlp import NLP
from monkeybar_pin.ocp.transcription.schemes import cubic_hermite
from monkeybar_pin.robot.model import Robot

GUESS_KINDS = ("auto", "noise", "linear", "pump")


@dataclass(frozen=True, eq=False)
class WarmStart:
    """A phase's arrays from an earlier solution, used as the initial guess of a new solve.

    Attributes:
        x: Knot states ``[q, v]``, N x (nq + nv) [rad, rad/s].
        u: Knot torques, N x nu [N m].
        um: Midpoint torques, (N - 1) x nu [N m], or ``None``.
        h: Steps, N - 1 [s], or ``None``.
        a: Knot accelerations, N x nv [rad/s^2] (shapes the interior-node guess), or ``None``.
        stages: Interior node ``[q, v, a]``, (N - 1) x m x (nq + 2 nv), from a solution of
            the same scheme (used as is when given), or ``None``.
    """

    x: NDArray[np.float64]
    u: NDArray[np.float64]
    um: NDArray[np.float64] | None = None
    h: NDArray[np.float64] | None = None
    a: NDArray[np.float64] | None = None
    stages: NDArray[np.float64] | None = None


@lru_cache(maxsize=256)
def wrap_centre(robot: Robot) -> NDArray[np.float64]:
    """Angles [rad] the catch poses and the phases' starts are wrapped around.

    Zero, except for a robot whose zero pose stands upright (its centre of mass above
    the grip, as CAD exports of pendulums are drawn): pi on the grip angle, so that
    hanging poses lie in (0, 2 pi] and do not straddle the wrap (a straight line
    between two of them would swing the robot over the bar).
    """
    com = pin.centerOfMass(robot.model, robot.model.createData(), np.zeros(robot.nq))
    upright = float((com - robot.plane.origin) @ robot.plane.vertical) > 0.0
    centre = np.zeros(robot.nq)
    centre[0] = np.pi if upright else 0.0
    centre.flags.writeable = False
    return centre


def wrapped(robot: Robot, q: ArrayLike) -> NDArray[np.float64]:
    """``q`` [rad] wrapped to within pi of :func:`wrap_centre` (upper end included)."""
    centre = wrap_centre(robot)
    return (np.asarray(q, dtype=float) - centre + np.pi) % (2 * np.pi) - np.pi + centre


def goal_configuration(robot: Robot, target: ArrayLike, *, iterations: int = 50,
                       ) -> NDArray[np.float64]:
    """A configuration putting the free hand at ``target`` (plane coords, rel. to grip) [rad].

    Of the catch poses :func:`goal_configurations` finds, the one with the lowest
    shoulder (the natural hanging pose).
    """
    return goal_configurations(robot, target, iterations=iterations)[0].copy()


def goal_configurations(robot: Robot, target: ArrayLike, *, iterations: int = 50,
                        ) -> tuple[NDArray[np.float64], ...]:
    """Every distinct catch pose putting the free hand at ``target`` [rad], hanging first.

    Damped Gauss-Newton on numeric Pinocchio kinematics from a few starts; the
    solutions within the model's position limits (where a joint has a range; angles
    wrapped by :func:`wrapped`) are sorted by shoulder height, lowest first: for a two-link
    robot, the hanging and the flipped elbow branch.
    Results are memoised per robot and target (read-only arrays).

    Raises:
        InvalidParameter: If no start reaches the target.
    """
    t = np.asarray(target, dtype=float).ravel()
    return _goal_configurations(robot, float(t[0]), float(t[1]), iterations)


@lru_cache(maxsize=256)
def _goal_configurations(robot: Robot, tx: float, tz: float, iterations: int,
                         ) -> tuple[NDArray[np.float64], ...]:
    model, data = robot.model, robot.model.createData()
    hand = robot.frame_id(robot.free_hand_frame)
    shoulder = robot.frame_id(robot.shoulder_frame) if robot.shoulder_frame else None
    rows = np.vstack([robot.plane.horizontal, robot.plane.vertical])
    target = np.array([tx, tz])

    def error(q: NDArray[np.float64]) -> NDArray[np.float64]:
        pin.framesForwardKinematics(model, data, q)
        return rows @ (data.oMf[hand].translation - robot.plane.origin) - target

    found: list[tuple[bool, float, int, NDArray[np.float64]]] = []
    lower, upper = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    for q in _ik_seeds(robot):
        for _ in range(iterations):
            err = error(q)
            if np.linalg.norm(err) < 1e-14:
                break
            J = rows @ pin.computeFrameJacobian(model, data, q, hand,
                                                pin.LOCAL_WORLD_ALIGNED)[:3]
            q = q - np.linalg.solve(J.T @ J + 1e-12 * np.eye(robot.nq), J.T @ err)
        if np.linalg.norm(error(q)) > 1e-8:
            continue
        q = wrapped(robot, q)
        bounded = lower < upper  # lower = upper = 0 is how many files leave limits unset
        outside = bool(np.any(bounded & ((q < lower) | (q > upper))))
        at = _shoulder_xz(robot, q) if shoulder is not None else None
        height = 0.0 if at is None else float(at[1])
        side = 0 if at is None else _side(target, at)
        if all(np.max(np.abs(q - other)) > 1e-6 for _, _, _, other in found):
            found.append((outside, height, side, q))
    if not found:
        raise InvalidParameter(f"no configuration reaches target {(tx, tz)}")
    # Poses within the position limits first; if none is, the others are still the
    # goals (the planner's diagnosis names the joint limits when no plan holds them).
    if any(not item[0] for item in found):
        found = [item for item in found if not item[0]]
    found.sort(key=lambda item: item[1])
    if shoulder is not None:  # one pose per branch: the lowest shoulder on each side
        lowest: dict[int, tuple[bool, float, int, NDArray[np.float64]]] = {}
        for item in found:
            lowest.setdefault(item[2], item)
        found = [item for item in found if lowest[item[2]] is item]
    for item in found:
        item[3].flags.writeable = False
    return tuple(item[3] for item in found)


def _shoulder_xz(robot: Robot, q: ArrayLike) -> NDArray[np.float64]:
    """The shoulder frame's plane position relative to the grip [m] (the robot has one)."""
    assert robot.shoulder_frame is not None
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, np.asarray(q, dtype=float))
    rows = np.vstack([robot.plane.horizontal, robot.plane.vertical])
    return rows @ (data.oMf[robot.frame_id(robot.shoulder_frame)].translation
                   - robot.plane.origin)


def shoulder_side(robot: Robot, target: ArrayLike, q: ArrayLike) -> int:
    """Which side of the bar line (grip to ``target``) the shoulder is on at ``q``.

    -1 below the line (for a target ahead: the hanging side), +1 above it, 0 on it
    within 1e-9 of the reach, or for a robot without a shoulder frame. This is the
    catch pose's branch: a two-link robot's two elbow branches lie on either side;
    the catch poses of a redundant (three or more links) robot form a continuum,
    and its members on one side are one branch.
    """
    if not robot.shoulder_frame:
        return 0
    return _side(target, _shoulder_xz(robot, q))


def _side(target: ArrayLike, s: NDArray[np.float64]) -> int:
    """:func:`shoulder_side` of a shoulder at plane position ``s`` [m]."""
    t = np.asarray(target, dtype=float).ravel()
    cross = float(t[0] * s[1] - t[1] * s[0])
    scale = max(float(np.hypot(t[0], t[1])) * float(np.hypot(s[0], s[1])), 1e-12)
    if abs(cross) <= 1e-9 * scale:
        return 0
    return 1 if cross > 0 else -1


def _ik_seeds(robot: Robot) -> list[NDArray[np.float64]]:
    """Starts of the goal search: the two-link elbow-up and elbow-down pairs.

    With three or more joints, also the same with the middle joints straight (a tail
    or a third arm hanging). A robot whose zero pose stands upright
    (:func:`wrap_centre`) is searched from the same pairs turned over first.
    """
    nq = robot.nq
    pairs = ([0.5, 1.0], [-0.5, -1.0], [1.0, -1.0], [-1.0, 1.0])
    seeds = [np.resize(np.asarray(p, dtype=float), nq) for p in pairs]
    if nq > 2:
        seeds += [np.r_[a, np.zeros(nq - 2), b] for a, b in pairs]
    centre = wrap_centre(robot)
    return [s + centre for s in seeds] + seeds if np.any(centre) else seeds


def seed_guess(nlp: NLP, block: PhaseBlock, kind: str = "noise", seed: int = 0,
               noise: float = 0.1, q0: ArrayLike | None = None,
               goal: ArrayLike | None = None, swings: int = 1) -> None:
    """Set the initial guess of ``block``'s variables in ``nlp``.

    Args:
        nlp: The NLP holding the block.
        block: The phase.
        kind: ``"auto"``: ``"noise"`` for a swing-up from a dead hang (a straight
            line from the equilibrium converges slowly), ``"linear"`` otherwise;
            ``"noise"``: zeros plus seeded Gaussian noise (the paper);
            ``"linear"``: straight-line interpolation of the angles from the start to
            a goal configuration, constant velocity; ``"pump"``: the straight line
            with a growing oscillation of the grip angle superposed (``swings``
            periods, an energy-pumping motion for a multi-swing step).
        seed: Random seed of the noise.
        noise: Standard deviation of the noise (rad, rad/s, N m).
        q0: Expected start angles [rad] when the phase's start is not fixed
            (a phase-graph edge supplies it).
        goal: Catch pose of the linear and pump guesses [rad] (default: the
            hanging pose, :func:`goal_configuration`).
        swings: Oscillation periods of the pump guess.
    """
    spec, robot = block.spec, block.spec.robot
    n, nq, nv, nu = spec.knots, robot.nq, robot.nv, robot.nu
    rng = np.random.default_rng(seed)
    if spec.start is not None:
        q0 = spec.start[0]
    q0 = np.zeros(nq) if q0 is None else np.asarray(q0, dtype=float)
    if kind == "auto":
        dead_hang = spec.start is not None and not np.any(np.concatenate(spec.start))
        kind = "noise" if dead_hang else "linear"
    if kind == "noise":
        x = rng.normal(0.0, noise, (n, nq + nv))
        u = rng.normal(0.0, noise, (n, nu))
    elif kind in ("linear", "pump"):
        qg = goal_configuration(robot, spec.target) if goal is None else np.asarray(goal)
        s = np.linspace(0.0, 1.0, n)[:, None]
        duration = (n - 1) * float(nlp.parameter_value(f"{block.prefix}/dt_goal")[0])
        q, qdot = q0 + s * (qg - q0), np.repeat(((qg - q0) / duration)[None], n, 0)
        if kind == "pump":
            phase = 2 * np.pi * swings * s[:, 0]
            q[:, 0] += 0.6 * s[:, 0] * np.sin(phase)
            qdot[:, 0] += 0.6 * (np.sin(phase) + phase * np.cos(phase)) / duration
        x = np.hstack([q, qdot])
        u = np.zeros((n, nu))
    else:
        raise InvalidParameter(f"unknown guess kind {kind!r}; choose one of {GUESS_KINDS}")
    if spec.start is not None:
        x[0] = np.concatenate(spec.start)
    elif kind in ("linear", "pump"):
        x[0, :nq] = q0
    nlp.set_guess(f"{block.prefix}/x", x)
    nlp.set_guess(f"{block.prefix}/u", u)
    if block.Um is not None:
        nlp.set_guess(f"{block.prefix}/um", rng.normal(0.0, noise, (n - 1, nu))
                      if kind == "noise" else np.zeros((n - 1, nu)))
    _interior_guess(nlp, block, x)


def _interior_guess(nlp: NLP, block: PhaseBlock, x: NDArray[np.float64],
                    h: NDArray[np.float64] | None = None,
                    a: NDArray[np.float64] | None = None) -> None:
    """Guess the interior node states (Lobatto IIIA) between the knot guesses ``x``.

    With steps ``h`` and knot accelerations ``a``, the cubic Hermite through the
    knots (the Hermite-Simpson interpolant); otherwise linear interpolation.
    """
    nq = block.spec.robot.nq
    x0, x1 = x[:-1], x[1:]
    for i, c in enumerate(block.scheme.interior):
        if h is not None and a is not None:
            hh = np.asarray(h, dtype=float).reshape(-1, 1)
            f0 = np.hstack([x0[:, nq:], a[:-1]])
            f1 = np.hstack([x1[:, nq:], a[1:]])
            z = cubic_hermite(c, hh, x0, x1, f0, f1)
        else:
            z = (1 - c) * x0 + c * x1
        nlp.set_guess(f"{block.prefix}/z{i}", z)


def warm_guess(nlp: NLP, block: PhaseBlock, warm: WarmStart) -> None:
    """Use an earlier solution as the guess of ``block``'s variables in ``nlp``.

    Raises:
        InvalidParameter: If the states do not have the block's knots and size.
    """
    x, u, um, h, a, stages = warm.x, warm.u, warm.um, warm.h, warm.a, warm.stages
    spec = block.spec
    x = np.asarray(x, dtype=float)
    if x.shape != (spec.knots, spec.robot.nq + spec.robot.nv):
        raise InvalidParameter(f"warm-start states must be {spec.knots} x "
                               f"{spec.robot.nq + spec.robot.nv}, got {x.shape}")
    nlp.set_guess(f"{block.prefix}/x", x)
    nlp.set_guess(f"{block.prefix}/u", u)
    if block.Um is not None and um is not None:
        nlp.set_guess(f"{block.prefix}/um", um)
    if h is not None:
        h = np.asarray(h, dtype=float).ravel()
        names = [b.name for b in nlp.variables]
        if f"{block.prefix}/h" in names:
            nlp.set_guess(f"{block.prefix}/h", h)
        else:
            nlp.set_guess(f"{block.prefix}/T", h.sum())
    if not block.Z:
        return
    width = spec.robot.nq + spec.robot.nv
    st = None if stages is None else np.asarray(stages, dtype=float)
    if st is not None and st.shape[:2] == (spec.knots - 1, len(block.Z)):
        for i in range(len(block.Z)):
            nlp.set_guess(f"{block.prefix}/z{i}", st[:, i, :width])
        return
    _interior_guess(nlp, block, x, None if h is None else np.asarray(h, dtype=float).ravel(),
                    None if a is None else np.asarray(a, dtype=float))
