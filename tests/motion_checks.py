"""Independent checks of a planned trajectory's re-integrated motion for the term tests.

Nothing here uses the terms' own functions: each phase is re-integrated from its
knots on ``pinocchio.aba`` (SciPy's DOP853, the scheme's torque interpolant), sampled
every millisecond, and the links are placed by Pinocchio's forward kinematics.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription.schemes import get_scheme
from monkeybar_pin.robot.rerooting import rooted_at


def motion(traj: Trajectory, step: float = 1e-3):
    """Per phase: the robot, and ``(q, v, tau)`` samples of its re-integrated motion."""
    source = traj.robot()
    scheme = get_scheme(traj.scheme)
    out = []
    for p in range(traj.n_phases):
        robot = rooted_at(source, traj.grip_hand[p])
        s = traj.phase_slice(p)
        q, v, tau, t = traj.q[s], traj.v[s], traj.tau[s], traj.time[s]
        mid = traj.tau_mid[s][:-1]
        data = robot.model.createData()
        qs, vs, us = [], [], []
        for k in range(len(t) - 1):
            h = t[k + 1] - t[k]
            um = mid[k] if scheme.uses_midpoint else None

            def u_of(x, k=k, h=h, um=um):
                return scheme.torque(x, h, tau[k], tau[k + 1], um)

            def f(x, y, u_of=u_of):
                a = pin.aba(robot.model, data, y[:robot.nq], y[robot.nq:],
                            robot.actuation @ u_of(x))
                return np.concatenate([y[robot.nq:], a])

            sol = solve_ivp(f, (0.0, h), np.concatenate([q[k], v[k]]), method="DOP853",
                            rtol=1e-10, atol=1e-10, dense_output=True)
            ts = np.linspace(0.0, h, max(2, int(np.ceil(h / step)) + 1))
            ys = sol.sol(ts).T
            qs.append(ys[:, :robot.nq])
            vs.append(ys[:, robot.nq:])
            us.append(np.array([u_of(x) for x in ts]))
        out.append((robot, np.vstack(qs), np.vstack(vs), np.vstack(us)))
    return out


def link_points(traj: Trajectory, step: float = 1e-3) -> list[np.ndarray]:
    """Per phase: samples x points x 2 layout positions [m] of grip, joints, free hand."""
    out = []
    bars = traj.bars
    for p, (robot, qs, _, _) in enumerate(motion(traj, step)):
        grip_bar = bars[int(traj.phase_bars[p][0])]
        data = robot.model.createData()
        pts = []
        for q in qs:
            pin.framesForwardKinematics(robot.model, data, q)
            grip = robot.plane.to_plane(data.oMf[robot.frame_id(robot.grip_frame)].translation)
            joints = [data.oMi[robot.model.getJointId(j)].translation
                      for j in robot.chain_joints[1:]]
            hand = data.oMf[robot.frame_id(robot.free_hand_frame)].translation
            xz = [robot.plane.to_plane(x) for x in (*joints, hand)]
            pts.append([grip_bar] + [grip_bar + x - grip for x in xz])
        out.append(np.array(pts))
    return out


def segment_distance(c: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of point ``c`` from segments ``a``-``b`` (arrays of points) [m]."""
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", c - a, d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
    return np.linalg.norm(c - a - t[:, None] * d, axis=1)


def min_disc_distance(traj: Trajectory, center, step: float = 1e-3) -> float:
    """Smallest distance of any link's segment from ``center`` over the motion [m]."""
    c = np.asarray(center, dtype=float)
    best = np.inf
    for pts in link_points(traj, step):
        for i in range(pts.shape[1] - 1):
            best = min(best, float(segment_distance(c, pts[:, i], pts[:, i + 1]).min()))
    return best


def peak_power(traj: Trajectory, step: float = 1e-3) -> float:
    """Largest ``|tau_j v_j|`` of any motor over the re-integrated motion [W]."""
    return max(float(np.max(np.abs(us * (vs @ robot.actuation))))
               for robot, _, vs, us in motion(traj, step))


def mechanical_work(traj: Trajectory, step: float = 1e-3) -> float:
    """``int sum_j |tau_j v_j| dt`` over the re-integrated motion [J] (trapezoid rule)."""
    total = 0.0
    for p, (robot, _, vs, us) in enumerate(motion(traj, step)):
        s = traj.phase_slice(p)
        t = traj.time[s]
        power = np.sum(np.abs(us * (vs @ robot.actuation)), axis=1)
        # samples of consecutive intervals share their end points: integrate per interval
        k0 = 0
        for k in range(len(t) - 1):
            h = t[k + 1] - t[k]
            n = max(2, int(np.ceil(h / step)) + 1)
            seg = power[k0:k0 + n]
            total += float(np.sum((seg[1:] + seg[:-1]) / 2) * h / (n - 1))
            k0 += n
    return total


def lowest_point(traj: Trajectory, step: float = 1e-3) -> float:
    """Lowest layout height of the grip, any joint or the free hand over the motion [m]."""
    return min(float(pts[..., 1].min()) for pts in link_points(traj, step))


def _seg_seg(a, b, c, d) -> np.ndarray:
    """Distance between segments a-b (arrays of points) and the fixed segment c-d [m]."""
    def cross(u, v):
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    ab, cd = b - a, d - c
    crossing = ((cross(ab, c - a) * cross(ab, d - a) < 0)
                & (cross(cd, a - c) * cross(cd, b - c) < 0))
    n = len(a)
    ends = np.minimum.reduce([
        segment_distance(np.broadcast_to(c, (n, 2)).copy(), a, b),
        segment_distance(np.broadcast_to(d, (n, 2)).copy(), a, b),
        segment_distance(a, np.broadcast_to(c, (n, 2)).copy(), np.broadcast_to(d, (n, 2)).copy()),
        segment_distance(b, np.broadcast_to(c, (n, 2)).copy(), np.broadcast_to(d, (n, 2)).copy()),
    ])
    return np.where(crossing, 0.0, ends)


def min_segment_distance(traj: Trajectory, c, d, step: float = 1e-3) -> float:
    """Smallest distance of any link's segment from the segment ``c``-``d`` [m]."""
    c, d = np.asarray(c, dtype=float), np.asarray(d, dtype=float)
    return min(float(_seg_seg(pts[:, i], pts[:, i + 1], c, d).min())
               for pts in link_points(traj, step) for i in range(pts.shape[1] - 1))
