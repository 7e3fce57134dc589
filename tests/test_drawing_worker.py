"""The drawing worker: plots and page of a saved plan from a second process, and the
command's own drawing when the worker cannot."""

from __future__ import annotations

from pathlib import Path

import pytest
from synthetic_trajectory import make_trajectory

from monkeybar_pin import cli
from monkeybar_pin.viz import worker as worker_mod
from monkeybar_pin.viz.worker import DrawingWorker


def test_worker_draws_a_saved_plan(tmp_path: Path) -> None:
    npz = make_trajectory().save(tmp_path / "trajectory.npz")
    with DrawingWorker() as worker:
        worker.draw(npz, tmp_path, html=True)
        assert worker.wait(), worker.error
    for name in ("plots/joint_angles.png", "plots/torque.png", "plots/strobe.png",
                 "animation.html"):
        assert (tmp_path / name).stat().st_size > 1000, name


def test_worker_reports_an_error(tmp_path: Path) -> None:
    with DrawingWorker() as worker:
        worker.draw(tmp_path / "missing.npz", tmp_path, html=False)
        assert not worker.wait()
    assert worker.error and "missing.npz" in worker.error


def test_worker_without_a_plan_exits(tmp_path: Path) -> None:
    worker = DrawingWorker()
    proc = worker.proc
    worker.close()  # the plan failed: nothing to draw
    assert proc is not None and proc.returncode == 0
    assert not worker.wait()


@pytest.mark.parametrize("works", [True, False])
def test_plan_writes_every_output_either_way(tmp_path: Path, monkeypatch, works: bool) -> None:
    """With the worker, or drawing in the command when the worker fails."""
    if not works:
        monkeypatch.setattr(worker_mod.DrawingWorker, "wait", lambda self: False)
    out = tmp_path / "plan"
    assert cli.main(["plan", "--bars", "1.5,1.4", "--quiet", "--out", str(out)]) == 0
    for name in ("trajectory.npz", "trajectory.csv", "summary.json", "animation.html",
                 "plots/joint_angles.png", "plots/torque.png", "plots/strobe.png"):
        assert (out / name).stat().st_size > 0, name
