"""Flight steps in the route search: a gap beyond reach is crossed by a ricochetal step."""

from __future__ import annotations

import numpy as np
import pytest

from monkeybar_pin.ocp.planning.field import HandholdField
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.route import (
    STEP_KINDS,
    NoRoute,
    feasible_steps,
    kinds_of,
    search_route,
)
from monkeybar_pin.ocp.planning.route_steps import FLIGHT_RANGE
from monkeybar_pin.robot.model import nominal_robot

ROBOT = nominal_robot()
R = ROBOT.reach


def _field(*points: tuple[float, float]) -> HandholdField:
    return HandholdField(tuple((x * R, z * R) for x, z in points))


def _spec() -> TraverseSpec:
    return TraverseSpec(ROBOT, BarLayout(((0.0, 0.0), (1.0, 0.0))))


def test_a_flight_step_is_tried_only_beyond_the_reach_and_within_its_range() -> None:
    """Within reach a step is a swing; beyond it, up to FLIGHT_RANGE reaches and above
    the robot, a flight; each pair gets the first kind that takes it."""
    flight = STEP_KINDS["flight"]
    field = _field((0, 0), (0.6, 0), (1.25, 0.1), (FLIGHT_RANGE + 0.05, 0), (1.1, -0.8))
    assert "a swing" in flight.refusal(ROBOT, field, 0, 1)
    assert flight.refusal(ROBOT, field, 0, 2) is None
    assert "beyond" in flight.refusal(ROBOT, field, 0, 3)
    assert "below" in flight.refusal(ROBOT, field, 0, 4)
    steps = feasible_steps(ROBOT, field, kinds_of(("swing", "flight")))
    assert {j: k.name for j, k in steps[0]} == {1: "swing", 2: "flight"}
    assert flight.prepare(_spec()).allow_flight and not STEP_KINDS["swing"].flies


@pytest.mark.slow
def test_a_gap_beyond_reach_is_flown_and_the_next_swing_starts_from_the_catch(
        tmp_path) -> None:  # noqa: ANN001
    """`monkeybar plan` on a field whose goal lies beyond the start's reach: no route
    with swings only (exit 3); with --allow-flight the route flies from the dead hang,
    then swings on from the state the catch left, and the route's plan (one NLP over
    release, flight and swing) is verified and costs no more than its summed
    primitives."""
    import json

    from monkeybar_pin import cli
    from monkeybar_pin.ocp.result.trajectory import Trajectory

    field = _field((0, 0), (1.2, 0.1), (1.8, 0.1))
    with pytest.raises(NoRoute):
        search_route(field, _spec())
    scenario = tmp_path / "field.toml"
    scenario.write_text(f"[bars]\npoints = {[list(b) for b in field.bars]}\n")
    out = tmp_path / "out"
    assert cli.main(["plan", str(scenario), "--out", str(out), "--quiet"]) == 3
    assert cli.main(["plan", str(scenario), "--allow-flight", "--out", str(out),
                     "--quiet"]) == 0
    route = json.loads((out / "summary.json").read_text())["route"]
    assert route["bars"] == [0, 1, 2] and route["steps"] == ["flight", "swing"]
    traj = Trajectory.load(out / "trajectory.npz")
    assert traj.stats["success"] and traj.verification["max_state_error"] <= 1e-3
    assert traj.verification["phase_kinds"] == ["release", "flight", "swing"]
    assert traj.stats["report"]["cost"] <= route["summed_phase_cost"] * (1 + 1e-9)
    np.testing.assert_allclose(traj.bars, field.array)
