"""Solver reuse across problems of one structure, and compiled against interpreted."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import hanging_from_two_bars

from monkeybar_pin.ocp import solve as solve_mod
from monkeybar_pin.ocp.dircol import PhaseSpec
from monkeybar_pin.ocp.phase import solve_phase
from monkeybar_pin.ocp.problem import CostWeights, SolverOptions, Transcription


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
