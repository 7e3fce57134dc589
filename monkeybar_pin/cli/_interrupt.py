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

SIGTERM and SIGHUP (a ``kill``, a closed terminal) are handled the same way, with
exit code 128 + the signal's number (143, 129). A signal the parent set to be
ignored (``nohup``) stays ignored.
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
_STATE: dict[str, Any] = {"interrupted": False, "reported": False, "signal": signal.SIGINT}
_ALSO = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))
_ROUTED: set[int] = set()


def install() -> bool:
    """Route SIGINT, SIGTERM and SIGHUP to the watcher thread (main thread, POSIX only).

    Returns:
        Whether the watcher runs (else Python's default ``KeyboardInterrupt``).
    """
    if threading.current_thread() is not threading.main_thread() or not hasattr(
            signal, "pthread_sigmask") or signal.getsignal(signal.SIGINT) is not (
            signal.default_int_handler):
        return False
    routed = {signal.SIGINT} | {s for s in _ALSO if signal.getsignal(s) is signal.SIG_DFL}
    for signum in routed:  # for a signal that reaches a thread of a library
        signal.signal(signum, _handler)
    signal.pthread_sigmask(signal.SIG_BLOCK, routed)
    _ROUTED.update(routed)
    threading.Thread(target=_watch, args=(frozenset(routed),), name="monkeybar-signals",
                     daemon=True).start()
    return True


def exit_code() -> int:
    """Exit code of an interrupted command: 128 + the signal's number (130 for Ctrl-C)."""
    return 128 + int(_STATE["signal"])


@contextmanager
def default_termination() -> Iterator[None]:
    """A block in which SIGTERM and SIGHUP have their default effect (end the process).

    For starting helper processes and threads (a local Dask cluster) that must stay
    killable: they inherit the signal mask of the thread that starts them.
    """
    unblock = _ROUTED & set(_ALSO)
    if unblock:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, unblock)
    try:
        yield
    finally:
        if unblock:
            signal.pthread_sigmask(signal.SIG_BLOCK, unblock)


def _handler(signum: int, frame: Any) -> None:
    """Python's handler: note the signal (the first counts), start the exit timer, interrupt."""
    with _LOCK:
        first = not _STATE["interrupted"]
        _STATE["interrupted"] = True
        if first and signum in _ALSO:
            _STATE["signal"] = signum
    if first:
        threading.Thread(target=_force_exit, daemon=True).start()
    if frame is not None and "casadi" in Path(frame.f_code.co_filename).parts:
        return  # inside a solve, CasADi would print a warning and fail the solve instead
    raise KeyboardInterrupt


def _watch(signals: frozenset[int]) -> None:
    signum = signal.sigwait(signals)
    with _LOCK:
        if not _STATE["interrupted"]:
            _STATE["signal"] = signum
    _thread.interrupt_main(signal.SIGINT)  # runs _handler in the main thread


def _force_exit() -> None:
    time.sleep(GRACE)
    with _LOCK:
        _remove_partial()
        if not _STATE["reported"]:
            report()
            sys.stdout.flush()
            os._exit(exit_code())


def report() -> None:
    """Print the one line of an interrupted command (once), naming SIGTERM or SIGHUP."""
    with _LOCK:
        if not _STATE["reported"]:
            _STATE["reported"] = True
            signum = int(_STATE["signal"])
            extra = "" if signum == signal.SIGINT else f" ({signal.Signals(signum).name})"
            print(MESSAGE + extra, file=sys.stderr, flush=True)


def consume() -> None:
    """Take a Ctrl-C (or SIGTERM, SIGHUP) as the command's normal end.

    For a command that runs until it is stopped (``monkeybar view``): no
    "interrupted" line and no forced exit; the command cleans up and exits 0.
    """
    with _LOCK:
        _STATE["reported"] = True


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
