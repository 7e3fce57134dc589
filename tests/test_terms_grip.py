"""The catch box on position: a hook that catches while moving, off the bar's centre."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from conftest import hanging_from_two_bars

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.io.scenario_terms import terms_from_list
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.phase import build_phase, solve_phase
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.planning.scales import resolved
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.result.verify import hand_tolerance, judge, verify_path, verify_trajectory
from monkeybar_pin.ocp.transcription import builtin_terms as bt
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.ocp.transcription.problem import Transcription
from monkeybar_pin.ocp.transcription.terms import Node, Term

LOW, HIGH = (-0.06, 0.03), (-0.04, 0.05)
"""A box 4-6 cm short of the target bar and 3-5 cm above it [m]."""


def _hand(robot, q, v=None) -> tuple[np.ndarray, np.ndarray]:
    data = robot.model.createData()
    fid = robot.frame_id(robot.free_hand_frame)
    pin.forwardKinematics(robot.model, data, q, np.zeros(robot.nv) if v is None else v)
    pin.updateFramePlacements(robot.model, data)
    pos = robot.plane.to_plane(data.oMf[fid].translation)
    vel = pin.getFrameVelocity(robot.model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
    return pos, np.array([vel @ robot.plane.horizontal, vel @ robot.plane.vertical])


def _swing(robot, terms=(), **kw) -> PhaseSpec:
    return PhaseSpec(robot, (1.5, 0.0), 20, hanging_from_two_bars(robot, 1.5), terms=terms,
                     origin=(1.5, 0.0), bars=((-1.5, 0.0), (3.0, 0.0)), **kw)


def test_a_moving_hook_catches_within_the_box_off_the_bar(robot) -> None:
    """Position and velocity boxes replace hand = bar: the hand ends inside both, off the
    bar's centre, also on the re-integrated motion; the phase's own catch is free."""
    tr = resolved(Transcription(), robot)
    box = bt.catch_box((-0.5, -0.5), (0.5, 0.5), position_lower=LOW, position_upper=HIGH)
    assert box.kind == "grip" and box.lower == (*LOW, -0.5, -0.5)
    spec = _swing(robot, (box,), end_at_rest=False)
    nlp, _ = build_phase(spec, tr)
    i = [c.name for c in nlp.constraints].index("phase0/catch")
    assert np.all(np.isinf(nlp._lbg[i])) and np.all(np.isinf(nlp._ubg[i]))
    free = solve_phase(_swing(robot, end_at_rest=False), tr)
    res = solve_phase(spec, tr, warm=free)
    assert res.report.success
    pos, vel = _hand(robot, res.q[-1], res.v[-1])
    rel = pos - np.array(spec.target)
    assert np.all(rel >= np.array(LOW) - 1e-6) and np.all(rel <= np.array(HIGH) + 1e-6)
    assert np.linalg.norm(rel) > 0.04  # not on the bar
    assert np.all(np.abs(vel) <= 0.5 + 1e-6)
    assert res.verification is not None and res.verification.hand_error == 0.0
    [rep] = verify_path(spec, res.scheme, res.q, res.v, res.tau, res.h, res.tau_mid)
    assert rep.term == "catch_box" and rep.samples == 1 and rep.holds


def test_without_the_position_box_the_hand_ends_on_the_bar(robot) -> None:
    """A velocity box alone stays a catch term: the hand still ends on the bar."""
    box = bt.catch_box((-0.5, -0.5), (0.5, 0.5))
    assert box.kind == "catch"
    tr = resolved(Transcription(), robot)
    free = solve_phase(_swing(robot, end_at_rest=False), tr)
    res = solve_phase(_swing(robot, (box,), end_at_rest=False), tr, warm=free)
    pos, _ = _hand(robot, res.q[-1])
    assert np.linalg.norm(pos - np.array([1.5, 0.0])) < 1e-6


def test_a_position_box_before_another_phase_is_refused_in_graph_mode(robot) -> None:
    box = bt.catch_box(position_lower=LOW, position_upper=HIGH, name="hook")
    with pytest.raises(InvalidParameter, match="term 'hook' .*applies to phase 0, which phase 1"
                       ".*in graph mode"):
        TraverseSpec(robot, BarLayout.equal(1.5, 4), start="two_bars", terms=(box,))
    TraverseSpec(robot, BarLayout.equal(1.5, 4), start="two_bars", terms=(box,),
                 mode="sequential")
    last = bt.catch_box(position_lower=LOW, position_upper=HIGH, phases=(1,))
    TraverseSpec(robot, BarLayout.equal(1.5, 4), start="two_bars", terms=(last,))
    with pytest.raises(InvalidParameter, match="needs a velocity or a position box"):
        bt.catch_box()


def test_a_traverse_ending_in_a_box_is_verified_and_verify_agrees(robot, tmp_path) -> None:
    """Graph mode, rest catch, one swing ending 4-6 cm short of its bar: planned,
    verified, and the saved plan is verified again by ``verify`` (hand off the bar)."""
    box = bt.catch_box(position_lower=LOW, position_upper=HIGH)
    traj = plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 3), start="two_bars",
                                      swing_knots=20, terms=(box,)))
    assert traj.stats["success"] and traj.verification["path_verified"]
    pos, _ = _hand(robot, traj.q[-1])
    assert np.all(pos - np.array([1.5, 0.0]) >= np.array(LOW) - 1e-6)
    assert np.linalg.norm(pos - np.array([1.5, 0.0])) > hand_tolerance(robot.reach)
    traj.save(tmp_path / "t.npz")
    back = Trajectory.load(tmp_path / "t.npz")
    reports = verify_trajectory(back)
    assert judge(reports, 1e-3, robot.reach).verified


def test_scenario_catch_box_with_a_position_box(robot) -> None:
    [t] = terms_from_list([{"type": "catch_box", "position_lower": list(LOW),
                            "position_upper": list(HIGH), "phases": [2]}], robot)
    assert t.kind == "grip" and t.upper == HIGH and t.phases == (2,)


@dataclass(frozen=True)
class _HandPoint:
    """The free hand as a point function (for the point API)."""

    def __call__(self, node: Node) -> ca.SX:
        return node.position(node.robot.free_hand_frame)


def test_point_functions_give_the_frames_velocity(robot) -> None:
    """A point function's velocity (d point / dq v) equals the frame's own velocity."""
    from monkeybar_pin.ocp.transcription.terms import node_function

    f_frame, _ = node_function(Term("a", "catch", bt.FrameVelocity("")), robot, 0)
    f_point, _ = node_function(Term("b", "catch", bt.FrameVelocity(_HandPoint())), robot, 0)
    rng = np.random.default_rng(0)
    args = [rng.normal(size=2), rng.normal(size=2), np.zeros(1), 0.05,
            np.zeros(f_frame.size1_in(4)), np.zeros(2), np.zeros((0, 2)), np.zeros(2)]
    from monkeybar_pin.robot.parametric import link_parameters

    args[4] = link_parameters(robot)
    assert np.allclose(np.asarray(f_frame(*args)), np.asarray(f_point(*args)), atol=1e-12)
    _, vel = _hand(robot, args[0], args[1])
    assert np.allclose(np.asarray(f_point(*args)).ravel(), vel, atol=1e-9)


def test_the_next_phase_grips_where_the_hand_caught(robot, tmp_path) -> None:
    """Sequential mode: phase 0 catches 4-6 cm short of bar 2, phase 1 swings from that
    point (its target, start and world frames consistent), the plan is verified and the
    saved plan verifies alike."""
    box = bt.catch_box(position_lower=LOW, position_upper=HIGH, phases=(0,))
    layout = BarLayout.equal(1.5, 4)
    traj = plan_traverse(TraverseSpec(robot, layout, start="two_bars", mode="sequential",
                                      swing_knots=20, terms=(box,)))
    assert traj.stats["success"] and traj.verification["verified"]
    end0 = int(np.flatnonzero(traj.phase == 0)[-1])
    caught, _ = _hand(robot, traj.q[end0])
    delta = caught - (layout.array[2] - layout.array[1])
    assert np.all(delta >= np.array(LOW) - 1e-6) and np.all(delta <= np.array(HIGH) + 1e-6)
    # phase 1 grips at bar 2 + delta, and its hand ends on bar 3
    grip1 = robot.plane.to_plane(traj.frames[traj.grip_hand[1]][end0 + 1])
    assert np.allclose(grip1, layout.array[2] + delta, atol=1e-9)
    assert traj.verification["max_catch_position_jump"] < 1e-9
    assert traj.verification["max_hand_error"] <= hand_tolerance(robot.reach)
    traj.save(tmp_path / "t.npz")
    reports = verify_trajectory(Trajectory.load(tmp_path / "t.npz"))
    assert judge(reports, 1e-3, robot.reach).verified
    assert reports[1].hand_error <= hand_tolerance(robot.reach)


def test_a_path_term_violated_between_the_nodes_is_refined(robot) -> None:
    """A power cap held at the nodes but exceeded between them (state error within the
    tolerance): the phase needs refinement, the violated and active intervals are split,
    and the refined phase holds the cap on the re-integrated motion."""
    from monkeybar_pin.ocp.planning.phase import refine, remesh
    from monkeybar_pin.ocp.planning.sequential import needs_refinement
    from monkeybar_pin.ocp.transcription.dircol import nominal_steps

    tr = resolved(Transcription(), robot)
    free = solve_phase(_swing(robot), tr)
    cap = 0.7 * float(np.max(np.abs(free.tau * (free.v @ robot.actuation))))
    spec = _swing(robot, (bt.power_cap(cap),))
    res = solve_phase(spec, tr, warm=free)
    ver = res.verification
    assert ver is not None and ver.max_state_error <= 1e-3 and ver.path_violated
    ratios = np.array(ver.path_ratios)
    assert len(ratios) == spec.knots - 1 and ratios.max() > 1
    [rep] = verify_path(spec, res.scheme, res.q, res.v, res.tau, res.h, res.tau_mid)
    assert not rep.holds and rep.worst_violation / rep.tolerance == pytest.approx(ratios.max())
    assert needs_refinement(TraverseSpec(robot, BarLayout.equal(1.5, 3)), res)
    times, _ = remesh(res, 1e-3, nominal_steps(spec, tr))
    inside = [int(np.sum((times > res.time[k]) & (times < res.time[k + 1])))
              for k in range(spec.knots - 1)]
    assert all(inside[k] >= 1 for k in np.flatnonzero(ratios >= -1.0))
    fine = refine(res, tr, tolerance=1e-3)
    assert fine.verification is not None and not fine.verification.path_violated
    assert all(r.holds for r in verify_path(fine.spec, fine.scheme, fine.q, fine.v, fine.tau,
                                            fine.h, fine.tau_mid))


def test_a_start_term_holds_at_the_first_knot(robot) -> None:
    """A ``"start"`` term bounds the first knot only (here its torque), also as checked."""
    tr = resolved(Transcription(), robot)
    first = Term("first_torque", "start", _Torque(), lower=0.5, upper=0.5)
    spec = _swing(robot, (first,))
    res = solve_phase(spec, tr, warm=solve_phase(_swing(robot), tr))
    assert res.tau[0, 0] == pytest.approx(0.5, abs=1e-6) and abs(res.tau[1, 0] - 0.5) > 1e-3
    [rep] = verify_path(spec, res.scheme, res.q, res.v, res.tau, res.h, res.tau_mid)
    assert rep.term == "first_torque" and rep.samples == 1 and rep.time == 0.0 and rep.holds


@dataclass(frozen=True)
class _Torque:
    def __call__(self, node: Node) -> ca.SX:
        return node.tau
