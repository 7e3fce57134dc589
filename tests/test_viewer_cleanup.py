"""``monkeybar view``: loopback by default, --host/--port, and no server left after a signal."""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from synthetic_trajectory import make_trajectory

from monkeybar_pin import cli


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("view") / "trajectory.npz"
    make_trajectory().save(path)
    return path


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _listening(pid: int) -> set[tuple[str, int]]:
    """(address, port) of the TCP sockets ``pid`` listens on."""
    return {(c.laddr.ip, c.laddr.port) for c in psutil.Process(pid).net_connections("tcp")
            if c.status == psutil.CONN_LISTEN}


def _port_listened(port: int) -> bool:
    return any(c.laddr.port == port and c.status == psutil.CONN_LISTEN
               for c in psutil.net_connections("tcp"))


def _start_view(plan: Path, *extra: str) -> tuple[subprocess.Popen[str], str]:
    proc = subprocess.Popen([sys.executable, "-m", "monkeybar_pin", "view", str(plan), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    line = proc.stdout.readline()  # blocks until the viewer is up (or the command ended)
    return proc, line


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_signal_stops_view_and_its_server(plan_file: Path, sig: signal.Signals) -> None:
    """SIGTERM/SIGHUP/SIGINT to ``view``: no server process nor listening socket left."""
    port = _free_port()
    proc, line = _start_view(plan_file, "--port", str(port))
    try:
        assert line.startswith(f"MeshCat viewer at http://127.0.0.1:{port}/"), (
            line, proc.stderr.read() if proc.poll() is not None else "")
        (server,) = psutil.Process(proc.pid).children()
        assert "monkeybar_pin.viz._server" in " ".join(server.cmdline())
        listening = _listening(server.pid)
        assert ("127.0.0.1", port) in listening
        assert all(ip == "127.0.0.1" for ip, _ in listening), listening  # web and zmq
        proc.send_signal(sig)
        assert proc.wait(timeout=20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    deadline = time.monotonic() + 10
    while psutil.pid_exists(server.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not psutil.pid_exists(server.pid) or server.status() == psutil.STATUS_ZOMBIE
    assert not _port_listened(port)
    out = proc.stdout.read() if proc.stdout else ""
    assert "You can open the visualizer" not in line + out


def test_server_ends_when_view_is_killed(plan_file: Path) -> None:
    """Even SIGKILL (no clean-up possible) leaves no server: it watches its parent."""
    port = _free_port()
    proc, line = _start_view(plan_file, "--port", str(port))
    assert line.startswith("MeshCat viewer at"), line
    (server,) = psutil.Process(proc.pid).children()
    proc.kill()
    proc.wait()
    server.wait(timeout=10)
    assert not _port_listened(port)


def test_host_option_serves_every_interface(plan_file: Path) -> None:
    """``--host 0.0.0.0`` binds the page there; the command socket stays on loopback."""
    port = _free_port()
    proc, line = _start_view(plan_file, "--host", "0.0.0.0", "--port", str(port))
    try:
        assert line.startswith(f"MeshCat viewer at http://0.0.0.0:{port}/"), line
        (server,) = psutil.Process(proc.pid).children()
        listening = _listening(server.pid)
        assert ("0.0.0.0", port) in listening
        assert {ip for ip, p in listening if p != port} == {"127.0.0.1"}
    finally:
        proc.terminate()
        proc.wait(timeout=20)


def test_taken_port_is_one_line_exit_2(plan_file: Path, capsys: pytest.CaptureFixture[str],
                                       ) -> None:
    """A port in use: exit 2 and one line naming it (no silent move to the next port)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        assert cli.main(["view", str(plan_file), "--port", str(port)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"127.0.0.1:{port}" in err[0], err
    assert cli.main(["view", str(plan_file), "--port", "70000"]) == 2
    assert "--port" in capsys.readouterr().err


def test_html_prints_only_the_path(plan_file: Path, tmp_path: Path) -> None:
    """``view --html`` prints the file written, not meshcat's "open the visualizer" line."""
    html = tmp_path / "page.html"
    res = subprocess.run([sys.executable, "-m", "monkeybar_pin", "view", str(plan_file),
                          "--html", str(html)], capture_output=True, text=True, timeout=120,
                         env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == str(html) and html.stat().st_size > 1e5
    assert not re.search(r"visualizer|Port: \d+ in use", res.stdout + res.stderr)


def test_package_meshes_drawn_in_viewer() -> None:
    """example-robot-data's ``package://`` meshes reach the viewer's geometry (not spheres)."""
    import pinocchio as pin

    from monkeybar_pin.robot.dynamics import free_root_model, free_root_visuals
    from monkeybar_pin.robot.model import load_robot

    urdf = (Path(pin.__file__).parents[4] / "share/example-robot-data/robots/"
            "double_pendulum_description/urdf/double_pendulum.urdf")
    with pytest.warns(UserWarning, match="geometry"):  # the tip placed on the mesh
        robot = load_robot(urdf, actuated=("joint2",))
    reloaded = load_robot(robot.urdf, actuated=("joint2",), free_hand_frame=robot.free_hand_frame)
    for r in (robot, reloaded):  # a saved plan keeps the resolved paths
        geom = free_root_visuals(r, free_root_model(r))
        paths = [g.meshPath for g in geom.geometryObjects]
        assert paths and all(p.endswith(".stl") and Path(p).is_file() for p in paths), paths


def _decoded(html: str) -> list[dict]:
    import base64

    import umsgpack

    blobs = re.findall(r"^\"([A-Za-z0-9+/=]+)\",$", html, re.M)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_offline_page_is_the_server_page() -> None:
    """The page built in process has the commands a MeshCat server gives (no server run)."""
    from monkeybar_pin.viz.viewer import TrajectoryViewer

    traj = make_trajectory()
    pages = []
    for offline in (False, True):
        with TrajectoryViewer(traj, fps=10, offline=offline) as viewer:
            assert (viewer.server_proc is None) == offline
            viewer.set_animation(play=True)
            pages.append(viewer.static_html())
    live, offline_page = (_decoded(p) for p in pages)
    assert [(c["type"], c["path"]) for c in live] == [(c["type"], c["path"])
                                                    for c in offline_page]
    for a, b in zip(live, offline_page, strict=True):
        if a["type"] in ("set_transform", "set_property"):
            assert a == b
        if a["type"] == "set_animation":
            assert a["animations"] == b["animations"] and a["options"] == b["options"]
    assert "new MeshCat.Viewer" in pages[1] and "viewer.animator.seek(t)" in pages[1]
    # each command is handled in the page's order, not in asynchronous fetches that may
    # complete out of order and leave the animation bound to objects not yet made
    assert not any('fetch("data:' in p for p in pages)
