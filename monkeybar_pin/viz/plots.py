"""Static plots of a planned traverse (matplotlib, Agg backend, headless).

Every function returns the :class:`matplotlib.figure.Figure` and, given ``path``,
also writes it as a PNG. The line data are the trajectory's knot values (no
resampling), so tests can compare ``ax.lines`` with the trajectory directly.
This module is the only one that imports matplotlib; the package ``__init__``
never does.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from monkeybar_pin.errors import InvalidParameter, MonkeybarError  # noqa: E402
from monkeybar_pin.ocp.result.trajectory import Trajectory  # noqa: E402

_QUANTITIES = {"q": ("joint angle", "rad"), "v": ("joint velocity", "rad/s"),
               "tau": ("torque", "N m")}


def _finish(fig: Figure, path: str | os.PathLike[str] | None) -> Figure:
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=100)
    return fig


def joint_labels(traj: Trajectory) -> tuple[list[str], list[str]]:
    """Legend labels of the angle columns and of the torque columns of ``traj``.

    Angles are phase-local (each phase uses the robot rooted at its grip hand):
    ``θ1`` is the passive grip joint, the gripping arm's angle from the vertical;
    the others are the relative angles of the actuated joints, named from the URDF
    (e.g. ``["θ1 grip (gripping arm from vertical)", "θ2 shoulder_joint (relative)"]``).
    A robot that does not load (a damaged file) falls back to
    ``q_j`` and ``tau_j``.
    """
    nq, nu = traj.q.shape[1], traj.tau.shape[1]
    try:
        robot = traj.robot()
    except MonkeybarError:
        return [f"q_{j}" for j in range(nq)], [f"tau_{j}" for j in range(nu)]
    model = robot.model
    by_index = {model.joints[model.getJointId(n)].idx_q: n for n in robot.chain_joints}
    angles = []
    for j in range(nq):
        name = by_index.get(j, f"q_{j}")
        role = "gripping arm from vertical" if name == robot.grip_joint else "relative"
        angles.append(f"θ{j + 1} {name} ({role})")
    torques = [f"τ {name}" for name in robot.actuated_joints]
    return angles, torques if len(torques) == nu else [f"tau_{j}" for j in range(nu)]


def _phase_lines(ax: Axes, traj: Trajectory) -> None:
    """Dotted vertical lines at the catch times (start of every phase after the first)."""
    for p in range(1, traj.n_phases):
        ax.axvline(traj.time[traj.phase_slice(p).start], color="0.5", ls=":", lw=1,
                   label="catch" if p == 1 else None)


def _per_phase(ax: Axes, traj: Trajectory, y: np.ndarray, label: str, color: str) -> None:
    """Plot y(t) one line per phase (no line across a catch), labelled once."""
    for p in range(traj.n_phases):
        s = traj.phase_slice(p)
        ax.plot(traj.time[s], y[s], color=color, label=label if p == 0 else None)


def plot_joint_angles(traj: Trajectory, path: str | os.PathLike[str] | None = None) -> Figure:
    """Joint angles [rad] vs time [s], one line per joint and phase, catches marked.

    Lines are ordered joint-major: ``ax.lines[j * P + p]`` is joint ``j`` in phase ``p``.
    """
    fig, ax = plt.subplots(figsize=(8, 4))
    labels, _ = joint_labels(traj)
    for j in range(traj.q.shape[1]):
        _per_phase(ax, traj, traj.q[:, j], labels[j], f"C{j}")
    _phase_lines(ax, traj)
    ax.set(xlabel="time [s]", ylabel="joint angle (phase-local) [rad]", title="Joint angles")
    ax.legend(loc="best")
    ax.grid(alpha=0.3)
    return _finish(fig, path)


def plot_torque(traj: Trajectory, path: str | os.PathLike[str] | None = None) -> Figure:
    """Actuated torques [N m] vs time [s] with the +-limits dashed and catches marked.

    ``ax.lines[j * P + p]`` is torque ``j`` in phase ``p``; the limit lines follow.
    """
    fig, ax = plt.subplots(figsize=(8, 4))
    nu = traj.tau.shape[1]
    _, labels = joint_labels(traj)
    for j in range(nu):
        _per_phase(ax, traj, traj.tau[:, j], labels[j], f"C{j}")
    for j in range(nu):
        lim = traj.torque_limits[j]
        if np.isfinite(lim):
            for sign in (1.0, -1.0):
                ax.axhline(sign * lim, color=f"C{j}", ls="--", lw=1,
                           label=f"{labels[j]} limit" if sign > 0 else None)
    _phase_lines(ax, traj)
    ax.set(xlabel="time [s]", ylabel="torque [N m]", title="Actuated torques")
    ax.legend(loc="best")
    ax.grid(alpha=0.3)
    return _finish(fig, path)


def strobe_points(traj: Trajectory, knots: list[int]) -> list[np.ndarray]:
    """Plane points (n, 2) [m] of the robot at each knot: grip hand, every joint, free hand.

    The source robot with its free planar root at ``q_world[k]``, so an N-link robot
    gives N + 1 points (its first grip hand, each chain joint after the grip joint, its
    free hand), anchored at the source grip hand's plane position ``q_world[k, :2]``.
    """
    import pinocchio as pin

    from monkeybar_pin.robot.dynamics import free_root_model

    robot = traj.robot()
    model = free_root_model(robot)
    data = model.createData()
    grip_id = model.getFrameId(robot.grip_frame, pin.FrameType.BODY)
    free_id = model.getFrameId(robot.free_hand_frame, pin.FrameType.BODY)
    joint_ids = [model.getJointId(j) for j in robot.chain_joints[1:]]
    out = []
    for k in knots:
        pin.framesForwardKinematics(model, data, traj.q_world[k])
        grip = data.oMf[grip_id].translation
        pts = [grip, *(data.oMi[j].translation for j in joint_ids), data.oMf[free_id].translation]
        rel = np.array(pts) - grip
        out.append(np.column_stack([traj.q_world[k, 0] + rel @ robot.plane.horizontal,
                                    traj.q_world[k, 1] + rel @ robot.plane.vertical]))
    return out


def bar_marker_radius(traj: Trajectory) -> float:
    """Radius [m] of the bar markers: 4 cm, less for a small layout or robot.

    At most a tenth of the closest bar spacing and 3 % of the robot's reach, so the
    markers of a 0.2 m layout do not cover the robot.
    """
    bars = traj.bars
    gaps = [float(np.linalg.norm(a - b)) for i, a in enumerate(bars) for b in bars[i + 1:]]
    reach = float(np.max(np.linalg.norm(traj.frames[traj.roles["free_hand"]]
                                        - traj.frames[traj.roles["grip_hand"]], axis=1)))
    return min(0.04, 0.1 * min(gaps, default=np.inf), 0.03 * max(reach, 1e-3))


def plot_strobe(traj: Trajectory, path: str | os.PathLike[str] | None = None,
                every: int = 2, field: np.ndarray | None = None) -> Figure:
    """Stroboscopic side view of every joint of the robot every ``every`` knots; bars.

    Plane coordinates: x along the plane's horizontal, z up [m], anchored at the
    source grip hand's plane position from ``q_world``. ``ax.lines[i]`` is the robot
    at knot ``i * every`` (then the final knot if not already drawn), through
    :func:`strobe_points`: grip hand, each joint, free hand; knots of a flight phase
    are drawn dashed in red ("in flight" in the legend). The bar markers
    (:func:`bar_marker_radius`) and the figure's height follow the layout, so the
    strip is filled whatever the robot's size. With ``field`` (every bar of a
    handhold field, (B, 2) [m]) the bars off the route are drawn hollow and the
    route as a dashed line through its bars.

    Raises:
        InvalidParameter: ``every < 1``.
    """
    if every < 1:
        raise InvalidParameter(f"every must be >= 1 knot, got {every}")
    knots = list(range(0, len(traj.time), every))
    if knots[-1] != len(traj.time) - 1:
        knots.append(len(traj.time) - 1)
    lines = strobe_points(traj, knots)
    radius = bar_marker_radius(traj)
    extra = np.zeros((0, 2)) if field is None else np.asarray(field, dtype=float).reshape(-1, 2)
    pts = np.concatenate([*lines, traj.bars, extra])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.05 * float(max(hi - lo)) + 2 * radius
    lo, hi = lo - pad, hi + pad
    width = 9.0
    aspect = float((hi[1] - lo[1]) / (hi[0] - lo[0]))
    height = float(np.clip(0.85 * width * aspect + 1.3, 2.6, 9.0))
    fig, ax = plt.subplots(figsize=(width, height))
    cmap = plt.get_cmap("viridis")
    fly = (np.isfinite(traj.flight_root[:, 0]) if traj.flight_root.size
           else np.zeros(len(traj.time), dtype=bool))
    flown = [n for n, k in enumerate(knots) if fly[k]]
    for n, xy in enumerate(lines):
        style = dict(ls="--", marker="s", color="tab:red") if n in flown else dict(
            ls="-", marker="o", color=cmap(n / max(len(knots) - 1, 1)))
        ax.plot(xy[:, 0], xy[:, 1], ms=3, lw=1.5, alpha=0.8, **style,  # type: ignore[arg-type]
                label="robot (early -> late)" if n == 0 else
                "in flight (both hands free)" if flown and n == flown[0] else None)
    for b, (x, z) in enumerate(traj.bars):
        ax.add_patch(plt.Circle((x, z), radius, color="0.2", zorder=5,
                                label="bar" if b == 0 else None))
    if field is not None:
        _draw_route(ax, traj.bars, extra, radius)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set(xlabel="x (plane horizontal) [m]", ylabel="z (vertical) [m]")
    ax.set_title(f"Stroboscopic view (every {every} knots)", loc="left")
    # above the axes, right of the title: off the robot
    ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=2, frameon=False,
              borderaxespad=0.2)
    ax.grid(alpha=0.3)
    return _finish(fig, path)


def _draw_route(ax: Axes, route: np.ndarray, field: np.ndarray, radius: float) -> None:
    """The field's bars off the route (hollow) and the route through its bars (dashed)."""
    off = [p for p in field if np.min(np.linalg.norm(route - p, axis=1)) > 1e-9]
    for n, (x, z) in enumerate(off):
        ax.add_patch(plt.Circle((x, z), radius, fill=False, color="0.4", zorder=5,
                                label="bar off the route" if n == 0 else None))
    ax.plot(route[:, 0], route[:, 1], "--", color="tab:red", lw=1.2, zorder=4, label="route")


def plot_overlay(trajs: Mapping[str, Trajectory], path: str | os.PathLike[str] | None = None,
                 quantity: str = "q") -> Figure:
    """Overlay ``quantity`` ("q", "v" or "tau") of several plans, one subplot per joint.

    ``fig.axes[j].lines[i]`` is plan ``i`` (in mapping order), all phases in one
    line (a vertical jump at each catch).

    Raises:
        InvalidParameter: Unknown quantity, no plans, or plans of different widths.
    """
    if quantity not in _QUANTITIES:
        raise InvalidParameter(f"quantity {quantity!r} is not one of {tuple(_QUANTITIES)}")
    if not trajs:
        raise InvalidParameter("plot_overlay needs at least one trajectory")
    widths = {getattr(t, quantity).shape[1] for t in trajs.values()}
    if len(widths) != 1:
        raise InvalidParameter(f"trajectories have different {quantity} widths {widths}")
    n = widths.pop()
    name, unit = _QUANTITIES[quantity]
    fig, axes = plt.subplots(n, 1, figsize=(8, 2.8 * n), sharex=True, squeeze=False)
    for j, ax in enumerate(axes[:, 0]):
        for label, traj in trajs.items():
            ax.plot(traj.time, getattr(traj, quantity)[:, j], label=label)
        ax.set(ylabel=f"{quantity}_{j} [{unit}]")
        ax.grid(alpha=0.3)
        ax.legend(loc="best")
    axes[0, 0].set_title(f"{name.capitalize()} of {len(trajs)} plans")
    axes[-1, 0].set_xlabel("time [s]")
    return _finish(fig, path)


PLOTS = ("joint_angles", "torque", "strobe")
"""The plots :func:`save_all` writes, ``plots/<name>.png``."""


def save_all(traj: Trajectory, out_dir: str | os.PathLike[str],
             names: Sequence[str] = PLOTS) -> list[Path]:
    """Write joint_angles.png, torque.png and strobe.png into ``out_dir/plots``.

    Args:
        traj: The plan.
        out_dir: The output folder.
        names: Only these plots (of :data:`PLOTS`).

    Returns:
        The written paths.
    """
    plots = Path(out_dir) / "plots"
    out = []
    draw = {"joint_angles": plot_joint_angles, "torque": plot_torque, "strobe": plot_strobe}
    for name in names:
        fig = draw[name](traj, plots / f"{name}.png")
        plt.close(fig)
        out.append(plots / f"{name}.png")
    return out
