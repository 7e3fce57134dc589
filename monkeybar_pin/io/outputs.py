"""What the command line writes about a plan.

The summary record, the phase lines, and the output directory, built beside its
place and swapped in whole (:func:`publish`).
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import IO, Any

from monkeybar_pin._files import atomic_write
from monkeybar_pin.errors import ScenarioError
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.result.trajectory import Trajectory


def phase_line(traj: Trajectory, p: int) -> str:
    """One line on phase ``p``: its bars, duration [s], effort and verified error."""
    grip, target = (int(i) for i in traj.phase_bars[p])
    dur = traj.stats.get("phase_durations", [math.nan] * traj.n_phases)[p]
    eff = traj.stats.get("phase_efforts", [math.nan] * traj.n_phases)[p]
    phases = traj.verification.get("phases", [])
    err = phases[p]["max_state_error"] if p < len(phases) else math.nan
    kinds = traj.verification.get("phase_kinds")  # plans with flight phases only
    kind = f" ({kinds[p]})" if kinds and p < len(kinds) else ""
    return (f"phase {p}: bar {grip} -> {target}{kind}  duration {dur:7.3f} s  "
            f"effort {eff:9.3f} N^2 m^2 s  verified error {err:.2e}")


def _solve_record(rep: dict[str, Any] | None) -> dict[str, Any] | None:
    """Status, iterations, solve time [s] and cost of one solve report (None if absent)."""
    if not rep:
        return None
    return {k: rep.get(k) for k in ("status", "iterations", "solve_time", "cost")}


def _phase_record(traj: Trajectory, p: int) -> dict[str, Any]:
    """Phase ``p``'s own numbers (docs/file_formats.md, ``summary.json``).

    Sequential mode solves each phase on its own: ``status``, ``iterations``,
    ``solve_time`` and ``cost`` are that solve's. Graph mode solves all phases in one
    NLP, whose iterations, time and cost do not split by phase: they are ``None``
    here (the whole-graph values are the summary's own), and ``seed`` holds the
    phase's own seeding solve when there was one.
    """
    st, ver = traj.stats, traj.verification
    own = st["phases"][p] if "phases" in st and p < len(st["phases"]) else None
    seeds = st.get("seed_phases") or []
    graph = st.get("report") or {}
    record: dict[str, Any] = {
        "index": p, "bars": [int(i) for i in traj.phase_bars[p]],
        "grip_hand": traj.grip_hand[p],
        "solved": "alone" if own is not None else "in the graph NLP",
        "status": (own or graph).get("status"),
        "iterations": None, "solve_time": None, "cost": None,
        "duration": st.get("phase_durations", [None] * traj.n_phases)[p],
        "effort": st.get("phase_efforts", [None] * traj.n_phases)[p],
        "verification": {k: v for k, v in
                         (ver.get("phases") or [{}] * traj.n_phases)[p].items()
                         if k != "interval_errors"}}
    if own is not None:
        record |= {k: own.get(k) for k in ("iterations", "solve_time", "cost")}
    if p < len(seeds) and len(seeds) == traj.n_phases:
        record["seed"] = _solve_record(seeds[p])
    return record


def iteration_counts(traj: Trajectory) -> dict[str, Any]:
    """IPOPT iterations behind a plan: ``total`` and its parts.

    Sequential mode: ``phases`` (each phase's solve, continuation and refinement
    included). Graph mode: ``seed`` (each phase's seeding solve), ``graph`` (the last
    whole-graph solve) and ``earlier_graph`` (the whole-graph solves before the last
    refinement round). ``total`` is their sum; the summary's ``iterations`` is the
    count of the solves that gave the plan (all but the seeding).
    """
    st = traj.stats
    if "phases" in st:
        parts: dict[str, Any] = {"phases": [int(r.get("iterations") or 0) for r in st["phases"]]}
        total = sum(parts["phases"])
    else:
        parts = {"seed": [int(r.get("iterations") or 0) for r in st.get("seed_phases") or []],
                 "graph": int((st.get("report") or {}).get("iterations") or 0),
                 "earlier_graph": [int(r.get("iterations") or 0)
                                   for r in st.get("earlier_reports") or []]}
        total = sum(parts["seed"]) + parts["graph"] + sum(parts["earlier_graph"])
    return {"total": total, **parts}


def summary(traj: Trajectory, spec: TraverseSpec) -> dict[str, Any]:
    """The ``summary.json`` record of a plan (format in docs/file_formats.md).

    ``success`` and ``status`` are the trajectory's own: the solves converged and the
    re-integration passed the tolerance the plan was held to.
    """
    st, ver = traj.stats, traj.verification
    report = st.get("report")
    phases = [_phase_record(traj, p) for p in range(traj.n_phases)]
    cost = (report or {}).get("cost") if report else sum(
        (ph.get("cost") or 0.0) for ph in phases)
    return {"success": bool(st.get("success", False)), "mode": st.get("mode", spec.mode),
            "status": st.get("status", "unknown"),
            "scenario": spec.to_dict(), "phases": phases, "cost": cost,
            "total_effort": st.get("total_effort"), "duration": st.get("duration"),
            "iterations": st.get("iterations"), "iteration_counts": iteration_counts(traj),
            "solve_time": st.get("solve_time"),
            "seed_solve_time": st.get("seed_solve_time", 0.0),
            "total_solve_time": st.get("total_solve_time", st.get("solve_time")),
            "wall_time": st.get("wall_time"),
            "ladder": st.get("ladder"), "phase_attempts": st.get("phase_attempts"),
            "verification": {k: v for k, v in ver.items() if k != "phases"},
            "versions": traj.versions}


PLAN_OUTPUTS = ("trajectory.npz", "trajectory.csv", "summary.json", "plots", "animation.html",
                "failed_iterate.npy")
"""What ``monkeybar plan`` writes into its output directory (and nothing else)."""


def failure_dir(out: Path) -> Path:
    """Where a failed plan writes its report: ``<out>.failed/``, beside ``out``."""
    return out.with_name(out.name + ".failed")


def check_output_dir(out: Path) -> None:
    """Refuse an output path that is not a directory, before any work is done.

    Raises:
        ScenarioError: ``out`` (or its ``.failed`` sibling) exists and is not a directory.
    """
    for path in (out, failure_dir(out)):
        if path.exists() and not path.is_dir():
            raise ScenarioError(f"output {str(path)!r} exists and is not a directory")


def staging_dir(out: Path) -> Path:
    """A new empty hidden directory beside ``out`` to build the output in.

    If the parent of an existing ``out`` is not writable (``--out .`` in a read-only
    parent), the directory is made inside ``out``; :func:`publish` then swaps the
    outputs name by name.
    """
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        path = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".partial"))
    except PermissionError:
        if not out.is_dir():
            raise
        path = Path(tempfile.mkdtemp(dir=out, prefix=".monkeybar.", suffix=".partial"))
    umask = os.umask(0)
    os.umask(umask)
    path.chmod(0o777 & ~umask)  # mkdtemp makes it private; the output is an ordinary folder
    return path


def publish(staging: Path, out: Path) -> None:
    """Swap the finished output in ``staging`` in as ``out``.

    If ``out`` holds only plan outputs (:data:`PLAN_OUTPUTS`), the old directory is
    renamed away and ``staging`` renamed in its place. If it also holds other files,
    only the plan outputs are swapped, name by name (an old output that the new run
    did not write goes too, so nothing stale stays beside the new plan). Each step
    is a rename on one file system; the old output is deleted last.
    """
    if not out.exists():
        os.replace(staging, out)
        return
    trash = Path(tempfile.mkdtemp(dir=staging.parent, prefix=f".{out.name}.", suffix=".old"))
    if set(os.listdir(out)) <= set(PLAN_OUTPUTS):
        os.replace(out, trash)  # onto the empty directory
        os.replace(staging, out)
    else:
        for name in PLAN_OUTPUTS:
            if (out / name).exists():
                os.replace(out / name, trash / name)
            if (staging / name).exists():
                os.replace(staging / name, out / name)
    shutil.rmtree(trash, ignore_errors=True)


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` through a temporary sibling renamed onto it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    data = text.encode("utf-8")

    def write(fh: IO[bytes]) -> None:
        fh.write(data)

    atomic_write(path, write)
