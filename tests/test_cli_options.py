"""Every command-line option is honoured or refused, and every scenario key has its option.

The walks below read the options from the parsers and the keys from the spec
classes, so an option or a field added later is checked without editing this file
(or fails here until it is classified).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from synthetic_trajectory import make_trajectory

from monkeybar_pin import cli
from monkeybar_pin._fields import FieldInfo, field_table
from monkeybar_pin.cli import _track_checks as checks
from monkeybar_pin.cli import track as track_cli
from monkeybar_pin.cli.plan import _SECTION_OPTIONS, _plan_fields, scenario_dict
from monkeybar_pin.errors import ScenarioError
from monkeybar_pin.io.scenario import ROBOT_OPTIONS, scenario_from_dict
from monkeybar_pin.ocp.planning.graph import TraverseSpec

ROOT = Path(__file__).resolve().parents[1]
URDF = str(ROOT / "robots" / "brachiator.urdf")
DOC = (ROOT / "docs" / "scenario_format.md").read_text()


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


def _subparser(name: str) -> argparse.ArgumentParser:
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[name]


def _options(name: str) -> dict[str, argparse.Action]:
    """Option string -> action of a subcommand (help left out)."""
    return {a.option_strings[0]: a for a in _subparser(name)._actions
            if a.option_strings and a.dest != "help"}


def _value(info: FieldInfo) -> tuple[list[str], Any]:
    """Command-line words giving ``info`` a valid value other than its default, and it."""
    if info.types == (bool,):
        return [], not info.default
    choices = info.choices or {"scheme": ("lobatto5", "trapezoidal"),
                               "catch": ("impact", "rest")}.get(info.name, ())
    if choices:
        value = next(c for c in choices if c != info.default)
        return [str(value)], value
    if float in info.types:
        return ["0.25"], 0.25
    return ["7"], 7


def _parse(argv: list[str]) -> tuple[dict[str, Any], TraverseSpec]:
    args = cli.build_parser().parse_args(["plan", *argv])
    d, base = scenario_dict(args)
    return d, scenario_from_dict(d, base)


def _field_argv(option: str, info: FieldInfo) -> tuple[list[str], Any]:
    words, value = _value(info)
    if info.types == (bool,):  # a default True is switched off with --no-<name>
        return [option if value else "--no-" + option[2:]], value
    return [option, *words], value


def _spec_tables() -> list[tuple[str, type, str]]:
    """(scenario section, spec class, option prefix) of every spec-derived table."""
    return [("plan", TraverseSpec, ""),
            *((section, cls, prefix) for section, (cls, prefix) in _SECTION_OPTIONS.items())]


def _section_of(spec: TraverseSpec, section: str) -> Any:
    obj: Any = spec
    for part in section.split(".")[0 if section != "plan" else 1:]:
        obj = getattr(obj, part)
    return obj


PLAN_NEEDS = {"max_impulse": ["--catch", "impact"]}
"""Plan options that take effect only together with another (refused alone, below)."""


def test_every_spec_field_has_a_plan_option_that_reaches_the_spec() -> None:
    """Each scalar field of TraverseSpec, Transcription, CostWeights and SolverOptions
    has its plan option; given a value, it lands in the scenario table and in the spec."""
    options = _options("plan")
    for section, cls, prefix in _spec_tables():
        names = _plan_fields() if cls is TraverseSpec else list(field_table(cls))
        for name in names:
            info = field_table(cls)[name]
            if info.nested is not None or dict in info.types:
                continue
            option = "--" + (prefix + name).replace("_", "-")
            assert option in options, f"{section}.{name} has no option {option}"
            argv, value = _field_argv(option, info)
            d, spec = _parse([*argv, *PLAN_NEEDS.get(name, [])])
            table = d
            for part in section.split("."):
                table = table[part]
            assert table[name] == value, (option, d)
            assert getattr(_section_of(spec, section), name) == value, option


def test_every_robot_and_bars_key_has_a_plan_option() -> None:
    """[robot] (urdf, the load options, the edit tables through --set) and [bars]
    (spacing, count, spacings, positions, heights) are reachable from the command line."""
    options = _options("plan")
    for key in ROBOT_OPTIONS:
        assert "--" + key.replace("_", "-") in options
    d, spec = _parse(["--urdf", URDF, "--set", "shoulder.mass=2.5", "--set", "arm1.inertia=0.3",
                      "--set", "arm2.length=0.9", "--set", "shoulder_joint.effort=20"])
    assert d["robot"]["masses"] == {"shoulder": 2.5} and d["robot"]["inertias"] == {"arm1": 0.3}
    assert d["robot"]["arm_lengths"] == {"arm2": 0.9}
    assert d["robot"]["efforts"] == {"shoulder_joint": 20.0}
    assert spec.robot.masses["shoulder"] == 2.5 and spec.robot.torque_limits[0] == 20.0
    assert spec.robot.link_lengths["arm2"] == pytest.approx(0.9)
    _, spec = _parse(["--spacing", "1.4", "--count", "4", "--heights", "0,0.1,0,0.2"])
    assert [tuple(b) for b in spec.layout.bars] == [(0.0, 0.0), (1.4, 0.1), (2.8, 0.0),
                                                     pytest.approx((4.2, 0.2))]
    _, spec = _parse(["--bars", "1.3,1.5"])
    assert len(spec.layout) == 3 and spec.layout.bars[2][0] == pytest.approx(2.8)
    _, spec = _parse(["--positions", "0,0,1.2,0.3"])
    assert spec.layout.bars == ((0.0, 0.0), (1.2, 0.3))
    _, spec = _parse(["--count", "3"])
    assert len(spec.layout) == 3 and spec.layout.bars[1] == (1.5, 0.0)
    d, spec = _parse(["--ipopt", "linear_solver=mumps", "--ipopt", "acceptable_iter=7"])
    assert spec.solver.ipopt == {"linear_solver": "mumps", "acceptable_iter": 7}


def test_scenario_format_doc_lists_every_key() -> None:
    """docs/scenario_format.md names every key a scenario takes, with its option."""
    for _, cls, _ in _spec_tables():
        for name, info in field_table(cls).items():
            if dict in info.types:
                assert f".{name}]" in DOC, f"{cls.__name__}.{name}"  # a table: [solver.ipopt]
            elif name == "terms":
                assert "[[terms]]" in DOC  # tables of their own (docs/terms.md)
            elif info.nested is None and name not in ("robot", "layout"):
                assert f"{name} =" in DOC, f"{cls.__name__}.{name}"
    for key, kind in ROBOT_OPTIONS.items():
        assert (f"[robot.{key}]" if kind == "ranges" else f"{key} =") in DOC, key
    for key in ("spacing", "count", "spacings", "positions", "heights"):
        assert f"{key} =" in DOC, key
    for option in ("--weight-tau", "--count", "--positions", "--set", "--ipopt", "--max-speed",
                   "--velocity-limits", "--joint-limits"):
        assert option in DOC, option


PLAN_OTHER = {"--out", "--no-html", "--quiet", "--verbose", "--knots", "--urdf", "--set",
              "--spacing", "--count", "--bars", "--positions", "--heights", "--ipopt"}
"""plan options that are not derived from a spec field (each checked below)."""


def test_every_plan_option_is_classified() -> None:
    """The plan options are exactly the field-derived ones, the load options and
    PLAN_OTHER, so a new option is checked by the walks above or added here."""
    derived = set()
    for _, cls, prefix in _spec_tables():
        names = _plan_fields() if cls is TraverseSpec else list(field_table(cls))
        derived |= {"--" + (prefix + n).replace("_", "-") for n in names
                    if field_table(cls)[n].nested is None and dict not in field_table(cls)[n].types}
    robot = {"--" + k.replace("_", "-") for k in ROBOT_OPTIONS}
    assert set(_options("plan")) == derived | robot | PLAN_OTHER


@pytest.mark.parametrize(("argv", "match"), [
    (["--spacing", "1.4", "--bars", "1.5,1.5"], "--spacing and --bars both give the bars"),
    (["--spacing", "1.4", "--positions", "0,0,1,0"], "both give the bars"),
    (["--bars", "1.5", "--positions", "0,0,1,0"], "both give the bars"),
    (["--count", "3", "--bars", "1.5,1.5"], "--count goes with an equal spacing"),
    (["--count", "3", "--positions", "0,0,1,0"], "--count goes with an equal spacing"),
    (["--positions", "0,0,1,0", "--heights", "0,0"], "--heights cannot be combined"),
    (["--positions", "0,0,1"], "(x, z) pairs"),
    (["--knots", "20", "--swing-knots", "25"], "disagree"),
    (["--verbose", "--print-level", "3"], "disagree"),
    (["--ipopt", "tol"], "--ipopt expects NAME=VALUE"),
    (["--set", "shoulder.mass"], "--set expects NAME.ATTR=VALUE"),
    (["--set", "shoulder.mass=1", "--set", "shoulder.mass=2"], "given twice"),
    (["--urdf", URDF, "--position-limits", "grip=-1,1", "--position-limits", "grip=-2,2"],
     "more than once"),
    (["--max-impulse", "5"], "catch 'rest' has none"),
    (["--graph-seed", "direct", "--mode", "sequential"], "mode = 'sequential' builds none"),
])
def test_conflicting_plan_options_are_refused(argv: list[str], match: str, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    """Options that cannot all be honoured exit 2 with one line, before planning."""
    t0 = time.perf_counter()
    assert cli.main(["plan", *argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0], err
    assert time.perf_counter() - t0 < 10.0 and not (tmp_path / "o").exists()


def test_count_keeps_or_sets_and_heights_keep_the_spacing(tmp_path: Path) -> None:
    """--spacing keeps a scenario's count, --count keeps its spacing, --heights keeps its
    spacings: each option changes its own part of [bars] only."""
    scenario = tmp_path / "s.toml"
    scenario.write_text("[bars]\nspacing = 1.2\ncount = 4\n")
    args = cli.build_parser().parse_args(["plan", str(scenario), "--spacing", "1.3"])
    assert scenario_dict(args)[0]["bars"] == {"spacing": 1.3, "count": 4}
    args = cli.build_parser().parse_args(["plan", str(scenario), "--count", "5"])
    assert scenario_dict(args)[0]["bars"] == {"spacing": 1.2, "count": 5}
    scenario.write_text("[bars]\nspacings = [1.2, 1.4]\n")
    args = cli.build_parser().parse_args(["plan", str(scenario), "--heights", "0,0.1,0.2"])
    assert scenario_dict(args)[0]["bars"] == {"spacings": [1.2, 1.4], "heights": [0, 0.1, 0.2]}
    scenario.write_text("[bars]\npositions = [[0, 0], [1.2, 0.1]]\n")
    args = cli.build_parser().parse_args(["plan", str(scenario), "--heights", "0,0.1"])
    with pytest.raises(ScenarioError, match="cannot be combined with the scenario's"):
        scenario_dict(args)


# --- track ------------------------------------------------------------------------

TRACK_COMMON = {"--trials", "--seed", "--out", "--quiet"}
"""track options every run honours."""
NEEDS = {"sim.delay": ["--control-dt", "0.005"], "sim.torque_lag": ["--control-dt", "0.005"]}
"""Options that are valid only together with another one."""


@pytest.fixture(scope="module")
def traj_file(tmp_path_factory: pytest.TempPathFactory) -> str:
    path = tmp_path_factory.mktemp("track") / "t.npz"
    make_trajectory().save(path)
    return str(path)


def _track_args(traj_file: str, *argv: str) -> argparse.Namespace:
    return cli.build_parser().parse_args(["track", traj_file, *argv])


def _other_value(action: argparse.Action) -> list[str]:
    """Words giving a track option a valid value other than its default."""
    if action.nargs == 0:
        return [action.option_strings[0]]
    if action.dest == "controller":
        return [action.option_strings[0], "tvlqr"]
    default = action.default
    value = (default * 0.5 if default else 0.001) if isinstance(default, float) else (
        default + 1 if isinstance(default, int) else default)
    return [action.option_strings[0], str(value)]


def test_every_track_option_is_honoured_or_refused(traj_file: str) -> None:
    """Walk the track options: without --robustness each perturbation and simulation
    option reaches its spec and --levels/--sweeps are refused (--controller is
    honoured by both runs); with --robustness
    every option it does not use is refused, the ones it uses pass."""
    traj = make_trajectory()
    uses = (set(checks._ROBUSTNESS_USES) | set(checks._ROBUSTNESS_ONLY)
            | set(checks._BOTH_RUNS))
    for option, action in _options("track").items():
        if option in TRACK_COMMON or option == "--robustness":
            continue
        words = [*_other_value(action), *NEEDS.get(action.dest, [])]
        plain = _track_args(traj_file, *words)
        if action.dest in checks._ROBUSTNESS_ONLY:
            with pytest.raises(ScenarioError, match="only apply to --robustness"):
                checks.check_args(plain, traj)
        else:
            checks.check_args(plain, traj)
            for prefix, cls in (("perturb.", checks.PerturbationSpec),
                                ("sim.", checks.SimOptions)):
                if action.dest.startswith(prefix):
                    spec = checks.spec_of(plain, cls, prefix)
                    assert getattr(spec, action.dest[len(prefix):]) == plain.__dict__[
                        action.dest], option
        robust = _track_args(traj_file, "--robustness", *words)
        if action.dest in uses:
            checks.check_args(robust, traj)
        else:
            assert action.dest.startswith(("perturb.", "sim.")) or action.dest == "filter", (
                f"{option}: classify it in cli/_track_checks.py (_ROBUSTNESS_USES) or refuse it")
            with pytest.raises(ScenarioError, match="--robustness runs its own"):
                checks.check_args(robust, traj)


def test_robustness_honours_control_dt(traj_file: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """--robustness --control-dt 0.01 scores the controllers at that sample period."""
    seen: dict[str, Any] = {}

    class Stop(Exception):
        pass

    def fake(traj: Any, controllers: Any, options: Any, progress: Any = None,
             tick: Any = None) -> Any:
        seen.update(options=options, controllers=controllers)
        raise Stop

    monkeypatch.setattr(track_cli, "score", fake)
    args = _track_args(traj_file, "--robustness", "--control-dt", "0.01", "--levels", "3",
                       "--controllers", "tvlqr")
    with pytest.raises(Stop):
        track_cli.run(args)
    assert seen["options"].control_dt == 0.01 and seen["options"].levels == 3
    assert seen["controllers"] == ("tvlqr",)


@pytest.mark.parametrize(("argv", "match"), [
    (["--levels", "0", "--robustness"], "--levels must be an integer >= 1"),
    (["--controllers", "pid", "--robustness"], "--controller: unknown pid"),
    (["--noise-dt", "0"], "noise_dt must be > 0"),
    (["--seed", "-1"], "--seed must be an integer >= 0"),
    (["--capture-radius", "5"], "more than a tenth of the smallest bar spacing"),
    (["--robustness", "--mass-error", "0.2"], "ignores --mass-error"),
    (["--levels", "3"], "only apply to --robustness"),
    (["--trials", "1000000000"], "above the limit of 10,000"),
    (["--control-dt", "1e-9"], "below 0.0001 s"),
    (["--noise-dt", "1e-9"], "below 0.0001 s"),
])
def test_track_validates_before_creating_out(argv: list[str], match: str, traj_file: str,
                                             tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    """Each bad track option: exit 2, one line, and --out is not created."""
    out = tmp_path / "out"
    assert cli.main(["track", traj_file, *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0], err
    assert not out.exists()


def test_other_commands_options_are_classified() -> None:
    """sweep, robot, view, verify and export take exactly the options their runs honour (each
    checked in test_sweep, test_hardening and test_cli), so a new one is noticed here."""
    load = {"--" + k.replace("_", "-") for k in ROBOT_OPTIONS}
    assert set(_options("sweep")) == {"--out", "--workers", "--scheduler", "--metric",
                                      "--axes", "--quiet"}
    assert set(_options("robot")) == {"--set", "--out"} | load
    assert set(_options("view")) == {"--html", "--host", "--port"}
    assert set(_options("verify")) == set()
    assert set(_options("export")) == {"--rate", "--out", "--no-gains"}  # test_export.py


def test_robot_honours_set_with_the_load_options(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """robot --set with load options edits the robot loaded with them and writes it."""
    out = tmp_path / "e.urdf"
    assert cli.main(["robot", URDF, "--torque-limits", "20", "--set", "shoulder.mass=2.5",
                     "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "20 N m" in text and out.is_file() and 'value="2.5"' in out.read_text()


# --- signals and --out --------------------------------------------------------------


@pytest.mark.skipif(not hasattr(signal, "pthread_sigmask"), reason="POSIX signals")
@pytest.mark.parametrize("name", ["SIGTERM", "SIGHUP"])
def test_sigterm_mid_solve_leaves_no_partial_output(name: str, tmp_path: Path) -> None:
    """SIGTERM or SIGHUP during plan: one line, exit 128 + its number, no hidden
    .OUT.*.partial folder left."""
    signum = getattr(signal, name)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "monkeybar_pin", "plan", "--bars", "1.5,1.5,1.5",
         "--knots", "150", "--swing-up-knots", "150", "--no-html", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
        preexec_fn=lambda: signal.signal(signum, signal.SIG_DFL))  # not an inherited SIG_IGN
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().startswith("planning")
        time.sleep(1.5)
        assert proc.poll() is None
        proc.send_signal(signum)
        _, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 128 + signum
    assert stderr == f"monkeybar: interrupted ({name})\n"
    assert list(tmp_path.iterdir()) == []


def test_out_through_a_symbolic_link(tmp_path: Path, own_solvers: None) -> None:
    """--out naming a link to a folder writes into the folder and keeps the link; a
    link to nothing is refused before planning."""
    target = tmp_path / "target"
    target.mkdir()
    link = tmp_path / "link"
    link.symlink_to(target)
    assert cli.main(["plan", "--bars", "1.5", "--no-html", "--quiet", "--out", str(link)]) == 0
    assert link.is_symlink() and (target / "trajectory.npz").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "target"]
    dangling = tmp_path / "dangling"
    dangling.symlink_to(tmp_path / "nowhere")
    assert cli.main(["plan", "--bars", "1.5", "--quiet", "--out", str(dangling)]) == 2
    assert not (tmp_path / "nowhere").exists()


def test_field_table_walk_sees_new_fields() -> None:
    """The walks read TraverseSpec's fields from the class (a guard on the walk itself)."""
    names = {f.name for f in dataclasses.fields(TraverseSpec)}
    assert set(_plan_fields()) == names - {"robot", "layout", "transcription", "solver", "terms"}
