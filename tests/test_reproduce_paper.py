"""scripts/paper/reproduce_paper.py --quick: its tables match the trajectories it saved."""

from __future__ import annotations

import json
import re
import runpy
import statistics
import sys
from pathlib import Path

import numpy as np
import pytest

from monkeybar_pin.ocp.result.trajectory import Trajectory

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "paper" / "reproduce_paper.py"

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Run the script once in quick mode into a temporary folder, its claims checked
    (every traverse planned and verified: exit 0)."""
    out = tmp_path_factory.mktemp("reproduce")
    argv = sys.argv
    sys.argv = [str(SCRIPT), "--quick", "--out", str(out), "--check"]
    try:
        with pytest.raises(SystemExit) as done:
            runpy.run_path(str(SCRIPT), run_name="__main__")
    finally:
        sys.argv = argv
    assert done.value.code == 0
    return out


def tables(md: str) -> list[tuple[list[str], list[list[str]]]]:
    """Every markdown table as (headers, rows)."""
    out, lines = [], md.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].startswith("| ") and i + 1 < len(lines) and lines[i + 1].startswith("|---"):
            headers = [c.strip() for c in lines[i].strip("|").split("|")]
            rows, i = [], i + 2
            while i < len(lines) and lines[i].startswith("| "):
                rows.append([c.strip() for c in lines[i].strip("|").split("|")])
                i += 1
            out.append((headers, rows))
        else:
            i += 1
    return out


def _tmean(t: np.ndarray, y: np.ndarray) -> float:
    h = np.diff(t)
    return float(np.sum(h * 0.5 * (y[:-1] + y[1:])) / np.sum(h))


def expected(traj: Trajectory) -> dict[str, float]:
    """Table values recomputed here from the trajectory arrays (independently of the script)."""
    phases = [np.flatnonzero(traj.phase == p) for p in range(traj.n_phases)]
    effort = travel = 0.0
    abs_int = np.zeros(2)
    turning = []
    for idx in phases:
        th1 = traj.q[idx, 0]
        turning += [abs(th1[k]) for k in range(1, len(th1) - 1)
                    if (th1[k] - th1[k - 1]) * (th1[k + 1] - th1[k]) < 0]
        t, tau, mid = traj.time[idx], traj.tau[idx, 0], traj.tau_mid[idx, 0]
        h = np.diff(t)
        effort += float(np.sum(h / 6 * (tau[:-1] ** 2 + 4 * mid[:-1] ** 2 + tau[1:] ** 2)))
        travel += float(np.abs(np.diff(traj.q[idx, 1])).sum())
        for j in range(2):
            abs_int[j] += _tmean(t, np.abs(traj.q[idx, j])) * (t[-1] - t[0])
    t0, th2 = traj.time[phases[0]], np.abs(traj.q[phases[0], 1])
    return {
        "peak abs theta1 [rad]": np.abs(traj.q[:, 0]).max(),
        "turning-point peak abs theta1 [rad]": max(turning) if turning else float("nan"),
        "peak abs theta2 [rad]": np.abs(traj.q[:, 1]).max(),
        "mean abs theta1 [rad]": abs_int[0] / traj.duration,
        "mean abs theta2 [rad]": abs_int[1] / traj.duration,
        "theta2 travel [rad]": travel,
        "peak abs torque [N m]": max(np.abs(traj.tau).max(), np.nanmax(np.abs(traj.tau_mid))),
        "effort [N^2 m^2 s]": effort,
        "duration [s]": traj.time[-1] - traj.time[0],
        "swing-up straight-arm time [%]": 100 * _tmean(t0, (th2 < 0.35).astype(float)),
        "swing-up mean abs theta2 [rad]": _tmean(t0, th2),
        "IPOPT time [s]": traj.stats["solve_time"] + traj.stats.get("seed_solve_time", 0.0),
        "wall time [s]": traj.stats["wall_time"],
        "iterations": traj.stats["iterations"],
        "re-integration error": traj.verification["max_state_error"],
    }


def matches(cell: str, value: float) -> bool:
    """``cell`` is ``value`` printed to its own precision."""
    text = cell.rstrip("%")
    if np.isnan(value):
        return text == "nan"
    if "e" in text:
        return abs(float(text) - value) <= 0.051 * abs(value) + 1e-300
    decimals = len(text.split(".")[1]) if "." in text else 0
    return abs(float(text) - value) <= 0.5 * 10.0**-decimals + 1e-9


def test_traverse_tables_match_saved_trajectories(run: Path) -> None:
    """Every metric cell of every traverse table equals its value recomputed from the .npz."""
    md = (run / "results.md").read_text()
    checked, files = 0, set()
    for headers, rows in tables(md):
        if "file" not in headers:
            continue
        for row in rows:
            cell = dict(zip(headers, row, strict=True))
            if cell["file"] == "-":
                assert cell["status"] != "converged"
                continue
            assert cell["status"] == "converged"
            files.add(cell["file"])
            want = expected(Trajectory.load(run / "trajectories" / cell["file"]))
            for header, value in want.items():
                if header in cell:
                    assert matches(cell[header], value), (cell["file"], header, cell[header], value)
                    checked += 1
    assert checked > 100
    saved = {p.name for p in (run / "trajectories").glob("*.npz")}
    assert saved == files  # no saved plan missing from the tables, none listed but unsaved


def test_cost_tables_match_saved_records(run: Path) -> None:
    """The cost-study tables aggregate cost_study.json: counts, rates and medians."""
    records = json.loads((run / "trajectories" / "cost_study.json").read_text())
    md = (run / "results.md").read_text()
    summary = next(rows for headers, rows in tables(md)
                   if headers[:3] == ["cost", "scheme", "seeds"])
    assert len(summary) == len({(r["cost"], r["scheme"]) for r in records})
    for row in summary:
        rs = [r for r in records if r["cost"] == row[0] and r["scheme"] == row[1]]
        ok = [r for r in rs if r["converged"]]
        assert int(row[2]) == len(rs) and int(row[3]) == len(ok)
        assert matches(row[4], 100 * len(ok) / len(rs))
        if ok:
            assert matches(row[6], statistics.median(r["iterations"] for r in ok))
            assert matches(row[7], 1e3 * statistics.median(r["solve_time"] for r in ok))
        fails = {r["status"] for r in rs if not r["converged"]}
        assert all(s in row[9] for s in fails)


def test_figures_written_and_linked(run: Path) -> None:
    """Every figure link in results.md points to a PNG the script wrote."""
    md = (run / "results.md").read_text()
    links = re.findall(r"\]\((figures/[^)]+\.png)\)", md)
    assert len(links) >= 6
    for link in links:
        assert (run / link).stat().st_size > 10_000
    assert "## Agreement with the paper" in md
    assert "holds" in md.split("## Agreement with the paper")[1]
