"""Bad input to sweeps, co-design, track, the robot options and N-link URDFs.

Each refusal is checked as a user meets it: exit 2 with one line on stderr (or a
package exception naming the argument), within 10 s, and nothing written.
"""

from __future__ import annotations

import json
import math
import re
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from synthetic_trajectory import make_trajectory
from urdf_builders import serial_chain

from monkeybar_pin import cli
from monkeybar_pin.design.codesign import optimize_design
from monkeybar_pin.design.params import apply_design
from monkeybar_pin.design.preflight import check_scheduler
from monkeybar_pin.design.runner import run_sweep
from monkeybar_pin.design.sweep import MAX_CASES, SweepSpec
from monkeybar_pin.errors import (
    InvalidParameter,
    MalformedURDF,
    ModelStructureError,
    MonkeybarError,
    UnitsError,
)
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import MAX_BARS, BarLayout
from monkeybar_pin.ocp.transcription.problem import Transcription
from monkeybar_pin.robot import bridge
from monkeybar_pin.robot.dynamics import bridge_inputs
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.load_checks import MIN_DENSITY
from monkeybar_pin.robot.model import load_robot, nominal_robot
from monkeybar_pin.robot.urdf import parse_urdf

ROOT = Path(__file__).resolve().parents[1]
NOMINAL = (ROOT / "robots" / "brachiator.urdf").read_text()
PENDULUM = Path(pin.__file__).parents[4] / (
    "share/example-robot-data/robots/double_pendulum_description/urdf/double_pendulum.urdf")
SWEEP = """
[bars]
spacing = 1.5
count = 3
[sweep]
kind = "grid"
[sweep.parameters]
"arm2.length" = [0.9, 1.1]
"""


@pytest.fixture
def own_solvers() -> Any:
    """Plans made by a test leave no solver behind for later tests (whose counts of
    solvers built would change)."""
    from monkeybar_pin.ocp.planning import phase
    from monkeybar_pin.ocp.transcription import solve

    solvers, templates = solve._SOLVERS.copy(), phase.TEMPLATES._items.copy()
    yield
    solve._SOLVERS.clear()
    solve._SOLVERS.update(solvers)
    phase.TEMPLATES._items.clear()
    phase.TEMPLATES._items.update(templates)


def refused(argv: list[str], capsys: pytest.CaptureFixture[str], match: str) -> str:
    """Run the command: exit 2, one stderr line containing ``match``, within 10 s."""
    t0 = time.perf_counter()
    rc = cli.main(argv)
    elapsed = time.perf_counter() - t0
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2, err
    assert len(err) == 1 and "Traceback" not in err[0], err
    assert match in err[0], err[0]
    assert elapsed < 10.0, f"{elapsed:.1f} s"
    return err[0]


def raises_fast(call: Callable[[], Any], error: type[Exception], match: str) -> None:
    """``call()`` raises ``error`` matching ``match`` within 10 s."""
    t0 = time.perf_counter()
    with pytest.raises(error, match=match):
        call()
    assert time.perf_counter() - t0 < 10.0


def _file(tmp_path: Path, text: str, name: str) -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def _scaled(text: str, length: float, mass: float = 1.0) -> str:
    """The nominal URDF with every offset times ``length`` and every mass times ``mass``."""
    def xyz(m: re.Match[str]) -> str:
        return 'xyz="' + " ".join(repr(float(v) * length) for v in m.group(1).split()) + '"'

    def value(m: re.Match[str]) -> str:
        return f'<mass value="{float(m.group(1)) * mass!r}"'

    def inertia(m: re.Match[str]) -> str:
        return f'{m.group(1)}="{float(m.group(2)) * mass * length**2!r}"'

    text = re.sub(r'xyz="([^"]*)"', xyz, text)
    text = re.sub(r'<mass value="([^"]*)"', value, text)
    return re.sub(r'\b(i[xyz]{2})="([^"]*)"', inertia, text)


# --- hangs and size limits ----------------------------------------------------


def test_joint_loops_and_two_parents_are_refused_at_once(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A loop of joints (a child that is also an ancestor), even one cut off from the
    root, and a link with two parent joints are refused by name, in the parser."""
    extra = ('<link name="a"/><link name="b"/>'
             '<joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>'
             '<joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>')
    loop = NOMINAL.replace("</robot>", extra + "</robot>")
    raises_fast(lambda: parse_urdf(loop), MalformedURDF, "loop .*'a' -> 'b' -> 'a'|'b' -> 'a'")
    refused(["robot", _file(tmp_path, loop, "loop.urdf")], capsys, "form a loop")
    back = NOMINAL.replace("</robot>", '<joint name="back" type="fixed"><parent link="arm2"/>'
                           '<child link="arm1"/></joint></robot>')
    refused(["robot", _file(tmp_path, back, "back.urdf")], capsys,
            "link 'arm1' is the child of two joints ('grip' and 'back')")


def test_bar_count_limit_comes_before_anything_linear() -> None:
    """BarLayout.equal(1.5, 10**8), 1001 spacings or 1001 positions: refused in
    microseconds; MAX_BARS bars are still a layout."""
    t0 = time.perf_counter()
    for call in (lambda: BarLayout.equal(1.5, 10**8),
                 lambda: BarLayout.from_spacings([1.5] * MAX_BARS),
                 lambda: BarLayout(tuple((1.5 * i, 0.0) for i in range(MAX_BARS + 1)))):
        with pytest.raises(InvalidParameter, match="above the limit of 1,000 bars"):
            call()
    assert time.perf_counter() - t0 < 0.5
    assert len(BarLayout.equal(1.5, MAX_BARS)) == MAX_BARS
    for bad in ("1.5", [True, 1.0], [1.5, math.nan]):
        with pytest.raises(InvalidParameter, match="spacings"):
            BarLayout.from_spacings(bad)  # type: ignore[arg-type]
    for heights in ("0,0", [True, 0.0], [0.0, "a"], 5):
        with pytest.raises(InvalidParameter, match="heights must be a sequence of numbers"):
            BarLayout.from_spacings([1.5], heights)  # type: ignore[arg-type]


@pytest.mark.parametrize(("length", "mass"), [(1000.0, 1.0), (1000.0, 1000.0), (100.0, 1.0)])
def test_urdf_in_millimetres_is_refused_by_the_density_bound(
        length: float, mass: float, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The nominal robot written in millimetres (masses in kg or g) or centimetres is
    refused at load, by plan and by robot, within seconds (it used to plan for minutes)."""
    text = _scaled(NOMINAL, length, mass)
    raises_fast(lambda: load_robot(text), UnitsError, "Is the URDF in millimetres")
    path = _file(tmp_path, text, "mm.urdf")
    refused(["robot", path], capsys, "per cube of its reach")
    refused(["plan", "--urdf", path, "--bars", "1500,1500", "--out", str(tmp_path / "o")],
            capsys, "URDF lengths are in metres")
    assert not (tmp_path / "o").exists()


def test_density_bound_keeps_small_and_large_robots() -> None:
    """The 0.2 m example-robot-data pendulum, 3 m chains and a 3 m nominal robot load;
    the bound is physical (air over a 1:30 slenderness), far below all of them."""
    assert MIN_DENSITY == pytest.approx(1.2 / 900)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # its tip link
        pendulum = load_robot(PENDULUM, actuated=["joint2"])
    assert pendulum.reach < 0.4
    for robot in (load_robot(serial_chain(2, length=3.0)), load_robot(serial_chain(4, 1.5)),
                  load_robot(_scaled(NOMINAL, 3.0))):
        assert robot.reach >= 6.0


def test_sweep_size_limit_is_counted_not_built() -> None:
    """10^9 random samples or a 10^10-case grid are refused from the counts at once."""
    base = TraverseSpec(nominal_robot(), BarLayout.equal(1.5, 3))
    values = tuple(np.linspace(0.5, 1.5, 100_000))
    raises_fast(lambda: SweepSpec(base, {"arm2.length": (0.5, 1.5)}, kind="random",
                                  samples=10**9), InvalidParameter, "1,000,000,000 cases")
    raises_fast(lambda: SweepSpec(base, {"arm2.length": values, "arm1.length": values}),
                InvalidParameter, "10,000,000,000 cases")
    ok = SweepSpec(base, {"arm2.length": (0.5, 1.5)}, kind="random", samples=MAX_CASES)
    assert ok.size() == MAX_CASES


@pytest.mark.parametrize("address", ["not-an-address", "http://10.0.0.5:8786", "",
                                     "tcp://host:99999", "tcp://127.0.0.1:1"])
def test_bad_scheduler_fails_fast_and_writes_nothing(
        address: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A malformed address or one where nothing answers: exit 2 in seconds, one line
    naming the scheduler, and no output folder."""
    out = tmp_path / "out"
    refused(["sweep", _file(tmp_path, SWEEP, "s.toml"), "--out", str(out),
             f"--scheduler={address}"], capsys, "scheduler")
    assert not out.exists()


def test_too_many_local_workers_are_refused(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    """--workers 100000 is refused before a cluster is started or a folder written."""
    refused(["sweep", _file(tmp_path, SWEEP, "s.toml"), "--out", str(tmp_path / "o"),
             "--workers", "100000"], capsys, "above the limit")
    assert not (tmp_path / "o").exists()


def test_a_server_that_is_not_dask_is_refused(tmp_path: Path) -> None:
    """Something that accepts the connection but does not greet like a Dask scheduler
    (here an HTTP-like server that says nothing first) is refused within the timeout."""
    import socket
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    port = server.getsockname()[1]

    def accept() -> None:
        conn, _ = server.accept()
        conn.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n")
        time.sleep(1.0)
        conn.close()

    threading.Thread(target=accept, daemon=True).start()
    try:
        raises_fast(lambda: check_scheduler(f"tcp://127.0.0.1:{port}", timeout=2.0),
                    InvalidParameter, "not a Dask scheduler")
    finally:
        server.close()


# --- tracebacks where one line belongs -------------------------------------------


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"torque_limits": 30.0}, "torque_limits must be a sequence of numbers"),
    ({"torque_limits": [math.nan]}, r"torque_limits\[0\] must be a number"),
    ({"torque_limits": ["1"]}, r"torque_limits\[0\] must be a number"),
    ({"position_limits": [("grip", (-1.0, 1.0))]}, "position_limits must be a mapping"),
    ({"position_limits": {"grip": (1.0, -1.0)}}, "lower 1.0 must be < upper -1.0"),
    ({"actuated": "shoulder_joint"}, "actuated must be a sequence of joint names, e.g. "
                                     r"\['shoulder_joint'\], got str"),
    ({"actuated": ["shoulder_joint", "shoulder_joint"]}, "more than once"),
    ({"grip_frame": 3}, "grip_frame must be a link or joint name"),
])
def test_load_robot_arguments_raise_package_errors(kwargs: dict[str, Any], match: str) -> None:
    """Wrong kinds of load_robot options raise InvalidParameter naming the option."""
    with pytest.raises(InvalidParameter, match=match):
        load_robot(NOMINAL, **kwargs)


def test_torque_limit_nan_on_the_command_line(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    """--torque-limits nan is refused in one line by plan and robot."""
    urdf = str(ROOT / "robots" / "brachiator.urdf")
    refused(["robot", urdf, "--torque-limits", "nan"], capsys, "torque_limits[0]")
    refused(["plan", "--urdf", urdf, "--torque-limits", "nan", "--out",
             str(tmp_path / "o")], capsys, "torque_limits[0]")


@pytest.mark.parametrize(("args", "kwargs", "match"), [
    (("base", {"arm2.length": (1.0,)}), {}, "SweepSpec.base must be a TraverseSpec"),
    ((None, ["arm2.length"]), {}, "SweepSpec.parameters must be a mapping"),
    ((None, {"arm2.length": "19"}), {}, "must be a sequence of numbers, got str '19'"),
    ((None, {"arm2.length": [True]}), {}, "must be numbers, got bool"),
    ((None, {"arm2.length": ["1.0"]}), {}, "must be numbers, got str"),
    ((None, {"arm2.length": (1.0,)}), {"seed": -1}, "seed must be an integer >= 0"),
    ((None, {"arm2.length": (1.0,)}), {"seed": 1.5}, "seed must be an integer >= 0"),
    ((None, {"arm2.length": (1.0,)}), {"seed": "x"}, "seed must be an integer >= 0"),
    ((None, {"arm2.length": (1.0,)}), {"catches": "impact"}, "catches must be a sequence"),
    ((None, {"arm2.length": (1.0,)}), {"catches": ("rest", "rest")}, "given twice"),
    ((None, {"arm2.length": (1.0,)}), {"layouts": "x"}, "layouts must be a sequence"),
    ((None, {"bar.mass": (1.0,)}), {}, "'bar' is welded to the root"),
])
def test_sweep_spec_arguments(args: tuple[Any, Any], kwargs: dict[str, Any], match: str) -> None:
    """SweepSpec names the bad argument: base, parameters, values, seed, catches, layouts,
    and refuses a design parameter of a link welded to the bar."""
    base = TraverseSpec(nominal_robot(), BarLayout.equal(1.5, 3))
    first = base if args[0] is None else args[0]
    with pytest.raises(InvalidParameter, match=match):
        SweepSpec(first, args[1], **kwargs)


@pytest.mark.parametrize(("sweep", "match"), [
    ("seed = -1\n", "seed must be an integer >= 0"),
    ("seed = 0.5\n", "seed must be an integer >= 0"),
    ('seed = "a"\n', "seed must be an integer >= 0"),
    ('catch = "impact"\n', "sweep.catch must be an array"),
])
def test_sweep_file_seeds_and_catches(sweep: str, match: str, tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    """Bad seeds and catches in a sweep file exit 2 with one line, nothing written."""
    text = SWEEP.replace('kind = "grid"\n', 'kind = "grid"\n' + sweep)
    refused(["sweep", _file(tmp_path, text, "s.toml"), "--out", str(tmp_path / "o")],
            capsys, match)
    assert not (tmp_path / "o").exists()


def test_optimize_design_argument_kinds() -> None:
    """optimize_design refuses free and constraints of the wrong kind before planning."""
    spec = TraverseSpec(nominal_robot(), BarLayout.equal(1.5, 3))
    cases = [({"free": ["arm2.length"]}, "free must be a mapping"),
             ({"free": {"arm2.length": "0.5,1"}}, "bounds of arm2.length must be"),
             ({"free": {"arm2.length": (0.5, 1.5)}, "constraints": ["total_length"]},
              "constraints must be a mapping"),
             ({"free": {"arm2.length": (0.5, 1.5)}, "constraints": {"total_length": "2"}},
              "constraint total_length must be a number"),
             ({"free": {"bar.mass": (0.5, 1.5)}}, "welded to the root"),
             ({"free": {"shoulder.mass": (True, 2.0)}}, "must be a number")]
    for kwargs, match in cases:
        raises_fast(lambda kw=kwargs: optimize_design(spec, **kw), InvalidParameter, match)
    raises_fast(lambda: optimize_design("spec", {"arm2.length": (0.5, 1.5)}),  # type: ignore
                InvalidParameter, "spec must be a TraverseSpec")


def test_booleans_and_text_are_not_masses() -> None:
    """masses={'shoulder': True} and a mass "2" are refused, not read as 1 kg and 2 kg."""
    robot = nominal_robot()
    for value in (True, "2"):
        with pytest.raises(InvalidParameter, match="mass of link 'shoulder'"):
            edit_robot(robot, masses={"shoulder": value})
        with pytest.raises(InvalidParameter, match="shoulder.mass must be a number"):
            apply_design(robot, {"shoulder.mass": value})


def test_damaged_cache_entry_is_rebuilt(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A truncated serialised function in the bridge cache is detected, generated again
    and reported in one warning; the functions are whole again."""
    monkeypatch.setenv("MONKEYBAR_CACHE_DIR", str(tmp_path))
    bridge._load_or_generate.cache_clear()
    urdf, frames, root = bridge_inputs(nominal_robot(), False)
    try:
        first = bridge.generate(urdf, frames, root)
        (entry,) = tmp_path.iterdir()
        damaged = entry / "ddq.casadi"
        damaged.write_text(damaged.read_text()[:200])
        bridge._load_or_generate.cache_clear()
        with pytest.warns(bridge.CacheRebuilt, match="was damaged .*generating it again"):
            again = bridge.generate(urdf, frames, root)
        q, v, tau = np.full(2, 0.3), np.full(2, -0.2), np.ones(1)
        assert np.allclose(np.array(again["ddq"](q, v, tau)), np.array(first["ddq"](q, v, tau)))
        bridge._load_or_generate.cache_clear()
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # whole again: no second warning
            bridge.generate(urdf, frames, root)
    finally:
        bridge._load_or_generate.cache_clear()


def test_damaged_cache_entry_is_one_line_on_the_command_line(tmp_path: Path) -> None:
    """The command shows the rebuilt entry as one warning line on stderr (a fresh
    process, so that nothing of the first run is held in memory)."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "MONKEYBAR_CACHE_DIR": str(tmp_path / "cache"),
           "PYTHONPATH": str(ROOT)}
    args = [sys.executable, "-m", "monkeybar_pin", "plan", "--bars", "1.5",
            "--swing-up-knots", "10", "--max-iter", "3", "--retry-budget", "0",
            "--refinements", "0", "--no-html", "--quiet", "--out", str(tmp_path / "o")]
    subprocess.run(args, env=env, capture_output=True, check=False, timeout=120)
    damaged = list((tmp_path / "cache").glob("*/M.casadi"))  # a short failing plan (exit 3)
    assert damaged
    for file in damaged:
        file.write_text("garbage")
    proc = subprocess.run(args, env=env, capture_output=True, text=True, check=False,
                          timeout=120)
    err = proc.stderr.strip().splitlines()
    warned = [line for line in err if line.startswith("monkeybar: warning: ")]
    assert len(warned) == 1 and "was damaged" in warned[0], err
    assert all(line.startswith("monkeybar") for line in err), err


# --- nonsense accepted silently --------------------------------------------------


def test_case_ids_cover_everything_that_defines_a_case() -> None:
    """Another bar spacing, objective, robot or knot count gives other case ids (so a
    re-run into an old folder plans again); the same sweep gives the same ids."""
    robot = nominal_robot()
    values = {"arm2.length": (0.9, 1.1)}

    def ids(**changes: Any) -> list[str]:
        base = TraverseSpec(changes.pop("robot", robot),
                            changes.pop("layout", BarLayout.equal(1.5, 3)), **changes)
        return [c.case_id for c in SweepSpec(base, values).cases()]

    same = ids()
    assert same == ids()
    others = [ids(layout=BarLayout.equal(1.4, 3)),
              ids(transcription=Transcription(objective="effort")),
              ids(swing_knots=25),
              ids(robot=edit_robot(robot, masses={"shoulder": 2.0}))]
    for other in others:
        assert not set(other) & set(same)


def test_a_rerun_with_other_spacing_plans_again(tmp_path: Path, own_solvers: None) -> None:
    """run_sweep into a folder of another layout finds no stored row to reuse."""
    robot = nominal_robot()
    a = SweepSpec(TraverseSpec(robot, BarLayout.equal(1.5, 3)), {"arm2.length": (1.0,)})
    b = SweepSpec(TraverseSpec(robot, BarLayout.equal(1.4, 3)), {"arm2.length": (1.0,)})
    (tmp_path / "cases").mkdir()
    old_id = a.cases()[0].case_id
    (tmp_path / "cases" / f"{old_id}.json").write_text(json.dumps({"case_id": old_id,
                                                                   "status": "ok"}))
    seen: list[dict[str, Any]] = []
    rows = run_sweep(b, tmp_path, progress=False, on_case=seen.append)
    assert len(seen) == 1 and rows[0]["case_id"] == b.cases()[0].case_id


def test_a_damaged_sweep_row_is_planned_again(tmp_path: Path, own_solvers: None) -> None:
    """A truncated row file is reported in a warning and its case planned again (a bar
    out of reach: no solve), instead of failing after every other case."""
    spec = SweepSpec(TraverseSpec(nominal_robot(), BarLayout.equal(2.5, 3)),
                     {"arm2.length": (1.0,)})
    (tmp_path / "cases").mkdir()
    (tmp_path / "cases" / f"{spec.cases()[0].case_id}.json").write_text('{"case_id": "ca')
    with pytest.warns(UserWarning, match="is damaged; planning"):
        rows = run_sweep(spec, tmp_path, progress=False)
    assert rows[0]["status"] == "unreachable"


def test_mimic_joints_are_refused_by_name(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """A moving <mimic> joint is refused, naming it and the joint it mimics."""
    text = NOMINAL.replace('<joint name="shoulder_joint" type="revolute">',
                           '<joint name="shoulder_joint" type="revolute">'
                           '<mimic joint="grip" multiplier="1"/>')
    with pytest.raises(ModelStructureError, match="'shoulder_joint' is a <mimic> joint"):
        load_robot(text)
    refused(["robot", _file(tmp_path, text, "m.urdf")], capsys, "mimic joints are not supported")


def test_empty_urdf_range_and_repeated_actuated_joint(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """<limit lower="1" upper="-1"> and --actuated J,J are refused by robot and plan."""
    text = NOMINAL.replace('lower="-31.4" upper="31.4"', 'lower="1" upper="-1"', 1)
    refused(["robot", _file(tmp_path, text, "r.urdf")], capsys, "lower=1 > upper=-1")
    urdf = str(ROOT / "robots" / "brachiator.urdf")
    refused(["robot", urdf, "--actuated", "shoulder_joint,shoulder_joint"], capsys,
            "more than once")
    refused(["plan", "--urdf", urdf, "--actuated", "shoulder_joint,shoulder_joint",
             "--out", str(tmp_path / "o")], capsys, "more than once")


@pytest.mark.parametrize(("old", "new", "match"), [
    ('velocity="30"', 'velocity="-30"', "velocity=-30 rad/s is negative"),
    ('<joint name="shoulder_joint" type="revolute">',
     '<joint name="shoulder_joint" type="revolute"><dynamics damping="-0.1"/>',
     "damping is negative"),
])
def test_negative_joint_data_are_refused(old: str, new: str, match: str) -> None:
    """A negative <limit velocity> or <dynamics damping> is refused, naming the joint."""
    with pytest.raises(MalformedURDF, match=match):
        load_robot(NOMINAL.replace(old, new, 1))


def test_invalid_base_scenario_of_a_sweep_is_refused_before_planning(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """swing_up_knots = 2 in a sweep's base: exit 2, as plan, and no case is run."""
    text = SWEEP.replace("[sweep]", "[plan]\nswing_up_knots = 2\n[sweep]")
    refused(["sweep", _file(tmp_path, text, "s.toml"), "--out", str(tmp_path / "o")],
            capsys, "knots must be an integer >= 3")
    assert not (tmp_path / "o").exists()


def test_editing_the_bar_in_a_scenario_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """[robot.masses] bar = 5 (or --set bar.mass=5) would change nothing: refused."""
    refused(["plan", "--set", "bar.mass=5", "--out", str(tmp_path / "o")], capsys,
            "robot.masses.bar: link 'bar' is welded to the bar")
    refused(["plan", "--set", "bar.inertia=0.1", "--out", str(tmp_path / "o")], capsys,
            "robot.inertias.bar")


def test_limits_options_need_limits_to_enforce() -> None:
    """--joint-limits and --velocity-limits on the example-robot-data pendulum (every range
    and velocity limit 0, i.e. none) would change nothing: refused, naming the fix;
    with --position-limits the joint limits are honoured."""
    from monkeybar_pin.io.scenario import scenario_from_dict

    robot = {"urdf": str(PENDULUM), "actuated": ["joint2"]}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # its tip link
        with pytest.raises(MonkeybarError, match="no joint of the robot has a position range"):
            scenario_from_dict({"robot": robot, "transcription": {"joint_limits": True}})
        with pytest.raises(MonkeybarError, match="no joint of the robot has a <limit velocity>"):
            scenario_from_dict({"robot": robot, "transcription": {"velocity_limits": True}})
        spec = scenario_from_dict({"robot": {**robot, "position_limits": {"joint2": [-2, 2]}},
                                   "transcription": {"joint_limits": True}})
    assert spec.transcription.joint_limits


def test_a_time_step_too_short_for_any_swing_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--dt-goal 1e-12 (the ladder's wider horizons ran out of memory) and 0.0005 s at 20
    knots are refused in one line naming the pendulum period; the bar coordinates are
    bounded, and a huge distance is shown in four digits."""
    for dt in ("1e-12", "0.0005"):
        refused(["plan", "--dt-goal", dt, "--out", str(tmp_path / "o")], capsys,
                "pendulum period (2.69 s), so no swing fits")
    refused(["plan", "--bars", "1e300,1e300", "--out", str(tmp_path / "o")], capsys,
            "beyond 1e+06 m: are the bars in metres?")
    refused(["plan", "--bars", "1e5,1e5", "--out", str(tmp_path / "o")], capsys,
            "is 100000.0000 m from the gripping hand")


def test_plan_options_without_effect_are_refused() -> None:
    """max_impulse without an impact catch and graph_seed in sequential mode would be
    ignored: refused; a sweep over both catches keeps max_impulse."""
    from monkeybar_pin.design.sweep_file import sweep_from_dict
    from monkeybar_pin.io.scenario import scenario_from_dict

    with pytest.raises(MonkeybarError, match="catch 'rest' has none"):
        scenario_from_dict({"plan": {"max_impulse": 5.0}})
    with pytest.raises(MonkeybarError, match="builds none"):
        scenario_from_dict({"plan": {"mode": "sequential", "graph_seed": "direct"}})
    assert scenario_from_dict({"plan": {"max_impulse": 5.0, "catch": "impact"}}).max_impulse == 5
    sweep = {"plan": {"max_impulse": 5.0}, "bars": {"spacing": 1.5, "count": 3},
             "sweep": {"catch": ["rest", "impact"], "parameters": {"arm2.length": [1.0]}}}
    assert sweep_from_dict(sweep).catches == ("rest", "impact")


def test_efforts_and_torque_limits_on_one_joint_are_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A scenario's torque_limits would override [robot.efforts]: refused, naming both."""
    urdf = ROOT / "robots" / "brachiator.urdf"
    text = (f'[robot]\nurdf = "{urdf}"\ntorque_limits = [30.0]\n[robot.efforts]\n'
            'shoulder_joint = 20.0\n[bars]\nspacing = 1.5\ncount = 3\n')
    refused(["plan", _file(tmp_path, text, "s.toml"), "--out", str(tmp_path / "o")], capsys,
            "robot.efforts sets the torque limit of ['shoulder_joint']")


# --- misleading messages ---------------------------------------------------------


def test_hand_and_grip_messages_name_the_real_problem() -> None:
    """A free hand on the grip hand or the shoulder, a grip frame off the grip axis and a
    grip joint that hangs from an arm each get their own message (not "branching")."""
    for frame in ("hand1", "shoulder"):
        with pytest.raises(ModelStructureError, match=f"free_hand_frame '{frame}' is moved "
                           r"only by \['grip'\].*end of the chain: arm2, hand2"):
            load_robot(NOMINAL, free_hand_frame=frame)
    with pytest.raises(ModelStructureError, match="grip_frame 'shoulder' is 1 m from its axis"):
        load_robot(NOMINAL, grip_frame="shoulder")
    with pytest.raises(ModelStructureError, match="grip_frame 'hand2' is moved only by"):
        load_robot(NOMINAL, grip_frame="hand2")
    with pytest.raises(ModelStructureError, match="grip_joint 'shoulder_joint' must hang from "
                       "the root link 'bar'"):
        load_robot(NOMINAL, grip_joint="shoulder_joint")
    with pytest.raises(ModelStructureError, match="actuated names 'grip', the joint on the bar"):
        load_robot(NOMINAL, actuated=["grip"])
    for frame, what in (("bar", "is moved by no joint"), ("hand2", "is one of the hands")):
        with pytest.raises(ModelStructureError, match=f"shoulder_frame '{frame}' {what}"):
            load_robot(NOMINAL, shoulder_frame=frame)


def test_free_hand_defaults_to_the_end_of_the_chain() -> None:
    """A serial robot whose tip link is not named *hand* still swings its tip, not the
    hand1 link on the grip (named *hand*)."""
    robot = load_robot(NOMINAL.replace('"hand2"', '"tip"'))
    assert robot.free_hand_frame == "tip" and robot.reach == pytest.approx(2.0)


def test_odd_link_names_plan_through_the_bridge(own_solvers: None) -> None:
    """Link names with a comma, a space and non-ASCII letters are mapped safely at the
    bridge: the robot plans and verifies, and keeps its own names."""
    from monkeybar_pin.ocp.planning.planner import plan_traverse

    text = (NOMINAL.replace('"hand2"', '"hand, 2"').replace('"arm1"', '"arm 1"')
            .replace('"shoulder"', '"Schulter-ü"'))
    robot = load_robot(text)
    assert robot.free_hand_frame == "hand, 2" and "Schulter-ü" in robot.frame_names
    traj = plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 3), swing_knots=20))
    assert traj.verification["max_state_error"] < 1e-3


def test_robustness_rebuilds_the_robot_with_its_load_options() -> None:
    """A plan of a robot that needs load options (its shoulder has effort 0 in the file):
    the robustness code rebuilds it through Trajectory.robot(), not the bare URDF."""
    from dataclasses import replace

    from monkeybar_pin.tracking.robustness import ScoreOptions, recover_misses

    traj = make_trajectory()
    passive = traj.urdf.replace('effort="25"', 'effort="0"')
    with pytest.raises(MonkeybarError, match="no actuated joint"):
        load_robot(passive)
    traj = replace(traj, urdf=passive, robot_options={"actuated": ("shoulder_joint",),
                                                      "torque_limits": (25.0,)})
    assert recover_misses(traj, "open_loop", "model_error", [], ScoreOptions(levels=1)) == 0
