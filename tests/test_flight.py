"""Flight phases (ricochetal brachiation): release, flight, catch, and the plans they make."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from monkeybar_pin.errors import InvalidParameter, UnreachableBar
from monkeybar_pin.ocp.planning.flight_assemble import phase_kinds, release_tension
from monkeybar_pin.ocp.planning.flight_plan import flight_gaps
from monkeybar_pin.ocp.planning.graph import TraverseSpec, build_graph
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.result.flight_verify import grip_forces, reintegrate_flight
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.result.verify import verify_trajectory
from monkeybar_pin.ocp.transcription.flight import FlightSpec, flight_knots
from monkeybar_pin.ocp.transcription.flight_edges import FlightCatch, ReleaseEdge
from monkeybar_pin.robot.dynamics import free_root_model
from monkeybar_pin.robot.model import load_robot, nominal_robot, robots_dir
from monkeybar_pin.robot.rerooting import RootSwap, reroot, rooted_at

G = float(np.linalg.norm(nominal_robot().model.gravity.linear))  # [m/s^2], 9.81


def _momentum(model: pin.Model, q: np.ndarray, v: np.ndarray,
              about: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Linear momentum [kg m/s] and angular momentum about the point ``about`` [kg m^2/s]."""
    data = model.createData()
    h = pin.computeCentroidalMomentum(model, data, q, v)
    com = data.com[0]
    return np.array(h.linear), np.array(h.angular) + np.cross(com - about, h.linear)


@pytest.fixture(scope="module")
def robot():
    return nominal_robot()


def test_release_keeps_positions_velocities_and_momentum(robot) -> None:
    """The flight starts where the swing ends: same hands, same hand speeds, same momentum."""
    rng = np.random.default_rng(3)
    free = free_root_model(robot)
    edge = ReleaseEdge(robot)
    for _ in range(5):
        q, v = rng.uniform(-2, 2, robot.nq), rng.uniform(-3, 3, robot.nv)
        qf, vf = edge.apply(q, v)
        assert np.array_equal(qf[2:], q) and np.array_equal(vf[2:], v)
        fixed_data, free_data = robot.model.createData(), free.createData()
        for model, data, x, xd in ((robot.model, fixed_data, q, v), (free, free_data, qf, vf)):
            pin.forwardKinematics(model, data, x, xd)
            pin.updateFramePlacements(model, data)
        for hand in (robot.grip_frame, robot.free_hand_frame):
            speeds = [pin.getFrameVelocity(m, d, m.getFrameId(hand),
                                           pin.LOCAL_WORLD_ALIGNED).linear
                      for m, d in ((robot.model, fixed_data), (free, free_data))]
            assert np.allclose(*speeds, atol=1e-12)
        lin0, ang0 = _momentum(robot.model, q, v, np.zeros(3))
        lin1, ang1 = _momentum(free, qf, vf, np.zeros(3))
        assert np.allclose(lin0, lin1, atol=1e-12) and np.allclose(ang0, ang1, atol=1e-12)


def test_grip_tension_is_the_bars_force_along_the_arm(robot) -> None:
    """Hanging still the bar carries the whole weight; the symbolic and RNEA tensions agree."""
    weight = sum(robot.masses.values()) * G
    edge = ReleaseEdge(robot)
    zero = np.zeros(robot.nq)
    assert edge.tension(zero, zero, zero) == pytest.approx(weight, rel=1e-3)
    assert grip_forces(robot, zero, zero, zero)[0] == pytest.approx(weight, rel=1e-3)
    rng = np.random.default_rng(4)
    for r in (robot, reroot(robot)):
        edge = ReleaseEdge(r)
        q, v, a = (rng.uniform(-2, 2, r.nq) for _ in range(3))
        assert edge.tension(q, v, a) == pytest.approx(grip_forces(r, q, v, a)[0], abs=1e-9)
        # The free-root model with the hand held reproduces the fixed model's torques.
        free = free_root_model(r)
        fixed = pin.rnea(r.model, r.model.createData(), q, v, a)
        floating = pin.rnea(free, free.createData(), *(np.r_[0.0, 0.0, x] for x in (q, v, a)))
        assert np.allclose(floating[2:], fixed, atol=1e-9)
    # Flung upwards fast enough, the hand would push: the tension changes sign.
    q = np.array([np.pi, 0.0])
    assert edge.tension(q, np.zeros(2), np.zeros(2)) < 0.0


def test_catch_from_flight_stops_the_hand_and_keeps_momentum_about_the_bar(robot) -> None:
    """The inelastic impact at the bar: the hand stops, angular momentum about it is kept."""
    b = reroot(robot)
    catch = FlightCatch(robot, b, RootSwap.between(robot, b))
    free = free_root_model(robot)
    rng = np.random.default_rng(5)
    for _ in range(5):
        qf = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-2, 2, robot.nq)]
        vf = rng.uniform(-3, 3, robot.nv + 2)
        v_plus = catch.post_velocity(qf, vf)
        data = free.createData()
        pin.forwardKinematics(free, data, qf, v_plus)
        pin.updateFramePlacements(free, data)
        hand = free.getFrameId(robot.free_hand_frame)
        assert np.allclose(pin.getFrameVelocity(free, data, hand, pin.LOCAL_WORLD_ALIGNED).linear,
                           0.0, atol=1e-10)
        bar = data.oMf[hand].translation.copy()
        lin0, ang0 = _momentum(free, qf, vf, bar)
        lin1, ang1 = _momentum(free, qf, v_plus, bar)
        assert np.allclose(ang0, ang1, atol=1e-10)
        plane = robot.plane
        impulse = catch.impulse(qf, vf)
        assert np.allclose(plane.horizontal @ (lin1 - lin0), impulse[0], atol=1e-10)
        assert np.allclose(plane.vertical @ (lin1 - lin0), impulse[1], atol=1e-10)


def test_gaps_beyond_reach_are_found_only_with_allow_flight(robot) -> None:
    reach = robot.reach
    layout = BarLayout.from_spacings([0.75 * reach, 1.25 * reach, 0.75 * reach])
    assert flight_gaps(TraverseSpec(robot, layout, allow_flight=True)) == (1,)
    assert flight_gaps(TraverseSpec(robot, layout)) == ()
    with pytest.raises(UnreachableBar):
        build_graph(TraverseSpec(robot, layout))
    within = BarLayout.from_spacings([0.75 * reach] * 3)
    assert flight_gaps(TraverseSpec(robot, within, allow_flight=True)) == ()
    with pytest.raises(InvalidParameter, match="flight_knots"):
        TraverseSpec(robot, layout, allow_flight=True, flight_knots=2)
    with pytest.raises(InvalidParameter):
        FlightSpec(robot, (2.5, 0.0), knots=2)
    assert flight_knots(robot, 0.05) == 14  # sqrt(2 * 2 m / g) = 0.64 s at 50 ms


def test_allow_flight_without_a_gap_plans_exactly_as_before(robot) -> None:
    """Every gap within reach: the option changes nothing (the same arrays, bit for bit)."""
    layout = BarLayout.from_spacings([1.5, 1.5])
    plain = plan_traverse(TraverseSpec(robot, layout, start="two_bars",
                                       mode="sequential"))
    flying = plan_traverse(TraverseSpec(robot, layout, start="two_bars",
                                        mode="sequential", allow_flight=True))
    for name in ("time", "q", "v", "tau", "q_world"):
        assert np.array_equal(getattr(plain, name), getattr(flying, name))
    assert flying.flight_root.size == 0 and phase_kinds(flying) == ("swing",)


@pytest.fixture(scope="module")
def leap(robot, tmp_path_factory):
    """Hanging from bar 1 (the free hand on bar 0), a gap of 1.25 reaches to bar 2, then bar 3."""
    reach = robot.reach
    layout = BarLayout.from_spacings([0.7 * reach, 1.25 * reach, 0.7 * reach])
    spec = TraverseSpec(robot, layout, start="two_bars", allow_flight=True)
    traj = plan_traverse(spec)
    return spec, traj, Trajectory.load(traj.save(tmp_path_factory.mktemp("leap") / "leap.npz"))


@pytest.mark.slow
def test_gap_of_125_reaches_is_crossed_in_flight_and_verified(robot, leap) -> None:
    spec, traj, back = leap
    assert traj.stats["success"] and traj.verification["verified"]
    assert phase_kinds(traj) == ("swing", "flight", "swing")
    assert traj.verification["phase_kinds"] == ["release", "flight", "swing"]
    assert traj.verification["max_state_error"] < 1e-3
    assert len(traj.verification["phases"]) == 3  # the flight is verified like the swings
    # Saved and read back, the file re-integrates to the same errors (plan and verify agree).
    again = verify_trajectory(back)
    for rep, rec in zip(again, traj.verification["phases"], strict=True):
        assert rep.max_state_error == pytest.approx(rec["max_state_error"], abs=1e-9)
        assert rep.hand_error <= traj.verification["hand_tolerance"]
    assert np.array_equal(back.flight_root, traj.flight_root, equal_nan=True)
    assert release_tension(back) >= 0.0  # the hand pulls on the bar up to the release
    assert traj.verification["grip_pulls"] and traj.verification["min_grip_tension"] >= 0.0


@pytest.mark.slow
def test_flight_is_ballistic_and_the_hands_are_continuous(robot, leap) -> None:
    spec, traj, _ = leap
    release, flight, after = (traj.phase_slice(p) for p in range(3))
    root = traj.flight_root[flight]
    # Release: the flight starts from the swing's last state, the released hand at rest on bar 1.
    assert np.allclose(root[0, :4], 0.0, atol=1e-9)
    assert np.allclose(traj.q[flight][0], traj.q[release][-1], atol=1e-9)
    assert np.allclose(traj.v[flight][0], traj.v[release][-1], atol=1e-9)
    for name in traj.frames:
        assert np.allclose(traj.frames[name][release.stop - 1], traj.frames[name][flight.start],
                           atol=1e-9)
    # Flight: re-integrated on numeric Pinocchio, the centre of mass falls at g, nothing more.
    qf = np.hstack([root[:, :2], traj.q[flight]])
    vf = np.hstack([root[:, 2:4], traj.v[flight]])
    mid = traj.tau_mid[flight][:-1]
    _, pieces = reintegrate_flight(robot, traj.scheme, qf, vf, traj.tau[flight],
                                   np.diff(traj.time[flight]), mid, samples=6)
    free = free_root_model(robot)
    data = free.createData()
    for piece in pieces:  # each interval integrated from its knot
        t = piece[:, 0]
        com = np.array([pin.centerOfMass(free, data, x[1:robot.nq + 3]) for x in piece])
        x = com @ robot.plane.horizontal
        z = com @ robot.plane.vertical + 0.5 * G * t**2
        for coord in (x, z):
            assert np.max(np.abs(coord - np.polyval(np.polyfit(t, coord, 1), t))) < 1e-8
    # The planned knots themselves fall freely to the collocation's accuracy.
    com = np.array([pin.centerOfMass(free, data, x) for x in qf])
    t = traj.time[flight] - traj.time[flight][0]
    x = com @ robot.plane.horizontal
    for coord in (x, com @ robot.plane.vertical + 0.5 * G * t**2):
        assert np.max(np.abs(coord - np.polyval(np.polyfit(t, coord, 1), t))) < 1e-3
    assert np.ptp(x) > 0.1 * robot.reach  # it does travel
    # Catch: the free hand is on bar 2, and the next swing starts from the impact map.
    assert traj.verification["phases"][1]["hand_error"] < traj.verification["hand_tolerance"]
    b = reroot(robot)
    catch = FlightCatch(robot, b, RootSwap.between(robot, b))
    q_next, v_next = catch.apply(qf[-1], vf[-1])
    assert rooted_at(robot, traj.grip_hand[2]).grip_frame == robot.free_hand_frame
    turns = (q_next - traj.q[after][0]) / (2 * np.pi)
    assert np.allclose(turns, np.round(turns), atol=1e-9)
    assert np.allclose(v_next, traj.v[after][0], atol=1e-9)


@pytest.mark.slow
def test_small_robot_crosses_its_gap_in_flight() -> None:
    """Another scale: the zoo's small robot (0.6 m reach, 3 N m) leaps 1.25 reaches."""
    robot = load_robot(robots_dir() / "zoo" / "small.urdf")
    reach = robot.reach
    layout = BarLayout.from_spacings([0.7 * reach, 1.25 * reach])
    traj = plan_traverse(TraverseSpec(robot, layout, start="two_bars", allow_flight=True))
    assert traj.stats["success"] and phase_kinds(traj) == ("swing", "flight")
    assert traj.verification["max_state_error"] < 1e-3
    assert traj.verification["min_grip_tension"] >= 0.0


def test_allow_flight_from_a_scenario_and_the_command_line() -> None:
    from monkeybar_pin import cli
    from monkeybar_pin.cli.plan import scenario_dict
    from monkeybar_pin.io.scenario import scenario_from_dict

    spec = scenario_from_dict({"plan": {"allow_flight": True, "flight_knots": 9}})
    assert spec.allow_flight and spec.flight_knots == 9
    assert not scenario_from_dict({}).allow_flight
    args = cli.build_parser().parse_args(["plan", "--allow-flight"])
    d, base = scenario_dict(args)
    assert scenario_from_dict(d, base).allow_flight
    from pathlib import Path

    from monkeybar_pin.io.scenario import load_scenario

    shipped = load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / "flight_gap.toml")
    assert shipped.allow_flight and flight_gaps(shipped) == (2,)


@pytest.mark.slow
def test_hybrid_simulator_releases_flies_and_catches(leap) -> None:
    """TVLQR on the exact plant: the release at its time, the flight caught, the last bar."""
    from monkeybar_pin.tracking.simulate import simulate
    from monkeybar_pin.tracking.tvlqr import TVLQRController

    traj = leap[1]
    res = simulate(traj, TVLQRController.from_trajectory(traj))
    release, flight, last = res.phases
    assert release.caught and release.reason == "released"
    assert release.end_time == pytest.approx(release.scheduled_time)
    assert flight.x.shape[1] == 2 * (traj.q.shape[1] + 2)  # the floating chain's states
    assert flight.caught and flight.hand_error < 2e-3
    assert last.caught and last.hand_error < 2e-3


@pytest.mark.slow
def test_strobe_plot_marks_the_flight(leap) -> None:
    """Knots of the flight are drawn dashed; the others solid (one line per drawn knot)."""
    import matplotlib

    matplotlib.use("Agg")
    from monkeybar_pin.viz.plots import plot_strobe

    traj = leap[1]
    fig = plot_strobe(traj, every=1)
    ax = fig.axes[0]
    flight = traj.phase_slice(1)
    assert len(ax.lines) == len(traj.time)
    styles = [ln.get_linestyle() for ln in ax.lines]
    assert all(styles[k] == "--" for k in range(flight.start, flight.stop))
    assert all(s == "-" for k, s in enumerate(styles) if not flight.start <= k < flight.stop)
    assert "in flight (both hands free)" in [t.get_text() for t in ax.get_legend().get_texts()]
