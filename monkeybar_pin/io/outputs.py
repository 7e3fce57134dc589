"""What the command line writes about a plan: the summary record and the phase lines."""

from __future__ import annotations

import math
from typing import Any

from monkeybar_pin.ocp.graph import TraverseSpec
from monkeybar_pin.ocp.trajectory import Trajectory


def phase_line(traj: Trajectory, p: int) -> str:
    """One line on phase ``p``: its bars, duration [s], effort and verified error."""
    grip, target = (int(i) for i in traj.phase_bars[p])
    dur = traj.stats.get("phase_durations", [math.nan] * traj.n_phases)[p]
    eff = traj.stats.get("phase_efforts", [math.nan] * traj.n_phases)[p]
    phases = traj.verification.get("phases", [])
    err = phases[p]["max_state_error"] if p < len(phases) else math.nan
    return (f"phase {p}: bar {grip} -> {target}  duration {dur:7.3f} s  "
            f"effort {eff:9.3f} N^2 m^2 s  verified error {err:.2e}")


def _phase_record(traj: Trajectory, p: int) -> dict[str, Any]:
    st, ver = traj.stats, traj.verification
    rep = (st["phases"][p] if "phases" in st else st.get("report")) or {}
    return {"index": p, "bars": [int(i) for i in traj.phase_bars[p]],
            "grip_hand": traj.grip_hand[p], "status": rep.get("status"),
            "iterations": rep.get("iterations"), "solve_time": rep.get("solve_time"),
            "cost": rep.get("cost"),
            "duration": st.get("phase_durations", [None] * traj.n_phases)[p],
            "effort": st.get("phase_efforts", [None] * traj.n_phases)[p],
            "verification": {k: v for k, v in
                             (ver.get("phases") or [{}] * traj.n_phases)[p].items()
                             if k != "interval_errors"}}


def summary(traj: Trajectory, spec: TraverseSpec) -> dict[str, Any]:
    """The ``summary.json`` record of a successful plan (format in docs/file_formats.md)."""
    st, ver = traj.stats, traj.verification
    report = st.get("report")
    phases = [_phase_record(traj, p) for p in range(traj.n_phases)]
    cost = (report or {}).get("cost") if report else sum(
        (ph.get("cost") or 0.0) for ph in phases)
    return {"success": True, "mode": st.get("mode", spec.mode), "status": "Solve_Succeeded",
            "scenario": spec.to_dict(), "phases": phases, "cost": cost,
            "total_effort": st.get("total_effort"), "duration": st.get("duration"),
            "iterations": st.get("iterations"), "solve_time": st.get("solve_time"),
            "wall_time": st.get("wall_time"),
            "ladder": st.get("ladder"), "phase_attempts": st.get("phase_attempts"),
            "verification": {k: v for k, v in ver.items() if k != "phases"},
            "versions": traj.versions}
