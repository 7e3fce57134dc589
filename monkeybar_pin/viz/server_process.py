"""Start the MeshCat server process (:mod:`monkeybar_pin.viz._server`) for a viewer.

The server listens on loopback unless told otherwise and ends with the process that
started it (it watches its parent).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.viz._server import LOOPBACK

SERVER_START_TIMEOUT = 30.0  # [s] for the server to print its URLs


def start_server(host: str = LOOPBACK, port: int | None = None,
                 ) -> tuple[subprocess.Popen[bytes], str, str]:
    """Start a MeshCat server (:mod:`monkeybar_pin.viz._server`) that ends with this process.

    Args:
        host: Address the web page is served on (the command socket stays on loopback).
        port: Web port; ``None``: the first free one from 7000.

    Returns:
        ``(process, zmq_url, web_url)``.

    Raises:
        InvalidParameter: The server could not start (the port is taken, the host is
            not an address of this machine), with its last error line.
    """
    args = [sys.executable, "-u", "-m", "monkeybar_pin.viz._server", "--host", host,
            "--parent", str(os.getpid())]
    if port is not None:
        args += ["--port", str(int(port))]
    with tempfile.TemporaryFile() as log:  # its log: never a pipe that could fill up
        proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=log,
                                start_new_session=True)
        assert proc.stdout is not None
        lines: dict[str, str] = {}
        for raw in proc.stdout:
            key, _, value = raw.decode("utf-8").strip().partition("=")
            lines[key] = value
            if {"zmq_url", "web_url"} <= set(lines):
                return proc, lines["zmq_url"], lines["web_url"]
        proc.wait()
        proc.stdout.close()
        log.seek(0)
        errors = [ln for ln in log.read().decode("utf-8", "replace").splitlines()
                  if ln.strip() and not ln.startswith(("Traceback", "  "))]
    where = f"{host}:{port}" if port is not None else host
    raise InvalidParameter(f"cannot start the MeshCat server on {where}: "
                           f"{errors[-1] if errors else f'exit code {proc.returncode}'}")
