"""The export of N-link robots: a re-rooted phase maps back to the source joints.

A synthetic two-phase traverse of a 3- and a 4-link chain (phase 0 on the source
robot, phase 1 on the robot re-rooted at its free hand) is exported, and every sample
is checked against physics the export does not use: the source robot's joint points
from the exported angles are the rooted robot's points at the sampled phase angles,
and the exported torques deliver the power the phase's torques deliver.
"""

from __future__ import annotations

import numpy as np
import pytest
from urdf_builders import serial_chain

from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.robot.model import Robot, load_robot
from monkeybar_pin.robot.rerooting import RootSwap, _chain_points, reroot
from monkeybar_pin.tracking.export import export_plan
from monkeybar_pin.tracking.tvlqr import wrap_angle


def two_phase_chain(n: int, length: float = 0.4, knots: int = 11) -> tuple[Trajectory, Robot]:
    """Phase 0: source-rooted; phase 1: re-rooted at the free hand (not dynamic)."""
    source = load_robot(serial_chain(n, length))
    rooted = reroot(source)
    swap = RootSwap.between(source, rooted)
    rng = np.random.default_rng(n)
    cols: dict[str, list[np.ndarray]] = {k: [] for k in ("time", "q", "v", "a", "tau",
                                                        "q_world", "phase")}
    frames: dict[str, list[np.ndarray]] = {f: [] for f in (source.grip_frame,
                                                           source.free_hand_frame,
                                                           source.shoulder_frame)}
    bars = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])
    for p, T in enumerate((1.0, 0.8)):
        t = np.linspace(0.0, T, knots)
        a0, a1 = rng.uniform(-0.8, 0.8, (2, n))
        s = (3 * (t / T) ** 2 - 2 * (t / T) ** 3)[:, None]
        ds = (6 * t / T**2 - 6 * t**2 / T**3)[:, None]
        q_src, v_src = a0 + (a1 - a0) * s, (a1 - a0) * ds
        if p == 0:
            q, v, robot = q_src, v_src, source
        else:
            q = np.array([swap.apply(qk, vk)[0] for qk, vk in zip(q_src, v_src, strict=True)])
            v = v_src @ swap.E.T
            robot = rooted
        tau = rng.normal(0, 1.0, (1, robot.nu)) * (1 + t[:, None])
        pos = [source.frame_positions(qk) for qk in q_src]
        grip = source.grip_frame if p == 0 else source.free_hand_frame
        hand0 = np.array([source.plane.to_plane(f[source.grip_frame] - f[grip]) for f in pos])
        origin = bars[p] + hand0
        cols["time"].append(t + (0.0 if p == 0 else 1.0))
        cols["q"].append(q)
        cols["v"].append(v)
        cols["a"].append(np.gradient(v, t, axis=0))
        cols["tau"].append(tau)
        cols["q_world"].append(np.hstack([origin, q_src]))
        cols["phase"].append(np.full(knots, p))
        for name in frames:
            frames[name].append(np.array([f[name] - f[grip] for f in pos])
                                + np.array([bars[p][0], 0.0, bars[p][1]]))
    cat = {k: np.concatenate(v) for k, v in cols.items()}
    traj = Trajectory(
        time=cat["time"], q=cat["q"], v=cat["v"], a=cat["a"], tau=cat["tau"],
        tau_mid=np.full_like(cat["tau"], np.nan), phase=cat["phase"], scheme="trapezoidal",
        bars=bars, phase_bars=np.array([[0, 1], [1, 2]]),
        grip_hand=(source.grip_frame, source.free_hand_frame), q_world=cat["q_world"],
        frames={k: np.concatenate(v) for k, v in frames.items()},
        torque_limits=source.torque_limits, urdf=source.urdf,
        plane_normal=source.plane.normal,
        roles={"grip_hand": source.grip_frame, "free_hand": source.free_hand_frame,
               "shoulder": source.shoulder_frame})
    return traj, source


@pytest.mark.parametrize("n", [3, 4])
def test_rerooted_phase_maps_to_source_joints(n: int) -> None:
    traj, source = two_phase_chain(n)
    rooted = reroot(source)
    out = export_plan(traj, rate=200.0, gains=False)
    assert out.joints[0] == source.grip_joint and len(out.joints) == n
    assert out.actuated == source.actuated_joints
    for i, t in enumerate(out.time):
        q_p, v_p, u_p, p = traj.sample(float(t))
        robot = source if p == 0 else rooted
        before = _chain_points(source, out.q[i])
        after = _chain_points(robot, q_p)
        if p == 1:  # the same points, walked from the other hand
            after = after[::-1] - after[-1] + before[0]
        np.testing.assert_allclose(after, before, atol=1e-12)
        power_src = (source.actuation @ out.tau[i]) @ out.v[i]
        power_p = (robot.actuation @ u_p) @ v_p
        assert power_src == pytest.approx(power_p, abs=1e-12)
        if p == 1:  # the passive coordinate of the source (its first link) gets no torque
            tau_full = np.linalg.pinv(source.actuation.T) @ out.tau[i]
            assert abs(tau_full[0]) < 1e-12
    # at the knots the angles are those of q_world (the first, a link's angle, up to 2 pi;
    # the joint angles exactly)
    checked = 0
    for k, t in enumerate(traj.time[:-1]):
        i = np.flatnonzero(out.time == t)  # exactly a knot (the data are not collocated)
        if i.size and traj.time[k + 1] != t:
            d = out.q[i[0]] - traj.q_world[k, 2:]
            np.testing.assert_allclose(wrap_angle(d[:1]), 0.0, atol=1e-9)
            np.testing.assert_allclose(d[1:], 0.0, atol=1e-9)
            checked += 1
    assert checked >= 4
