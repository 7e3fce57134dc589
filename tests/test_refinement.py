"""Error-driven mesh refinement: split where the re-integrated error is, merge only far below."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.phase import (
    MAX_SPLIT,
    REFINE_SAFETY,
    PhaseResult,
    refined_spec,
    remesh,
)
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.result.verify import VerificationReport
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.ocp.transcription.problem import Transcription
from monkeybar_pin.ocp.transcription.schemes import MAX_UNIFORM_STEPS, uniform_steps
from monkeybar_pin.ocp.transcription.solve import SolveReport
from monkeybar_pin.robot.editing import edit_robot

TOL = 1e-3


def _result(robot, errors: list[float], scheme: str = "hermite_simpson") -> PhaseResult:
    """A phase of ``len(errors)`` unequal intervals with the given re-integration errors."""
    n = len(errors) + 1
    h = 0.05 * (1.0 + 0.5 * np.sin(np.arange(n - 1)))
    time = np.concatenate([[0.0], np.cumsum(h)])
    zeros = np.zeros((n, robot.nq))
    spec = PhaseSpec(robot, (1.5, 0.0), n, (np.zeros(robot.nq), np.zeros(robot.nv)))
    report = SolveReport("Solve_Succeeded", True, 1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1, 1)
    ver = VerificationReport(tuple(errors), max(errors), 0.0, 1.0)
    return PhaseResult(spec, scheme, time, zeros, zeros, zeros, np.zeros((n, robot.nu)),
                       np.zeros((n - 1, robot.nu)), h, report, ver)


def test_only_intervals_above_the_target_are_split(robot) -> None:
    """A large error splits its own interval into more pieces than a small excess does;
    intervals within the target are kept as they are (same knot times); the phase keeps
    its duration and its nominal steps add up to the same total."""
    errors = [1e-5, 1e-5, 2e-3, 1e-5, 5e-2, 1e-5, 1e-5]
    res = _result(robot, errors)
    nominal = np.full(len(errors), 0.05)
    times, steps = remesh(res, TOL, nominal)
    assert times[0] == 0.0 and times[-1] == pytest.approx(res.duration, abs=1e-15)
    assert np.sum(steps) == pytest.approx(np.sum(nominal))
    assert np.all(np.diff(times) > 0) and len(steps) == len(times) - 1
    pieces = [int(np.sum((times > res.time[k] + 1e-12) & (times < res.time[k + 1] - 1e-12))) + 1
              for k in range(len(errors))]
    assert pieces[0] == pieces[1] == pieces[3] == pieces[5] == pieces[6] == 1
    assert 2 <= pieces[2] < pieces[4] <= MAX_SPLIT
    # the predicted error of each piece (cubic convergence assumed) meets the target
    assert errors[4] / pieces[4] ** 3 <= TOL / REFINE_SAFETY
    for k in (0, 1, 3, 5, 6):
        assert np.any(np.isclose(times, res.time[k]))


def test_needless_intervals_are_merged_far_from_any_split(robot) -> None:
    """Runs of intervals resolved far beyond the tolerance are merged in pairs, but not
    next to an interval that needs splitting; nothing is merged at ordinary errors."""
    tiny = 1e-12
    res = _result(robot, [tiny] * 8 + [5e-3] + [tiny] * 3)
    times, steps = remesh(res, TOL, np.full(12, 0.05))
    assert len(times) - 1 < 12  # the first run was coarsened...
    assert np.any(np.isclose(steps, 0.1))
    for k in (7, 8, 9, 10):  # ...but not within two intervals of the split
        assert np.any(np.isclose(times, res.time[k]))
    ordinary = _result(robot, [1e-4] * 12)
    t2, s2 = remesh(ordinary, TOL, np.full(12, 0.05))
    np.testing.assert_allclose(t2, ordinary.time)


def test_spread_error_refines_uniformly_localised_error_where_it_is(robot) -> None:
    """A uniform mesh with a tenth or more of its intervals above the split target gets
    1.5 times its intervals and a step shrunk alike (uniform, no per-interval steps);
    one with the error at a single interval is split there only; a phase refined
    uniformly before stays uniform whatever its errors."""
    tr = Transcription(dt_goal=0.05)
    spread = _result(robot, [2e-3 if k % 4 == 0 else 1e-5 for k in range(20)])
    new, warm = refined_spec(spread, TOL, tr)
    assert (new.knots, new.steps) == (1 + int(np.ceil(1.5 * 20)), None)
    assert new.dt_goal == pytest.approx(0.05 * 20 / 30)
    assert len(warm.h) == new.knots - 1
    local = _result(robot, [1e-5] * 9 + [5e-2] + [1e-5] * 10)
    new, _ = refined_spec(local, TOL, tr)
    assert new.steps is not None and new.dt_goal == 0.05
    assert 21 < new.knots < 31 and np.sum(new.steps) == pytest.approx(20 * 0.05)
    once = replace(local, spec=replace(local.spec, dt_goal=0.05 * 20 / 30))
    new, _ = refined_spec(once, TOL, tr)  # 5e-2 at order 5: two 1.5 steps at once
    assert (new.knots, new.steps) == (1 + int(np.ceil(1.5 * np.ceil(1.5 * 20))), None)


def test_a_far_too_coarse_uniform_mesh_takes_the_steps_its_order_predicts() -> None:
    """The 1.5 steps of a uniform round are as many as the scheme's order predicts
    to bring the largest error to the tolerance: one for an error just above it, more
    the further above (fewer for a higher order), never more than the cap, and one
    when the error is already within (a path term asked for the refinement)."""
    assert uniform_steps(2e-3, TOL, 5) == 1
    assert uniform_steps(2e-2, TOL, 5) == 2
    assert uniform_steps(0.32, TOL, 5) == 3  # a 20-knot phase that verifies at 67
    assert uniform_steps(0.32, TOL, 9) == 2
    assert uniform_steps(0.9, TOL, 3) == MAX_UNIFORM_STEPS
    assert uniform_steps(62.0, TOL, 9) == 1  # a mesh that misses the motion altogether
    assert uniform_steps(5e-4, TOL, 5) == uniform_steps(float("nan"), TOL, 5) == 1
    for err, order in ((2e-3, 5), (0.32, 5), (0.32, 9), (5e-2, 3)):
        n = uniform_steps(err, TOL, order)  # the predicted error of those steps is in
        assert err / 1.5 ** (order * n) <= TOL or n == MAX_UNIFORM_STEPS
        assert n == 1 or err / 1.5 ** (order * (n - 1)) > TOL  # and one step fewer is not


@pytest.mark.slow
def test_refinement_of_a_spread_error_verifies(robot) -> None:
    """The paper's 1:2 robot needs refinement at its default knots (one swing-up
    interval re-integrates at 0.13, a third of them above the split target): the
    refined plan verifies below the tolerance, each refined phase on a uniform mesh
    (the swing-up's error is spread over the phase) whose knots are the 1.5 steps'
    counts, a swing after a refined swing starting on its step."""
    heavy = edit_robot(robot, masses={"shoulder": 1.0, "hand1": 2.0, "hand2": 2.0})
    spec = TraverseSpec(heavy, BarLayout.equal(1.5, 3), mode="sequential")
    traj = plan_traverse(spec)
    assert traj.stats["success"] and traj.verification["max_state_error"] <= TOL
    assert 1 <= max(traj.stats["refinements"]) <= spec.refinements
    step = spec.transcription.step
    dt = step  # the nominal step of the previous phase
    for p, done in enumerate(traj.stats["refinements"]):
        base = spec.swing_up_knots if p == 0 else spec.swing_knots
        first = base
        if p >= 2 and dt < step / 1.5:  # a refined swing's step is carried to the next
            first = 1 + int(np.ceil((base - 1) * step / dt - 1e-9))
        knots = [first]
        for _ in range(done * MAX_UNIFORM_STEPS):  # the uniform steps' knot counts
            knots.append(1 + int(np.ceil(1.5 * (knots[-1] - 1))))
        n = int(np.count_nonzero(traj.phase == p))
        assert n in knots[done:]
        dt = step * (base - 1) / (n - 1)  # the step the phase ended on


def test_a_local_round_that_made_the_error_worse_is_redone_uniformly(robot) -> None:
    """A locally refined mesh that re-integrates worse than the mesh it came from has
    diverged (not one that improved, nor a uniform one); the better mesh is then
    refined uniformly: 1.5 times its intervals, no per-interval steps, its mean
    nominal step shrunk alike (the duration bounds stay)."""
    from monkeybar_pin.ocp.planning.sequential import diverged, uniform_refinement

    old = _result(robot, [1e-5] * 9 + [2e-3] + [1e-5] * 10)
    steps = tuple(float(x) for x in np.linspace(0.04, 0.06, 20))
    old = replace(old, spec=replace(old.spec, dt_goal=0.05, steps=steps))
    worse = replace(old, verification=replace(old.verification, max_state_error=5e-3))
    better = replace(old, verification=replace(old.verification, max_state_error=1e-3))
    assert diverged(worse, old, TOL) and not diverged(better, old, TOL)
    uniform = replace(worse, spec=replace(worse.spec, steps=None))
    assert not diverged(uniform, old, TOL)
    new, warm = uniform_refinement(old, TOL, Transcription(dt_goal=0.05))
    assert (new.knots, new.steps) == (31, None)
    assert new.dt_goal * 30 == pytest.approx(np.mean(steps) * 20)
    assert len(warm.h) == 30
