"""Drawing a plan in a second process while the first one plans.

Importing matplotlib, meshcat and Pinocchio's visualisers takes longer than the
default plan's solve. :class:`DrawingWorker` starts ``python -m
monkeybar_pin.viz.worker`` before planning: the worker imports them at once (on
the second core), then waits for a saved trajectory on its stdin, writes the plots
(:func:`~monkeybar_pin.viz.plots.save_all`) and the page
(:func:`~monkeybar_pin.viz.viewer.static_html`) and reports ``ok`` (or ``error:
<message>``) on its stdout. The command waits for that report before it publishes
its output, so every output is there when it returns; should the worker fail, the
command draws in its own process instead (and any error is its own). If the
planning process ends first, the worker reads the end of its stdin and exits
without drawing; once it has begun, it ends as soon as the command closes its stdin
(the command gave up, or was interrupted and removed its output).

Protocol, one line each way: in, the trajectory path, the output folder and 1 or 0
(the page), separated by tabs; out, the report.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path


class DrawingWorker:
    """A worker process that draws one saved plan (see the module docstring)."""

    def __init__(self, html: bool = True) -> None:
        """Start the worker; ``html``: it will draw the page too (it imports meshcat)."""
        env = {**os.environ, "PYTHONWARNINGS": "ignore"}  # its warnings are not the user's
        self.error: str | None = None
        self._sent = False
        try:
            self.proc: subprocess.Popen[str] | None = subprocess.Popen(
                [sys.executable, "-m", "monkeybar_pin.viz.worker", "html" if html else "plots"],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env)
        except OSError as err:
            self.proc, self.error = None, str(err)

    def draw(self, trajectory: Path, out_dir: Path, html: bool = True) -> None:
        """Ask for the plots (and the page) of ``trajectory`` in ``out_dir``."""
        if self.proc is None or self.proc.stdin is None:
            return
        try:
            self.proc.stdin.write(f"{trajectory}\t{out_dir}\t{int(html)}\n")
            self.proc.stdin.flush()
            self._sent = True
        except OSError as err:  # the worker died
            self.error = str(err)

    def wait(self) -> bool:
        """Wait for the drawings; whether the worker wrote them (else :attr:`error` says why)."""
        if self.proc is None or self.proc.stdout is None or not self._sent:
            self.close()
            return False
        line = self.proc.stdout.readline().strip()
        self.close()
        if line != "ok":
            self.error = line.removeprefix("error: ") or "the drawing worker ended"
        return line == "ok"

    def close(self) -> None:
        """End the worker (it exits at the end of its stdin) and release its pipes."""
        proc, self.proc = self.proc, None
        if proc is None:
            return
        for pipe in (proc.stdin,):
            if pipe is not None and not pipe.closed:
                try:
                    pipe.close()
                except OSError:
                    pass
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        for pipe in (proc.stdout, proc.stderr):
            if pipe is not None:
                pipe.close()

    def __enter__(self) -> DrawingWorker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def draw(trajectory: Path, out_dir: Path, html: bool) -> None:
    """Write ``out_dir/plots/*.png`` and (``html``) ``out_dir/animation.html`` of a saved plan."""
    from monkeybar_pin.ocp.trajectory import Trajectory
    from monkeybar_pin.viz.plots import save_all
    from monkeybar_pin.viz.viewer import static_html

    traj = Trajectory.load(trajectory)
    save_all(traj, out_dir)
    if html:
        static_html(traj, out_dir / "animation.html")


def main() -> None:
    """The worker: import the drawing libraries, then draw what stdin asks, once."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the command handles Ctrl-C and stops us
    import monkeybar_pin.viz.plots  # noqa: F401  (the imports are the point: done early)

    if sys.argv[1:] != ["plots"]:
        import monkeybar_pin.viz.viewer  # noqa: F401

    line = sys.stdin.readline()
    if not line.strip():
        return  # the command ended before there was a plan to draw

    def end_with_the_command() -> None:  # stdin closes when the command ends or gives up
        sys.stdin.read()
        os._exit(0)  # nothing half-drawn is written after the command removed its output

    threading.Thread(target=end_with_the_command, daemon=True).start()
    try:
        npz, out, html = line.rstrip("\n").split("\t")
        draw(Path(npz), Path(out), html == "1")
    except Exception as err:  # noqa: BLE001  (reported to the command, which raises it)
        print(f"error: {' '.join(str(err).split()) or type(err).__name__}", flush=True)
        return
    print("ok", flush=True)


if __name__ == "__main__":
    main()
