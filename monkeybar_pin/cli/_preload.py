"""Importing what a command needs later while it does other work."""

from __future__ import annotations

import contextlib
import importlib
import threading

PRELOAD = ("scipy.integrate",)
"""Modules the plan needs only after its first solve (verification), imported meanwhile."""


def preload() -> None:
    """Import :data:`PRELOAD` in a daemon thread while the plan builds its first solver.

    CasADi's building and IPOPT's solve run without holding Python's lock, so the
    import (about 0.5 s) overlaps them on the second core; the verification's own
    import then finds the module loaded (or waits for the import to end).
    """
    def load() -> None:
        for name in PRELOAD:
            with contextlib.suppress(Exception):  # the user's import reports any error
                importlib.import_module(name)

    threading.Thread(target=load, name="monkeybar-preload", daemon=True).start()
