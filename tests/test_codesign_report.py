"""Co-design reporting: the objective optimised, both objectives, values at their bounds,
and the scenario beside the URDF that reproduces the re-plan."""

from __future__ import annotations

from pathlib import Path

import pytest
import tomllib

from monkeybar_pin import BarLayout, TraverseSpec, load_scenario, nominal_robot, plan_traverse
from monkeybar_pin.design.codesign import optimize_design, plan_cost


@pytest.fixture(scope="module")
def result():
    spec = TraverseSpec(nominal_robot(), BarLayout.equal(1.5, 3))
    # a narrow box on the mass: the optimum presses against one side of it
    return spec, optimize_design(spec, free={"hand2.mass": (0.95, 1.05),
                                             "arm2.length": (0.7, 1.3)}, rounds=1)


def test_objective_is_the_traverse_own_and_both_reported(result) -> None:
    spec, res = result
    assert res.objective == spec.transcription.objective == "quadratic"
    nominal = plan_traverse(spec)  # what `monkeybar plan` gives for this robot
    assert res.nominal_cost == pytest.approx(plan_cost(nominal), rel=1e-6)
    assert res.nominal_effort == pytest.approx(nominal.stats["total_effort"], rel=1e-6)
    report = res.report()
    assert report["objective"] == "quadratic"
    assert set(report["effort"]) == {"nominal", "codesign", "replanned"}
    assert set(report["cost"]) == {"nominal", "replanned"}
    assert report["cost"]["replanned"] <= report["cost"]["nominal"] * (1 + 1e-3)


def test_values_at_bounds_flagged(result) -> None:
    _, res = result
    flagged = res.at_bounds
    for name, (lo, hi) in res.bounds.items():
        v = res.values[name]
        at = "lower" if v - lo <= 1e-4 * (hi - lo) else "upper" if hi - v <= 1e-4 * (hi - lo) \
            else None
        assert flagged.get(name) == at
    assert "hand2.mass" in flagged  # the narrow box binds


def test_scenario_beside_urdf_reproduces_replan(result, tmp_path: Path) -> None:
    _, res = result
    urdf = res.write_urdf(tmp_path / "optimum.urdf")
    scenario = tmp_path / "optimum.toml"
    text = scenario.read_text()
    assert "objective = \"quadratic\"" in text and "at its" in text
    assert tomllib.loads(text)["robot"]["urdf"] == urdf.name
    again = plan_traverse(load_scenario(scenario))
    assert again.stats["total_effort"] == pytest.approx(res.replanned_effort, rel=1e-6)
    assert plan_cost(again) == pytest.approx(res.replanned_cost, rel=1e-6)
