"""What a sweep is checked for before any case is planned or any folder written.

The Dask scheduler's address (its form, and a Dask greeting within
:data:`CONNECT_TIMEOUT`), the base plan options on every layout and catch, and the
metric and axes of the maps. Each check raises
:class:`~monkeybar_pin.errors.InvalidParameter` naming the argument.
"""

from __future__ import annotations

import os
import re
import socket
import time
from dataclasses import replace

from monkeybar_pin.design.sweep import SweepSpec
from monkeybar_pin.errors import InvalidParameter, UnreachableBar
from monkeybar_pin.ocp.planning.graph import build_graph

NUMERIC_COLUMNS = ("effort", "duration", "peak_torque", "verified_error", "iterations",
                   "solver_builds", "wall_time", "peak_rss_mb")
"""The numeric result columns of a row: the metrics a heat map can show."""

MAX_WORKERS = 4 * (os.cpu_count() or 1)
"""Largest number of local worker processes (each holds its own solvers in memory)."""

CONNECT_TIMEOUT = 5.0
"""Time a Dask scheduler has to answer [s] before a sweep is refused."""

_ADDRESS = re.compile(r"^(?:(tcp|tls)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")


def check_scheduler(address: object, timeout: float = CONNECT_TIMEOUT) -> str:
    """The Dask scheduler address, checked in form and answering within ``timeout`` [s].

    Args:
        address: ``tcp://HOST:PORT``, ``tls://HOST:PORT`` or ``HOST:PORT``.
        timeout: Time the scheduler has to accept a connection and greet [s].

    Returns:
        The address.

    Raises:
        InvalidParameter: A malformed address (naming the form expected), or nothing
            answering at it within ``timeout``.
    """
    match = _ADDRESS.match(address) if isinstance(address, str) else None
    port = int(match.group(3)) if match else 0
    if match is None or not 0 < port < 65536:
        raise InvalidParameter(
            f"scheduler address {address!r} is not of the form tcp://HOST:PORT (or "
            "tls://HOST:PORT, HOST:PORT), e.g. tcp://10.0.0.5:8786")
    host = match.group(2).strip("[]")
    try:
        start = time.monotonic()  # one deadline for the connection and the greeting
        sock = socket.create_connection((host, port), timeout=timeout)
    except OSError as err:
        reason = (f"no answer within {timeout:g} s" if isinstance(err, TimeoutError)
                  else (err.strerror or str(err)))
        raise InvalidParameter(
            f"scheduler: no Dask scheduler answers at {address!r} ({reason}); start one with "
            "`dask scheduler`, or drop --scheduler") from None
    with sock:
        try:
            problem = "" if match.group(1) == "tls" else _greeting(
                sock, max(timeout - (time.monotonic() - start), 0.1))
        except OSError:
            problem = f"it sent nothing within {timeout:g} s"
    if problem:
        raise InvalidParameter(f"scheduler: {address!r} accepts connections but is not a Dask "
                               f"scheduler ({problem}); give the scheduler's own address")
    return match.string


def _greeting(sock: socket.socket, timeout: float) -> str:
    """What is wrong with the first bytes a server sends, or ``""`` for a Dask greeting.

    A Dask scheduler greets a new TCP connection at once with a handshake message:
    its total length and its frame count, each an 8-byte little-endian integer.

    Raises:
        TimeoutError: Nothing within ``timeout`` [s].
    """
    sock.settimeout(timeout)
    data = b""
    while len(data) < 16:
        chunk = sock.recv(16 - len(data))
        if not chunk:
            return "it closed the connection"
        data += chunk
    length, frames = int.from_bytes(data[:8], "little"), int.from_bytes(data[8:], "little")
    if not (0 < length < 1 << 20 and 0 < frames < 64):
        return f"it sent {data[:12]!r}"
    return ""


def check_sweep(spec: SweepSpec) -> None:
    """Refuse, before any case is planned, what every case would fail on.

    Each layout and catch is laid out with the base robot: a plan option that no case
    can use (too few knots, an NLP above the size limit...) raises here, as ``plan``
    refuses it. A bar out of the base robot's reach is left to the cases (a design
    may reach it).

    Raises:
        InvalidParameter: A plan option of the base scenario that every case refuses.
        ProblemTooLarge: A layout whose plan is above the NLP size limit.
    """
    for layout in spec.layouts:
        for catch in spec.catches:
            try:
                build_graph(replace(spec.base, layout=layout, catch=catch))
            except UnreachableBar:
                continue


def check_axes(spec: SweepSpec, metric: str, axes: tuple[str, str] | None,
               ) -> tuple[str, str]:
    """The axes of the maps (default: the first two parameters, or the first and the layout).

    Raises:
        InvalidParameter: ``metric`` is not one of :data:`NUMERIC_COLUMNS`, or an axis
            is not a design parameter nor ``layout`` (or both axes are the same).
    """
    if metric not in NUMERIC_COLUMNS:
        raise InvalidParameter(f"metric {metric!r} is not a numeric result column; choose "
                               f"one of {', '.join(NUMERIC_COLUMNS)}")
    if axes is None:
        return ((spec.names[0], spec.names[1]) if len(spec.names) > 1
                else (spec.names[0], "layout"))
    allowed = (*spec.names, "layout")
    if isinstance(axes, str) or len(axes) != 2:
        raise InvalidParameter(f"axes must be two column names, got {axes!r}")
    for axis in axes:
        if axis not in allowed:
            raise InvalidParameter(f"axis {axis!r} is not a numeric column of this sweep; "
                                   f"choose from {', '.join(allowed)}")
    if axes[0] == axes[1]:
        raise InvalidParameter(f"the two axes are the same column {axes[0]!r}")
    return axes[0], axes[1]
