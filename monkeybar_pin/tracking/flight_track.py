"""Flight phases in the hybrid simulator and the tracking controllers.

A flight is simulated and tracked on the floating robot: the robot rooted at the
hand that released, with the free planar root model of
:func:`~monkeybar_pin.robot.dynamics.free_root_model` as its Pinocchio model and the
actuation ``S_f`` (two unactuated root rows), so that the phase machinery (numeric
``pinocchio.aba``, catch events on the free hand, ABA derivatives for TVLQR) runs on
it unchanged. The swing before a flight runs to its scheduled time and releases
(:class:`~monkeybar_pin.ocp.transcription.flight_edges.ReleaseEdge`); the flight ends when the free
hand meets the target bar, and the inelastic impact of
:class:`~monkeybar_pin.ocp.transcription.flight_edges.FlightCatch` on the plant starts the next
swing.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.ocp.planning.flight_assemble import phase_kinds
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription.flight_edges import FlightCatch, ReleaseEdge
from monkeybar_pin.ocp.transcription.schemes import cubic_hermite
from monkeybar_pin.robot.dynamics import free_actuation, free_root_model
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.rerooting import RootSwap


def floating(robot: Robot) -> Robot:
    """``robot`` (rooted at the hand that released) as a floating chain.

    The same robot with the free planar root model and ``S_f``: ``q = [x, z, q]``, the
    released hand relative to the release bar [m], then the robot's joints.
    """
    return replace(robot, model=free_root_model(robot), actuation=free_actuation(robot))


def flight_sampler(traj: Trajectory, p: int) -> Callable[[float], NDArray[np.float64]]:
    """``sample(t) = [q_f, v_f, u]`` of flight phase ``p`` at plan time ``t`` [s].

    The joints by the plan's own interpolant (:meth:`Trajectory.sample`), the root by
    the cubic Hermite of :attr:`Trajectory.flight_root` (positions with the velocities
    as slopes, velocities with the accelerations).
    """
    s = traj.phase_slice(p)
    t_knots, root = traj.time[s], traj.flight_root[s]

    def sample(t: float) -> NDArray[np.float64]:
        k = int(np.clip(np.searchsorted(t_knots, t, side="right") - 1, 0, len(t_knots) - 2))
        h = t_knots[k + 1] - t_knots[k]
        r = (t - t_knots[k]) / h
        xz = cubic_hermite(r, h, root[k, :2], root[k + 1, :2], root[k, 2:4], root[k + 1, 2:4])
        vxz = cubic_hermite(r, h, root[k, 2:4], root[k + 1, 2:4], root[k, 4:], root[k + 1, 4:])
        q, v, u, _ = traj.sample(t)
        return np.concatenate([xz, q, vxz, v, u])

    return sample


def kinds(traj: Trajectory) -> tuple[str, ...]:
    """``"flight"``, ``"release"`` (the swing before a flight) or ``"swing"`` per phase."""
    base = phase_kinds(traj)
    return tuple("release" if k == "swing" and p + 1 < len(base) and base[p + 1] == "flight"
                 else k for p, k in enumerate(base))


def flight_plant(robot: Robot, damping: NDArray[np.float64] | None, kind: str,
                 ) -> tuple[Robot, NDArray[np.float64] | None]:
    """The plant of a phase of ``kind`` (floating in a flight) and its joint damping."""
    if kind != "flight":
        return robot, damping
    return floating(robot), None if damping is None else np.r_[0.0, 0.0, damping]


def reset(robot: Robot, nxt: Robot, kind: str, x: NDArray[np.float64],
          edge_cls: type) -> NDArray[np.float64]:
    """The next phase's start from the end ``x`` of a phase of ``kind`` (angles not wrapped).

    A swing's catch applies the plan's reset edge ``edge_cls``, a release the
    :class:`~monkeybar_pin.ocp.transcription.flight_edges.ReleaseEdge` (the coordinates change,
    nothing else), the end of a flight the inelastic impact of
    :class:`~monkeybar_pin.ocp.transcription.flight_edges.FlightCatch`, all on the plant
    (``robot`` rooted at the grip of the phase, ``nxt`` at the next one's).
    """
    if kind == "release":
        qf, vf = ReleaseEdge(robot).apply(x[:robot.nq], x[robot.nq:])
        return np.concatenate([qf, vf])
    if kind == "flight":
        catch = FlightCatch(robot, nxt, RootSwap.between(robot, nxt))
        nf = robot.nq + 2
        q, v = catch.apply(x[:nf], x[nf:])
        return np.concatenate([q, v])
    return np.asarray(edge_cls(robot, nxt, RootSwap.between(robot, nxt)).apply(x), dtype=float)
