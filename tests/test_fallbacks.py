"""The planner's second tries, each reached by a constructed failure.

Backtracking into the other catch pose, the relaxed-torque last resort, the graph
fallback (re-seeded graph, or the phase-by-phase plan kept) and the direct graph
seeding. A failure that would take a long physical construction is forced by
replacing one solve with a failing one; what follows runs for real, and each test
checks the plan that comes out: a success, verified, with the path taken recorded.
"""

from __future__ import annotations

import numpy as np
import pytest

from monkeybar_pin import BarLayout, TraverseSpec, plan_traverse
from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.ocp.planning import planner, sequential
from monkeybar_pin.ocp.planning.branches import branch_index
from monkeybar_pin.ocp.planning.graph import build_graph
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.result.verify import verify_trajectory
from monkeybar_pin.robot.model import nominal_robot

LAYOUT = BarLayout.equal(1.5, 3)


def _verified(traj: Trajectory) -> None:
    """A success whose fresh re-integration is within the recorded tolerance."""
    assert traj.stats["success"] is True and traj.stats["status"] == "Verified"
    tol = traj.verification["tolerance"]
    assert max(r.max_state_error for r in verify_trajectory(traj)) <= tol
    assert max(r.hand_error for r in verify_trajectory(traj)) < 1e-6


def test_backtracking_re_solves_the_previous_phase_into_its_other_pose(monkeypatch) -> None:
    """Phase 1 cannot start from phase 0's hanging catch pose (forced): the planner
    goes back, solves phase 0 into its other catch pose, and plans phase 1 from
    there. The plan verifies and its first catch is in the other pose."""
    spec = TraverseSpec(nominal_robot(), LAYOUT, mode="sequential")
    real = sequential.solve_one
    calls: list[tuple[int, int | None]] = []

    def solve_one(spec, graph, p, results, warm, pose=None, progress=None):  # noqa: ANN001, ANN202
        calls.append((p, pose))
        if p == 1 and branch_index(results[0].spec, results[0].q[-1]) == 0:
            return None, 0, None  # nothing starts from the hanging pose
        return real(spec, graph, p, results, warm, pose)

    monkeypatch.setattr(sequential, "solve_one", solve_one)
    traj = plan_traverse(spec)
    _verified(traj)
    assert calls[:3] == [(0, None), (1, None), (0, 1)] and calls[3][0] == 1
    graph = build_graph(spec)
    end = traj.phase_slice(0).stop - 1
    assert branch_index(graph.phases[0], traj.q[end]) == 1


def test_no_pose_left_to_backtrack_to_ends_in_the_last_resort(monkeypatch) -> None:
    """When the first phase's ladder keeps nothing (forced) there is no earlier phase
    to go back to: the relaxed-torque solve is tried, its torque is within the limit,
    and its rescue is the plan; the attempts name it."""
    spec = TraverseSpec(nominal_robot(), BarLayout.equal(1.5, 2), mode="sequential")
    real = sequential.solve_one

    def solve_one(spec, graph, p, results, warm, pose=None, progress=None):  # noqa: ANN001, ANN202
        if p == 0:
            return None, 0, None
        return real(spec, graph, p, results, warm, pose)

    monkeypatch.setattr(sequential, "solve_one", solve_one)
    traj = plan_traverse(spec)
    _verified(traj)
    rescue = traj.stats["phase_attempts"][0][-1]
    assert rescue["rung"]["guess"] == "relaxed" and rescue["success"]
    assert np.abs(traj.tau).max() <= traj.torque_limits.max() + 1e-6


def test_last_resort_fails_diagnosed_when_the_relaxed_torque_is_too_high(monkeypatch) -> None:
    """With the first phase's ladder forced to keep nothing and a shoulder limited to
    1 N m, the relaxed solve needs more than the limit: PlanningFailed names the step
    and the torque it needs, over twice the limit."""
    from monkeybar_pin.robot.editing import edit_robot

    weak = edit_robot(nominal_robot(), efforts={"shoulder_joint": 1.0})
    spec = TraverseSpec(weak, BarLayout.equal(1.5, 2), mode="sequential", retry_budget=0)
    monkeypatch.setattr(sequential, "solve_one",
                        lambda *args, **kwargs: (None, 0, None))
    with pytest.raises(PlanningFailed, match=r"step 0 \(bar 0 -> 1\)") as err:
        plan_traverse(spec)
    assert err.value.reason == "torque" and "limit 1.0 N m" in str(err.value)
    needed = err.value.stats["diagnosis"]["needed_torque"][0]
    assert needed > 2.0 and f"at most {needed:.1f} N m" in str(err.value)


@pytest.fixture()
def graph_fails_once(monkeypatch) -> list[int]:  # noqa: ANN001
    """The first whole-graph solve fails (IPOPT's status); later ones run."""
    real = planner._solve_graph
    calls: list[int] = []

    def solve_graph(spec, graph, warm=None):  # noqa: ANN001, ANN202
        calls.append(len(graph.phases))
        if len(calls) == 1:
            raise PlanningFailed("Restoration_Failed", {}, None)
        return real(spec, graph, warm)

    monkeypatch.setattr(planner, "_solve_graph", solve_graph)
    return calls


def test_graph_fallback_re_seeds_with_the_traverse_catch(graph_fails_once) -> None:
    """A failed whole-graph solve of an impact traverse is re-seeded phase by phase
    with impact catches and solved again: the plan verifies and records the fallback."""
    traj = plan_traverse(TraverseSpec(nominal_robot(), LAYOUT, catch="impact"))
    _verified(traj)
    assert len(graph_fails_once) >= 2
    assert traj.stats["ladder"]["fallback"] == "impact seeds"
    assert traj.stats["mode"] == "graph"


def test_graph_fallback_keeps_the_phase_by_phase_plan(monkeypatch) -> None:
    """When the re-seeded graph fails too, the phase-by-phase plan is kept, verified,
    and the fallback is recorded as "sequential"."""
    def fail(spec, graph, warm=None):  # noqa: ANN001, ANN202
        raise PlanningFailed("Restoration_Failed", {}, None)

    monkeypatch.setattr(planner, "_solve_graph", fail)
    traj = plan_traverse(TraverseSpec(nominal_robot(), LAYOUT))
    _verified(traj)
    assert traj.stats["ladder"]["fallback"] == "sequential"


def test_graph_failure_without_a_ladder_budget_is_raised(monkeypatch) -> None:
    """With the retry budget at 0 there is no fallback: the graph's failure is raised."""
    def fail(spec, graph, warm=None):  # noqa: ANN001, ANN202
        raise PlanningFailed("Restoration_Failed", {}, None)

    monkeypatch.setattr(planner, "_solve_graph", fail)
    with pytest.raises(PlanningFailed) as err:
        plan_traverse(TraverseSpec(nominal_robot(), LAYOUT, retry_budget=0))
    assert err.value.status == "Restoration_Failed"


def test_direct_graph_seeding_solves_the_whole_nlp_at_once() -> None:
    """graph_seed="direct" skips the phase-by-phase seeding (no seed solve time, no
    seed phases) and solves the whole NLP from the guess: a verified plan that
    catches every bar. On this traverse it lands in a costlier local optimum than the
    seeded graph, which is why the seeding is the default."""
    direct = plan_traverse(TraverseSpec(nominal_robot(), LAYOUT, graph_seed="direct"))
    _verified(direct)
    assert direct.stats["seed_solve_time"] == 0.0 and "seed_phases" not in direct.stats
    assert direct.stats["mode"] == "graph" and direct.n_phases == len(LAYOUT) - 1
