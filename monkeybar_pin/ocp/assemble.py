"""Turn solved phases into one :class:`~monkeybar_pin.ocp.trajectory.Trajectory`."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from monkeybar_pin.ocp.graph import PhaseGraph, TraverseSpec
from monkeybar_pin.ocp.phase import PhaseResult
from monkeybar_pin.ocp.stats import PlanStats
from monkeybar_pin.ocp.trajectory import FRAME_NAMES, Trajectory
from monkeybar_pin.robot.model import Robot


def _world_frames(spec: TraverseSpec, robot: Robot, bar_xz: np.ndarray,
                  q: np.ndarray) -> dict[str, np.ndarray]:
    model, data = robot.model, robot.model.createData()
    anchor = spec.robot.plane.to_world(bar_xz) - robot.plane.origin
    out: dict[str, list[np.ndarray]] = {name: [] for name in FRAME_NAMES}
    for qk in q:
        pin.framesForwardKinematics(model, data, qk)
        for name in FRAME_NAMES:
            fid = model.getFrameId(name, pin.FrameType.BODY)
            out[name].append(anchor + data.oMf[fid].translation)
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
    frames: dict[str, list[np.ndarray]] = {name: [] for name in FRAME_NAMES}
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
        world = _world_frames(spec, robot, bars[graph.grip_bars[p]], res.q)
        for name in FRAME_NAMES:
            frames[name].append(world[name])
        if robot is source:
            q_src = res.q
        else:
            assert back is not None  # a second rooting exists only after an edge
            q_src = np.array([np.asarray(back.apply(qk, np.zeros(robot.nv))[0],
                                         dtype=float).ravel() for qk in res.q])
        hand1 = np.array([source.plane.to_plane(x) for x in world["hand1"]])
        cols["q_world"].append(np.hstack([hand1, q_src]))
    cat = {k: np.concatenate(v) for k, v in cols.items()}
    world = {k: np.concatenate(v) for k, v in frames.items()}
    reports = [r.verification for r in results if r.verification is not None]
    jumps = [max(float(np.linalg.norm(world[f][results_end(results, p)] -
                                      world[f][results_end(results, p) + 1]))
                 for f in FRAME_NAMES) for p in range(len(results) - 1)]
    verification = {
        "phases": [r.to_dict() for r in reports],
        "max_state_error": max((r.max_state_error for r in reports), default=float("nan")),
        "max_hand_error": max((r.hand_error for r in reports), default=float("nan")),
        "min_torque_margin": min((r.torque_margin for r in reports), default=float("nan")),
        "max_catch_position_jump": max(jumps, default=0.0),
    }
    efforts = [r.effort for r in results]
    totals = stats.to_dict()
    totals.update({
        "success": True,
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
        stats=totals, verification=verification, stages=cat["stages"])


def results_end(results: list[PhaseResult], p: int) -> int:
    """Index of the last knot of phase ``p`` in the concatenated arrays."""
    return int(sum(len(r.time) for r in results[: p + 1]) - 1)
