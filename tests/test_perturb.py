"""Perturbations, the Monte-Carlo robustness report, the track command and the study script."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

from monkeybar_pin import BarLayout, TraverseSpec, cli, plan_traverse
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.tracking.perturb import Perturbation, PerturbationSpec, monte_carlo

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


@pytest.fixture(scope="module")
def traj3(robot) -> Trajectory:  # noqa: ANN001
    """A three-bar plan."""
    return plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 3)))


def test_sampling_is_seeded_and_bounded(robot) -> None:  # noqa: ANN001
    """Same rng seed, same draw; factors within [1 - e, 1 + e]; angle errors within bound."""
    spec = PerturbationSpec(mass_error=0.1, inertia_error=0.2, length_error=0.05,
                            damping=0.3, initial_error_deg=1.0)
    a = spec.sample(robot, np.random.default_rng([0, 1]))
    b = spec.sample(robot, np.random.default_rng([0, 1]))
    c = spec.sample(robot, np.random.default_rng([0, 2]))
    assert a == b and a != c
    assert set(a.mass_factors) == {"hand1", "shoulder", "hand2"}
    assert set(a.inertia_factors) == {"arm1", "arm2"}
    assert set(a.length_factors) == {"arm1", "arm2"}
    assert all(0.9 <= f <= 1.1 for f in a.mass_factors.values())
    assert all(0.8 <= f <= 1.2 for f in a.inertia_factors.values())
    assert np.abs(a.initial_error[:2]).max() <= np.deg2rad(1.0)
    assert a.initial_error[2:] == (0.0, 0.0)
    assert a.damping == {"grip": 0.3, "shoulder_joint": 0.3}


def test_plant_is_the_edited_robot(robot) -> None:  # noqa: ANN001
    """Perturbation.plant scales the URDF masses, inertias and arm lengths."""
    pert = Perturbation(mass_factors={"hand2": 1.1}, inertia_factors={"arm1": 0.9},
                        length_factors={"arm2": 1.05}, damping={"grip": 0.1})
    plant = pert.plant(robot)
    assert plant.robot.masses["hand2"] == pytest.approx(1.1)
    assert plant.robot.link_lengths["arm2"] == pytest.approx(1.05)
    assert plant.robot.link_lengths["arm1"] == pytest.approx(1.0)
    from monkeybar_pin.robot.urdf import parse_urdf

    assert parse_urdf(plant.robot.urdf).links["arm1"].inertia[0, 0] == pytest.approx(0.18)
    assert plant.damping == {"grip": 0.1}
    assert Perturbation().plant(robot).robot is robot


def test_spec_is_validated() -> None:
    """Negative or >= 100 % bounds raise InvalidParameter."""
    with pytest.raises(InvalidParameter, match="mass_error must be < 1"):
        PerturbationSpec(mass_error=1.0)
    with pytest.raises(InvalidParameter, match="damping must be >= 0"):
        PerturbationSpec(damping=-0.1)


def test_report_small_run(traj3) -> None:  # noqa: ANN001
    """Two trials: the table, Markdown and JSON form hold one row per controller."""
    rep = monte_carlo(traj3, PerturbationSpec(), trials=2, seed=1)
    assert set(rep.modes) == {"tvlqr", "open_loop"} and rep.trials == 2
    m = rep.modes["tvlqr"]
    assert m.caught.shape == (2, 2) and m.distance.shape == (2, 2)
    assert "catch 2" in rep.table() and rep.markdown().count("\n") == 3
    d = rep.to_dict()
    assert d["modes"]["open_loop"]["caught"] and len(d["perturbations"]) == 2
    with pytest.raises(InvalidParameter, match="trials"):
        monte_carlo(traj3, trials=0)
    with pytest.raises(InvalidParameter, match="modes"):
        monte_carlo(traj3, trials=1, modes=("pid",))


@pytest.mark.slow
def test_tvlqr_is_robust_open_loop_is_not(traj3) -> None:  # noqa: ANN001
    """+-10 % masses and inertias, 1 deg initial error, 5 seeded trials, 2 cm radius.

    TVLQR catches both bars in >= 95 % of the trials (all five); open loop fails in most.
    The 6-bar, 20-trial version is docs/tracking_results.md's, checked by
    ``scripts/tracking_study.py --check``.
    """
    rep = monte_carlo(traj3, PerturbationSpec(mass_error=0.1, inertia_error=0.1,
                                              initial_error_deg=1.0), trials=5, seed=0)
    print(rep.table())
    assert rep.modes["tvlqr"].success_rate >= 0.95
    assert rep.modes["open_loop"].success_rate < 0.5
    caught = rep.modes["tvlqr"].distance[rep.modes["tvlqr"].caught]
    assert np.all(caught < 0.02)


def test_track_command(traj3, tmp_path, capsys) -> None:  # noqa: ANN001
    """monkeybar track prints the exact-model runs and the table, writes JSON and a plot."""
    path = tmp_path / "plan.npz"
    traj3.save(path)
    rc = cli.main(["track", str(path), "--trials", "2", "--mass-error", "0.05",
                   "--out", str(tmp_path / "out")])
    text = capsys.readouterr().out
    assert rc == 0
    assert "exact model, tvlqr" in text and "all caught" in text
    assert (tmp_path / "out" / "tracking.json").is_file()
    assert (tmp_path / "out" / "tracking.png").is_file()
    assert cli.main(["track", str(path), "--trials", "1", "--quiet",
                     "--out", str(tmp_path / "q")]) == 0
    assert capsys.readouterr().out == ""


def test_track_bad_input(tmp_path, capsys) -> None:  # noqa: ANN001
    """A missing file or a bad option exits 2 with one line on stderr."""
    assert cli.main(["track", str(tmp_path / "none.npz")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not found" in err


def test_plot_tracking(traj3) -> None:  # noqa: ANN001
    """The plot has one distance line per run and phase."""
    from monkeybar_pin.tracking.plots import plot_tracking
    from monkeybar_pin.tracking.simulate import simulate
    from monkeybar_pin.tracking.tvlqr import open_loop_controller

    run = simulate(traj3, open_loop_controller(traj3))
    fig = plot_tracking({"open_loop": run})
    assert len(fig.axes) == 2
    assert len([ln for ln in fig.axes[0].lines if len(ln.get_xdata()) > 1]) >= 2


def test_study_script_quick(tmp_path, monkeypatch, capsys) -> None:  # noqa: ANN001
    """scripts/tracking_study.py --quick runs and writes its Markdown where told."""
    out = tmp_path / "tracking_results.md"
    monkeypatch.setattr(sys, "argv", ["tracking_study.py", "--quick", "--output", str(out)])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(SCRIPTS / "tracking_study.py"), run_name="__main__")
    assert done.value.code == 0
    assert "all caught" in capsys.readouterr().out
    assert "| tvlqr |" in out.read_text()
