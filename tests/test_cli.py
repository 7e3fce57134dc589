"""The monkeybar command line: outputs, printed lines and exit codes."""

from __future__ import annotations

import dataclasses
import inspect
import json
import subprocess
import sys
from pathlib import Path

import pinocchio as pin
import pytest
from urdf_builders import tipless_chain

import monkeybar_pin
from monkeybar_pin import cli
from monkeybar_pin.cli.plan import scenario_dict
from monkeybar_pin.io.scenario import ROBOT_OPTIONS
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.result.verify import DEFAULT_TOLERANCE
from monkeybar_pin.robot.model import load_robot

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
    assert summary["status"] == "Verified"
    assert len(summary["phases"]) == 2
    assert summary["phases"][1]["bars"] == [1, 2]
    ver = summary["verification"]
    assert ver["verified"] is True and ver["tolerance"] == DEFAULT_TOLERANCE
    assert ver["max_state_error"] <= DEFAULT_TOLERANCE
    assert "numpy" in summary["versions"]
    traj = Trajectory.load(out / "trajectory.npz")
    assert traj.bars[-1][0] == pytest.approx(2.9)


def test_plan_prints_one_line_per_phase(planned: tuple[Path, int, str]) -> None:
    """Each phase gets a line with its bars, and a summary table follows."""
    _, _, text = planned
    assert "phase 0: bar 0 -> 1" in text and "phase 1: bar 1 -> 2" in text
    assert "total effort" in text and "max state error" in text


def test_solve_time_counts_the_seeding(planned: tuple[Path, int, str]) -> None:
    """The summary reports the phase-by-phase seeding, the graph NLP and their sum."""
    out, _, text = planned
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seed_solve_time"] > 0.0 and summary["solve_time"] > 0.0
    assert summary["total_solve_time"] == pytest.approx(
        summary["seed_solve_time"] + summary["solve_time"])
    line = next(row for row in text.splitlines() if row.startswith("solve time"))
    assert f"{summary['total_solve_time']:.3f} (seeding {summary['seed_solve_time']:.3f} + " \
           f"graph NLP {summary['solve_time']:.3f})" in line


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


# --- bad input: exit 2 and one line on stderr ---------------------------------------


def _bad(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """Run the command; assert exit 2 and exactly one stderr line, and return that line."""
    rc = cli.main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2, err
    assert len(err) == 1, err
    return err[0]


def _scenario(tmp_path: Path, text: str, name: str = "s.toml") -> str:
    path = tmp_path / name
    path.write_text("[bars]\nspacing = 1.5\ncount = 3\n" + text)
    return str(path)


def _urdf(tmp_path: Path, old: str, new: str, name: str = "r.urdf") -> str:
    text = URDF.read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1))
    return str(path)


@pytest.mark.parametrize("table,expected", [
    ("foo = 1", "unknown IPOPT option 'foo'"),
    ("print_level = 99", "IPOPT option 'print_level' must be an integer with 0 <= print_level "
                         "<= 12, got int 99"),
    ("tol = 'small'", "IPOPT option 'tol' must be a number with 0 < tol, got str 'small'"),
    ("mu_strategy = 'fast'", "IPOPT option 'mu_strategy' must be one of 'monotone', "
                             "'adaptive', got str 'fast'"),
    ("max_iter = 2.5", "IPOPT option 'max_iter' must be an integer"),
])
def test_bad_ipopt_option_exit_2(table: str, expected: str, tmp_path: Path,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    """[solver.ipopt] is checked against IPOPT's own option list: exit 2 naming the option,
    nothing written."""
    line = _bad(["plan", _scenario(tmp_path, "[solver.ipopt]\n" + table + "\n"),
                 "--out", str(tmp_path / "out")], capsys)
    assert expected in line
    assert not (tmp_path / "out").exists()


def test_negative_seed_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A negative seed for the noise guess is bad input, not a numpy traceback."""
    line = _bad(["plan", "--seed", "-5", "--guess", "noise", "--out", str(tmp_path)], capsys)
    assert "seed must be an integer >= 0, got -5" in line


def test_binary_urdf_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A binary file as URDF (robot command, --urdf, scenario robot.urdf) is one line."""
    binary = tmp_path / "robot.urdf"
    binary.write_bytes(bytes(range(256)) * 4)
    for argv in (["robot", str(binary)], ["plan", "--urdf", str(binary), "--out", str(tmp_path)],
                 ["plan", _scenario(tmp_path, f"[robot]\nurdf = '{binary}'\n"),
                  "--out", str(tmp_path)]):
        assert "is not a URDF text file (not UTF-8" in _bad(argv, capsys)


@pytest.mark.parametrize("old,new,expected", [
    ('ixx="0.2"', 'ixx="abc"', "link 'arm1' <inertia>: ixx='abc' is not a number"),
    ('<limit effort="0" velocity', '<limit effort="abc" velocity',
     "joint 'grip' <limit>: effort='abc' is not a number"),
    ('<mass value="1"/>', '<mass value="nan"/>', "<mass>: value='nan' is not a finite number"),
    ('ixx="0.2"', 'ixx="inf"', "ixx='inf' is not a finite number"),
    ('<origin xyz="0 0 -1"', '<origin xyz="0 0 nan"', "has a non-finite number"),
])
def test_bad_urdf_value_exit_2(old: str, new: str, expected: str, tmp_path: Path,
                               capsys: pytest.CaptureFixture[str]) -> None:
    """Non-numeric or non-finite URDF numbers are refused (Pinocchio would drop a NaN mass)."""
    assert expected in _bad(["robot", _urdf(tmp_path, old, new)], capsys)


def test_non_finite_edits_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--set and [robot.masses] refuse inf and NaN, and nothing is written."""
    out = tmp_path / "edited.urdf"
    line = _bad(["robot", str(URDF), "--set", "shoulder.mass=inf", "--out", str(out)], capsys)
    assert "mass of link 'shoulder' must be >= 0 kg and finite, got inf" in line
    assert not out.exists()
    line = _bad(["robot", str(URDF), "--set", "arm1.length=nan"], capsys)
    assert "arm length of link 'arm1' must be > 0 m and finite, got nan" in line
    line = _bad(["plan", _scenario(tmp_path, "[robot.masses]\nshoulder = inf\n"),
                 "--out", str(tmp_path / "o")], capsys)
    assert "[robot]: mass of link 'shoulder' must be >= 0 kg and finite, got inf" in line


@pytest.fixture(scope="module")
def damaged(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Trajectory files damaged in the ways a user meets (tests/synthetic_trajectory.py)."""
    from synthetic_trajectory import damaged_files

    return damaged_files(tmp_path_factory.mktemp("damaged"))


@pytest.mark.parametrize("kind", ["truncated", "empty", "csv", "no q", "nan q"])
@pytest.mark.parametrize("command", [["verify"], ["view", "--html", "x.html"], ["track"]])
def test_damaged_trajectory_exit_2(kind: str, command: list[str],
                                   damaged: dict[str, Path],
                                   capsys: pytest.CaptureFixture[str]) -> None:
    """verify, view and track say "not a valid trajectory file" with the reason, exit 2."""
    from synthetic_trajectory import DAMAGE_REASONS

    argv = [command[0], str(damaged[kind]), *command[1:]]
    line = _bad(argv, capsys)
    assert f"not a valid trajectory file: {str(damaged[kind])!r} ({DAMAGE_REASONS[kind]}" in line
    assert "pickled" not in line


def test_too_large_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """1000 bars or 100000 knots are refused up front with the estimated size."""
    big = tmp_path / "big.toml"
    big.write_text("[bars]\nspacing = 1.5\ncount = 1000\n")
    line = _bad(["plan", str(big), "--quiet", "--out", str(tmp_path / "o")], capsys)
    assert "about 137,932 decision variables (999 phases" in line and "limit is 50,000" in line
    line = _bad(["plan", "--swing-knots", "100000", "--mode", "sequential", "--quiet",
                 "--out", str(tmp_path / "o")], capsys)
    assert "about 699,998 decision variables" in line
    assert not (tmp_path / "o").exists()


def test_bar_inside_inner_reach_exit_2(tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    """Arms 1.0 and 0.5 m cannot bring the hands closer than 0.5 m: a bar 0.3 m away is
    reported as too close, not as too far."""
    path = tmp_path / "close.toml"
    path.write_text("[robot.arm_lengths]\narm1 = 1.0\narm2 = 0.5\n"
                    "[bars]\nspacing = 0.3\ncount = 3\n")
    line = _bad(["plan", str(path), "--quiet", "--out", str(tmp_path / "o")], capsys)
    assert "is 0.3000 m from the gripping hand" in line
    assert "at least 0.5000 m apart" in line and "the bar is too close" in line
    assert "move the bar closer" not in line


def test_robot_without_a_hand_is_not_a_plan_error(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    """A robot whose free hand sits on its last joint's axis (no tip link, and a centre of
    mass on that axis, so no point to put one) is refused as a robot problem (no "[plan]:"
    prefix), naming the hand and the fix."""
    urdf = tmp_path / "tipless.urdf"
    urdf.write_text(tipless_chain("0 0 0"))
    scenario = tmp_path / "s.toml"
    scenario.write_text(f'[robot]\nurdf = "{urdf}"\n[bars]\nspacing = 0.3\ncount = 4\n')
    line = _bad(["plan", str(scenario), "--quiet", "--out", str(tmp_path / "o")], capsys)
    assert line.startswith("monkeybar: error: robot ") and "has no hand past its last joint" in line
    assert "[plan]" not in line and "--free-hand-frame NAME ([robot] free_hand_frame" in line


PENDULUM = Path(pin.__file__).parents[4] / (
    "share/example-robot-data/robots/double_pendulum_description/urdf/double_pendulum.urdf")
RICMONK = ROOT / "robots" / "ricmonk.urdf"
TWO_DOFS = Path(pin.__file__).parents[4] / (
    "share/example-robot-data/robots/asr_twodof_description/urdf/TwoDofs.urdf")


@pytest.mark.filterwarnings("ignore:robot '2dof_planar'")  # its tip link (tests/test_tip.py)
def test_robot_takes_the_load_options(capsys: pytest.CaptureFixture[str]) -> None:
    """robot loads files that need options, and prints what they made: the pendulum with
    --actuated, --torque-limits and --position-limits (its hand 0.22 m past the elbow),
    RicMonk with --grip-joint (its hook passive whatever its effort)."""
    assert cli.main(["robot", str(PENDULUM), "--actuated", "joint2", "--torque-limits", "0.5",
                     "--position-limits", "joint2=-2,2.5"]) == 0
    text = capsys.readouterr().out
    assert "joint joint2: actuated, effort 0.5 N m, position [-2, 2.5] rad" in text
    assert "free hand link2_tip" in text and "arm link2: length 0.2200 m" in text
    assert cli.main(["robot", str(RICMONK), "--grip-joint", "virtul_joint_hook_1",
                     "--torque-limits", "6,6", "--shoulder-frame", "tail"]) == 0
    text = capsys.readouterr().out
    assert "grip joint virtul_joint_hook_1 (hand hook_1), free hand hook_2" in text
    assert "joint virtul_joint_hook_1: passive" in text and "effort 6 N m" in text


@pytest.mark.parametrize(("argv", "match"), [
    (["robot", str(PENDULUM)], "no actuated joint"),
    (["robot", str(PENDULUM), "--actuated", "elbow"], "unknown joint 'elbow'"),
    (["robot", str(PENDULUM), "--actuated", ","], "comma-separated names"),
    (["robot", str(PENDULUM), "--actuated", "joint2", "--torque-limits", "1,x"],
     "comma-separated numbers"),
    (["robot", str(PENDULUM), "--actuated", "joint2", "--torque-limits", "1,2"],
     "torque_limits has 2 values for 1 actuated"),
    (["robot", str(PENDULUM), "--actuated", "joint2", "--position-limits", "joint2=1"],
     "JOINT=LOWER,UPPER"),
    (["robot", str(PENDULUM), "--actuated", "joint2", "--position-limits", "joint2=1,0"],
     "lower 1.0 must be < upper 0.0"),
    (["robot", str(RICMONK), "--grip-joint", "Joint1"], "must hang from the root link"),
    (["robot", str(URDF), "--free-hand-frame", "elbow"], "unknown frame 'elbow'"),
    (["robot", str(TWO_DOFS), "--grip-joint", "J1"], "'J1' axis [0.0, 0.0, 1.0] (world) is not "
                                                     "horizontal"),
    (["plan", "--actuated", "joint2"], "robot.actuated needs robot.urdf"),
    (["plan", "--urdf", str(PENDULUM), "--grip-joint", "joint9"], "unknown joint 'joint9'"),
])
def test_robot_options_bad_values_exit_2(argv: list[str], match: str, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    """A bad load option of robot or plan exits 2 with one line naming the problem."""
    line = _bad([*argv, "--out", str(tmp_path / "o")] if argv[0] == "plan" else argv, capsys)
    assert match in line


def test_plan_and_robot_share_the_load_options() -> None:
    """plan and robot offer one option per [robot] load key, and those keys are exactly
    load_robot's keyword arguments; plan's options land in the scenario's [robot]."""
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices
    wanted = {f"robot.{k}" for k in inspect.signature(load_robot).parameters if k != "source"}
    assert set(ROBOT_OPTIONS) == {k.removeprefix("robot.") for k in wanted}
    for name in ("plan", "robot"):
        assert {a.dest for a in sub[name]._actions if a.dest.startswith("robot.")} == wanted
    args = parser.parse_args(["plan", "--urdf", str(PENDULUM), "--actuated", "joint2",
                              "--position-limits", "joint1=-3,3", "--position-limits",
                              "joint2=-1,1"])
    d, _ = scenario_dict(args)
    assert d["robot"] == {"urdf": str(PENDULUM), "actuated": ["joint2"],
                          "position_limits": {"joint1": [-3.0, 3.0], "joint2": [-1.0, 1.0]}}


def test_no_arguments_prints_usage(capsys: pytest.CaptureFixture[str]) -> None:
    """`monkeybar` alone prints the usage and the subcommands, exit 2."""
    import sys as _sys

    old = _sys.argv
    _sys.argv = ["monkeybar"]
    try:
        rc = cli.main([])
    finally:
        _sys.argv = old
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("usage: monkeybar")
    for name in ("plan", "view", "verify", "robot", "track"):
        assert name in err


def test_plan_options_have_help() -> None:
    """--mode, --catch and --scheme (like every plan option) carry a help text, and
    docs/usage.md counts the subcommands right."""
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    plan = sub.choices["plan"]
    helps = {o: a.help for a in plan._actions for o in a.option_strings}
    for option in ("--mode", "--catch", "--scheme"):
        assert helps[option] and len(helps[option]) > 20, option
    words = {4: "four", 5: "five", 6: "six", 7: "seven", 8: "eight"}
    usage = (ROOT / "docs" / "usage.md").read_text()
    assert f"has {words[len(sub.choices)]} subcommands" in usage


def test_start_up_imports_no_urdf_editing() -> None:
    """Importing the command line loads neither yourdfpy/trimesh nor SciPy, nor the
    sweep's Arrow, nor the drawing libraries (their import took 0.1 to 1 s of every
    call; scripts/startup_benchmark.py and scripts/cli_benchmark.py time it)."""
    code = ("import sys, monkeybar_pin.cli; "
            "print(sorted(m for m in ('yourdfpy', 'trimesh', 'scipy', 'scipy.integrate', "
            "'pyarrow', 'dask', 'matplotlib', 'meshcat') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


def test_package_import_is_lazy() -> None:
    """``import monkeybar_pin`` (the start of ``python -m monkeybar_pin``) loads no
    subpackage; each public name loads its module on first use, and every name of
    ``__all__`` resolves to the object its module defines."""
    code = ("import sys, importlib, monkeybar_pin as m; "
            "print(sorted(k for k in sys.modules if k.startswith('monkeybar_pin.'))); "
            "bad = [n for n in m.__all__ if n != '__version__' and getattr(m, n) is not "
            "getattr(importlib.import_module(m._WHERE[n]), n)]; print(bad); "
            "print('tracking' in dir(m) or 'plan_traverse' in dir(m))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    assert out == ["[]", "[]", "True"]
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        _ = monkeybar_pin.not_a_name  # noqa: B018


def test_command_ends_with_its_code_and_output() -> None:
    """The command itself ends its process once done (no interpreter tear-down): with
    its exit code, its whole output on a pipe, and the atexit handlers run; a non-daemon
    thread still running ends the process the usual way, after the thread."""
    code = ("import atexit, sys, threading, time; from monkeybar_pin import cli; "
            "atexit.register(lambda: print('atexit ran')); "
            "sys.argv = ['monkeybar'] + sys.argv[1:]; {extra}cli.main()")
    res = subprocess.run([sys.executable, "-c", code.format(extra=""), "--help"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0
    assert res.stdout.startswith("usage: monkeybar") and res.stdout.endswith("atexit ran\n")
    res = subprocess.run([sys.executable, "-c", code.format(extra=""), "verify", "no.npz"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "no.npz" in res.stderr and res.stdout == "atexit ran\n"
    late = "threading.Thread(target=lambda: (time.sleep(0.5), print('thread done'))).start(); "
    res = subprocess.run([sys.executable, "-c", code.format(extra=late), "--help"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and "thread done" in res.stdout and "atexit ran" in res.stdout


def test_other_subcommands_import_no_tracking() -> None:
    """``plan`` (and every subcommand but ``track``) runs without importing the tracking
    package, whose controllers and sweeps only ``track``'s options need; ``track``
    still has them all, and the help lists every subcommand."""
    code = ("import sys; from monkeybar_pin import cli; "
            "print(cli.main(['plan', 'missing.toml'])); "
            "print(any(m.startswith('monkeybar_pin.tracking') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["2", "False"]
    lazy = cli.build_parser("plan")
    full = cli.build_parser()
    sub = [next(a for a in p._actions if a.dest == "command") for p in (lazy, full)]
    assert list(sub[0].choices) == list(sub[1].choices)
    assert lazy.format_help() == full.format_help()  # the same subcommands and help lines
    assert "--mass-error" not in sub[0].choices["track"].format_help()
    track = next(a for a in cli.build_parser("track")._actions if a.dest == "command")
    assert "--mass-error" in track.choices["track"].format_help()
