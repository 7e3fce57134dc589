"""Tests of monkeybar_pin.viz.viewer: a live MeshCat session and the static page in Chromium."""

from __future__ import annotations

import base64
import os
import re
import shutil
import subprocess
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from synthetic_trajectory import DURATIONS, SPACING, make_trajectory

from monkeybar_pin.robot.dynamics import free_root_model, free_root_visuals
from monkeybar_pin.viz.viewer import TrajectoryViewer, static_html

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def traj():
    return make_trajectory()


def _commands(html: str) -> list[dict]:
    """Decode the msgpack drawing commands embedded in a static MeshCat page."""
    blobs = re.findall(r"^\"([A-Za-z0-9+/=]+)\",$", html, re.M)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_source_model_matches_frames(traj) -> None:
    """The viewer's free-root model puts hand1/hand2/shoulder where traj.frames says."""
    from monkeybar_pin.robot.model import nominal_robot

    robot = nominal_robot()
    model = free_root_model(robot)
    geom = free_root_visuals(robot, model)
    assert model.nq == 4 and {g.name.rsplit("_", 1)[0] for g in geom.geometryObjects} == {
        "arm1", "hand1", "shoulder", "arm2", "hand2"}
    data = model.createData()
    for k in (0, 7, 15, 21):
        pin.framesForwardKinematics(model, data, traj.q_world[k])
        for name, pos in traj.frames.items():
            np.testing.assert_allclose(data.oMf[model.getFrameId(name)].translation, pos[k],
                                       atol=1e-12)


def test_live_session_loads_robot_animation_and_shuts_down(traj) -> None:
    """A loopback server gets the robot, bars and animation; close() ends the subprocess."""
    viewer = TrajectoryViewer(traj, fps=20)
    proc = viewer.server_proc
    try:
        assert proc is not None and proc.poll() is None
        assert viewer.url.startswith("http://127.0.0.1:")
        viewer.play()
        cmds = _commands(viewer.static_html())
        paths = {c["path"] for c in cmds if c["type"] == "set_object"}
        assert {"/meshcat/robot/visuals/arm2_0", "/meshcat/bars/bar_2",
                "/meshcat/trace/phase_1"} <= paths
        (anim,) = [c for c in cmds if c["type"] == "set_animation"]
        assert anim["options"]["play"] is True
        clips = {a["path"]: a["clip"] for a in anim["animations"]}
        clip = clips["/meshcat/robot/visuals/arm2_0"]
        assert clip["fps"] == 20
        keys = clip["tracks"][0]["keys"]
        assert len(keys) == int(round(traj.duration * 20)) + 1  # 1.8 s at 20 fps
        np.testing.assert_allclose(viewer.frame_times()[[0, -1]], [0.0, traj.duration])
        # a second client on the same server does not own (or stop) it
        other = TrajectoryViewer(traj, zmq_url=viewer.vis.window.zmq_url, trace=False)
        assert other.server_proc is None
        other.close()
        assert proc.poll() is None
    finally:
        viewer.close()
    assert proc.returncode is not None
    assert not Path(f"/proc/{proc.pid}").exists()
    viewer.close()  # idempotent


def test_configuration_keeps_grip_hand_on_bar(traj) -> None:
    """Between knots of the hand2 phase the drawn configuration keeps hand2 on its bar."""
    with TrajectoryViewer(traj, trace=False) as viewer:
        data = viewer.model.createData()
        fid = viewer.model.getFrameId("hand2")
        for t in np.linspace(DURATIONS[0], traj.duration, 23):
            pin.framesForwardKinematics(viewer.model, data, viewer.configuration(t))
            np.testing.assert_allclose(data.oMf[fid].translation, [SPACING, 0, 0], atol=1e-12)
        np.testing.assert_allclose(viewer.configuration(0.33)[2:], traj.sample_world(0.33)[2:])


def _screenshot(page: Path, t: float, out: Path, tmp: Path) -> np.ndarray:
    home = tmp / f"home_{t}"
    home.mkdir()
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--no-first-run", f"--user-data-dir={home / 'profile'}", f"--screenshot={out}",
           "--window-size=800,600", "--virtual-time-budget=5000", f"{page.as_uri()}#t={t}"]
    subprocess.run(cmd, check=True, timeout=180, capture_output=True,
                   env={**os.environ, "HOME": str(home)})
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return mpimg.imread(out)[..., :3]


def _orange(img: np.ndarray) -> np.ndarray:
    """Mask of arm2's colour (URDF arm2_orange, rgba 0.95 0.55 0.1) under Phong shading."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 0.55) & (r - b > 0.4) & (g > 0.25) & (g < 0.8 * r) & (b < 0.35)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (apt-get install chromium)")
def test_static_html_renders_moving_robot_in_chromium(traj, tmp_path) -> None:
    """Headless Chromium draws the robot (arm2 orange) and it moves between 0.1 s and 1.5 s."""
    page = static_html(traj, tmp_path / "animation.html")
    html = page.read_text()
    assert "MeshCat.Viewer" in html and not re.search(r"<script[^>]+src=", html)  # inlined
    early = _screenshot(page, 0.1, tmp_path / "early.png", tmp_path)
    late = _screenshot(page, 1.5, tmp_path / "late.png", tmp_path)
    masks = [_orange(early), _orange(late)]
    counts = [int(m.sum()) for m in masks]
    assert min(counts) > 300, f"robot not drawn: orange pixel counts {counts}"
    centroids = [np.argwhere(m).mean(axis=0) for m in masks]
    assert np.linalg.norm(centroids[1] - centroids[0]) > 40, centroids
    background = early[5:60, 5:60].reshape(-1, 3)  # top-left corner: sky gradient only
    assert not _orange(background[None]).any()
