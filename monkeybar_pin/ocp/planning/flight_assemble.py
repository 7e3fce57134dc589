"""Turn the solved steps of a traverse with flight phases into one Trajectory.

Swings are stored as :func:`~monkeybar_pin.ocp.planning.assemble.assemble` stores them. A
flight's knots carry the flying robot's joint angles in ``q``, ``v``, ``a`` (the robot
rooted at the hand that released) and its free root, the released hand relative to
the release bar, in :attr:`~monkeybar_pin.ocp.result.trajectory.Trajectory.flight_root`;
``q_world`` places the whole chain in the plane at every knot, so the viewer draws
the floating robot as it draws a swing.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.ocp.planning.assemble import _path_verdict, _world_frames, role_frames
from monkeybar_pin.ocp.planning.flight_unit import FlightPlan
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.result.flight_verify import grip_forces
from monkeybar_pin.ocp.result.stats import PlanStats, SeedStats
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.result.verify import judge, reintegrated_samples
from monkeybar_pin.robot.rerooting import RootSwap, reroot, rooted_at


def phase_kinds(traj: Trajectory) -> tuple[str, ...]:
    """``"flight"`` for each flight phase of ``traj``, ``"swing"`` for the others."""
    if not traj.flight_root.size:
        return ("swing",) * traj.n_phases
    fly = np.isfinite(traj.flight_root[:, 0])
    return tuple("flight" if fly[traj.phase_slice(p)].all() else "swing"
                 for p in range(traj.n_phases))


def _columns(res: Any, kind: str, nq: int) -> dict[str, NDArray[np.float64]]:
    """A phase's knot columns (a flight's joints only) and its free-root block."""
    n = len(res.time)
    nu = res.tau.shape[1]
    lo = 2 if kind == "flight" else 0
    mid = np.full((n, nu), np.nan)
    if res.tau_mid is not None:
        mid[:-1] = res.tau_mid
    root = np.full((n, 6), np.nan)
    width = 3 * nq
    m = 0 if res.stages is None else res.stages.shape[1]
    stages = np.full((n, m, width), np.nan)
    if kind == "flight":
        root = np.hstack([res.q[:, :2], res.v[:, :2], res.a[:, :2]])
        if res.stages is not None:
            nf = nq + 2
            keep = [*range(2, nf), *range(nf + 2, 2 * nf), *range(2 * nf + 2, 3 * nf)]
            stages[:-1] = res.stages[:, :, keep]
    elif res.stages is not None:
        stages[:-1] = res.stages
    return {"q": res.q[:, lo:], "v": res.v[:, lo:], "a": res.a[:, lo:], "tau": res.tau,
            "tau_mid": mid, "flight_root": root, "stages": stages}


def _world(spec: TraverseSpec, res: Any, kind: str, bar: NDArray[np.float64],
           back: RootSwap) -> tuple[dict[str, NDArray[np.float64]], NDArray[np.float64]]:
    """World frames and ``q_world`` of a phase's knots."""
    source = spec.robot
    robot = res.spec.robot
    roles = role_frames(source)
    angles = res.q[:, 2:] if kind == "flight" else res.q
    if robot is source:
        q_src = angles
    else:
        q_src = np.array([np.asarray(back.apply(qk, np.zeros(robot.nv))[0], dtype=float).ravel()
                          for qk in angles])
    gripping = roles["grip_hand"] if robot is source else roles["free_hand"]
    if kind == "flight":
        parts = [_world_frames(spec, gripping, bar + res.q[k, :2], q_src[k:k + 1])
                 for k in range(len(res.time))]
        world = {f: np.vstack([w[f] for w in parts]) for f in parts[0]}
    else:
        world = _world_frames(spec, gripping, bar, q_src)
    grip_xz = np.array([source.plane.to_plane(x) for x in world[roles["grip_hand"]]])
    return world, np.hstack([grip_xz, q_src])


def _verification(spec: TraverseSpec, plan: FlightPlan, world: dict[str, NDArray[np.float64]],
                  ends: list[int]) -> dict[str, Any]:
    """The plan's verification record: every phase, the arm tension before each release."""
    results = plan.phases
    reports = [r.verification for r in results if r.verification is not None]
    bars = [(g, g + 1) for g in plan.grip_bars]
    verdict = judge(reports if len(reports) == len(results) else [], spec.max_state_error,
                    spec.robot.reach, bars)
    jumps = [max(float(np.linalg.norm(w[e] - w[e + 1])) for w in world.values())
             for e in ends[:-1]]
    ver: dict[str, Any] = {
        "phases": [r.to_dict() for r in reports],
        "max_state_error": max((r.max_state_error for r in reports), default=float("nan")),
        "max_hand_error": max((r.hand_error for r in reports), default=float("nan")),
        "min_torque_margin": min((r.torque_margin for r in reports), default=float("nan")),
        "max_catch_position_jump": max(jumps, default=0.0),
        **verdict.to_dict(),
        "phase_kinds": list(plan.kinds),
        "min_grip_tension": min((u.min_tension for u in plan.units), default=float("nan")),
        "catch_impulses": [u.impulse.tolist() for u in plan.units],
    }
    pulls = all(u.pulls for u in plan.units)
    ver["grip_pulls"] = pulls
    if not pulls:
        line = (f"the hand pushes on the bar before a release (arm tension "
                f"{ver['min_grip_tension']:.3g} N on the re-integrated swing)")
        ver["verified"] = False
        ver["message"] = "; ".join(m for m in (str(ver["message"]), line) if m)
    swings = [r for r, k in zip(results, plan.kinds, strict=True) if k != "flight"]
    _path_verdict(swings, ver)
    return ver


def assemble_flight(spec: TraverseSpec, plan: FlightPlan, wall_time: float,
                    how: str = "steps") -> Trajectory:
    """Concatenate the phases of a flight plan with their world positions and reports.

    ``how``: how the plan was solved (``"steps"``, ``"one NLP"``...), stored as
    ``stats["flight_solve"]``.
    """
    source = spec.robot
    bars = spec.layout.array

    back = RootSwap.between(source, reroot(source)).inverse()
    names = list(dict.fromkeys(role_frames(source).values()))
    cols: dict[str, list[NDArray[np.float64]]] = {}
    frames: dict[str, list[NDArray[np.float64]]] = {n: [] for n in names}
    offset, ends, count = 0.0, [], 0
    for p, (res, kind) in enumerate(zip(plan.phases, plan.kinds, strict=True)):
        block = _columns(res, kind, source.nq)
        world, q_world = _world(spec, res, kind, bars[plan.grip_bars[p]], back)
        block |= {"time": offset + res.time, "phase": np.full(len(res.time), p),
                  "q_world": q_world}
        for key, val in block.items():
            cols.setdefault(key, []).append(val)
        for n in names:
            frames[n].append(world[n])
        offset += res.duration
        count += len(res.time)
        ends.append(count - 1)
    cat = {k: np.concatenate(v) for k, v in cols.items()}
    world_all = {k: np.concatenate(v) for k, v in frames.items()}
    verification = _verification(spec, plan, world_all, ends)
    steps = PlanStats.sequential(plan.reports, plan.refinements)
    stats = steps if plan.graph_report is None else replace(
        PlanStats.graph(plan.graph_report), seeding=SeedStats(plan.reports, plan.refinements))
    converged = all(r.success for r in stats.reports)
    verified = converged and bool(verification["verified"])
    efforts = [r.effort for r in plan.phases]
    totals = stats.to_dict()
    totals.update({
        "wall_time": wall_time, "success": verified,
        "status": "Verified" if verified else "Unverified" if converged else "Failed",
        "phase_efforts": efforts, "total_effort": float(sum(efforts)),
        "phase_durations": [r.duration for r in plan.phases], "duration": float(offset),
        "iterations": stats.iterations, "solve_time": stats.solve_time,
        "seed_solve_time": stats.seed_solve_time, "total_solve_time": stats.total_solve_time,
        "phase_kinds": list(plan.kinds), "flight_solve": how,
        "flight_phases": [p for p, k in enumerate(plan.kinds) if k == "flight"],
    })
    return Trajectory(
        time=cat["time"], q=cat["q"], v=cat["v"], a=cat["a"], tau=cat["tau"],
        tau_mid=cat["tau_mid"], phase=cat["phase"].astype(np.int64),
        scheme=plan.phases[0].scheme, bars=bars,
        phase_bars=np.array([[i, i + 1] for i in plan.grip_bars], dtype=np.int64),
        grip_hand=tuple(r.spec.robot.grip_frame for r in plan.phases),
        q_world=cat["q_world"], frames=world_all,
        torque_limits=np.asarray(source.torque_limits), urdf=source.urdf,
        plane_normal=source.plane.normal, scenario=spec.to_dict(), stats=totals,
        verification=verification, stages=cat["stages"], roles=role_frames(source),
        robot_options=dict(source.load_options), flight_root=cat["flight_root"])


def release_tension(traj: Trajectory) -> float:
    """Smallest arm tension [N] over the re-integrated swings that end in a release.

    Each such swing (the phase before a flight) is re-integrated from its knots on
    numeric Pinocchio and the tension taken from the free-root RNEA
    (:func:`~monkeybar_pin.ocp.result.flight_verify.grip_forces`); ``nan`` without flight.
    """
    import pinocchio as pin


    kinds = phase_kinds(traj)
    source = traj.robot()
    least = float("nan")
    for p in range(traj.n_phases - 1):
        if kinds[p] == "flight" or kinds[p + 1] != "flight":
            continue
        robot = rooted_at(source, traj.grip_hand[p])
        s = traj.phase_slice(p)
        mid = traj.tau_mid[s][:-1] if np.isfinite(traj.tau_mid[s][:-1]).all() else None
        _, q, v, tau, _ = reintegrated_samples(robot, traj.scheme, traj.q[s], traj.v[s],
                                               traj.tau[s], np.diff(traj.time[s]), mid)
        data = robot.model.createData()
        a = np.array([pin.aba(robot.model, data, qk, vk, robot.actuation @ uk)
                      for qk, vk, uk in zip(q, v, tau, strict=True)])
        least = float(np.nanmin([least, grip_forces(robot, q, v, a).min()]))
    return least
