"""Solver reuse across problems of one structure, and compiled against interpreted."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import hanging_from_two_bars

from monkeybar_pin.ocp.planning.phase import solve_phase
from monkeybar_pin.ocp.transcription import solve as solve_mod
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.ocp.transcription.problem import CostWeights, SolverOptions, Transcription


def test_solver_is_reused_for_new_targets_and_weights(robot) -> None:
    """Changing only the target bar or the weights reuses the built solver,
    and the reused solver solves the new problem (the hand ends on the new bar)."""
    solve_mod._SOLVERS.clear()
    start = hanging_from_two_bars(robot, 1.5)
    first = solve_phase(PhaseSpec(robot, (1.5, 0.0), 20, start))
    moved = solve_phase(PhaseSpec(robot, (1.45, 0.05), 20, start),
                        Transcription(weights=CostWeights(q=2.0)))
    assert first.report.solver_source == "built"
    assert moved.report.solver_source == "reused"
    assert moved.verification.hand_error < 1e-6
    other = solve_phase(PhaseSpec(robot, (1.5, 0.0), 21, start))
    assert other.report.solver_source == "built"  # a new structure


@pytest.mark.slow
@pytest.mark.skipif(solve_mod.compiler() is None, reason="no C compiler on this machine")
def test_codegen_matches_interpreted(robot, tmp_path, monkeypatch) -> None:
    """The NLP compiled to C gives the interpreted solution to 1e-8, and the second
    build loads the compiled library from the disk cache."""
    monkeypatch.setenv("MONKEYBAR_CACHE_DIR", str(tmp_path))
    spec = PhaseSpec(robot, (1.5, 0.0), 20, hanging_from_two_bars(robot, 1.5))
    solve_mod._SOLVERS.clear()
    interpreted = solve_phase(spec)
    compiled = solve_phase(spec, solver=SolverOptions(codegen=True))
    assert compiled.report.solver_source == "codegen"
    libs = list((tmp_path / "codegen").glob("*.so"))
    assert len(libs) == 1
    np.testing.assert_allclose(compiled.q, interpreted.q, atol=1e-8)
    np.testing.assert_allclose(compiled.tau, interpreted.tau, atol=1e-8)
    solve_mod._SOLVERS.clear()
    again = solve_phase(spec, solver=SolverOptions(codegen=True))
    assert again.report.solver_source == "codegen"
    assert again.report.build_time < compiled.report.build_time / 5


def test_link_parameter_variants_reuse_solver_and_dynamics(monkeypatch) -> None:
    """Variants with other masses, inertias or arm lengths plan with no new solver and
    no new bridge run (both counted), and each plan re-integrates on the variant's own
    numeric Pinocchio model (so the NLP used the variant's parameters)."""
    from monkeybar_pin.ocp.planning.graph import TraverseSpec
    from monkeybar_pin.ocp.planning.layout import BarLayout
    from monkeybar_pin.ocp.planning.planner import plan_traverse
    from monkeybar_pin.robot import bridge as bridge_mod
    from monkeybar_pin.robot.editing import edit_robot
    from monkeybar_pin.robot.model import nominal_robot

    nominal = nominal_robot()
    layout = BarLayout.equal(1.5, 3)
    # No refinement: every variant keeps the knots, hence the structure; the plans
    # are held to 5e-3 (a plan above its tolerance would raise).
    first = plan_traverse(TraverseSpec(nominal, layout, catch="impact", refinements=0,
                                       max_state_error=5e-3))
    builds, runs = [], []
    real_nlpsol = solve_mod.ca.nlpsol
    monkeypatch.setattr(solve_mod.ca, "nlpsol",
                        lambda *a, **k: builds.append(a[0]) or real_nlpsol(*a, **k))
    monkeypatch.setattr(bridge_mod, "_run", lambda *a: runs.append(a))
    variants = [edit_robot(nominal, masses={"shoulder": 3.5}),
                edit_robot(nominal, arm_lengths={"arm1": 1.1, "arm2": 0.9},
                           inertias={"arm2": 0.12})]
    for variant in variants:
        traj = plan_traverse(TraverseSpec(variant, layout, catch="impact",
                                          refinements=0, max_state_error=5e-3))
        assert traj.stats["success"] and traj.verification["max_state_error"] <= 5e-3
        assert abs(traj.stats["total_effort"] - first.stats["total_effort"]) > 1e-3
    assert builds == [] and runs == []


@pytest.mark.parametrize("catch", ["rest", "impact"])
def test_nlp_template_numbers_equal_a_fresh_build(catch: str) -> None:
    """A traverse NLP copied from the template of another robot variant and layout has
    exactly the bounds, guess and parameter values of the same traverse built anew;
    and the one-phase template likewise."""
    from monkeybar_pin.ocp.planning import graph as graph_mod
    from monkeybar_pin.ocp.planning import phase as phase_mod
    from monkeybar_pin.ocp.planning.graph import TraverseSpec, build_traverse
    from monkeybar_pin.ocp.planning.layout import BarLayout
    from monkeybar_pin.ocp.planning.phase import build_phase
    from monkeybar_pin.robot.editing import edit_robot
    from monkeybar_pin.robot.model import nominal_robot

    nominal = nominal_robot()
    variant = edit_robot(nominal, masses={"shoulder": 2.2}, arm_lengths={"arm1": 1.1})
    first = TraverseSpec(nominal, BarLayout.equal(1.5, 4), catch=catch, max_impulse=9.0)
    second = TraverseSpec(variant, BarLayout.from_spacings([1.4, 1.6, 1.5], [0.0, 0.1, -0.1, 0]),
                          catch=catch, max_impulse=9.0, seed=4)
    for templates, build in ((graph_mod.TEMPLATES, build_traverse),
                             (phase_mod.TEMPLATES, None)):
        templates.clear()
        if build is None:  # one phase: the last swing of each traverse
            def build(spec):  # noqa: ANN001, ANN202
                from monkeybar_pin.ocp.planning.graph import build_graph
                return build_phase(build_graph(spec).phases[-1], spec.transcription)
        build(first)
        copied = build(second)[0]
        templates.clear()
        fresh = build(second)[0]
        assert copied.structure == fresh.structure
        a, b = copied.bounds(), fresh.bounds()
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
