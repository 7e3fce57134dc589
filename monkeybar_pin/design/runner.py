"""Run a sweep: plan every case, serially, on local processes or on a Dask cluster.

Each case's row (JSON) and trajectory (``.npz``) are written atomically into the
output directory as soon as the case is done, by the process that drives the
sweep (so a remote cluster needs no shared file system); a re-run skips every
case whose row exists. Workers are long-lived processes: the dynamics, and the
solvers (keyed by structure, not by link parameters), are built once per worker
and reused by every later case of the same structure. IPOPT is deterministic, so
serial and parallel runs give the same rows, bit for bit (wall time and memory
aside).
"""

from __future__ import annotations

import json
import os
import resource
import tempfile
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from monkeybar_pin.design.params import apply_design
from monkeybar_pin.design.plots import heat_map, success_map
from monkeybar_pin.design.preflight import (
    CONNECT_TIMEOUT,
    MAX_WORKERS,
    check_axes,
    check_scheduler,
    check_sweep,
)
from monkeybar_pin.design.sweep import Case, SweepSpec
from monkeybar_pin.design.table import write_results
from monkeybar_pin.errors import (
    InvalidParameter,
    MonkeybarError,
    PlanningFailed,
    RobotDescriptionError,
    UnreachableBar,
)
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.robot.model import Robot, load_robot

RESULT_COLUMNS = ("status", "effort", "duration", "peak_torque", "verified_error",
                  "iterations")
"""Row entries that depend only on the case (equal across serial and parallel runs)."""

_PER_CASE = ("robot", "layout", "catch")



@dataclass(frozen=True)
class CaseTask:
    """Everything a worker needs to plan one case (picklable, no Pinocchio objects).

    Attributes:
        case: The case.
        urdf: URDF text of the base robot.
        load_options: Its :func:`load_robot` options, as ``(key, value)`` pairs.
        bars: Bar positions of the case's layout [m].
        plan: The other :class:`TraverseSpec` fields, as ``(name, value)`` pairs.
    """

    case: Case
    urdf: str
    load_options: tuple[tuple[str, Any], ...]
    bars: tuple[tuple[float, float], ...]
    plan: tuple[tuple[str, Any], ...]


def tasks_of(spec: SweepSpec, cases: Sequence[Case]) -> list[CaseTask]:
    """The worker tasks of ``cases`` of ``spec``."""
    base = spec.base
    plan = tuple((f.name, getattr(base, f.name)) for f in fields(TraverseSpec)
                 if f.name not in _PER_CASE)
    options = tuple(base.robot.load_options.items())
    return [CaseTask(c, base.robot.urdf, options, spec.layouts[c.layout].bars, plan)
            for c in cases]


_ROBOTS: dict[tuple[str, str], Robot] = {}


def _base_robot(task: CaseTask) -> Robot:
    key = (task.urdf, repr(task.load_options))
    if key not in _ROBOTS:
        _ROBOTS[key] = load_robot(task.urdf, **dict(task.load_options))
    return _ROBOTS[key]


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _reports(stats: dict[str, Any]) -> list[dict[str, Any]]:
    out = [stats["report"], *stats.get("earlier_reports", [])] if "report" in stats else []
    return out + list(stats.get("phases", [])) + list(stats.get("seed_phases", []))


def _metrics(traj: Trajectory) -> dict[str, Any]:
    """The row entries of a plan.

    Its status is ``"ok"`` only for a success: converged and verified within the
    case's own ``max_state_error``.
    """
    err = float(traj.verification["max_state_error"])
    return {"status": "ok" if traj.stats.get("success") else "unverified",
            "effort": float(traj.stats["total_effort"]), "duration": float(traj.duration),
            "peak_torque": float(np.abs(traj.tau).max()), "verified_error": err,
            "iterations": int(traj.stats["iterations"]),
            # Solvers built for this case (0 when the worker had built them before).
            "solver_builds": sum(r["solver_source"] == "built" for r in _reports(traj.stats))}


def run_case(task: CaseTask) -> tuple[dict[str, Any], Trajectory | None]:
    """Plan one case; never raises for a case that cannot be planned.

    Returns:
        The row (values, status, effort [N^2 m^2 s], duration [s], peak torque
        [N m], verified error, wall time [s], peak memory of the worker [MB]) and
        the trajectory (``None`` if planning failed).
    """
    t0 = time.perf_counter()
    case = task.case
    row: dict[str, Any] = {"case_id": case.case_id, "index": case.index, **dict(case.values),
                           "layout": case.layout, "catch": case.catch}
    traj, message = None, ""
    try:
        robot = apply_design(_base_robot(task), dict(case.values))
        spec = TraverseSpec(robot, BarLayout(task.bars), catch=case.catch, **dict(task.plan))
        traj = plan_traverse(spec)
        row.update(_metrics(traj))
    except UnreachableBar as err:
        row["status"], message = "unreachable", str(err)
    except PlanningFailed as err:
        if err.trajectory is not None:  # converged, re-integration above the tolerance
            row.update(_metrics(err.trajectory))
        row["status"], message = ("unverified" if err.trajectory is not None else "failed",
                                  str(err))
    except (InvalidParameter, RobotDescriptionError) as err:
        row["status"], message = "invalid", str(err)
    for key in (*RESULT_COLUMNS, "solver_builds"):
        row.setdefault(key, float("nan") if key != "status" else "failed")
    row.update(message=message, wall_time=time.perf_counter() - t0, peak_rss_mb=_peak_mb())
    return row, traj


def _atomic_text(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


def row_path(out: Path, case: Case) -> Path:
    """Where the row of ``case`` is stored under the output directory ``out``."""
    return out / "cases" / f"{case.case_id}.json"


def _store(out: Path, row: dict[str, Any], traj: Trajectory | None) -> dict[str, Any]:
    """Write the trajectory, then the row (the row marks the case as done)."""
    row = dict(row)
    row["trajectory"] = ""
    if traj is not None:
        rel = Path("trajectories") / f"{row['case_id']}.npz"
        traj.save(out / rel)
        row["trajectory"] = str(rel)
    _atomic_text(out / "cases" / f"{row['case_id']}.json", json.dumps(row, sort_keys=True))
    return row


def _executed(tasks: list[CaseTask], workers: int, scheduler: str | None,
              ) -> Iterator[tuple[dict[str, Any], Trajectory | None]]:
    """Results of ``tasks`` as they complete: in this process, or on Dask."""
    if scheduler is None and workers <= 0:
        yield from map(run_case, tasks)
        return
    # Imported only for a parallel run: the engine takes about a second to import.
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
    try:
        client = Client(scheduler if scheduler is not None else cluster,
                        timeout=f"{2 * CONNECT_TIMEOUT:g}s")
    except (OSError, TimeoutError) as err:
        if cluster is not None:
            cluster.close()
        raise InvalidParameter(f"scheduler: cannot connect to {scheduler!r}: {err}") from None
    try:
        futures = client.map(run_case, tasks, pure=False)
        for future in as_completed(futures):
            yield future.result()
            future.release()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_sweep(spec: SweepSpec, out: str | os.PathLike[str], *, workers: int = 0,
              scheduler: str | None = None, progress: bool = True,
              on_case: Callable[[dict[str, Any]], None] | None = None) -> list[dict[str, Any]]:
    """Plan every case of ``spec`` not yet done in ``out``; returns all rows in case order.

    Args:
        spec: The sweep.
        out: Output directory (``cases/*.json`` rows, ``trajectories/*.npz``).
        workers: 0: in this process; N: a Dask ``LocalCluster`` of N processes.
        scheduler: Address of a running Dask scheduler (overrides ``workers``).
        progress: Show a progress bar with an ETA (tqdm, on stderr).
        on_case: Called with each new row once it is stored.

    A stored row that cannot be read is reported (a warning) and its case planned
    again.

    Raises:
        InvalidParameter: ``workers`` is negative or above :data:`MAX_WORKERS`, a bad
            or silent ``scheduler``
            (:func:`check_scheduler`), or a base plan option every case refuses
            (:func:`check_sweep`); all before anything is written.
        MonkeybarError: A row file disappeared or was damaged during the run.
    """
    if not isinstance(spec, SweepSpec):
        raise InvalidParameter(f"spec must be a SweepSpec, got {type(spec).__name__}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
        raise InvalidParameter(f"workers must be an integer >= 0, got {workers!r}")
    if workers > MAX_WORKERS:
        raise InvalidParameter(f"workers: {workers:,} local processes is above the limit of "
                               f"{MAX_WORKERS} (4 per core of this machine); for more, start "
                               "a Dask cluster and give its scheduler")
    if scheduler is not None:
        check_scheduler(scheduler)
    check_sweep(spec)
    root = Path(out)
    (root / "cases").mkdir(parents=True, exist_ok=True)
    (root / "trajectories").mkdir(exist_ok=True)
    cases = spec.cases()
    todo = [c for c in cases if not _done(root, c)]
    bar = tqdm(total=len(cases), initial=len(cases) - len(todo), unit="case",
               desc="sweep", disable=not progress, dynamic_ncols=True)
    try:
        for row, traj in _executed(tasks_of(spec, todo), workers, scheduler):
            stored = _store(root, row, traj)
            bar.update(1)
            if on_case is not None:
                on_case(stored)
    finally:
        bar.close()
    return [read_row(row_path(root, c)) for c in cases]


def _done(root: Path, case: Case) -> bool:
    """Whether ``case`` has a readable row of its own; a damaged one is planned again."""
    path = row_path(root, case)
    if not path.is_file():
        return False
    try:
        good = read_row(path)["case_id"] == case.case_id
    except MonkeybarError:
        good = False
    if not good:
        warnings.warn(f"the sweep row {str(path)!r} is damaged; planning {case.case_id} again",
                      stacklevel=3)
    return good


def read_row(path: Path) -> dict[str, Any]:
    """A stored row.

    Raises:
        MonkeybarError: The file is not a row written by :func:`run_sweep`.
    """
    try:
        row = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise MonkeybarError(f"cannot read sweep row {str(path)!r}: {err}") from err
    if not isinstance(row, dict) or "case_id" not in row:
        raise MonkeybarError(f"{str(path)!r} is not a sweep row")
    return row


def sweep(spec: SweepSpec, out: str | os.PathLike[str], *, workers: int = 0,
          scheduler: str | None = None, progress: bool = True, metric: str = "effort",
          axes: tuple[str, str] | None = None,
          on_case: Callable[[dict[str, Any]], None] | None = None) -> list[dict[str, Any]]:
    """Run a sweep (see :func:`run_sweep`), then write its table and maps into ``out``.

    Writes ``results.csv`` and ``results.parquet`` (one row per case), and
    ``heatmap_<metric>.png`` and ``success.png`` over ``axes`` (default: the first two
    design parameters, or the first one and the layout index).

    Returns:
        The rows, in case order.

    Raises:
        InvalidParameter: ``metric`` is not a numeric column, or ``axes`` not two
            numeric columns (design parameters, ``layout``), before any case is
            planned; and as :func:`run_sweep`.
    """
    x, y = check_axes(spec, metric, axes)
    rows = run_sweep(spec, out, workers=workers, scheduler=scheduler, progress=progress,
                     on_case=on_case)
    write_results(rows, out)
    heat_map(rows, x, y, metric, Path(out) / f"heatmap_{metric}.png")
    success_map(rows, x, y, Path(out) / "success.png")
    return rows
