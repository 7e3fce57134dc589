"""Ctrl-C for the ``monkeybar`` command: one line, exit 130, no partial output.

A Ctrl-C can be lost or garbled by the default handling: CasADi turns a
``KeyboardInterrupt`` raised inside a solve into a warning and a failed solve
(which would read as exit 3), IPOPT swaps in its own SIGINT handler while it
solves, and an import can swallow the exception. :func:`install` therefore
blocks SIGINT in the main thread, waits for it in a watcher thread (the solver
releases the GIL, so the watcher runs during a solve) and installs a handler that
notes the Ctrl-C (for a signal that reaches a library's own thread). The handler
raises ``KeyboardInterrupt`` in the main thread, except inside a CasADi call;
:func:`check_interrupt` raises it at the command's checkpoints. If the process is still
running :data:`GRACE` seconds later (inside a solve, or the exception was
swallowed), a timer thread removes the registered partial outputs, prints the
one line and ends the process with exit code 130. Publishing finished output
holds the same lock, so it is never cut in half.
"""

from __future__ import annotations

import _thread
import os
import shutil
import signal
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

EXIT_INTERRUPTED = 130  #: 128 + SIGINT, the shell's convention.
GRACE = 1.0  #: Time the main thread has to unwind after a Ctrl-C [s].
MESSAGE = "monkeybar: interrupted"

_LOCK = threading.RLock()
_PARTIAL: set[Path] = set()
_STATE = {"interrupted": False, "reported": False}


def install() -> bool:
    """Route SIGINT to the watcher thread (main thread, POSIX only).

    Returns:
        Whether the watcher runs (else Python's default ``KeyboardInterrupt``).
    """
    if threading.current_thread() is not threading.main_thread() or not hasattr(
            signal, "pthread_sigmask") or signal.getsignal(signal.SIGINT) is not (
            signal.default_int_handler):
        return False
    signal.signal(signal.SIGINT, _handler)  # for a SIGINT that reaches a thread of a library
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    threading.Thread(target=_watch, name="monkeybar-sigint", daemon=True).start()
    return True


def _handler(signum: int, frame: Any) -> None:
    """Python's SIGINT handler: note the Ctrl-C, start the exit timer, interrupt."""
    with _LOCK:
        first = not _STATE["interrupted"]
        _STATE["interrupted"] = True
    if first:
        threading.Thread(target=_force_exit, daemon=True).start()
    if frame is not None and "casadi" in Path(frame.f_code.co_filename).parts:
        return  # inside a solve, CasADi would print a warning and fail the solve instead
    raise KeyboardInterrupt


def _watch() -> None:
    signal.sigwait({signal.SIGINT})
    _thread.interrupt_main(signal.SIGINT)  # runs _handler in the main thread


def _force_exit() -> None:
    time.sleep(GRACE)
    with _LOCK:
        _remove_partial()
        if not _STATE["reported"]:
            report()
            sys.stdout.flush()
            os._exit(EXIT_INTERRUPTED)


def report() -> None:
    """Print the one line of an interrupted command (once)."""
    with _LOCK:
        if not _STATE["reported"]:
            _STATE["reported"] = True
            print(MESSAGE, file=sys.stderr, flush=True)


def interrupted() -> bool:
    """Whether a Ctrl-C arrived (also when its ``KeyboardInterrupt`` was swallowed)."""
    return bool(_STATE["interrupted"])


def check_interrupt() -> None:
    """Raise ``KeyboardInterrupt`` if a Ctrl-C arrived."""
    if interrupted():
        raise KeyboardInterrupt


@contextmanager
def partial(path: Path) -> Iterator[Path]:
    """Register ``path`` as partial output: removed on exit from the block, or on Ctrl-C."""
    with _LOCK:
        _PARTIAL.add(path)
    try:
        yield path
    finally:
        with _LOCK:
            _PARTIAL.discard(path)
            shutil.rmtree(path, ignore_errors=True)


@contextmanager
def uninterruptible() -> Iterator[None]:
    """A block that a Ctrl-C does not cut short (raises first if one already came)."""
    with _LOCK:
        check_interrupt()
        yield


def _remove_partial() -> None:
    for path in list(_PARTIAL):
        shutil.rmtree(path, ignore_errors=True)
