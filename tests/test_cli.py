"""The monkeybar command line: outputs, printed lines and exit codes."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest

from monkeybar_pin import cli
from monkeybar_pin.robot.model import load_robot
from monkeybar_pin.ocp.trajectory import Trajectory

ROOT = Path(__file__).resolve().parent.parent
URDF = ROOT / "robots" / "brachiator.urdf"


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, str]:
    """A three-bar plan written by ``monkeybar plan`` (exit code and stdout)."""
    out = tmp_path_factory.mktemp("plan")
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = cli.main(["plan", "--bars", "1.5,1.4", "--knots", "20", "--out", str(out)])
    return out, rc, buf.getvalue()


def test_plan_writes_all_outputs(planned: tuple[Path, int, str]) -> None:
    """plan exits 0 and writes the trajectory, CSV, summary, plots and animation."""
    out, rc, _ = planned
    assert rc == 0
    for name in ("trajectory.npz", "trajectory.csv", "summary.json", "animation.html",
                 "plots/joint_angles.png", "plots/torque.png", "plots/strobe.png"):
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] is True and summary["mode"] == "graph"
    assert len(summary["phases"]) == 2
    assert summary["phases"][1]["bars"] == [1, 2]
    assert summary["verification"]["max_state_error"] < 1e-2
    assert "numpy" in summary["versions"]
    traj = Trajectory.load(out / "trajectory.npz")
    assert traj.bars[-1][0] == pytest.approx(2.9)


def test_plan_prints_one_line_per_phase(planned: tuple[Path, int, str]) -> None:
    """Each phase gets a line with its bars, and a summary table follows."""
    _, _, text = planned
    assert "phase 0: bar 0 -> 1" in text and "phase 1: bar 1 -> 2" in text
    assert "total effort" in text and "max state error" in text


def test_verify_saved_plan(planned: tuple[Path, int, str],
                           capsys: pytest.CaptureFixture[str]) -> None:
    """verify re-integrates every phase of a good plan and exits 0."""
    out, _, _ = planned
    assert cli.main(["verify", str(out / "trajectory.npz")]) == 0
    text = capsys.readouterr().out
    assert text.count(" ok") == 2 and "verified" in text


def test_verify_detects_tampering(planned: tuple[Path, int, str], tmp_path: Path,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    """verify exits 1 when the torques no longer produce the saved states."""
    traj = Trajectory.load(planned[0] / "trajectory.npz")
    bad = dataclasses.replace(traj, tau=traj.tau + 2.0, tau_mid=traj.tau_mid + 2.0)
    bad.save(tmp_path / "bad.npz")
    assert cli.main(["verify", str(tmp_path / "bad.npz")]) == 1
    assert "FAILED" in capsys.readouterr().out


def test_view_exports_html(planned: tuple[Path, int, str], tmp_path: Path) -> None:
    """view --html writes a standalone page."""
    html = tmp_path / "anim.html"
    assert cli.main(["view", str(planned[0] / "trajectory.npz"), "--html", str(html)]) == 0
    assert html.stat().st_size > 1000


def test_quiet_prints_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--quiet prints nothing on success."""
    rc = cli.main(["plan", "--bars", "1.5", "--knots", "10", "--quiet", "--no-html",
                   "--out", str(tmp_path)])
    assert rc == 0
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""


@pytest.mark.parametrize(("argv", "match"), [
    (["plan", "missing.toml"], "scenario file not found"),
    (["plan", "--mode", "parallel"], "invalid choice"),
    (["plan", "--spacing", "2.5", "--no-html"], "robot reaches at most"),
    (["plan", "--bars", "1.5,x"], "comma-separated numbers"),
    (["verify", "missing.npz"], "trajectory file not found"),
    (["robot", "missing.urdf"], "URDF file not found"),
    (["robot", str(URDF), "--set", "elbow.mass=1"], "unknown link 'elbow'"),
    (["robot", str(URDF), "--set", "shoulder.colour=1"], "unknown attribute 'colour'"),
    (["frobnicate"], "invalid choice"),
])
def test_bad_input_exit_2(argv: list[str], match: str, tmp_path: Path,
                          capsys: pytest.CaptureFixture[str],
                          monkeypatch: pytest.MonkeyPatch) -> None:
    """Bad input exits 2 with one line on stderr and no traceback."""
    monkeypatch.chdir(tmp_path)
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert match in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_robot_edit_and_write(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """robot --set edits masses, efforts and lengths and writes a loadable URDF."""
    out = tmp_path / "edited.urdf"
    rc = cli.main(["robot", str(URDF), "--set", "shoulder.mass=2", "--set",
                   "shoulder_joint.effort=20", "--set", "arm1.length=0.8", "--set",
                   "arm2.inertia=0.3", "--out", str(out)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "reach 1.8000 m" in text and "effort 20 N m" in text
    robot = load_robot(out)
    assert robot.masses["shoulder"] == pytest.approx(2.0)
    assert robot.torque_limits[0] == pytest.approx(20.0)


def test_python_m_plan(tmp_path: Path) -> None:
    """``python -m monkeybar_pin plan --quiet`` plans the default scenario."""
    proc = subprocess.run([sys.executable, "-m", "monkeybar_pin", "plan", "--quiet", "--out",
                           str(tmp_path / "out")], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""
    assert (tmp_path / "out" / "trajectory.npz").is_file()
    assert (tmp_path / "out" / "animation.html").is_file()
