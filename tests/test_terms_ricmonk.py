"""RicMonk's BF problem posed with built-in terms (``scripts/ricmonk_bf.py``)."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


@pytest.fixture()
def bf(monkeypatch):  # noqa: ANN201
    monkeypatch.syspath_prepend(str(SCRIPTS))
    import ricmonk_bf

    return ricmonk_bf


def test_their_numbers_become_the_terms(bf) -> None:
    """Weights R T_j and K V_i, the 0.005-0.5 s steps, the boxes and the clearances."""
    hp = bf.hyperparameters()
    spec, tr = bf.bf_problem(hp)
    terms = {t.name: t for t in spec.terms}
    assert terms["their_cost"].fn.torque == (6000.0, 5000.0)
    assert terms["their_cost"].fn.velocity == (0.0, 500.0, 200.0)
    assert (terms["steps"].lower, terms["steps"].upper) == (0.005, 0.5)
    assert terms["gripper_position"].kind == "grip"
    assert terms["first_torque"].kind == "start" and terms["first_torque"].upper == 0.0
    assert np.allclose(terms["gripper_position"].lower, (0.015, 0.025))
    assert np.allclose(terms["gripper_velocity"].upper, (0.91, -1.19))
    assert terms["gripper_clearance"].lower == (0.003, 0.03, 0.09)
    assert list(spec.robot.torque_limits) == [4.0, 4.0] and tr.max_speed == 12.0
    assert np.allclose(spec.robot.model.upperPositionLimit, hp["theta_limit"])


def test_the_published_plan_meets_their_constraints_and_costs_by_their_formula(bf) -> None:
    """Their gripper point ends in their box (the published final state), every
    constraint holds at the rows, and J is the trapezoid of their integrand."""
    hp = bf.hyperparameters()
    rows = bf.published_rows()
    margins = bf.constraint_margins(hp, rows["q"], rows["v"], rows["tau"])
    assert min(margins.values()) >= -1e-6
    assert abs(margins["final position"]) < 1e-6  # their box is active, as they solved it
    g = bf.running_cost(hp, rows["v"], rows["tau"])
    assert g[0] == pytest.approx(500 * rows["v"][0, 1] ** 2 + 200 * rows["v"][0, 2] ** 2)
    assert bf.trapezoid(rows["t"], g) == pytest.approx(np.trapezoid(g, rows["t"]))
    moved = {**rows, "q": rows["q"] + np.array([0.0, 0.0, 0.05])}
    assert bf.constraint_margins(hp, moved["q"], rows["v"], rows["tau"])["final position"] < 0


@pytest.mark.slow
def test_bf_quick_check(monkeypatch, capsys) -> None:
    """Planned cold from the pump guess and verified; every claim holds (10-20 s)."""
    monkeypatch.syspath_prepend(str(SCRIPTS))
    monkeypatch.setattr(sys, "argv", ["ricmonk_bf.py", "--quick", "--check"])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(SCRIPTS / "ricmonk_bf.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert done.value.code == 0, out[-2000:]
    assert "DOES NOT HOLD" not in out and "check: 5 of 5 claims hold" in out
