"""Scenario files: shipped scenarios load, bad input gives a clear ScenarioError."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from monkeybar_pin import cli
from monkeybar_pin.errors import ScenarioError
from monkeybar_pin.io.scenario import (
    DEFAULT_SCENARIO,
    load_scenario,
    read_scenario,
    scenario_from_dict,
)
from monkeybar_pin.ocp.planning.graph import TraverseSpec

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
SHIPPED = sorted(SCENARIOS.glob("*.toml"))
URDF = Path(__file__).resolve().parent.parent / "robots" / "brachiator.urdf"


def test_all_expected_scenarios_are_shipped() -> None:
    """The scenarios of the paper's tables are all in scenarios/."""
    names = {p.stem for p in SHIPPED}
    assert {"default", "table1_mass_3to1", "table1_mass_5to1", "table1_mass_1to2",
            "table2_spacing_1.1", "table2_spacing_1.8", "mixed_spacing", "heights"} <= names


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_scenario_loads(path: Path) -> None:
    """Every shipped scenario builds a TraverseSpec over at least five bars."""
    spec = load_scenario(path)
    assert isinstance(spec, TraverseSpec)
    assert len(spec.layout) >= 5


def test_default_file_matches_embedded_default() -> None:
    """scenarios/default.toml and the embedded default are the same scenario."""
    assert read_scenario(SCENARIOS / "default.toml") == DEFAULT_SCENARIO
    a, b = load_scenario(SCENARIOS / "default.toml"), scenario_from_dict({})
    assert a.to_dict() == b.to_dict()


def test_scenario_values_reach_the_spec() -> None:
    """Masses, mixed spacings and heights end up in the robot and the layout."""
    heavy = load_scenario(SCENARIOS / "table1_mass_3to1.toml")
    assert heavy.robot.masses["shoulder"] == pytest.approx(3.0)
    assert heavy.robot.masses["hand1"] == pytest.approx(1.0)
    mixed = load_scenario(SCENARIOS / "mixed_spacing.toml")
    assert [b[0] for b in mixed.layout.bars] == pytest.approx([0, 1.3, 2.8, 3.9, 5.8, 7.2])
    hs = load_scenario(SCENARIOS / "heights.toml")
    assert [b[1] for b in hs.layout.bars] == pytest.approx([0, 0.2, -0.1, 0.3, 0, 0.1])


def test_all_sections_parse(tmp_path: Path) -> None:
    """Every documented section and key is accepted and lands in the spec."""
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "robot.urdf").write_text(URDF.read_text())
    (tmp_path / "s.toml").write_text("""
catch = "impact"
[robot]
urdf = "r/robot.urdf"
[robot.efforts]
shoulder_joint = 20.0
[robot.arm_lengths]
arm1 = 1.1
[robot.inertias]
arm1 = 0.01
[bars]
positions = [[0, 0], [1.4, 0.1], [2.8, 0.0]]
[plan]
start = "two_bars"
mode = "sequential"
swing_up_knots = 25
swing_knots = 15
max_impulse = 5
guess = "linear"
seed = 3
[transcription]
scheme = "trapezoidal"
time_mode = "shared"
objective = "effort"
dynamics = "implicit"
dt_goal = 0.04
clearance = 0.1
joint_limits = true
[transcription.weights]
q = 2
tau = 0.1
[solver]
max_iter = 50
tol = 1e-6
print_level = 0
[solver.ipopt]
linear_solver = "mumps"
""")
    spec = load_scenario(tmp_path / "s.toml")
    assert spec.catch == "impact" and spec.start == "two_bars" and spec.mode == "sequential"
    assert (spec.swing_up_knots, spec.swing_knots, spec.seed) == (25, 15, 3)
    assert spec.max_impulse == 5.0 and spec.guess == "linear"
    assert spec.layout.bars[1] == (1.4, 0.1)
    assert spec.robot.torque_limits[0] == 20.0
    assert spec.robot.link_lengths["arm1"] == pytest.approx(1.1)
    tr = spec.transcription
    assert (tr.scheme, tr.time_mode, tr.objective, tr.dynamics) == (
        "trapezoidal", "shared", "effort", "implicit")
    assert tr.dt_goal == 0.04 and tr.clearance == 0.1 and tr.joint_limits
    assert tr.weights.q == 2.0 and tr.weights.tau == 0.1
    assert spec.solver.max_iter == 50 and spec.solver.ipopt == {"linear_solver": "mumps"}


@pytest.mark.parametrize(("d", "match"), [
    ({"foo": 1}, r"unknown key 'foo'.*allowed keys: robot"),
    ({"plan": {"knots": 3}}, r"unknown key plan\.'knots'.*swing_knots"),
    ({"bars": {"spacin": 1.5}}, r"unknown key bars\.'spacin'"),
    ({"transcription": {"weights": {"x": 1}}}, r"transcription\.weights\.'x'.*q, v, tau"),
    ({"solver": {"maxiter": 3}}, r"solver\.'maxiter'.*max_iter"),
    ({"robot": {"mass": {}}}, r"robot\.'mass'.*masses"),
])
def test_unknown_keys(d: dict, match: str) -> None:
    """An unknown key is named, with the allowed ones."""
    with pytest.raises(ScenarioError, match=match):
        scenario_from_dict(d)


@pytest.mark.parametrize(("d", "match"), [
    ({"bars": {"spacing": "1.5"}}, r"bars\.spacing must be a number"),
    ({"bars": {"count": 6.0, "spacing": 1.5}}, r"bars\.count must be an integer"),
    ({"plan": {"swing_knots": True}}, r"plan\.swing_knots must be an integer"),
    ({"seed": 1.5}, r"plan\.seed must be an integer"),
    ({"bars": {"spacings": 1.5}}, r"bars\.spacings must be an array"),
    ({"transcription": {"joint_limits": 1}}, r"transcription\.joint_limits must be a boolean"),
    ({"robot": {"masses": {"shoulder": "heavy"}}}, r"robot\.masses\.shoulder must be a number"),
    ({"solver": []}, r"\[solver\] must be a table"),
])
def test_wrong_types(d: dict, match: str) -> None:
    """A value of the wrong type names the key and the expected type."""
    with pytest.raises(ScenarioError, match=match):
        scenario_from_dict(d)


@pytest.mark.parametrize(("d", "match"), [
    ({"bars": {"spacing": -1.0}}, r"\[bars\].*spacings must be > 0"),
    ({"bars": {"spacing": 1.5, "count": 1}}, r"\[bars\].*n_bars"),
    ({"bars": {"spacing": 1.5, "count": 3, "heights": [0, 1]}}, r"3 bars need 3 heights"),
    ({"bars": {"spacing": 1.5, "spacings": [1.5]}}, r"one of spacing, spacings or positions"),
    ({"mode": "parallel"}, r"\[plan\].*mode must be one of"),
    ({"transcription": {"scheme": "rk4"}}, r"\[transcription\].*scheme"),
    ({"solver": {"max_iter": 0}}, r"\[solver\].*max_iter"),
    ({"robot": {"masses": {"shoulder": -1.0}}}, r"\[robot\].*mass"),
    ({"robot": {"masses": {"elbow": 1.0}}}, r"\[robot\].*unknown link 'elbow'"),
    ({"robot": {"urdf": "missing.urdf"}}, r"URDF file not found"),
])
def test_impossible_values(d: dict, match: str) -> None:
    """Impossible values raise ScenarioError with the reason."""
    with pytest.raises(ScenarioError, match=match):
        scenario_from_dict(d)


def test_missing_and_malformed_files(tmp_path: Path) -> None:
    """A missing or non-TOML scenario file is a ScenarioError."""
    with pytest.raises(ScenarioError, match="scenario file not found"):
        load_scenario(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[bars\nspacing = 1")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(bad)


def test_forced_failure_exit_3(tmp_path: Path) -> None:
    """--max-iter 1 fails: exit 3; OUT.failed/ holds summary.json (success false) and the
    last iterate; OUT itself is not created."""
    out = tmp_path / "out"
    rc = cli.main(["plan", str(SCENARIOS / "default.toml"), "--max-iter", "1", "--quiet",
                   "--out", str(out)])
    assert rc == 3
    report = tmp_path / "out.failed"
    summary = json.loads((report / "summary.json").read_text())
    assert summary["success"] is False
    assert summary["status"] == "Maximum_Iterations_Exceeded"
    assert (report / "failed_iterate.npy").is_file()
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.failed"]  # nothing partial
