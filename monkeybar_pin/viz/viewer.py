"""MeshCat playback of a planned traverse through Pinocchio's ``MeshcatVisualizer``.

The robot is the source URDF (rooted at its first grip hand) with a free planar root
``[x, z, theta1]``
(:func:`~monkeybar_pin.robot.dynamics.free_root_model`), drawn with the URDF's own
visuals; the bars are cylinders along the plane normal. :class:`TrajectoryViewer`
streams the scene to a MeshCat server (:mod:`monkeybar_pin.viz._server`, loopback
unless told otherwise); :func:`static_html` writes a self-contained page (three.js
inlined) that plays the animation, or freezes at ``#t=<seconds>``, built in this
process without a server.
This module, its page builder (`_page`) and its server process (`_server`) are the only
ones that import meshcat.

Scene layout: ``/meshcat`` is shifted by minus the centre of the layout, so the
orbit target (the world origin of three.js) is the middle of the bars and the
default camera, placed along the plane normal, sees the plane head-on.
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
from pathlib import Path
from typing import IO, Any

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation
from numpy.typing import NDArray

from monkeybar_pin._files import atomic_write
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.robot.dynamics import free_root_model, free_root_visuals
from monkeybar_pin.viz._page import SEEK_JS, SceneRecorder, in_order
from monkeybar_pin.viz._pinviz import meshcat_visualizer
from monkeybar_pin.viz._server import LOOPBACK
from monkeybar_pin.viz.server_process import start_server

MeshcatVisualizer = meshcat_visualizer()  # not pinocchio.visualize's other visualisers
BAR_RADIUS = 0.02  # [m]
BAR_LENGTH = 0.3  # [m]
_FOV_HALF_TAN = np.tan(np.radians(75.0 / 2))  # meshcat's default vertical field of view
def _connect(zmq_url: str) -> meshcat.Visualizer:
    """A meshcat client of the server at ``zmq_url``, without meshcat's "open" message."""
    with contextlib.redirect_stdout(io.StringIO()):
        return meshcat.Visualizer(zmq_url=zmq_url)


def _translation(p: NDArray[np.float64]) -> NDArray[np.float64]:
    T = np.eye(4)
    T[:3, 3] = p
    return T


class TrajectoryViewer:
    """A live MeshCat scene of a trajectory.

    Args:
        traj: The trajectory to show.
        zmq_url: An existing MeshCat server (``tcp://127.0.0.1:6000``); ``None``
            starts one (:func:`~monkeybar_pin.viz.server_process.start_server`),
            terminated by :meth:`close`.
        open: Open the page in a web browser.
        fps: Animation frame rate [1/s]; frames are sampled at ``1 / fps`` [s].
        trace: Draw the path of the free hand of each phase as a line.
        host: Address a started server serves the page on (default loopback only;
            ``0.0.0.0``: every interface).
        port: Web port of a started server (default: the first free one from 7000).
        offline: Keep the scene in this process (:class:`SceneRecorder`) instead of
            a server: for :meth:`static_html` alone (no browser can connect).

    Raises:
        InvalidParameter: ``fps <= 0``, or the server cannot start on ``host:port``.
    """

    def __init__(self, traj: Trajectory, zmq_url: str | None = None, open: bool = False,
                 fps: float = 30.0, trace: bool = True, host: str = LOOPBACK,
                 port: int | None = None, offline: bool = False) -> None:
        if not fps > 0.0:
            raise InvalidParameter(f"fps must be > 0 frames/s, got {fps}")
        self.traj, self.fps = traj, float(fps)
        self.robot = traj.robot()
        self.model = free_root_model(self.robot)
        self.visual_model = free_root_visuals(self.robot, self.model)
        self._data = self.model.createData()
        self._frames: tuple[float, NDArray[np.float64], NDArray[np.float64]] | None = None
        self.server_proc: subprocess.Popen[bytes] | None = None
        if offline:
            self.vis = meshcat.Visualizer(window=SceneRecorder())
        else:
            if zmq_url is None:
                self.server_proc, zmq_url, _ = start_server(host, port)
            try:
                self.vis = _connect(zmq_url)
            except BaseException:
                self._stop_server()
                raise
        try:
            self.viz = MeshcatVisualizer(self.model, None, self.visual_model)
            self.viz.initViewer(viewer=self.vis, open=open)
            self.viz.loadViewerModel(rootNodeName="robot")
            self.vis["robot"].set_transform(_translation(self.robot.plane.origin))
            self.viz.display(traj.q_world[0])
            self.show_bars()
            if trace:
                self.show_trace()
            self.frame_camera()
        except BaseException:
            self.close()
            raise

    @property
    def url(self) -> str:
        """URL of the MeshCat page.

        Raises:
            InvalidParameter: An offline viewer has no page to visit.
        """
        if isinstance(self.vis.window, SceneRecorder):
            raise InvalidParameter("an offline viewer has no URL; use static_html()")
        return str(self.vis.url())

    def _plane_points(self) -> NDArray[np.float64]:
        """(n, 2) plane coordinates [m] of the bars and every knot's frames."""
        pts = [self.traj.bars]
        pts += [np.array([self.robot.plane.to_plane(p) for p in f])
                for f in self.traj.frames.values()]
        return np.concatenate(pts)

    def show_bars(self) -> None:
        """Draw each bar as a grey cylinder along the plane normal at its world position."""
        plane = self.robot.plane
        R = np.column_stack([plane.horizontal, plane.normal, np.cross(plane.horizontal,
                                                                      plane.normal)])
        for b, xz in enumerate(self.traj.bars):
            node = self.vis["bars"][f"bar_{b}"]
            node.set_object(mg.Cylinder(BAR_LENGTH, BAR_RADIUS),
                            mg.MeshPhongMaterial(color=0x7F7F7F))
            T = _translation(plane.to_world(xz))
            T[:3, :3] = R  # three.js cylinders run along their local y axis
            node.set_transform(T)

    def show_trace(self) -> None:
        """Draw the world path of each phase's free hand, at the animation frames, as a line."""
        data = self.model.createData()
        times, configurations = self.frame_configurations()
        for p in range(self.traj.n_phases):
            free = self.traj.free_hands[p]
            fid = self.model.getFrameId(free, pin.FrameType.BODY)
            s = self.traj.phase_slice(p)
            t0, t1 = self.traj.time[s.start], self.traj.time[s.stop - 1]
            rows = []
            for q in configurations[(times >= t0) & (times <= t1)]:
                pin.framesForwardKinematics(self.model, data, q)
                rows.append(data.oMf[fid].translation + self.robot.plane.origin)
            pts = np.array(rows)
            self.vis["trace"][f"phase_{p}"].set_object(mg.Line(
                mg.PointsGeometry(pts.T.astype(np.float32)),
                mg.LineBasicMaterial(color=0x228B22, linewidth=2)))

    def frame_camera(self, margin: float = 0.3) -> None:
        """Centre the layout at the orbit target and back the camera off to see all of it.

        Args:
            margin: Free space around the bars and the swept robot [m].
        """
        pts = self._plane_points()
        lo, hi = pts.min(axis=0) - margin, pts.max(axis=0) + margin
        centre = self.robot.plane.to_world((lo + hi) / 2)
        self.vis.set_transform(_translation(-centre))  # the /meshcat root
        half_w, half_h = (hi - lo) / 2
        dist = 1.15 * max(half_h / _FOV_HALF_TAN, half_w / (_FOV_HALF_TAN * 4 / 3))
        n = self.robot.plane.normal * dist  # world offset; "rotated" maps y-up to z-up
        self.vis["/Cameras/default"].set_transform(np.eye(4))
        self.vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(n[0]), float(n[2]), float(-n[1])])
        for node in ("/Grid", "/Axes"):  # both would sit at the layout centre
            self.vis[node].set_property("visible", False)

    def frame_times(self) -> NDArray[np.float64]:
        """Animation sample times [s]: every ``1 / fps`` from the start, plus the end."""
        t0, t1 = self.traj.time[0], self.traj.time[-1]
        n = int(np.floor((t1 - t0) * self.fps + 1e-9))
        return np.unique(np.r_[t0 + np.arange(n + 1) / self.fps, t1])

    def configuration(self, t: float) -> NDArray[np.float64]:
        """Source configuration ``[x, z, theta1, theta2, ...]`` to draw at ``t`` [s].

        :meth:`Trajectory.sample_world` interpolated linearly, then the root
        ``(x, z)`` shifted so that the gripping hand sits exactly where
        :attr:`Trajectory.frames` puts it (on its bar): between knots the
        angles interpolate linearly and the hand does not drift off the bar.
        """
        qw = self.traj.sample_world(t).copy()
        p = self.traj.sample(t)[3]
        s = self.traj.phase_slice(p)
        grip = self.traj.grip_hand[p]
        target = np.array([np.interp(t, self.traj.time[s], c)
                           for c in self.traj.frames[grip][s].T])
        pin.framesForwardKinematics(self.model, self._data, qw)
        hand = (self._data.oMf[self.model.getFrameId(grip, pin.FrameType.BODY)].translation
                + self.robot.plane.origin)
        err = target - hand
        qw[:2] += [err @ self.robot.plane.horizontal, err @ self.robot.plane.vertical]
        return qw

    def frame_configurations(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """:meth:`frame_times` and the :meth:`configuration` drawn at each, one row per frame.

        Computed once per frame rate, for both the trace and the animation.
        """
        if self._frames is None or self._frames[0] != self.fps:
            times = self.frame_times()
            self._frames = (self.fps, times, np.array([self.configuration(t) for t in times]))
        return self._frames[1], self._frames[2]

    def animation(self) -> Animation:
        """The traverse as a meshcat animation (one frame per :meth:`frame_times`)."""
        anim = Animation(default_framerate=self.fps)
        try:
            for i, q in enumerate(self.frame_configurations()[1]):
                with anim.at_frame(self.vis, i) as frame:
                    self.viz.viewer = frame  # record placements instead of sending them
                    self.viz.display(q)
        finally:
            self.viz.viewer = self.vis
        return anim

    def set_animation(self, play: bool = False, loop: bool = False) -> None:
        """Send the animation to the viewer (paused unless ``play``)."""
        self.vis.set_animation(self.animation(), play=play,
                               repetitions=float("inf") if loop else 1)

    def play(self, loop: bool = False) -> None:
        """Play the traverse in real time in every connected browser."""
        self.set_animation(play=True, loop=loop)

    def static_html(self) -> str:
        """The current scene as one self-contained HTML page (see :func:`static_html`)."""
        html = in_order(str(self.vis.static_html()))
        return html.replace("</body>", SEEK_JS + "</body>", 1)

    def close(self) -> None:
        """Disconnect and terminate the MeshCat server this viewer started (if any)."""
        socket = getattr(self.vis.window, "zmq_socket", None)
        if socket is not None:
            socket.close(linger=0)
        self._stop_server()

    def _stop_server(self) -> None:
        proc, self.server_proc = self.server_proc, None
        if proc is not None and proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if proc is not None:
            for pipe in (proc.stdout, proc.stderr):
                if pipe is not None:
                    pipe.close()

    def __enter__(self) -> TrajectoryViewer:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def static_html(traj: Trajectory, path: str | os.PathLike[str], fps: float = 30.0) -> Path:
    """Write a self-contained HTML page (three.js inlined) that plays ``traj``.

    Opening ``path`` plays the traverse once; ``path#t=0.8`` (or ``?t=0.8``) shows
    it frozen at 0.8 s. The scene is assembled in this process (:class:`SceneRecorder`),
    as a MeshCat server would, without starting one.

    Returns:
        The path written (atomically).
    """
    with TrajectoryViewer(traj, fps=fps, offline=True) as viewer:
        viewer.set_animation(play=True)
        html = viewer.static_html()
    def write(fh: IO[bytes]) -> None:
        fh.write(html.encode("utf-8"))

    return atomic_write(path, write)
