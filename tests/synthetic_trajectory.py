"""A synthetic two-phase traverse of the nominal robot, for the trajectory/plot/viewer tests.

Bars at x = 0, 1.2, 2.4 m (z = 0). Phase 0 grips bar 0 with hand1 and swings from
dead hang to hand2 on bar 1; phase 1 grips bar 1 with hand2 and brings hand1 to
bar 2. Joint angles follow the cubic smooth step ``q0 + (q1 - q0)(3s^2 - 2s^3)``
and torques are quadratic in time, so the Hermite-Simpson and Lobatto interpolants
are exact.
Phase 1 uses a hand2-rooted model: ``phi1`` = absolute angle of arm 2 (hand2 ->
shoulder) from the downward vertical, ``phi2`` = arm 1 relative to arm 2; then
``theta1 = phi1 + phi2 + pi`` and ``theta2 = -phi2``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription.schemes import SCHEMES
from monkeybar_pin.robot.dynamics import free_root_model
from monkeybar_pin.robot.model import Robot, nominal_robot

SPACING = 1.2
ALPHA = float(np.arcsin(SPACING / 2.0))  # arm angle from vertical with both hands on bars
BETA = float(np.pi - 2.0 * ALPHA)
DURATIONS = (1.0, 0.8)


def _step(t, T, q0, q1):
    """Cubic smooth step and its first two derivatives, at times t (n,) -> (n, 2)."""
    s = (t / T)[:, None]
    d = np.asarray(q1) - np.asarray(q0)
    return (q0 + d * (3 * s**2 - 2 * s**3), d * (6 * s - 6 * s**2) / T,
            d * (6 - 12 * s) / T**2)


def _world(q_local, p, bar):
    """q_world [x, z, theta1, theta2] for phase p from local angles (n, 2)."""
    n = len(q_local)
    if p == 0:
        return np.column_stack([np.full(n, bar[0]), np.full(n, bar[1]), q_local])
    phi1, phi2 = q_local[:, 0], q_local[:, 1]
    shoulder = np.column_stack([bar[0] + np.sin(phi1), bar[1] - np.cos(phi1)])
    hand1 = shoulder + np.column_stack([np.sin(phi1 + phi2), -np.cos(phi1 + phi2)])
    return np.column_stack([hand1, phi1 + phi2 + np.pi, -phi2])


def frames_of(robot: Robot, q_world: np.ndarray) -> dict[str, np.ndarray]:
    """World positions of hand1, hand2, shoulder by numeric Pinocchio on the free-root model."""
    model = free_root_model(robot)
    data = model.createData()
    out: dict[str, list[np.ndarray]] = {n: [] for n in ("hand1", "hand2", "shoulder")}
    for qw in q_world:
        pin.framesForwardKinematics(model, data, qw)
        for name, rows in out.items():
            rows.append(data.oMf[model.getFrameId(name)].translation.copy())
    return {n: np.array(r) for n, r in out.items()}


def make_trajectory(scheme: str = "hermite_simpson", knots: int = 11) -> Trajectory:
    """The synthetic two-phase traverse with ``knots`` knots per phase."""
    robot = nominal_robot()
    bars = np.array([[0.0, 0.0], [SPACING, 0.0], [2 * SPACING, 0.0]])
    ends = [((0.0, 0.0), (ALPHA, BETA)), ((-ALPHA, -BETA), (ALPHA, BETA))]
    cols: dict[str, list[np.ndarray]] = {k: [] for k in ("time", "q", "v", "a", "tau",
                                                         "tau_mid", "phase", "q_world",
                                                         "stages")}
    interior = SCHEMES[scheme].interior if scheme in SCHEMES else ()
    t_start = 0.0
    for p, (T, (q0, q1)) in enumerate(zip(DURATIONS, ends, strict=True)):
        t = np.linspace(0.0, T, knots)
        q, v, a = _step(t, T, np.array(q0), np.array(q1))
        torque = lambda tt: (3.0 - 4.0 * tt + 2.5 * tt**2)[:, None]  # noqa: E731
        mid = torque(t + 0.5 * np.r_[np.diff(t), 0.0])
        mid[-1] = np.nan
        if scheme == "trapezoidal":
            mid[:] = np.nan
        stages = np.full((knots, len(interior), 6), np.nan)
        for i, c in enumerate(interior):  # exact [q, v, a] at the interior nodes
            stages[:-1, i] = np.hstack(_step(t[:-1] + c * np.diff(t), T, np.array(q0),
                                             np.array(q1)))
        cols["stages"].append(stages)
        for key, val in (("time", t_start + t), ("q", q), ("v", v), ("a", a),
                         ("tau", torque(t)), ("tau_mid", mid), ("phase", np.full(knots, p)),
                         ("q_world", _world(q, p, bars[p]))):
            cols[key].append(val)
        t_start += T
    arrays = {k: np.concatenate(v) for k, v in cols.items()}
    return Trajectory(
        **arrays, scheme=scheme, bars=bars, phase_bars=np.array([[0, 1], [1, 2]]),
        grip_hand=("hand1", "hand2"), frames=frames_of(robot, arrays["q_world"]),
        torque_limits=robot.torque_limits, urdf=robot.urdf, plane_normal=robot.plane.normal,
        scenario={"name": "synthetic", "bars": bars.tolist()},
        stats={"iter_count": np.int64(0), "success": True},
        verification={"max_defect": 0.0},
    )


DAMAGE_REASONS = {"truncated": "not an .npz archive", "empty": "not an .npz archive",
                  "csv": "not an .npz archive", "no q": "missing entry 'q'",
                  "no stats": "missing entry 'stats'", "nan q": "q must be finite at every knot",
                  "inf v": "v must be finite at every knot", "npy": "a single .npy array"}
"""What ``Trajectory.load`` says about each file of :func:`damaged_files`."""


def damaged_files(folder: Path) -> dict[str, Path]:
    """Trajectory files damaged as a user meets them, by the keys of :data:`DAMAGE_REASONS`:
    truncated, empty, a CSV, an entry missing, a NaN or inf knot, a bare ``.npy``."""
    good = make_trajectory().save(folder / "good.npz")
    data = good.read_bytes()
    (folder / "truncated.npz").write_bytes(data[: len(data) // 2])
    (folder / "empty.npz").write_bytes(b"")
    make_trajectory().to_csv(folder / "plan.csv")
    np.save(folder / "array.npy", np.zeros(3))
    with np.load(good) as z:
        entries = {k: z[k] for k in z.files}
    paths = {"truncated": folder / "truncated.npz", "empty": folder / "empty.npz",
             "csv": folder / "plan.csv", "npy": folder / "array.npy"}
    for kind, name in (("no q", "q"), ("no stats", "stats")):
        paths[kind] = folder / f"no_{name}.npz"
        np.savez(paths[kind], **{k: v for k, v in entries.items() if k != name})
    for kind, name, value in (("nan q", "q", np.nan), ("inf v", "v", np.inf)):
        array = entries[name].copy()
        array[3, 0] = value
        paths[kind] = folder / f"{kind.replace(' ', '_')}.npz"
        np.savez(paths[kind], **{**entries, name: array})
    return paths
