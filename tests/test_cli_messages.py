"""What a user reads: flags instead of Python syntax, one-line warnings, a one-line robot
repr, an indented edited URDF, arm masses and inertias, one exit-code table."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from urdf_builders import serial_chain

from monkeybar_pin import cli, nominal_robot
from monkeybar_pin.cli._messages import for_command_line
from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.robot.model import load_robot

ROOT = Path(__file__).parents[1]
DOUBLE_PENDULUM = (Path(pin.__file__).parents[4] / "share/example-robot-data/robots/"
                   "double_pendulum_description/urdf/double_pendulum.urdf")


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "monkeybar_pin", *args], capture_output=True,
                          text=True, timeout=300)


def test_errors_name_flags(tmp_path: Path, capsys) -> None:
    urdf = tmp_path / "zero.urdf"
    urdf.write_text(serial_chain(2, effort=0.0))
    assert cli.main(["robot", str(urdf)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--actuated J1,J2" in err[0] and "actuated=(" not in err[0]


def test_warning_is_one_clean_line() -> None:
    res = _run("robot", str(DOUBLE_PENDULUM), "--actuated", "joint2")
    assert res.returncode == 0, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("monkeybar: warning: robot '2dof_planar'")
    assert "--free-hand-frame NAME" in lines[0] and "free_hand_frame=" not in lines[0]
    assert not re.search(r"\.py:\d+|UserWarning|warnings\.warn", res.stderr)


def test_planning_failure_text_for_the_command_line() -> None:
    err = PlanningFailed("Maximum_Iterations_Exceeded", {"iter_count": 3000}, np.zeros(3))
    text = for_command_line(str(err))
    assert ".best_iterate" in str(err) and ".best_iterate" not in text
    assert "saved as OUT.failed/failed_iterate.npy" in text
    assert "(--max-iter)" in text and "(max_iter)" not in text


def test_robot_repr_is_one_line() -> None:
    text = repr(nominal_robot())
    assert "\n" not in text and "<robot" not in text and len(text) < 300
    assert "brachiator" in text and "shoulder_joint: 25 N m" in text


def test_robot_shows_arm_bodies_and_writes_indented_urdf(tmp_path: Path, capsys) -> None:
    out = tmp_path / "edited.urdf"
    assert cli.main(["robot", str(ROOT / "robots/brachiator.urdf"), "--set", "shoulder.mass=2",
                     "--out", str(out)]) == 0
    shown = capsys.readouterr().out
    # arm1 carries hand1 (at the grip) and the 2 kg shoulder at 1 m: 2 kg at 2/3 m
    line = next(x for x in shown.splitlines() if x.strip().startswith("arm arm1"))
    assert "body (arm1 + hand1, shoulder) mass 3 kg" in line
    assert "centre of mass 0.6667 m" in line
    # 0.2 (rod) + 2 kg x (1 m)^2 = 2.2 kg m^2 at the joint
    assert "2.2 kg m^2 at the joint" in line
    assert "link arm1: mass 0 kg, inertia diagonal [0.2, 0.2, 0.2] kg m^2" in shown
    text = out.read_text()
    lines = text.splitlines()
    assert len(lines) > 40 and max(len(x) for x in lines) < 120
    assert lines[0].startswith("<?xml") and lines[2].startswith("  <link")
    assert load_robot(out).masses["shoulder"] == 2.0


def test_usage_exit_codes_listed_once() -> None:
    usage = (ROOT / "docs/usage.md").read_text()
    codes = re.findall(r"^\| (\d+) \|", usage, flags=re.M)
    assert sorted(codes) == sorted(set(codes)) and {"0", "1", "2", "3", "130"} <= set(codes)
    assert usage.count("`PlanningFailed` carries") == 1


@pytest.mark.parametrize("message, expected", [
    ("or name it with grip_joint=... (passive)",
     "or name it with --grip-joint NAME ([robot] grip_joint in a scenario) (passive)"),
    ("pass free_hand_frame=...", "pass --free-hand-frame NAME ([robot] free_hand_frame in a "
     "scenario)"),
    ("pass max_impulse=...", "pass --max-impulse X"),
    ("robot.torque_limits needs robot.urdf",
     "robot.torque_limits needs robot.urdf (on the command line: --torque-limits, --urdf)"),
])
def test_for_command_line(message: str, expected: str) -> None:
    assert for_command_line(message) == expected
