"""User terms: the API, the NLP they add, their errors, the scenario tables, the verifier."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from conftest import hanging_from_two_bars
from urdf_builders import serial_chain

from monkeybar_pin.errors import InvalidParameter, ScenarioError
from monkeybar_pin.io.scenario import scenario_from_dict
from monkeybar_pin.ocp.planning.graph import TraverseSpec, build_graph, build_traverse
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.phase import build_phase, solve_phase
from monkeybar_pin.ocp.planning.scales import resolved
from monkeybar_pin.ocp.result.verify import verify_path
from monkeybar_pin.ocp.transcription import builtin_terms as bt
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec, phase_structure
from monkeybar_pin.ocp.transcription.problem import Transcription
from monkeybar_pin.ocp.transcription.terms import Term, chain_frames
from monkeybar_pin.robot.model import load_robot


def _swing(robot, knots=12, terms=(), **kw) -> PhaseSpec:
    return PhaseSpec(robot, (1.5, 0.0), knots, hanging_from_two_bars(robot, 1.5), terms=terms,
                     origin=(1.5, 0.0), bars=((-1.5, 0.0), (3.0, 0.0)), **kw)


def _objective_at_guess(nlp) -> float:
    prob = nlp.problem()
    b = nlp.bounds()
    return float(ca.Function("f", [prob["x"], prob["p"]], [prob["f"]])(b["x0"], b["p"]))


def test_a_phase_without_terms_keeps_its_structure(robot) -> None:
    """No term: the structure key and the NLP's blocks are exactly those of before."""
    tr = resolved(Transcription(), robot)
    spec = _swing(robot)
    key = phase_structure(spec, tr)
    assert len(key) == 9 and key[3] == 12
    nlp, _ = build_phase(spec, tr)
    names = [b.name for b in nlp.variables + nlp.constraints + nlp.parameters]
    assert not any("term" in n or n.endswith(("/origin", "/bars")) for n in names)


def test_terms_are_part_of_the_structure(robot) -> None:
    tr = resolved(Transcription(), robot)
    plain = phase_structure(_swing(robot), tr)
    a = phase_structure(_swing(robot, terms=(Term("t", "path", lambda n: n.q[0]),)), tr)
    b = phase_structure(_swing(robot, terms=(Term("t", "path", lambda n: n.q[1]),)), tr)
    assert len({plain, a, b}) == 3  # two different functions never share an NLP
    same = [phase_structure(_swing(robot, terms=(bt.power_cap(p),)), tr) for p in (10.0, 20.0)]
    assert same[0] == same[1]  # built-in terms of equal functions do (bounds are numbers)
    assert phase_structure(_swing(robot, terms=(bt.step_range(0.01, 0.2),)), tr) == plain


@pytest.mark.parametrize("scheme", ["hermite_simpson", "lobatto5", "trapezoidal"])
def test_running_term_is_the_scheme_quadrature(robot, scheme: str) -> None:
    """A running term of 1 adds ``weight * duration``; a terminal one its value once."""
    tr = resolved(Transcription(scheme=scheme), robot)
    base = _objective_at_guess(build_phase(_swing(robot), tr)[0])
    one = Term("one", "running", lambda n: ca.SX(1.0) + 0 * n.h, weight=3.0)
    nlp, block = build_phase(_swing(robot, terms=(one,)), tr)
    h = nlp.bounds()["x0"][nlp.block(f"{block.prefix}/h").start:nlp.block(
        f"{block.prefix}/h").stop]
    assert _objective_at_guess(nlp) == pytest.approx(base + 3.0 * h.sum(), rel=1e-12)
    end = Term("end", "terminal", lambda n: n.q[0] ** 2, weight=2.0)
    nlp2, _ = build_phase(_swing(robot, terms=(end,)), tr)
    q_end = nlp2.bounds()["x0"][nlp2.block("phase0/x").start:][11 * 4]
    assert _objective_at_guess(nlp2) == pytest.approx(base + 2.0 * q_end**2, rel=1e-12)


@pytest.mark.parametrize("scheme, inner", [("hermite_simpson", 1), ("lobatto5", 3),
                                           ("trapezoidal", 0)])
def test_path_constraint_at_knots_and_collocation_nodes(robot, scheme: str, inner: int) -> None:
    tr = resolved(Transcription(scheme=scheme), robot)
    nlp, _ = build_phase(_swing(robot, terms=(bt.power_cap(10.0, between=0),)), tr)
    block = next(b for b in nlp.constraints if b.name == "phase0/term/power")
    assert block.shape == (12 + 11 * inner, robot.nu)
    nlp4, _ = build_phase(_swing(robot, terms=(bt.power_cap(10.0, between=4),)), tr)
    assert next(b for b in nlp4.constraints if b.name == "phase0/term/power").shape == (
        12 + 11 * (inner + 4), robot.nu)
    i = nlp.constraints.index(block)
    assert np.all(nlp._ubg[i] == 10.0) and np.all(nlp._lbg[i] == -10.0)


def test_peak_term_adds_an_epigraph_variable(robot) -> None:
    tr = resolved(Transcription(), robot)
    nlp, _ = build_phase(_swing(robot, terms=(bt.peak_torque(0.5),)), tr)
    assert nlp.block("phase0/term/peak_torque").shape == (1, 1)
    block = next(b for b in nlp.constraints if b.name == "phase0/term/peak_torque")
    assert block.shape == (12 + 11, 2 * robot.nu)


def test_step_range_replaces_the_step_bounds(robot) -> None:
    tr = resolved(Transcription(), robot)
    nlp, _ = build_phase(_swing(robot, terms=(bt.step_range(0.005, 0.5),)), tr)
    b = nlp.bounds()
    h = nlp.block("phase0/h")
    assert np.all(b["lbx"][h.start:h.stop] == 0.005) and np.all(b["ubx"][h.start:h.stop] == 0.5)
    shared = resolved(Transcription(time_mode="shared"), robot)
    nlp, _ = build_phase(_swing(robot, terms=(bt.step_range(0.005, 0.5),)), shared)
    T = nlp.block("phase0/T")
    assert nlp.bounds()["lbx"][T.start] == pytest.approx(0.005 * 11)
    assert nlp.bounds()["ubx"][T.start] == pytest.approx(0.5 * 11)


@pytest.mark.parametrize("term, match", [
    (Term("square", "path", lambda n: ca.SX.ones(2, 2)), "'square' must return a scalar or a "
                                                          "column, got a 2 x 2"),
    (Term("ghost", "path", lambda n: n.position("tail_tip")), "'ghost'.*tail_tip"),
    (Term("vec", "running", lambda n: n.q), "'vec': a running cost must be a scalar"),
    (Term("boom", "path", lambda n: 1 / 0), "'boom' fails: ZeroDivisionError"),
    (Term("nan", "path", lambda n: ca.log(n.q[1] - 10.0), lower=0.0),
     "'nan' is not a number at the first guess of phase 0"),
    (Term("logtau", "running", lambda n: ca.log(n.tau[0])), "'logtau' is not a number"),
    (bt.floor(0.5, name="high_floor"), "'high_floor' is infeasible at the bounds"),
    (Term("bounds", "path", lambda n: n.q, lower=(0.0, 0.0, 0.0)), "'bounds' has 2 outputs"),
])
def test_malformed_terms_raise_one_line_naming_the_term(robot, term: Term, match: str) -> None:
    with pytest.raises(InvalidParameter, match=match) as err:
        build_phase(_swing(robot, terms=(term,)), resolved(Transcription(), robot))
    assert "\n" not in str(err.value)


def test_term_checks_at_construction(robot) -> None:
    with pytest.raises(InvalidParameter, match="'w' is infeasible at its bounds"):
        Term("w", "path", lambda n: n.q[0], lower=1.0, upper=0.0)
    with pytest.raises(InvalidParameter, match="unknown kind"):
        Term("w", "cost", lambda n: n.q[0])  # type: ignore[arg-type]
    with pytest.raises(InvalidParameter, match="given twice"):
        TraverseSpec(robot, BarLayout.equal(1.5, 3), terms=(bt.power_cap(1.0),) * 2)
    with pytest.raises(InvalidParameter, match="phases \\(5,\\) outside 0..1"):
        TraverseSpec(robot, BarLayout.equal(1.5, 3), terms=(bt.power_cap(1.0, phases=(5,)),))


def test_graph_passes_terms_origins_and_bars(robot) -> None:
    spec = TraverseSpec(robot, BarLayout.equal(1.5, 4),
                        terms=(bt.power_cap(5.0), bt.peak_torque(phases=(1,))))
    graph = build_graph(spec)
    assert [len(p.terms) for p in graph.phases] == [1, 2, 1]
    assert [p.origin for p in graph.phases] == [(0.0, 0.0), (1.5, 0.0), (3.0, 0.0)]
    assert graph.phases[1].bars == ((-1.5, 0.0), (3.0, 0.0))
    nlp, blocks = build_traverse(spec, graph)
    assert [b.name for b in nlp.variables if "term" in b.name] == ["phase1/term/peak_torque"]


def test_node_positions_match_the_layout(robot) -> None:
    """``node.world`` of the free hand at the catch is the target bar in every phase."""
    spec = TraverseSpec(robot, BarLayout.from_spacings([1.5, 1.3], [0.0, 0.2, -0.1]))
    for ph in build_graph(spec).phases:
        from monkeybar_pin.ocp.planning.guess import goal_configuration
        from monkeybar_pin.ocp.transcription.term_nlp import term_function
        from monkeybar_pin.robot.parametric import link_parameters

        t = Term("hand", "path", lambda n: n.world(n.robot.free_hand_frame))
        f, _ = term_function(t, ph.robot, len(ph.bars))
        q = goal_configuration(ph.robot, ph.target)
        got = np.asarray(f(q, np.zeros(2), np.zeros(1), 0.1, link_parameters(ph.robot),
                           ph.origin, np.reshape(ph.bars, (-1, 2)), ph.target)).ravel()
        assert got == pytest.approx(np.add(ph.origin, ph.target), abs=1e-9)


def test_chain_frames_of_other_link_counts() -> None:
    for n in (2, 3, 4):
        robot = load_robot(serial_chain(n, 0.4))
        assert len(chain_frames(robot)) == n + 1


def test_verify_path_finds_a_violation_between_knots(robot) -> None:
    tr = resolved(Transcription(), robot)
    res = solve_phase(_swing(robot, 20), tr)
    peak = float(np.max(np.abs(res.tau * (res.v @ robot.actuation))))
    loose = _swing(robot, 20, terms=(bt.power_cap(2 * peak),))
    tight = _swing(robot, 20, terms=(bt.power_cap(0.5 * peak),))
    ok = verify_path(loose, res.scheme, res.q, res.v, res.tau, res.h, res.tau_mid)
    bad = verify_path(tight, res.scheme, res.q, res.v, res.tau, res.h, res.tau_mid)
    assert ok[0].holds and ok[0].worst_violation == 0.0
    assert not bad[0].holds and bad[0].worst_violation > 0.4 * peak
    assert bad[0].samples >= res.duration / 1e-3


def test_scenario_terms(robot) -> None:
    spec = scenario_from_dict({
        "bars": {"spacing": 1.5, "count": 3},
        "terms": [{"type": "obstacle", "center": [0.75, -1.6], "radius": 0.1, "margin": 0.02},
                  {"type": "power_cap", "power": 30.0, "phases": [1]},
                  {"type": "work", "weight": 2.0},
                  {"type": "steps", "lower": 0.005, "upper": 0.5}]})
    names = [t.name for t in spec.terms]
    assert names == ["obstacle", "power", "work", "steps"]
    assert spec.terms[1].phases == (1,) and spec.terms[2].weight == 2.0
    assert spec.terms[2].fn == bt.SmoothWork(bt.work_smoothing(robot))


@pytest.mark.parametrize("table, match", [
    ({"type": "blob"}, r"terms\[0\].type must be one of"),
    ({"type": "obstacle", "center": [0, 0], "radius": 0.1, "colour": 1},
     r"unknown key 'colour' in terms\[0\] \(obstacle\)"),
    ({"type": "obstacle", "center": [0, 0]}, r"terms\[0\] \(obstacle\) needs radius"),
    ({"type": "power_cap", "power": -1.0}, r"terms\[0\] \(power_cap\).*power must be > 0"),
])
def test_scenario_term_errors(table: dict, match: str) -> None:
    with pytest.raises(ScenarioError, match=match):
        scenario_from_dict({"bars": {"spacing": 1.5, "count": 3}, "terms": [table]})


def test_cli_exits_2_on_a_malformed_term(tmp_path, capsys) -> None:
    from monkeybar_pin import cli

    path = tmp_path / "bad.toml"
    path.write_text('[bars]\nspacing = 1.5\ncount = 3\n[[terms]]\ntype = "clearance"\n'
                    'frame = "no_such_frame"\ndistance = 0.1\n')
    assert cli.main(["plan", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "clear_no_such_frame" in err[0] and "no_such_frame" in err[0]


@pytest.mark.parametrize("scheme", ["hermite_simpson", "lobatto5"])
def test_between_points_follow_the_scheme_interpolant(robot, scheme: str) -> None:
    """A path term of ``[q; v; tau]`` at the interpolated points is the plan's interpolant."""
    from monkeybar_pin.ocp.planning.guess import warm_guess
    from monkeybar_pin.ocp.transcription.schemes import get_scheme

    tr = resolved(Transcription(scheme=scheme), robot)
    res = solve_phase(_swing(robot, 20), tr)
    term = Term("x", "path", lambda n: ca.vertcat(n.q, n.v, n.tau), between=3)
    nlp, block = build_phase(_swing(robot, 20, terms=(term,)), tr)
    warm_guess(nlp, block, res.warm_start())
    prob, b = nlp.problem(), nlp.bounds()
    g = np.asarray(ca.Function("g", [prob["x"], prob["p"]], [prob["g"]])(b["x0"], b["p"])).ravel()
    con = next(c for c in nlp.constraints if c.name == "phase0/term/x")
    rows = g[con.start:con.stop].reshape(con.shape)
    sch = get_scheme(scheme)
    n_inner = 19 * (1 if sch.uses_midpoint and not sch.interior else len(sch.interior))
    extra = rows[20 + n_inner:].reshape(3, 19, -1)
    for j, r in enumerate((0.5 / 3, 1.5 / 3, 2.5 / 3)):
        for k in (0, 7, 18):
            h = res.h[k]
            x0, x1 = np.r_[res.q[k], res.v[k]], np.r_[res.q[k + 1], res.v[k + 1]]
            f0, f1 = np.r_[res.v[k], res.a[k]], np.r_[res.v[k + 1], res.a[k + 1]]
            st = None if res.stages is None else res.stages[k]
            x = sch.interpolate(r * h, h, x0, x1, f0, f1, st)
            um = None if res.tau_mid is None else res.tau_mid[k]
            u = sch.torque(r * h, h, res.tau[k], res.tau[k + 1], um)
            assert extra[j, k] == pytest.approx(np.r_[x, u], abs=1e-9)


def test_peak_torque_epigraph_is_the_peak(robot) -> None:
    """At the optimum the epigraph variable is the largest |tau| over the nodes."""
    from monkeybar_pin.ocp.planning.guess import seed_guess
    from monkeybar_pin.ocp.planning.phase import extract
    from monkeybar_pin.ocp.transcription.solve import solve_nlp

    tr = resolved(Transcription(), robot)
    nlp, block = build_phase(_swing(robot, 20, terms=(bt.peak_torque(weight=1.0),)), tr)
    seed_guess(nlp, block, "linear", 0)
    w, report = solve_nlp(nlp)
    assert report.success
    arr = extract(nlp, block, w)
    peak = max(np.abs(arr["tau"]).max(), np.abs(arr["tau_mid"]).max())
    assert w[nlp.block("phase0/term/peak_torque").start] == pytest.approx(peak, rel=1e-6)


def test_catch_terms_hold_at_a_moving_catch(robot) -> None:
    """A catch while moving: the hand's speed bound and velocity box hold at the catch,
    on the re-integrated motion too."""
    import pinocchio as pin

    tr = resolved(Transcription(), robot)
    free = solve_phase(_swing(robot, 20, end_at_rest=False), tr)
    terms = (bt.catch_speed(0.3), bt.catch_box((-0.2, -0.25), (0.2, 0.25)),
             bt.catch_posture((-np.pi, -np.pi), (np.pi, np.pi)))
    spec = _swing(robot, 20, end_at_rest=False, terms=terms)
    res = solve_phase(spec, tr, warm=free)
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, res.q[-1], res.v[-1])
    hand = pin.getFrameVelocity(robot.model, data, robot.frame_id(robot.free_hand_frame),
                                pin.LOCAL_WORLD_ALIGNED).linear
    assert np.linalg.norm(hand) <= 0.3 + 1e-6
    reports = verify_path(spec, res.scheme, res.q, res.v, res.tau, res.h, res.tau_mid)
    assert [r.term for r in reports] == ["catch_speed", "catch_box", "posture"]
    assert all(r.holds and r.samples == 1 for r in reports)


def test_other_running_and_clearance_terms_solve(robot) -> None:
    terms = (bt.joint_weights((0.01,), (0.1, 0.1)), bt.cost_of_transport(0.5, weight=0.1),
             bt.frame_clearance("shoulder", 0.3))
    spec = _swing(robot, 20, terms=terms)
    res = solve_phase(spec, resolved(Transcription(), robot))
    reports = verify_path(spec, res.scheme, res.q, res.v, res.tau, res.h, res.tau_mid)
    assert res.report.success and reports[0].term == "clear_shoulder" and reports[0].holds
    with pytest.raises(InvalidParameter, match="joint weights need 1 torque and 2 velocity"):
        build_phase(_swing(robot, terms=(bt.joint_weights((1.0, 1.0), (1.0,)),)),
                    resolved(Transcription(), robot))


def test_cli_plans_a_scenario_with_terms(tmp_path, capsys) -> None:
    import json

    from monkeybar_pin import cli

    path = tmp_path / "capped.toml"
    path.write_text('[bars]\nspacing = 1.5\ncount = 2\n[[terms]]\ntype = "power_cap"\n'
                    'power = 40.0\n')
    assert cli.main(["plan", str(path), "--out", str(tmp_path / "out"), "--no-html"]) == 0
    assert "max path violation" in capsys.readouterr().out
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["verification"]["path_verified"] is True
    assert summary["scenario"]["terms"][0]["name"] == "power"
