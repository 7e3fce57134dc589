"""Route choice over handhold fields: costs from primitives, search, the plan of the route."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.planning.field import HandholdField, step_refusal
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.planning.route import (
    STEP_KINDS,
    NoRoute,
    PrimitiveCache,
    Route,
    plan_route,
    primitive_cost,
    register_step,
    robot_key,
    route_spec,
    search_route,
)
from monkeybar_pin.ocp.transcription import builtin_terms as bt
from monkeybar_pin.robot.model import load_robot, nominal_robot, robots_dir
from monkeybar_pin.robot.rerooting import reroot

NOMINAL = nominal_robot()
SMALL = load_robot(str(robots_dir() / "zoo" / "small.urdf"))


def _spec(robot, **kw) -> TraverseSpec:  # noqa: ANN001
    return TraverseSpec(robot, BarLayout(((0.0, 0.0), (1.0, 0.0))), swing_up_knots=24,
                        swing_knots=16, **kw)


def _scaled(robot, points) -> HandholdField:  # noqa: ANN001
    """A field drawn in reaches of ``robot``, from bar 0 to the last."""
    return HandholdField(tuple((x * robot.reach, z * robot.reach) for x, z in points))


BACKWARD = ((0, 0), (-0.4, 0.4), (0.35, 0.9), (1.1, 1.0))
"""The goal (bar 3) is reachable only by first stepping back and up to bar 1."""


def test_a_route_that_starts_backward() -> None:
    """Where only a step back leads on, the route takes it, and the route's plan is one
    verified traverse over exactly those bars whose objective is the summed phase costs
    (each phase solved as its primitive was)."""
    field = _scaled(NOMINAL, BACKWARD)
    assert step_refusal(NOMINAL, field, 0, 2) and step_refusal(NOMINAL, field, 0, 3)
    planned = plan_route(field, _spec(NOMINAL))
    assert planned.route.bars == (0, 1, 2, 3)
    assert planned.trajectory.stats["success"]
    assert planned.trajectory.verification["max_state_error"] <= 1e-3
    np.testing.assert_allclose(planned.trajectory.bars, field.array)
    assert planned.cost == pytest.approx(planned.route.cost, rel=1e-6)


@pytest.mark.slow
def test_a_small_robot_skips_a_bar() -> None:
    """The 0.6 m zoo robot on a field drawn in its reaches: a route is found, planned and
    verified, and it is the cheaper of the two routes (one long swing-up, or a swing-up
    and a swing)."""
    field = _scaled(SMALL, ((0, 0), (0.45, 0.05), (0.9, 0.0)))
    spec, cache = _spec(SMALL, retry_budget=0.0), PrimitiveCache()  # first rungs only
    planned = plan_route(field, spec, cache=cache)
    assert planned.trajectory.verification["max_state_error"] <= 1e-3
    arr, other = field.array, {(0, 2): (0, 1, 2), (0, 1, 2): (0, 2)}[planned.route.bars]
    costs = [primitive_cost(spec, STEP_KINDS["swing"], r, b, a, cache, last)
             for r, b, a, last in _phases(SMALL, arr, other)]
    assert None in costs or planned.route.cost <= sum(costs)


def _phases(robot, arr, bars):  # noqa: ANN001, ANN202
    """(gripping robot, bar behind, target, last) of each phase of route ``bars``."""
    robots = (robot, reroot(robot))
    return [(robots[p % 2], None if p == 0 else arr[bars[p - 1]] - arr[bars[p]],
             arr[bars[p + 1]] - arr[bars[p]], p == len(bars) - 2) for p in range(len(bars) - 1)]


def test_search_is_the_least_summed_cost_of_its_routes() -> None:
    """With a bar to take or skip, the search's route has the lesser summed phase cost
    of the two routes (the study checks this against every route of ten fields)."""
    field = _scaled(NOMINAL, ((0, 0), (0.35, 0.0), (0.7, 0.05)))
    spec, cache = _spec(NOMINAL), PrimitiveCache()
    route = search_route(field, spec, cache=cache)
    sums = {}
    for bars in ((0, 2), (0, 1, 2)):
        costs = [primitive_cost(spec, STEP_KINDS["swing"], r, b, a, cache, last)
                 for r, b, a, last in _phases(NOMINAL, field.array, bars)]
        assert None not in costs
        sums[bars] = sum(costs)
    best = min(sums, key=sums.__getitem__)
    assert route.bars == best
    assert route.cost == pytest.approx(sums[best], rel=1e-12)


@pytest.mark.slow
def test_a_ladder_field_plans_exactly_as_the_ladder() -> None:
    """A field whose bars are a ladder out of skipping reach gives the ladder itself, and
    the plan of the route is the chain planner's plan of that ladder, knot for knot; the
    repeated phases come from the cache."""
    bars = tuple((1.5 * k, 0.0) for k in range(4))
    spec, cache = _spec(NOMINAL, mode="sequential"), PrimitiveCache()
    planned = plan_route(HandholdField(bars), spec, cache=cache)
    assert planned.route.bars == (0, 1, 2, 3)
    assert cache.hits >= 1  # the steady 1.5 m swing is planned once (symmetric robot)
    ladder = plan_traverse(replace(spec, layout=BarLayout(bars)))
    np.testing.assert_array_equal(planned.trajectory.q, ladder.q)
    np.testing.assert_array_equal(planned.trajectory.tau, ladder.tau)


def test_unreachable_goal_names_the_closest_reachable_bar() -> None:
    """A goal beyond every route is refused (PlanningFailed, exit 3) naming the reachable
    bar nearest to it."""
    field = HandholdField(((0, 0), (1.2, 0.0), (4.0, 0.0)))
    with pytest.raises(NoRoute, match="closest reachable bar is 1, 2.800 m") as err:
        search_route(field, _spec(NOMINAL))
    assert err.value.closest == 1 and err.value.goal == 2


def test_cli_unreachable_goal_exits_3(tmp_path: Path) -> None:
    """``monkeybar plan`` on a field whose goal no route reaches: exit 3, the closest
    reachable bar named, ``--out`` untouched."""
    scenario = tmp_path / "field.toml"
    scenario.write_text("[bars]\npoints = [[0, 0], [5.0, 0]]\nstart_bar = 0\ngoal_bar = 1\n")
    out = tmp_path / "out"
    run = subprocess.run([sys.executable, "-m", "monkeybar_pin", "plan", str(scenario),
                          "--out", str(out), "--no-html", "--quiet"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 3, run.stderr
    assert "closest reachable bar is 0" in run.stderr
    assert not out.exists()


@dataclass(frozen=True)
class _OnlyPairs:
    """A test step kind: swings, but only between the listed bar pairs."""

    pairs: frozenset[tuple[int, int]]
    name: str = "only_pairs"
    flies: bool = False

    def refusal(self, robot, field, i, j):  # noqa: ANN001, ANN201
        return None if (i, j) in self.pairs else "not listed"

    def prepare(self, spec: TraverseSpec) -> TraverseSpec:
        return spec


def test_step_kinds_are_a_registry() -> None:
    """An unknown step kind is refused; a registered one decides the feasible steps."""
    field = HandholdField(((0, 0), (1.0, 0.0), (1.4, 0.1)), 0, 2)
    with pytest.raises(InvalidParameter, match="unknown step kind 'hop'"):
        search_route(field, _spec(NOMINAL), steps=("hop",))
    register_step(_OnlyPairs(frozenset({(0, 1), (1, 2)})))
    try:
        route = search_route(field, _spec(NOMINAL), steps=("only_pairs",))
    finally:
        del STEP_KINDS["only_pairs"]
    assert route.bars == (0, 1, 2) and route.kinds == ("only_pairs", "only_pairs")


def test_routes_refuse_user_terms_and_symmetric_robots_share_primitives() -> None:
    """User terms are refused on a field (their phases depend on the route); the
    re-rooted twin of a hand-symmetric robot shares its cache key, and the route's spec
    carries the route's bars from the dead hang."""
    field = HandholdField(((0, 0), (1.0, 0.0)))
    with pytest.raises(InvalidParameter, match="user terms"):
        plan_route(field, _spec(NOMINAL, terms=(bt.floor(-5.0),)))
    assert robot_key(reroot(NOMINAL), NOMINAL) == robot_key(NOMINAL, NOMINAL)
    spec = route_spec(field, _spec(NOMINAL), Route((0, 1), ("swing",), (1.0,)))
    assert spec.layout.bars == field.bars and spec.start == "dead_hang"


@pytest.mark.slow
def test_route_study_quick_check(tmp_path: Path, monkeypatch, capsys) -> None:  # noqa: ANN001
    """The route study's quick variant (one 6-bar field, every simple route planned)
    checks its claims: every one holds, and the report names its check."""
    import runpy

    scripts = Path(__file__).resolve().parents[1] / "scripts"
    out = tmp_path / "route.md"
    monkeypatch.syspath_prepend(str(scripts))
    monkeypatch.setattr(sys, "argv", ["route_study.py", "--quick", "--check", "--out", str(out)])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(scripts / "route_study.py"), run_name="__main__")
    text = capsys.readouterr().out
    assert done.value.code == 0, text[-2000:]
    assert "check: 3 of 3 claims hold" in text and "DOES NOT HOLD" not in text
    assert "`python scripts/route_study.py --quick --check`" in out.read_text()


@pytest.mark.slow
def test_cli_plans_a_field_and_records_the_route(tmp_path: Path) -> None:
    """``monkeybar plan`` on a field: exit 0, the route in summary.json as field indices
    (with the field), the trajectory over the route's bars, the strobe drawn."""
    import json

    scenario = tmp_path / "field.toml"
    scenario.write_text("[bars]\npoints = [[0, 0], [1.0, 0], [1.4, 0.1]]\ngoal_bar = 2\n\n"
                        "[plan]\nswing_up_knots = 24\nswing_knots = 16\n")
    out = tmp_path / "out"
    run = subprocess.run([sys.executable, "-m", "monkeybar_pin", "plan", str(scenario),
                          "--out", str(out), "--no-html"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    summary = json.loads((out / "summary.json").read_text())
    route = summary["route"]
    assert route["start_bar"] == 0 and route["goal_bar"] == 2 and len(route["field"]) == 3
    assert route["bars"][0] == 0 and route["bars"][-1] == 2
    assert summary["verification"]["verified"]
    assert "route 0 -> " in run.stdout
    assert (out / "plots" / "strobe.png").is_file()
