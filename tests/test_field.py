"""Handhold fields: validation, the per-step checks from the robot's own lengths, scenarios."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from monkeybar_pin.errors import InvalidParameter, ScenarioError
from monkeybar_pin.io.scenario import scenario_from_dict
from monkeybar_pin.io.scenario_field import field_of
from monkeybar_pin.ocp.planning.field import (
    REACH_FRACTION,
    HandholdField,
    bar_clearance,
    catch_pose,
    hang_depth,
    seeded_field,
    step_refusal,
)
from monkeybar_pin.robot.model import load_robot, nominal_robot, robots_dir

NOMINAL = nominal_robot()
SMALL = load_robot(str(robots_dir() / "zoo" / "small.urdf"))


def test_field_refuses_coincident_bars_and_start_at_goal() -> None:
    """Two bars at one position, or a start that is the goal, are refused with one line."""
    with pytest.raises(InvalidParameter, match="bars 0 and 2 are at the same position"):
        HandholdField(((0, 0), (1, 0), (0, 0)), 0, 1)
    with pytest.raises(InvalidParameter, match="same bar"):
        HandholdField(((0, 0), (1, 0)), 1, 1)
    with pytest.raises(InvalidParameter, match="goal_bar 5 is not a bar"):
        HandholdField(((0, 0), (1, 0)), 0, 5)
    assert HandholdField(((0, 0), (1, 0), (2, 0))).goal == 2  # default: the last bar


def test_bars_inside_each_other_follow_the_robots_scale() -> None:
    """The same 5 cm gap is two bars inside each other for the 2 m robot, not for the 0.6 m one."""
    field = HandholdField(((0, 0), (0.05, 0.0), (0.5, 0.0)), 0, 2)
    assert bar_clearance(NOMINAL) == pytest.approx(0.1)
    assert bar_clearance(SMALL) == pytest.approx(0.03)
    with pytest.raises(InvalidParameter, match="bars 0 and 1 are 0.0500 m apart") as err:
        field.check_spacing(NOMINAL)
    assert "\n" not in str(err.value)
    field.check_spacing(SMALL)


@pytest.mark.parametrize("robot", [NOMINAL, SMALL], ids=["nominal", "small"])
def test_step_checks_scale_with_the_robot(robot) -> None:  # noqa: ANN001
    """Reach, "above the robot" and clearance, on a field drawn in reaches: the same
    verdicts for both robots, and backward steps as feasible as forward ones."""
    r = robot.reach
    field = HandholdField(tuple((x * r, z * r) for x, z in (
        (0, 0), (0.5, 0.1), (-0.5, 0.1), (0.99, 0), (0.45, -0.6), (0.3, 0.3))), 0, 1)
    assert step_refusal(robot, field, 0, 1) is None
    assert step_refusal(robot, field, 0, 2) is None  # backward, mirrored
    assert "beyond" in step_refusal(robot, field, 0, 3)  # 0.99 reach > REACH_FRACTION
    assert REACH_FRACTION < 0.99
    depth = hang_depth(robot)
    assert 0.6 * r > depth  # bar 4 lies below the hanging robot's centre of mass
    assert "not above the robot" in step_refusal(robot, field, 0, 4)
    assert step_refusal(robot, field, 4, 0) is None  # the same pair upward is fine
    pts = catch_pose(robot, *field.bars[1])
    on_link = tuple((pts[-2] + pts[-1]) / 2)  # a bar half-way along the last link
    blocked = HandholdField((*field.bars, on_link), 0, 1)
    assert "inside the robot's catch pose" in step_refusal(robot, blocked, 0, 1)


def test_seeded_fields_are_reproducible_and_linked() -> None:
    """A seed gives one field, scaled to the robot's reach, its bars apart and start to
    goal linked by feasible swings."""
    a, b = seeded_field(NOMINAL, 8, 4), seeded_field(NOMINAL, 8, 4)
    assert a == b and len(a) == 8 and (a.start, a.goal) == (0, 7)
    small = seeded_field(SMALL, 8, 4)
    assert small.bars[-1][0] == pytest.approx(a.bars[-1][0] * SMALL.reach / NOMINAL.reach)
    for f, robot in ((a, NOMINAL), (small, SMALL)):
        f.check_spacing(robot)
        seen, todo = {f.start}, [f.start]
        while todo:
            i = todo.pop()
            new = [j for j in range(len(f)) if j not in seen
                   and step_refusal(robot, f, i, j) is None]
            seen.update(new)
            todo += new
        assert f.goal in seen


def test_scenario_points_make_a_field() -> None:
    """``[bars] points`` with ``start_bar``/``goal_bar`` are a field; the traverse's layout
    is (start, goal) until the route replaces it; bad combinations are scenario errors."""
    d = {"bars": {"points": [[0, 0], [1.0, 0.2], [-0.8, 0.1], [1.9, 0]], "start_bar": 0,
                  "goal_bar": 3}}
    spec = scenario_from_dict(d)
    field = field_of(d)
    assert field is not None and field.bars[2] == (-0.8, 0.1) and field.goal == 3
    assert spec.layout.bars == ((0.0, 0.0), (1.9, 0.0))
    assert field_of({"bars": {"spacing": 1.5, "count": 4}}) is None
    bad = [({"points": [[0, 0], [1, 0]], "start_bar": 1, "goal_bar": 1}, "same bar"),
           ({"spacing": 1.5, "start_bar": 0}, "only goes with bars.points"),
           ({"points": [[0, 0], [1, 0]], "spacing": 1.5}, "cannot be combined"),
           ({"points": [[0, 0], [1]]}, r"bars.points\[1\]"),
           ({"points": [[0, 0], [1, 0]], "goal_bar": True}, "integer")]
    for table, message in bad:
        with pytest.raises(ScenarioError, match=message):
            scenario_from_dict({"bars": table})


@pytest.mark.parametrize("points,message", [
    ("[[0, 0], [0.05, 0], [1.2, 0]]", "inside each other"),
    ("[[0, 0], [1.2, 0]]\nstart_bar = 1\ngoal_bar = 1", "same bar")])
def test_cli_bad_field_exits_2_with_one_line(tmp_path: Path, points: str, message: str) -> None:
    """``monkeybar plan`` refuses bars inside each other and a start at the goal: exit 2,
    one line, nothing written."""
    scenario = tmp_path / "field.toml"
    scenario.write_text(f"[bars]\npoints = {points}\n")
    out = tmp_path / "out"
    run = subprocess.run([sys.executable, "-m", "monkeybar_pin", "plan", str(scenario),
                          "--out", str(out), "--no-html", "--quiet"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2, run.stderr
    lines = [ln for ln in run.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and message in lines[0]
    assert not out.exists()


def test_catch_pose_clearance_uses_every_other_bar() -> None:
    """The clearance check sees bars of the field that are not on the step (not the two
    bars of the step itself)."""
    field = HandholdField(((0, 0), (1.0, 0.0)), 0, 1)
    assert step_refusal(NOMINAL, field, 0, 1) is None
    elbow = (0.5, -math.sqrt(1 - 0.25))  # the nominal robot's elbow at a 1 m level catch
    crowded = HandholdField((*field.bars, elbow), 0, 1)
    assert "bar 2" in step_refusal(NOMINAL, crowded, 0, 1)
    assert np.isfinite(hang_depth(NOMINAL))


def test_strobe_draws_the_route_over_the_field(tmp_path: Path) -> None:
    """With the field, the strobe adds the bars off the route (hollow) and the route line
    through the route's bars; without it, nothing changes."""
    from synthetic_trajectory import SPACING, make_trajectory

    from monkeybar_pin.viz import plots

    traj = make_trajectory()
    plain = plots.plot_strobe(traj)
    field = np.array([[0.0, 0.0], [SPACING, 0.0], [0.5 * SPACING, 0.4], [2 * SPACING, 0.0]])
    fig = plots.plot_strobe(traj, tmp_path / "strobe.png", field=field)
    ax = fig.axes[0]
    hollow = [p for p in ax.patches if not p.get_fill()]
    assert [p.center for p in hollow] == [(0.5 * SPACING, 0.4)]
    assert len(ax.patches) == len(plain.axes[0].patches) + 1
    route = ax.lines[-1]
    np.testing.assert_allclose(route.get_xdata(), traj.bars[:, 0])
    assert len(ax.lines) == len(plain.axes[0].lines) + 1
    assert (tmp_path / "strobe.png").stat().st_size > 0
