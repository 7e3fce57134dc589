"""A plan at a fixed rate, for a real robot: positions, velocities, torques and TVLQR gains.

:func:`export_plan` samples a :class:`~monkeybar_pin.ocp.result.trajectory.Trajectory` every
``1 / rate`` seconds with its own interpolant (:meth:`Trajectory.sample`) and writes
everything in one convention, whatever the phase:

* **Joints** are the source URDF's moving joints, in Pinocchio's order. Their angles
  are the source robot's coordinates with the plane as the world: the first one is
  the angle of the source robot's first link about the plane normal from the
  source's dead hang (the source grip joint's coordinate; in a phase where the
  other hand grips it is that link's world angle, no joint turns it; defined up to
  a multiple of 2 pi, which may change at a catch), the others the source URDF's
  relative joint angles [rad], so an encoder reads the same value in every phase.
  A phase planned on the re-rooted robot is mapped back with its
  :class:`~monkeybar_pin.robot.rerooting.RootSwap`.
* **Torques** are those of the source URDF's actuated joints [N m] (the re-rooted
  model's, mapped by the transpose of the swap).
* **Gains** ``K`` give ``u = u_ff - K (x - x_ref)``, ``x = [q, v]`` in the same
  coordinates [N m/rad, N m s/rad] (TVLQR of the plan, default weights).
* **Phases**: each row names its phase, the hand that grips (``grip_hand``) and the
  bars (``grip_bar``, ``target_bar``, indices into ``bars``). At a catch time the
  later phase is given.

CSV: one row per sample, a header naming the columns with their units (the
conventions are in the JSON file and in ``docs/file_formats.md``). JSON: the same
columns as arrays plus the conventions, joint names, bars and rate.
"""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin._files import atomic_write
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.robot.rerooting import joint_names, rooted_at, to_source
from monkeybar_pin.tracking.tvlqr import TrackingWeights, TVLQRController

FORMAT = "monkeybar_pin.export"
FORMAT_VERSION = 1
CONVENTIONS = (
    "Angles: the source URDF's coordinates with the plane of motion as the world. The "
    "first joint's angle is the source robot's first link angle about the plane normal "
    "from the source's dead hang (in phases where the other hand grips, that link's "
    "world angle: no motor turns it; up to a multiple of 2 pi); the others are the "
    "source URDF's relative joint angles [rad]. Velocities [rad/s] are their rates. "
    "Torques [N m] act on the source URDF's actuated joints (positive about the joint "
    "axis). Gains K [N m/rad, N m s/rad]: "
    "u = u_ff - K ([q, v] - [q_ref, v_ref]), angle errors wrapped to (-pi, pi]. "
    "grip_hand names the frame holding a bar in each row; grip_bar and target_bar index "
    "'bars' (plane x, z [m]). At a catch time the later phase is given.")


@dataclass(frozen=True, eq=False)
class PlanExport:
    """A plan sampled at a fixed rate, in the source robot's coordinates.

    Attributes:
        rate: Samples per second [1/s].
        time: Sample times (n,) [s], ``time[0] + i / rate``.
        phase: Phase of each sample (n,).
        grip_hand: Frame gripping a bar at each sample (n,).
        joints: Source URDF joints, in the order of the columns of ``q`` and ``v``.
        actuated: Source URDF actuated joints, in the order of ``tau``.
        q: Joint angles (n, nq) [rad].
        v: Joint velocities (n, nv) [rad/s].
        tau: Feed-forward torques (n, nu) [N m].
        gains: TVLQR gains (n, nu, nq + nv) [N m/rad, N m s/rad]; None if not exported.
        phase_bars: ``(grip bar, target bar)`` per phase (P, 2).
        bars: Bar positions in the plane (B, 2) [m].
        robot: The source robot's name.
    """

    rate: float
    time: NDArray[np.float64]
    phase: NDArray[np.int64]
    grip_hand: tuple[str, ...]
    joints: tuple[str, ...]
    actuated: tuple[str, ...]
    q: NDArray[np.float64]
    v: NDArray[np.float64]
    tau: NDArray[np.float64]
    gains: NDArray[np.float64] | None
    phase_bars: NDArray[np.int64]
    bars: NDArray[np.float64]
    robot: str

    def header(self) -> list[str]:
        """CSV column names with units."""
        cols = ["time [s]", "phase", "grip_hand", "grip_bar", "target_bar"]
        cols += [f"q_{j} [rad]" for j in self.joints]
        cols += [f"v_{j} [rad/s]" for j in self.joints]
        cols += [f"tau_{j} [N m]" for j in self.actuated]
        if self.gains is not None:
            cols += [f"K_{a}_{kind}_{j} [{unit}]" for a in self.actuated
                     for kind, unit in (("q", "N m/rad"), ("v", "N m s/rad"))
                     for j in self.joints]
        return cols

    def rows(self) -> list[list[str]]:
        """CSV rows (numbers written with ``repr``: they read back exactly)."""
        out = []
        for i in range(len(self.time)):
            p = int(self.phase[i])
            nums = [*self.q[i], *self.v[i], *self.tau[i]]
            if self.gains is not None:
                nums += list(self.gains[i].ravel())
            out.append([repr(float(self.time[i])), str(p), self.grip_hand[i],
                        str(int(self.phase_bars[p, 0])), str(int(self.phase_bars[p, 1]))]
                       + [repr(float(x)) for x in nums])
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON form: the columns as arrays, with the conventions and metadata."""
        return {
            "format": FORMAT, "format_version": FORMAT_VERSION, "robot": self.robot,
            "rate": self.rate, "conventions": CONVENTIONS,
            "joints": list(self.joints), "actuated": list(self.actuated),
            "units": {"time": "s", "q": "rad", "v": "rad/s", "tau": "N m",
                      "gains": "N m/rad (q columns), N m s/rad (v columns)"},
            "bars": self.bars.tolist(), "phase_bars": self.phase_bars.tolist(),
            "time": self.time.tolist(), "phase": self.phase.tolist(),
            "grip_hand": list(self.grip_hand), "q": self.q.tolist(), "v": self.v.tolist(),
            "tau": self.tau.tolist(),
            "gains": None if self.gains is None else self.gains.tolist(),
        }

    def write(self, path: str | os.PathLike[str]) -> Path:
        """Write ``.csv`` or ``.json`` (by the suffix), atomically.

        Raises:
            InvalidParameter: Another suffix.
        """
        suffix = Path(path).suffix.lower()
        if suffix == ".json":
            text = json.dumps(self.to_dict(), indent=1) + "\n"

            def write_json(fh: IO[bytes]) -> None:
                fh.write(text.encode("utf-8"))

            return atomic_write(path, write_json)
        if suffix != ".csv":
            raise InvalidParameter(f"export file must end in .csv or .json, got {str(path)!r}")

        def write_csv(fh: IO[bytes]) -> None:
            wrapper = io.TextIOWrapper(fh, encoding="utf-8", newline="")
            writer = csv.writer(wrapper)
            writer.writerow(self.header())
            writer.writerows(self.rows())
            wrapper.flush()
            wrapper.detach()

        return atomic_write(path, write_csv)


def fixed_rate_times(traj: Trajectory, rate: float) -> NDArray[np.float64]:
    """``time[0] + i / rate`` for every ``i`` with the time inside the plan [s].

    Raises:
        InvalidParameter: ``rate`` is not a positive finite number.
    """
    if not (np.isfinite(rate) and rate > 0.0):
        raise InvalidParameter(f"rate must be a positive number of samples per second, "
                               f"got {rate}")
    n = int(np.floor(traj.duration * rate + 1e-9))
    return np.asarray(traj.time[0] + np.arange(n + 1) / rate, dtype=float)


def export_plan(traj: Trajectory, rate: float = 500.0, *, gains: bool = True,
                weights: TrackingWeights | None = None) -> PlanExport:
    """Sample ``traj`` every ``1 / rate`` s in the source robot's coordinates.

    Args:
        traj: The plan.
        rate: Samples per second [1/s].
        gains: Also compute the TVLQR gains (a Riccati sweep per phase).
        weights: TVLQR weights (default :class:`TrackingWeights`).

    Returns:
        The export (see the module docstring for the conventions).

    Raises:
        InvalidParameter: A non-positive rate.
    """
    times = fixed_rate_times(traj, rate)
    source = traj.robot()
    rooted = [rooted_at(source, traj.grip_hand[p]) for p in range(traj.n_phases)]
    maps = [to_source(source, r) for r in rooted]
    ctl = TVLQRController.from_trajectory(traj, weights, model=source) if gains else None
    starts = [float(traj.time[traj.phase_slice(p).start]) for p in range(traj.n_phases)]
    n, nq, nu = len(times), source.nq, source.nu
    q, v, tau = np.zeros((n, nq)), np.zeros((n, nq)), np.zeros((n, nu))
    K = np.zeros((n, nu, 2 * nq)) if ctl is not None else None
    phase = np.zeros(n, dtype=np.int64)
    for i, t in enumerate(times):
        qp, vp, up, p = traj.sample(float(t))
        A, a0, T = maps[p]
        q[i], v[i], tau[i], phase[i] = A @ qp + a0, A @ vp, T @ up, p
        if K is not None and ctl is not None:
            # u_p = u_ff - K_p (x_p - x_ref,p), x_p - x_ref,p = blockdiag(Ai, Ai) (x - x_ref)
            Ai = np.linalg.inv(A)
            M = np.block([[Ai, np.zeros((nq, nq))], [np.zeros((nq, nq)), Ai]])
            K[i] = T @ ctl.gain(p, float(t) - starts[p]) @ M
    actuated = tuple(source.actuated_joints)
    joints = joint_names(source)
    return PlanExport(float(rate), times, phase, tuple(traj.grip_hand[p] for p in phase),
                      joints, actuated, q, v, tau, K, traj.phase_bars.copy(),
                      traj.bars.copy(), source.name)
