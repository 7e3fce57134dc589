"""Tests of monkeybar_pin.viz.plots: PNG files, and line data equal to the trajectory."""

from __future__ import annotations

import subprocess
import sys

import matplotlib.image as mpimg
import matplotlib.pyplot as plt
import numpy as np
import pytest
from synthetic_trajectory import SPACING, make_trajectory

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.viz import plots

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def traj():
    return make_trajectory()


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _assert_png(path) -> None:
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
    assert img.std() > 0.01  # not blank


def test_joint_angles_lines_equal_trajectory(traj, tmp_path) -> None:
    """ax.lines[j*P + p] holds (time, q[:, j]) of phase p; catches are vertical lines."""
    fig = plots.plot_joint_angles(traj, tmp_path / "q.png")
    ax = fig.axes[0]
    P = traj.n_phases
    for j in range(traj.q.shape[1]):
        for p in range(P):
            s = traj.phase_slice(p)
            line = ax.lines[j * P + p]
            np.testing.assert_array_equal(line.get_xdata(), traj.time[s])
            np.testing.assert_array_equal(line.get_ydata(), traj.q[s, j])
    catch = ax.lines[traj.q.shape[1] * P]
    np.testing.assert_array_equal(catch.get_xdata(), [traj.time[11]] * 2)
    assert "[s]" in ax.get_xlabel() and "[rad]" in ax.get_ylabel()
    assert ax.get_legend() is not None
    _assert_png(tmp_path / "q.png")


def test_torque_lines_and_limits(traj, tmp_path) -> None:
    """Torque lines equal tau; dashed horizontal lines sit at +-torque_limits."""
    fig = plots.plot_torque(traj, tmp_path / "tau.png")
    ax = fig.axes[0]
    for p in range(traj.n_phases):
        s = traj.phase_slice(p)
        np.testing.assert_array_equal(ax.lines[p].get_ydata(), traj.tau[s, 0])
        np.testing.assert_array_equal(ax.lines[p].get_xdata(), traj.time[s])
    dashed = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
    assert sorted(ln.get_ydata()[0] for ln in dashed) == [-traj.torque_limits[0],
                                                          traj.torque_limits[0]]
    assert "[N m]" in ax.get_ylabel()
    _assert_png(tmp_path / "tau.png")


def test_strobe_segments_from_frames(traj, tmp_path) -> None:
    """Each strobe line is hand1-shoulder-hand2 in plane coordinates; bars are circles."""
    fig = plots.plot_strobe(traj, tmp_path / "strobe.png", every=5)
    ax = fig.axes[0]
    knots = [0, 5, 10, 15, 20, 21]
    assert len(ax.lines) == len(knots)
    for line, k in zip(ax.lines, knots, strict=True):
        pts = np.array([traj.frames[f][k] for f in ("hand1", "shoulder", "hand2")])
        np.testing.assert_allclose(line.get_xdata(), pts[:, 0], atol=1e-12)
        np.testing.assert_allclose(line.get_ydata(), pts[:, 2], atol=1e-12)
    centers = sorted(c.center for c in ax.patches)
    assert centers == [(0.0, 0.0), (SPACING, 0.0), (2 * SPACING, 0.0)]
    assert ax.get_aspect() == 1.0
    _assert_png(tmp_path / "strobe.png")
    with pytest.raises(InvalidParameter, match="every"):
        plots.plot_strobe(traj, every=0)


def test_overlay_by_label(traj, tmp_path) -> None:
    """Overlay has one subplot per joint, one line per plan, legend labels = mapping keys."""
    other = make_trajectory("trapezoidal", knots=7)
    fig = plots.plot_overlay({"hs": traj, "trap": other}, tmp_path / "o.png", quantity="v")
    assert len(fig.axes) == 2
    for j, ax in enumerate(fig.axes):
        np.testing.assert_array_equal(ax.lines[0].get_ydata(), traj.v[:, j])
        np.testing.assert_array_equal(ax.lines[1].get_xdata(), other.time)
        assert [t.get_text() for t in ax.get_legend().get_texts()] == ["hs", "trap"]
    _assert_png(tmp_path / "o.png")
    with pytest.raises(InvalidParameter, match="quantity"):
        plots.plot_overlay({"hs": traj}, quantity="x")


def test_save_all_writes_pngs(traj, tmp_path) -> None:
    """save_all writes three valid PNGs under out_dir/plots."""
    paths = plots.save_all(traj, tmp_path)
    assert [p.name for p in paths] == ["joint_angles.png", "torque.png", "strobe.png"]
    for p in paths:
        assert p.parent == tmp_path / "plots"
        _assert_png(p)


def test_package_import_does_not_load_matplotlib() -> None:
    """Importing monkeybar_pin (and its trajectory module) does not import matplotlib."""
    code = ("import sys, monkeybar_pin, monkeybar_pin.ocp.result.trajectory; "
            "assert 'matplotlib' not in sys.modules and 'meshcat' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_joints_are_labelled_by_name_and_role(traj) -> None:
    """The legends name the joints from the URDF and what the phase-local angles mean."""
    angles = [t.get_text() for t in plots.plot_joint_angles(traj).axes[0].get_legend().get_texts()]
    assert angles[:2] == ["θ1 grip (gripping arm from vertical)",
                          "θ2 shoulder_joint (relative)"]
    torques = [t.get_text() for t in plots.plot_torque(traj).axes[0].get_legend().get_texts()]
    assert torques[0] == "τ shoulder_joint" and "τ shoulder_joint limit" in torques


def test_strobe_legend_does_not_cover_the_robot(traj) -> None:
    """The strobe's legend sits above the axes, so no drawn robot lies under it."""
    fig = plots.plot_strobe(traj)
    fig.canvas.draw()
    ax = fig.axes[0]
    legend = ax.get_legend().get_window_extent()
    assert legend.y0 >= ax.get_window_extent().y1 - 1
