"""``summary.json`` per phase: each phase's own solve numbers, or none; iterations and parts."""

from __future__ import annotations

import pytest

from monkeybar_pin import BarLayout, TraverseSpec, nominal_robot, plan_traverse
from monkeybar_pin.io.outputs import iteration_counts, summary


@pytest.fixture(scope="module", params=["graph", "sequential"])
def planned(request):
    spec = TraverseSpec(nominal_robot(), BarLayout.from_spacings([1.5, 1.4, 1.3]),
                        mode=request.param)
    traj = plan_traverse(spec)
    return request.param, traj, summary(traj, spec)


def test_phase_values_are_their_own(planned) -> None:
    mode, traj, doc = planned
    phases = doc["phases"]
    if mode == "graph":
        # one NLP: its iterations, time and cost are the summary's, not any phase's
        assert all(ph["iterations"] is None and ph["cost"] is None and
                   ph["solve_time"] is None for ph in phases)
        assert all(ph["solved"] == "in the graph NLP" for ph in phases)
        seeds = traj.stats["seed_phases"]
        assert [ph["seed"]["iterations"] for ph in phases] == [r["iterations"] for r in seeds]
        assert [ph["seed"]["cost"] for ph in phases] == [r["cost"] for r in seeds]
        assert doc["cost"] == traj.stats["report"]["cost"]
    else:
        reports = traj.stats["phases"]
        assert [ph["iterations"] for ph in phases] == [r["iterations"] for r in reports]
        assert [ph["cost"] for ph in phases] == [r["cost"] for r in reports]
        assert len({ph["cost"] for ph in phases}) > 1  # not one value repeated
        assert doc["cost"] == pytest.approx(sum(ph["cost"] for ph in phases))
        assert all(ph["solved"] == "alone" and "seed" not in ph for ph in phases)


def test_iterations_total_and_parts(planned) -> None:
    mode, traj, doc = planned
    counts = doc["iteration_counts"]
    assert counts == iteration_counts(traj)
    if mode == "graph":
        assert counts["graph"] == traj.stats["report"]["iterations"]
        assert counts["total"] == sum(counts["seed"]) + counts["graph"] + sum(
            counts["earlier_graph"])
        assert doc["iterations"] == counts["graph"] + sum(counts["earlier_graph"])
    else:
        assert counts["total"] == sum(counts["phases"]) == doc["iterations"]
