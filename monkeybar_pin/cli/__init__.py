"""The ``monkeybar`` command line: plan, view, verify, track and export a traverse; robot, sweep.

Exit codes: 0 success, 1 verification failed (``verify``; ``track``: TVLQR
misses a bar on the exact model), 2 bad input (one line on stderr), 3 planning
failed (``plan``; the report goes to OUT.failed/, OUT is left as it was),
130 interrupted (Ctrl-C; SIGTERM 143, SIGHUP 129; nothing partial is left behind).
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence
from typing import Any

from monkeybar_pin.cli import _interrupt, export, inspect, plan, sweep
from monkeybar_pin.cli._common import EXIT_BAD_INPUT, TRACK_HELP, Parser, UsageError
from monkeybar_pin.cli._messages import for_command_line, one_line, show_warning
from monkeybar_pin.errors import MonkeybarError


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser of the ``monkeybar`` command.

    Args:
        command: The subcommand that will run, if known. ``track``'s options come from
            the tracking package (controllers, perturbations, sweeps), whose import
            another subcommand need not pay: for any other ``command`` the ``track``
            entry has its help line only. ``None``: every subcommand in full.
    """
    parser = Parser(prog="monkeybar", description=__doc__,
                    formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    plan.add_parser(sub)
    inspect.add_parsers(sub)
    if command is None or command == "track":
        from monkeybar_pin.cli import track

        track.add_parser(sub)
    else:
        sub.add_parser("track", help=TRACK_HELP)
    export.add_parser(sub)
    sweep.add_parser(sub)
    return parser


def _command(argv: Sequence[str]) -> str | None:
    """The subcommand named in ``argv`` (its first word), if any."""
    return argv[0] if argv and not argv[0].startswith("-") else None


def _one_line(message: Warning | str, category: type[Warning], filename: str, lineno: int,
              file: Any = None, line: str | None = None) -> None:
    """Show a warning as one line on stderr (``monkeybar: warning: ...``)."""
    print(f"monkeybar: warning: {message}", file=sys.stderr if file is None else file)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``monkeybar`` command, its warnings shown as one line each (see :func:`_run`).

    As the command itself (``argv`` ``None``), the process ends as soon as the command
    is done (:func:`_end`); called from Python, it returns the exit code.
    """
    with warnings.catch_warnings():
        warnings.showwarning = _one_line
        # A library's deprecation notice is nothing the command's user can act on.
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        code = _run(argv)
    if argv is None:
        _end(code)
    return code


def _end(code: int) -> None:
    """End the command's process with ``code`` once its output is out.

    The command's work is done and written (every output is published, or removed on
    failure, before this); what the interpreter would still do is tear down CasADi's,
    Pinocchio's and NumPy's objects, about 0.2 s of nothing for the user. The
    ``atexit`` handlers (temporary folders' clean-up among them) still run, and both
    streams are flushed; then the process exits with ``code``. While a thread that
    the interpreter would wait for still runs, the interpreter ends as usual.
    """
    import atexit
    import threading

    if any(not t.daemon for t in threading.enumerate() if t is not threading.main_thread()):
        return
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe or stream: nothing more to say
            pass
    os._exit(code)


def _run(argv: Sequence[str] | None = None) -> int:
    """Run the ``monkeybar`` command.

    Args:
        argv: Arguments without the program name (default: ``sys.argv[1:]``).

    Returns:
        The exit code (0 ok, 1 not verified, 2 bad input, 3 planning failed,
        130 interrupted).
    """
    if argv is None:  # the command itself (not a call from Python): Ctrl-C and warnings
        _interrupt.install()
        warnings.showwarning = show_warning
    try:
        words = list(sys.argv[1:] if argv is None else argv)
        parser = build_parser(_command(words))
        if not words:
            print(parser.format_help(), file=sys.stderr, end="")
            return EXIT_BAD_INPUT
        args = parser.parse_args(argv)
        return int(args.func(args))
    except KeyboardInterrupt:
        _interrupt.report()
        return _interrupt.exit_code()
    except UsageError as err:
        print(err, file=sys.stderr)
        return EXIT_BAD_INPUT
    except SystemExit as err:  # --help
        return int(err.code or 0) if isinstance(err.code, int) else EXIT_BAD_INPUT
    except MonkeybarError as err:
        print(f"monkeybar: error: {one_line(for_command_line(str(err)))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as err:
        print(f"monkeybar: error: {one_line(str(err))}", file=sys.stderr)
        return EXIT_BAD_INPUT


__all__ = ["build_parser", "main"]
