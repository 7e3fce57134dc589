"""The drawing worker: plots and page of a saved plan from a second process, and the
command's own drawing when the worker cannot."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
from synthetic_trajectory import make_trajectory

from monkeybar_pin import cli
from monkeybar_pin.viz import worker as worker_mod
from monkeybar_pin.viz.worker import DrawingWorker


@pytest.fixture(params=["fork", "spawn"])
def how(request, monkeypatch) -> str:
    """Both kinds of worker: a fork of this process, and a new interpreter."""
    if request.param == "spawn":
        monkeypatch.setattr(worker_mod, "_fork_is_safe", lambda: False)
    elif not worker_mod._fork_is_safe():  # an earlier test left a thread (tqdm's monitor)
        pytest.skip("other threads run in this process; test_fork_in_a_fresh_process forks")
    return request.param


def test_fork_in_a_fresh_process(tmp_path: Path) -> None:
    """The command's case: a process whose only other thread is the Ctrl-C watcher forks."""
    npz = make_trajectory().save(tmp_path / "trajectory.npz")
    code = f"""
import threading
from pathlib import Path
from monkeybar_pin.cli import _interrupt
from monkeybar_pin.viz import worker as w
assert _interrupt.install()
assert [t.name for t in threading.enumerate()][1:] == ["monkeybar-signals"], threading.enumerate()
with w.DrawingWorker() as d:
    assert d._pid is not None
    d.draw(Path({str(npz)!r}), Path({str(tmp_path)!r}))
    assert d.wait(), d.error
print("forked and drew")
"""
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0 and "forked and drew" in res.stdout, res.stderr
    assert (tmp_path / "animation.html").stat().st_size > 1e5
    assert (tmp_path / "plots" / "strobe.png").stat().st_size > 1000


def test_worker_draws_a_saved_plan(tmp_path: Path, how: str) -> None:
    npz = make_trajectory().save(tmp_path / "trajectory.npz")
    with DrawingWorker() as worker:
        assert (worker._pid is not None) == (how == "fork")
        worker.draw(npz, tmp_path, html=True)
        assert worker.wait(), worker.error
    for name in ("plots/joint_angles.png", "plots/torque.png", "plots/strobe.png",
                 "animation.html"):
        assert (tmp_path / name).stat().st_size > 1000, name


def test_worker_reports_an_error(tmp_path: Path, how: str) -> None:
    with DrawingWorker() as worker:
        worker.draw(tmp_path / "missing.npz", tmp_path, html=False)
        assert not worker.wait()
    assert worker.error and "missing.npz" in worker.error


def test_worker_without_a_plan_exits(how: str) -> None:
    worker = DrawingWorker(html=False)
    pid = worker._pid if how == "fork" else worker._proc.pid
    worker.close()  # the plan failed: nothing to draw; close() reaps the worker
    assert not Path(f"/proc/{pid}").exists()
    assert not worker.wait() and worker.error


def test_stuck_worker_is_given_up(tmp_path: Path) -> None:
    """No report in time: the command is told, and the (forked) worker is ended."""
    npz = make_trajectory().save(tmp_path / "trajectory.npz")
    code = f"""
import time
from pathlib import Path
from monkeybar_pin.viz import worker as w
w.draw = lambda *a: time.sleep(60)  # the fork inherits it: a worker that never reports
d = w.DrawingWorker(html=False)
pid = d._pid
assert pid is not None
d.draw(Path({str(npz)!r}), Path({str(tmp_path)!r}), html=False)
t0 = time.monotonic()
assert not d.wait(timeout=2.0) and "no report" in d.error, d.error
assert time.monotonic() - t0 < 10 and not Path(f"/proc/{{pid}}").exists()
print("given up")
"""
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0 and "given up" in res.stdout, res.stderr


@pytest.mark.parametrize("works", [True, False])
def test_plan_writes_every_output_either_way(tmp_path: Path, monkeypatch, works: bool) -> None:
    """With the worker, or drawing in the command when the worker fails. A failed wait
    ends the worker, as the real one does, before the command draws by itself (a
    worker still drawing into the folder would race the command's own drawing)."""
    if not works:
        monkeypatch.setattr(worker_mod.DrawingWorker, "wait",
                            lambda self, timeout=0: self.close() or False)
    out = tmp_path / "plan"
    assert cli.main(["plan", "--bars", "1.5,1.4", "--quiet", "--out", str(out)]) == 0
    for name in ("trajectory.npz", "trajectory.csv", "summary.json", "animation.html",
                 "plots/joint_angles.png", "plots/torque.png", "plots/strobe.png"):
        assert (out / name).stat().st_size > 0, name


def test_page_drawn_beside_the_plots(tmp_path: Path) -> None:
    """The page and the strobe plot are each drawn by a fork of the drawing process
    while it draws the time plots; a failure there is the drawing's error. (In a fresh
    process: with other threads about, as in a test run, the drawings are not forked.)"""
    npz = make_trajectory().save(tmp_path / "trajectory.npz")
    code = f"""
from pathlib import Path
import pytest
from monkeybar_pin.viz import viewer, worker as w
forks = []
real = w._in_a_fork
w._in_a_fork = lambda job: forks.append(real(job)) or forks[-1]
out = Path({str(tmp_path)!r})
w.draw(Path({str(npz)!r}), out, html=True)
assert len(forks) == 2 and None not in forks and not w._helper, forks
assert (out / "animation.html").stat().st_size > 1e5
for name in ("joint_angles", "torque", "strobe"):
    assert (out / "plots" / f"{{name}}.png").stat().st_size > 1000
def broken(*args, **kwargs):
    raise OSError("no room for the page")
viewer.static_html = broken  # the fork inherits it
with pytest.raises(RuntimeError, match="no room for the page"):
    w.draw(Path({str(npz)!r}), out / "again", html=True)
assert not w._helper
print("drawn beside")
"""
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0 and "drawn beside" in res.stdout, res.stderr


def test_viewer_imports_no_other_visualiser() -> None:
    """The viewer loads Pinocchio's MeshcatVisualizer without the Viser one's trimesh
    (a second of the drawing worker's start); the other visualisers still import."""
    code = ("import sys; from monkeybar_pin.viz import viewer; "
            "print('trimesh' in sys.modules); "
            "from pinocchio.visualize import MeshcatVisualizer, BaseVisualizer; "
            "print(MeshcatVisualizer is viewer.MeshcatVisualizer); "
            "import pinocchio.visualize as pv; print(pv.GepettoVisualizer.__name__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "True", "GepettoVisualizer"]


def test_drawing_forks_end_with_the_worker() -> None:
    """A drawing's fork does not outlive the process that forked it, even when that one
    is killed (SIGKILL) mid-drawing (Linux: the fork asks for SIGKILL at its parent's end)."""
    if not sys.platform.startswith("linux"):
        pytest.skip("PR_SET_PDEATHSIG is Linux's")
    code = ("import time; from monkeybar_pin.viz import worker as w; "
            "fork = w._in_a_fork(lambda: time.sleep(60)); print(fork[0], flush=True); "
            "time.sleep(60)")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        drawing = Path(f"/proc/{int(proc.stdout.readline())}")
        assert drawing.exists()
    finally:
        proc.kill()  # the stand-in worker, killed mid-drawing
        proc.wait(timeout=30)
        proc.stdout.close()
    deadline = time.monotonic() + 10
    while drawing.exists() and "State:\tZ" not in _status(drawing):
        assert time.monotonic() < deadline, "the drawing outlived its worker"
        time.sleep(0.05)


def _status(proc_dir: Path) -> str:
    try:
        return (proc_dir / "status").read_text()
    except OSError:  # gone meanwhile
        return "State:\tZ"
