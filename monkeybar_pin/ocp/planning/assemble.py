"""Turn solved phases into one :class:`~monkeybar_pin.ocp.result.trajectory.Trajectory`."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from monkeybar_pin.ocp.planning.graph import PhaseGraph, TraverseSpec
from monkeybar_pin.ocp.planning.phase import PhaseResult
from monkeybar_pin.ocp.result.stats import PlanStats
from monkeybar_pin.ocp.result.trajectory import ROLES, Trajectory
from monkeybar_pin.ocp.result.verify import PathReport, catch_offset, judge, verify_path
from monkeybar_pin.robot.model import Robot


def role_frames(robot: Robot) -> dict[str, str]:
    """The frame of each role (:data:`~monkeybar_pin.ocp.result.trajectory.ROLES`) of ``robot``."""
    shoulder = robot.shoulder_frame or robot.free_hand_frame
    return dict(zip(ROLES, (robot.grip_frame, robot.free_hand_frame, shoulder), strict=True))


def _world_frames(spec: TraverseSpec, gripping: str, bar_xz: np.ndarray,
                  q_src: np.ndarray) -> dict[str, np.ndarray]:
    """World positions [m] of the source robot's role frames at source angles ``q_src``.

    The source model places the frames; the whole robot is then shifted in the plane
    so that the frame ``gripping`` (the hand holding the bar in this phase) is on the
    bar at ``bar_xz``. A catch keeps every link's orientation, so the same source
    angles describe the robot in either rooting.
    """
    source = spec.robot
    names = list(dict.fromkeys([*role_frames(source).values(), gripping]))
    model, data = source.model, source.model.createData()
    plane = source.plane
    out: dict[str, list[np.ndarray]] = {name: [] for name in names}
    for qk in q_src:
        pin.framesForwardKinematics(model, data, qk)
        pos = {n: data.oMf[model.getFrameId(n, pin.FrameType.BODY)].translation for n in names}
        shift = plane.to_world(bar_xz) - plane.to_world(plane.to_plane(pos[gripping]))
        for name in names:
            out[name].append(pos[name] + shift)
    return {k: np.array(v) for k, v in out.items()}


def assemble(spec: TraverseSpec, graph: PhaseGraph, results: list[PhaseResult],
             stats: PlanStats) -> Trajectory:
    """Concatenate the phases' knots, world positions and reports."""
    source = spec.robot
    bars = spec.layout.array
    back = graph.edges[0].swap.inverse() if graph.edges else None
    cols: dict[str, list[np.ndarray]] = {k: [] for k in
                                         ("time", "q", "v", "a", "tau", "tau_mid", "phase",
                                          "q_world", "stages")}
    roles = role_frames(source)
    names = list(dict.fromkeys(roles.values()))
    frames: dict[str, list[np.ndarray]] = {name: [] for name in names}
    offset = 0.0
    for p, res in enumerate(results):
        robot = res.spec.robot
        n = len(res.time)
        cols["time"].append(offset + res.time)
        offset += res.duration
        for key in ("q", "v", "a", "tau"):
            cols[key].append(getattr(res, key))
        mid = np.full((n, robot.nu), np.nan)
        if res.tau_mid is not None:
            mid[:-1] = res.tau_mid
        cols["tau_mid"].append(mid)
        m = 0 if res.stages is None else res.stages.shape[1]
        stages = np.full((n, m, robot.nq + 2 * robot.nv), np.nan)
        if res.stages is not None:
            stages[:-1] = res.stages
        cols["stages"].append(stages)
        cols["phase"].append(np.full(n, p))
        if robot is source:
            q_src = res.q
        else:
            assert back is not None  # a second rooting exists only after an edge
            q_src = np.array([np.asarray(back.apply(qk, np.zeros(robot.nv))[0],
                                         dtype=float).ravel() for qk in res.q])
        gripping = roles["grip_hand"] if robot is source else roles["free_hand"]
        # After a catch box on position the phase grips where the hand caught.
        caught = (catch_offset(results[p - 1].spec, results[p - 1].q[-1]) if p > 0
                  else np.zeros(2))
        world = _world_frames(spec, gripping, bars[graph.grip_bars[p]] + caught, q_src)
        for name in names:
            frames[name].append(world[name])
        grip_xz = np.array([source.plane.to_plane(x) for x in world[roles["grip_hand"]]])
        cols["q_world"].append(np.hstack([grip_xz, q_src]))
    cat = {k: np.concatenate(v) for k, v in cols.items()}
    world = {k: np.concatenate(v) for k, v in frames.items()}
    verification, converged, status = _verification(spec, graph, results, stats, world, names)
    efforts = [r.effort for r in results]
    totals = stats.to_dict()
    totals.update({
        "success": converged and bool(verification["verified"]),
        "status": status,
        "phase_efforts": efforts,
        "total_effort": float(sum(efforts)),
        "phase_durations": [r.duration for r in results],
        "duration": float(offset),
        "iterations": stats.iterations,
        "solve_time": stats.solve_time,
        "seed_solve_time": stats.seed_solve_time,
        "total_solve_time": stats.total_solve_time,
    })
    return Trajectory(
        time=cat["time"], q=cat["q"], v=cat["v"], a=cat["a"], tau=cat["tau"],
        tau_mid=cat["tau_mid"], phase=cat["phase"].astype(np.int64),
        scheme=results[0].scheme, bars=bars,
        phase_bars=np.array([[i, i + 1] for i in graph.grip_bars], dtype=np.int64),
        grip_hand=tuple(r.spec.robot.grip_frame for r in results),
        q_world=cat["q_world"], frames=world, torque_limits=np.asarray(source.torque_limits),
        urdf=source.urdf, plane_normal=source.plane.normal, scenario=spec.to_dict(),
        stats=totals, verification=verification, stages=cat["stages"], roles=roles,
        robot_options=dict(source.load_options))


def _verification(spec: TraverseSpec, graph: PhaseGraph, results: list[PhaseResult],
                  stats: PlanStats, world: dict[str, np.ndarray], names: list[str],
                  ) -> tuple[dict[str, object], bool, str]:
    """The plan's verification record, whether its solves converged, and its status.

    The status is ``"Verified"`` (converged and within ``spec.max_state_error``),
    ``"Unverified"`` (converged, above it) or the solver's status.
    """
    reports = [r.verification for r in results if r.verification is not None]
    jumps = [max(float(np.linalg.norm(world[f][results_end(results, p)] -
                                      world[f][results_end(results, p) + 1]))
                 for f in names) for p in range(len(results) - 1)]
    phase_bars = [(i, i + 1) for i in graph.grip_bars]
    verdict = judge(reports if len(reports) == len(results) else [], spec.max_state_error,
                    spec.robot.reach, phase_bars)
    verification = {
        "phases": [r.to_dict() for r in reports],
        "max_state_error": max((r.max_state_error for r in reports), default=float("nan")),
        "max_hand_error": max((r.hand_error for r in reports), default=float("nan")),
        "min_torque_margin": min((r.torque_margin for r in reports), default=float("nan")),
        "max_catch_position_jump": max(jumps, default=0.0),
        **verdict.to_dict(),
    }
    verified = bool(verdict.verified) and _path_verdict(results, verification)
    converged = all(r.success for r in stats.reports)
    status = ("Verified" if converged and verified
              else "Unverified" if converged else stats.reports[-1].status)
    return verification, converged, status


def results_end(results: list[PhaseResult], p: int) -> int:
    """Index of the last knot of phase ``p`` in the concatenated arrays."""
    return int(sum(len(r.time) for r in results[: p + 1]) - 1)


def _path_verdict(results: list[PhaseResult], verification: dict[str, object]) -> bool:
    """Check the phases' path and catch terms on the re-integrated motion.

    Without such terms nothing is added and the plan's verdict stands. Otherwise
    ``verification`` gets ``"path"`` (one record per term and phase),
    ``"max_path_violation"`` and ``"path_verified"``; a violation above its
    tolerance makes the plan unverified, and is named in ``"verified"`` and
    ``"message"``.

    Returns:
        Whether every path and catch term holds.
    """
    reports: list[PathReport] = []
    for r in results:
        reports += verify_path(r.spec, r.scheme, r.q, r.v, r.tau, r.h, r.tau_mid)
    if not reports:
        return True
    holds = all(rep.holds for rep in reports)
    worst = max(reports, key=lambda rep: rep.worst_violation / rep.tolerance)
    verification["path"] = [rep.to_dict() for rep in reports]
    verification["max_path_violation"] = worst.worst_violation
    verification["path_verified"] = holds
    if not holds:
        bad = sum(not rep.holds for rep in reports)
        line = (f"term {worst.term!r} is violated by {worst.worst_violation:.3g} at "
                f"t = {worst.time:.3f} s of phase {worst.phase} on the re-integrated motion "
                f"(tolerance {worst.tolerance:.3g}; {bad} of {len(reports)} checks fail)")
        verification["verified"] = False
        verification["message"] = "; ".join(m for m in (str(verification["message"]), line) if m)
    return holds
