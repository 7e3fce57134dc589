"""Files: atomic writes and the package versions recorded with every output.

The bottom layer (no project imports), used by the trajectory format, the viewer
and the command line's outputs.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import IO


def package_versions() -> dict[str, str]:
    """Installed versions of monkeybar_pin, pinocchio (``pin``), casadi and numpy."""
    out = {}
    for key, dist in (("monkeybar_pin", "monkeybar-pin"), ("pinocchio", "pin"),
                      ("casadi", "casadi"), ("numpy", "numpy")):
        try:
            out[key] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[key] = "unknown"
    return out



def atomic_write(path: str | os.PathLike[str], write: Callable[[IO[bytes]], None]) -> Path:
    """Call ``write`` on a temp file next to ``path``, then rename it onto ``path``.

    A failure inside ``write`` removes the temp file and leaves ``path`` untouched.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the usual permissions
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
