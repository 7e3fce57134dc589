"""Drawings of any robot: the strobe of an N-link chain and a small layout; the sweep heat map."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from synthetic_trajectory import make_trajectory  # noqa: E402
from urdf_builders import serial_chain  # noqa: E402

from monkeybar_pin.design import plots as design_plots  # noqa: E402
from monkeybar_pin.ocp.result.trajectory import Trajectory  # noqa: E402
from monkeybar_pin.robot.model import load_robot  # noqa: E402
from monkeybar_pin.viz import plots  # noqa: E402


def chain_trajectory(n: int, length: float, spacing: float, knots: int = 15) -> Trajectory:
    """One trapezoidal phase of an ``n``-link chain with arms of ``length`` (not dynamic:
    the angles sweep smoothly; the drawings only need consistent kinematics)."""
    robot = load_robot(serial_chain(n, length))
    t = np.linspace(0.0, 1.0, knots)
    s = (3 * t**2 - 2 * t**3)[:, None]
    q = s * np.linspace(0.6, -0.4, n)[None, :]
    v = np.gradient(q, t, axis=0)
    frames = {name: np.array([robot.frame_positions(qk)[name] for qk in q])
              for name in (robot.grip_frame, robot.free_hand_frame, robot.shoulder_frame)}
    return Trajectory(
        time=t, q=q, v=v, a=np.gradient(v, t, axis=0), tau=np.zeros((knots, robot.nu)),
        tau_mid=np.full((knots, robot.nu), np.nan), phase=np.zeros(knots, dtype=int),
        scheme="trapezoidal", bars=np.array([[0.0, 0.0], [spacing, 0.0]]),
        phase_bars=np.array([[0, 1]]), grip_hand=(robot.grip_frame,),
        q_world=np.hstack([np.zeros((knots, 2)), q]), frames=frames,
        torque_limits=robot.torque_limits, urdf=robot.urdf, plane_normal=robot.plane.normal,
        roles={"grip_hand": robot.grip_frame, "free_hand": robot.free_hand_frame,
               "shoulder": robot.shoulder_frame})


@pytest.mark.parametrize("n, length, spacing", [(3, 0.1, 0.2), (4, 0.5, 1.2)])
def test_strobe_draws_every_joint(n: int, length: float, spacing: float) -> None:
    """Each strobe line has the grip hand, every joint and the free hand: N segments of
    the arm length (the two-segment drawing stretched a 3-link robot's "arm")."""
    traj = chain_trajectory(n, length, spacing)
    fig = plots.plot_strobe(traj, every=3)
    ax = fig.axes[0]
    for line in ax.lines:
        xy = np.column_stack([line.get_xdata(), line.get_ydata()])
        assert len(xy) == n + 1
        np.testing.assert_allclose(np.linalg.norm(np.diff(xy, axis=0), axis=1), length,
                                   atol=1e-9)
    last = np.column_stack([ax.lines[-1].get_xdata(), ax.lines[-1].get_ydata()])
    hand = traj.frames[traj.roles["free_hand"]][-1]
    np.testing.assert_allclose(last[-1], [hand[0], hand[2]], atol=1e-9)
    plt.close(fig)


def _axes_fill(fig) -> float:
    fig.canvas.draw()
    box = fig.axes[0].get_window_extent()
    full = fig.bbox
    return float(box.width * box.height / (full.width * full.height))


def test_small_layout_markers_and_fill() -> None:
    """At 0.2 m spacing the bar markers stay small next to the robot, and the strip
    fills most of the figure, as for the full-size robot."""
    small = chain_trajectory(3, 0.1, 0.2)
    fig = plots.plot_strobe(small)
    (circle, _) = fig.axes[0].patches
    assert circle.radius <= 0.1 * 0.2 and circle.radius <= 0.03 * 0.3 + 1e-12
    assert _axes_fill(fig) > 0.5
    plt.close(fig)
    big = make_trajectory()
    assert plots.bar_marker_radius(big) == 0.04
    fig = plots.plot_strobe(big)
    assert _axes_fill(fig) > 0.5
    plt.close(fig)


def _rows(masses: list[float], layouts: int) -> list[dict]:
    rows = []
    for m in masses:
        for lay in range(layouts):
            rows.append({"arm1.mass": m, "layout": lay, "status": "ok",
                         "effort": 10 * m + lay, "peak_torque": 1.0})
    rows.append({"arm1.mass": masses[0], "layout": 0, "status": "failed", "effort": None,
                 "peak_torque": None})
    return rows


def test_heat_map_ticks_units_title(tmp_path: Path, monkeypatch) -> None:
    """Two masses give two cells ticked at the masses (not bands 0-2, 2-4), with units,
    a title and the layout axis named."""
    drawn = {}
    real_savefig = matplotlib.figure.Figure.savefig

    def keep(fig, *a, **k):
        drawn["fig"] = fig
        return real_savefig(fig, *a, **k)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", keep)
    path = design_plots.heat_map(_rows([1.0, 3.0], 3), "arm1.mass", "layout", "effort",
                                 tmp_path / "heat.png")
    assert path.stat().st_size > 1000
    ax = drawn["fig"].axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["1", "3"]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["0", "1", "2"]
    assert ax.get_xlabel() == "arm1.mass [kg]"
    assert ax.get_ylabel().startswith("layout (index")
    assert "effort" in ax.get_title()
    assert drawn["fig"].axes[1].get_ylabel() == "effort [N^2 m^2 s]"
    texts = sorted(t.get_text() for t in ax.texts)
    assert texts == sorted(f"{10 * m + lay:.3g}" for m in (1.0, 3.0) for lay in range(3))
    design_plots.success_map(_rows([0.5, 0.7, 2.0], 2), "arm1.mass", "layout",
                             tmp_path / "ok.png")
    ax = drawn["fig"].axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0.5", "0.7", "2"]
    assert ax.get_title().startswith("Planned and verified")
