"""Drawing a plan in a second process while the first one plans.

Importing matplotlib, meshcat and Pinocchio's visualisers takes longer than the
default plan's solve. :class:`DrawingWorker` starts a worker process before
planning: the worker imports them at once (on the second core), then waits for a
saved trajectory, writes the plots (:func:`~monkeybar_pin.viz.plots.save_all`) and
the page (:func:`~monkeybar_pin.viz.viewer.static_html`), the page and the strobe plot
each in a fork of itself at the same time, and reports ``ok`` (or
``error: <message>``). The command waits for that report before it publishes its
output, so every output is there when it returns; should the worker fail, or not
report within :data:`REPORT_TIMEOUT`, the command draws in its own process instead
(and any error is its own). If the command ends first, the worker sees its request
pipe close and exits without drawing; once it has begun, it ends as soon as the
command closes that pipe (the command gave up, or was interrupted and removed its
output).

Where the command runs alone in its process (no thread but the Ctrl-C watcher of
:mod:`monkeybar_pin.cli._interrupt`), the worker is a fork of it: it shares the
command's imports (numpy, CasADi, Pinocchio, the package) instead of importing them
again. Elsewhere (a call from Python with other threads about) it is a new
interpreter, ``python -m monkeybar_pin.viz.worker``.

Protocol, one line each way: in, the trajectory path, the output folder and 1 or 0
(the page), separated by tabs; out, the report.
"""

from __future__ import annotations

import contextlib
import io
import os
import signal
import subprocess
import sys
import threading
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import IO

REPORT_TIMEOUT = 120.0
"""Longest wait for the worker's report [s] before the command draws by itself."""
_QUIET_THREADS = ("monkeybar-signals",)  # threads that hold no lock a fork could inherit
_WATCH_THREAD = "monkeybar-drawing-watch"  # the worker's: waits for the request pipe to close


def _default_signals() -> None:
    """In a forked worker: SIGINT, SIGTERM and SIGHUP unblocked, with their default effect."""
    names = ("SIGINT", "SIGTERM", "SIGHUP")
    sigs = {getattr(signal, n) for n in names if hasattr(signal, n)}
    for sig in sigs:
        signal.signal(sig, signal.SIG_DFL)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, sigs)


def _fork_is_safe() -> bool:
    others = [t for t in threading.enumerate() if t is not threading.main_thread()]
    return hasattr(os, "fork") and all(t.name in _QUIET_THREADS for t in others)


class DrawingWorker:
    """A worker process that draws one saved plan (see the module docstring).

    Args:
        html: The worker will draw the page too (it imports meshcat at start).
    """

    def __init__(self, html: bool = True) -> None:
        self.error: str | None = None
        self._sent = False
        self._requests: IO[str] | None = None
        self._reports: IO[str] | None = None
        self._pid: int | None = None
        self._proc: subprocess.Popen[str] | None = None
        try:
            if _fork_is_safe():
                self._fork(html)
            else:
                self._spawn(html)
        except OSError as err:
            self.close()
            self.error = str(err)

    def _fork(self, html: bool) -> None:
        req_r, req_w = os.pipe()
        rep_r, rep_w = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:  # the worker: never returns into the command
            code = 0
            try:
                _default_signals()  # a kill ends it at once (the command's watcher is not here)
                os.close(req_w)
                os.close(rep_r)
                with os.fdopen(req_r) as requests, os.fdopen(rep_w, "w") as reports:
                    serve(requests, reports, html)
            except BaseException:  # noqa: BLE001  (nothing may escape a forked child)
                code = 1
            finally:
                os._exit(code)
        os.close(req_r)
        os.close(rep_w)
        self._pid = pid
        self._requests, self._reports = os.fdopen(req_w, "w"), os.fdopen(rep_r)

    def _spawn(self, html: bool) -> None:
        env = {**os.environ, "PYTHONWARNINGS": "ignore"}  # its warnings are not the user's
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "monkeybar_pin.viz.worker", "html" if html else "plots"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
            text=True, env=env)
        self._requests, self._reports = self._proc.stdin, self._proc.stdout

    def draw(self, trajectory: Path, out_dir: Path, html: bool = True) -> None:
        """Ask for the plots (and the page) of ``trajectory`` in ``out_dir``."""
        if self._requests is None:
            return
        try:
            self._requests.write(f"{trajectory}\t{out_dir}\t{int(html)}\n")
            self._requests.flush()
            self._sent = True
        except OSError as err:  # the worker died
            self.error = str(err)

    def wait(self, timeout: float = REPORT_TIMEOUT) -> bool:
        """Wait for the drawings; whether the worker wrote them (else :attr:`error` says why).

        Args:
            timeout: Longest wait for the report [s].
        """
        line = ""
        if self._reports is not None and self._sent:
            import selectors

            with selectors.DefaultSelector() as sel:
                sel.register(self._reports, selectors.EVENT_READ)
                if sel.select(timeout):
                    line = self._reports.readline().strip()
                else:
                    self.error = f"no report from the drawing worker in {timeout:g} s"
        self.close()
        if line != "ok" and self.error is None:
            self.error = line.removeprefix("error: ") or "the drawing worker ended"
        return line == "ok"

    def close(self) -> None:
        """End the worker (it exits when its request pipe closes) and release the pipes."""
        for pipe in (self._requests, self._reports):
            if pipe is not None and not pipe.closed:
                try:
                    pipe.close()
                except OSError:
                    pass
        self._requests = self._reports = None
        proc, self._proc = self._proc, None
        if proc is not None:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        pid, self._pid = self._pid, None
        if pid is not None:
            deadline = time.monotonic() + 10
            while os.waitpid(pid, os.WNOHANG) == (0, 0):
                if time.monotonic() > deadline:
                    os.kill(pid, signal.SIGKILL)
                    os.waitpid(pid, 0)
                    break
                time.sleep(0.01)

    def __enter__(self) -> DrawingWorker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


_helper: list[int] = []
"""The processes drawing beside this one, while they draw (their pids)."""


def _end_with_parent(parent: int) -> None:
    """Have this fork of ``parent`` killed when ``parent`` ends (Linux only).

    However the parent ends, so a drawing never outlives a worker that was killed; a
    fork whose parent ended before it asked exits at once.
    """
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:
        os._exit(1)


def _in_a_fork(job: Callable[[], object]) -> tuple[int, int] | None:
    """Start ``job`` (one drawing) in a fork of this process.

    The page, the strobe plot and the two time plots take about as long as each
    other: drawn at once they take both cores, not one after the other. Returns the
    fork's pid and the read end of the pipe its error message comes back on (empty:
    it drew), or ``None`` where this process cannot fork (then the caller draws).
    """
    others = [t for t in threading.enumerate() if t is not threading.main_thread()]
    if not hasattr(os, "fork") or any(t.name != _WATCH_THREAD for t in others):
        return None
    err_r, err_w = os.pipe()
    sys.stdout.flush()
    sys.stderr.flush()
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:  # the drawing's process: never returns
        code = 0
        try:
            _end_with_parent(parent)
            os.close(err_r)
            with contextlib.redirect_stdout(io.StringIO()):  # stdout may be the report pipe
                job()
        except BaseException as err:  # noqa: BLE001  (nothing may escape a forked child)
            code = 1
            os.write(err_w, (" ".join(str(err).split()) or type(err).__name__).encode())
        finally:
            os._exit(code)
    os.close(err_w)
    _helper.append(pid)
    return pid, err_r


def _fork_done(fork: tuple[int, int], wait: bool = True) -> str:
    """A drawing's process ended (waited for, or killed): its error message ("" if none)."""
    pid, err_r = fork
    if not wait:
        os.kill(pid, signal.SIGKILL)
    with os.fdopen(err_r, "rb") as fh:
        message = fh.read().decode(errors="replace")
    _, status = os.waitpid(pid, 0)
    _helper.remove(pid)
    if not message and status != 0:
        message = f"a drawing process ended with status {status}"
    return message


def draw(trajectory: Path, out_dir: Path, html: bool) -> None:
    """Write ``out_dir/plots/*.png`` and (``html``) ``out_dir/animation.html`` of a saved plan.

    Where this process can fork, the page and the strobe plot are each drawn by a
    fork of it while it draws the time plots.

    Raises:
        RuntimeError: A drawing's process failed (its message).
    """
    from monkeybar_pin.ocp.result.trajectory import Trajectory
    from monkeybar_pin.viz import plots

    traj = Trajectory.load(trajectory)
    jobs: list[Callable[[], object]] = [lambda: plots.save_all(traj, out_dir, ("strobe",))]
    if html:  # meshcat loads only for the page
        from monkeybar_pin.viz import viewer

        jobs.insert(0, lambda: viewer.static_html(traj, out_dir / "animation.html"))
    forks = [(job, _in_a_fork(job)) for job in jobs]
    try:
        plots.save_all(traj, out_dir, ("joint_angles", "torque"))
        for job, fork in forks:
            if fork is None:
                job()
    except BaseException:
        for _, fork in forks:
            if fork is not None:
                _fork_done(fork, wait=False)
        raise
    errors = [m for m in (_fork_done(f) for _, f in forks if f is not None) if m]
    if errors:
        raise RuntimeError("; ".join(errors))


def serve(requests: IO[str], reports: IO[str], html: bool) -> None:
    """The worker's work: import the drawing libraries, then draw one request.

    Args:
        requests: Where the request line comes from (its end: the command is done).
        reports: Where the report goes.
        html: Import meshcat too (the page will be wanted).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the command handles Ctrl-C and stops us
    warnings.simplefilter("ignore")  # the command gives the user's warnings, not ours
    import monkeybar_pin.viz.plots  # noqa: F401  (the imports are the point: done early)

    if html:
        import monkeybar_pin.viz.viewer  # noqa: F401

    line = requests.readline()
    if not line.strip():
        return  # the command ended before there was a plan to draw

    def end_with_the_command() -> None:
        requests.read()
        for pid in list(_helper):  # the drawings' processes too
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
        os._exit(0)  # nothing half-drawn is written after the command removed its output

    threading.Thread(target=end_with_the_command, name=_WATCH_THREAD, daemon=True).start()
    try:
        npz, out, page = line.rstrip("\n").split("\t")
        draw(Path(npz), Path(out), page == "1")
    except Exception as err:  # noqa: BLE001  (reported to the command, which draws itself)
        reports.write(f"error: {' '.join(str(err).split()) or type(err).__name__}\n")
    else:
        reports.write("ok\n")
    reports.flush()


def main() -> None:
    """The worker as its own interpreter: requests on stdin, the report on stdout."""
    serve(sys.stdin, sys.stdout, sys.argv[1:] != ["plots"])


if __name__ == "__main__":
    main()
