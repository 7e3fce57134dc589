"""The phase-graph planner: whole traverses, both modes, both catch edges."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from cases import traverse_cases

from monkeybar_pin.errors import InvalidParameter, UnreachableBar
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.planner import TraverseSpec, build_graph, plan_traverse
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.result.verify import DEFAULT_TOLERANCE
from monkeybar_pin.ocp.transcription.problem import Transcription
from monkeybar_pin.robot.model import nominal_robot

NOMINAL = nominal_robot()
ALL_CASES = traverse_cases(NOMINAL)
HS_NEEDS_REFINEMENT = ("spacing_1.8", "mass_1_to_2", "asymmetric")
BASE_ACCURATE = {  # Hermite-Simpson verifies < 1e-3 with 30 + 4 x 20 knots as given
    k: v for k, v in ALL_CASES.items() if k not in HS_NEEDS_REFINEMENT}


def _check(traj: Trajectory, layout: BarLayout, skipped: int = 0) -> None:
    """A success: verified within its recorded tolerance (the default), every bar caught."""
    ver = traj.verification
    assert traj.stats["success"] and traj.stats["status"] == "Verified"
    assert ver["verified"] and ver["tolerance"] == DEFAULT_TOLERANCE
    assert ver["max_hand_error"] < 1e-6
    assert ver["min_torque_margin"] > -1e-6
    assert ver["max_state_error"] <= ver["tolerance"]
    assert traj.n_phases == len(layout) - 1 - skipped
    for p, (_, target) in enumerate(traj.phase_bars):  # every catch on its bar
        free = "hand2" if traj.grip_hand[p] == "hand1" else "hand1"
        end = traj.phase_slice(p).stop - 1
        xz = np.array([traj.frames[free][end] @ [1, 0, 0], traj.frames[free][end] @ [0, 0, 1]])
        assert np.linalg.norm(xz - traj.bars[target]) < 1e-6


def _both_modes(robot, layout, **kwargs):
    return [plan_traverse(TraverseSpec(robot, layout, mode=m, **kwargs))
            for m in ("graph", "sequential")]


def _check_paper_knots(robot, layout, scheme: str) -> None:
    """Both modes at 30 + 4 x 20 knots, no refinement: checked, knots kept, same plan."""
    graph, seq = _both_modes(robot, layout, refinements=0,
                             transcription=Transcription(scheme=scheme))
    for traj in (graph, seq):
        _check(traj, layout)
        assert traj.scheme == scheme
        assert [traj.phase_slice(p).stop - traj.phase_slice(p).start
                for p in range(traj.n_phases)] == [30, 20, 20, 20, 20]
    np.testing.assert_allclose(graph.q, seq.q, atol=1e-5)
    assert graph.stats["total_effort"] == pytest.approx(seq.stats["total_effort"], rel=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(BASE_ACCURATE))
def test_traverse_at_paper_knots(case: str) -> None:
    """Rest catches, 30 + 4 x 20 knots, no refinement: both modes succeed, catch every
    bar, verify below 1e-3 and give the same plan."""
    _check_paper_knots(*BASE_ACCURATE[case], "hermite_simpson")


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(ALL_CASES))
def test_traverse_at_paper_knots_lobatto(case: str) -> None:
    """Every case at 30 + 4 x 20 knots with no refinement, the dynamics collocated at
    five Lobatto nodes per interval (same knots and torque variables as
    Hermite-Simpson): both modes succeed, catch every bar, verify below 1e-3, keep
    the torque limits and give the same plan."""
    _check_paper_knots(*ALL_CASES[case], "lobatto5")


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(ALL_CASES))
def test_traverse_with_refinement(case: str) -> None:
    """Default planning (phases refined until verified below 1e-3): every case,
    both modes, same effort."""
    robot, layout = ALL_CASES[case]
    graph, seq = _both_modes(robot, layout)
    for traj in (graph, seq):
        _check(traj, layout)
    assert graph.stats["total_effort"] == pytest.approx(seq.stats["total_effort"], rel=1e-3)


def test_asymmetric_phases_alternate_models() -> None:
    """For an asymmetric robot the phases alternate between the two rootings."""
    robot = ALL_CASES["asymmetric"][0]
    graph = build_graph(TraverseSpec(robot, BarLayout.equal(1.5, 4)))
    assert [r.grip_frame for r in graph.robots] == ["hand1", "hand2", "hand1"]
    assert graph.robots[0] is robot and graph.robots[2] is robot
    assert list(graph.robots[1].link_lengths.values()) == pytest.approx([0.8, 1.0])


@pytest.fixture(scope="module")
def nominal_rest() -> Trajectory:
    """The nominal 6-bar traverse at 1.5 m, graph mode, rest catches."""
    return plan_traverse(TraverseSpec(NOMINAL, BarLayout.equal(1.5, 6)))


def _coms(traj: Trajectory, k: int, p: int) -> np.ndarray:
    """World centre of mass of every body at knot k of phase p (source robot, free root)."""
    from monkeybar_pin.robot.dynamics import free_root_model

    model = free_root_model(NOMINAL)
    data = model.createData()
    pin.forwardKinematics(model, data, traj.q_world[k])
    return np.array([data.oMi[j].act(model.inertias[j].lever) for j in range(1, model.njoints)])


def test_world_positions_continuous_across_catches(nominal_rest: Trajectory) -> None:
    """Hands, shoulder and every body's centre of mass are continuous at each catch."""
    traj = nominal_rest
    assert traj.verification["max_catch_position_jump"] < 1e-9
    for p in range(traj.n_phases - 1):
        end = traj.phase_slice(p).stop - 1
        for name, pos in traj.frames.items():
            np.testing.assert_allclose(pos[end], pos[end + 1], atol=1e-9, err_msg=name)
        np.testing.assert_allclose(_coms(traj, end, p), _coms(traj, end + 1, p + 1), atol=1e-9)


def test_rest_catches_keep_energy_continuous(nominal_rest: Trajectory) -> None:
    """With rest catches the velocity is zero on both sides and the energy equal."""
    from monkeybar_pin.robot.dynamics import free_root_model

    model = free_root_model(NOMINAL)
    data = model.createData()
    traj = nominal_rest
    for p in range(traj.n_phases - 1):
        end = traj.phase_slice(p).stop - 1
        assert np.allclose(traj.v[end], 0) and np.allclose(traj.v[end + 1], 0)
        e = [pin.computePotentialEnergy(model, data, traj.q_world[k]) for k in (end, end + 1)]
        assert e[0] == pytest.approx(e[1], abs=1e-9)


@pytest.mark.slow
def test_impact_catches_save_effort(nominal_rest: Trajectory) -> None:
    """Impact catches in graph mode succeed and need less effort than rest catches;
    the catching hand is at rest after each impact (the new grip)."""
    impact = plan_traverse(TraverseSpec(NOMINAL, BarLayout.equal(1.5, 6), catch="impact"))
    _check(impact, BarLayout.equal(1.5, 6))
    ratio = impact.stats["total_effort"] / nominal_rest.stats["total_effort"]
    assert ratio < 1.0, ratio
    moving = [p for p in range(impact.n_phases - 1)
              if np.linalg.norm(impact.v[impact.phase_slice(p).stop - 1]) > 1e-3]
    assert moving, "no catch happened with velocity"


def test_save_load_round_trip_and_csv(nominal_rest: Trajectory, tmp_path) -> None:
    """Save/load reproduces every array exactly; the CSV has a header and one row per knot."""
    path = nominal_rest.save(tmp_path / "t.npz")
    back = Trajectory.load(path)
    for name in ("time", "q", "v", "a", "tau", "q_world"):
        np.testing.assert_array_equal(getattr(back, name), getattr(nominal_rest, name))
    assert back.stats == nominal_rest.stats and back.urdf == nominal_rest.urdf
    rows = (tmp_path / "t.csv")
    nominal_rest.to_csv(rows)
    lines = rows.read_text().strip().splitlines()
    assert lines[0].startswith("time") and len(lines) == len(nominal_rest.time) + 1


def test_unreachable_step_is_named() -> None:
    """A step beyond reach raises UnreachableBar naming the step before any solve."""
    layout = BarLayout.from_spacings([1.5, 1.5, 2.3])
    with pytest.raises(UnreachableBar, match="bar of step 2 is 2.3000 m") as err:
        build_graph(TraverseSpec(NOMINAL, layout))
    assert err.value.index == 2


def test_bad_traverse_options() -> None:
    """Unknown modes and too-short layouts are refused."""
    with pytest.raises(InvalidParameter, match="mode must be one of"):
        TraverseSpec(NOMINAL, BarLayout.equal(1.5, 3), mode="parallel")
    with pytest.raises(InvalidParameter, match="at least two finite"):
        BarLayout(((0.0, 0.0),))
    with pytest.raises(InvalidParameter, match="needs at least three bars"):
        TraverseSpec(NOMINAL, BarLayout.equal(1.5, 2), start="two_bars")


def test_start_hanging_from_two_bars() -> None:
    """Starting on two bars skips the swing-up and catches the remaining bars."""
    layout = BarLayout.equal(1.5, 4)
    traj = plan_traverse(TraverseSpec(NOMINAL, layout, start="two_bars"))
    _check(traj, layout, skipped=1)
    assert traj.n_phases == 2 and traj.phase_bars[0].tolist() == [1, 2]


def test_lobatto_trajectory_samples_its_interior_nodes() -> None:
    """A Lobatto plan stores its interior node states and Trajectory.sample passes
    through them (the quintic, not the knots' cubic Hermite)."""
    from monkeybar_pin.ocp.transcription.schemes import cubic_hermite, get_scheme

    traj = plan_traverse(TraverseSpec(NOMINAL, BarLayout.equal(1.5, 3),
                                      transcription=Transcription(scheme="lobatto5")))
    nodes = get_scheme("lobatto5").interior
    worst_cubic = 0.0
    for p in range(traj.n_phases):
        s = traj.phase_slice(p)
        for k in range(s.start, s.stop - 1):
            h = traj.time[k + 1] - traj.time[k]
            for i, c in enumerate(nodes):
                q, v, _, _ = traj.sample(traj.time[k] + c * h)
                np.testing.assert_allclose(np.r_[q, v], traj.stages[k, i, :4], atol=1e-9)
                cubic = cubic_hermite(c, h, traj.q[k], traj.q[k + 1], traj.v[k], traj.v[k + 1])
                worst_cubic = max(worst_cubic, float(np.abs(cubic - q).max()))
    assert worst_cubic > 1e-6  # the knots alone would not give these states
