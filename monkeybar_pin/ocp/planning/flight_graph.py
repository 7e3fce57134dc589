"""A traverse with flight phases as one NLP (graph mode), started from its solved steps.

Every phase of a :class:`~monkeybar_pin.ocp.planning.flight_unit.FlightPlan` becomes a block of
one NLP on the phases' own (refined) meshes: swings and the swings that end in a
release by :func:`~monkeybar_pin.ocp.transcription.dircol.add_phase`, flights by
:func:`~monkeybar_pin.ocp.transcription.flight.add_flight`. A swing's end is linked to the next
start by the traverse's catch edge, a release to its flight by
:class:`~monkeybar_pin.ocp.transcription.flight_edges.ReleaseEdge` (with the arm tension kept up
along the swing) and a flight to the next swing by the impact of
:class:`~monkeybar_pin.ocp.transcription.flight_edges.FlightCatch`. Started from the step-by-step
solution, IPOPT trades effort across the edges (e.g. a release that leaves the next
swing less to brake); the result is kept only if every phase still verifies.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import casadi as ca
import numpy as np

from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.ocp.planning.flight_unit import (
    FlightPlan,
    _flight_guess,
    finish_unit,
    link_release,
)
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.guess import WarmStart, warm_guess
from monkeybar_pin.ocp.planning.phase import result_from
from monkeybar_pin.ocp.result.flight_result import flight_result
from monkeybar_pin.ocp.transcription.dircol import add_phase
from monkeybar_pin.ocp.transcription.edges import CatchEdge
from monkeybar_pin.ocp.transcription.flight import add_flight
from monkeybar_pin.ocp.transcription.flight_edges import FlightCatch
from monkeybar_pin.ocp.transcription.nlp import NLP
from monkeybar_pin.ocp.transcription.problem import SolverOptions
from monkeybar_pin.ocp.transcription.solve import SolveReport, solve_nlp


def _catch_link(nlp: NLP, prev: Any, block: Any, catch: FlightCatch, wrap: np.ndarray,
                e: int) -> None:
    """The next swing starts from the impact map of the flight's end (angles unwrapped)."""
    nqf = prev.spec.nq
    theta = nlp.parameter(f"edge{e}/theta", catch.theta_size, 1, catch.link_parameters())
    q_next, v_next = catch.casadi_function()(prev.X[-1, :nqf].T, prev.X[-1, nqf:].T, theta)[:2]
    w = nlp.parameter(f"edge{e}/wrap", len(wrap), 1, wrap)
    nlp.constrain(f"edge{e}", block.X[0, :].T - ca.vertcat(q_next - w, v_next))
    if catch.max_impulse is not None:
        impulse = catch.casadi_function()(prev.X[-1, :nqf].T, prev.X[-1, nqf:].T, theta)[2]
        nlp.constrain(f"edge{e}/impulse", catch.max_impulse**2 - ca.sumsqr(impulse), 0.0, np.inf)


def _swing_link(nlp: NLP, prev: Any, block: Any, edge: CatchEdge, wrap: np.ndarray,
                e: int) -> None:
    """A swing's catch edge to the next swing (as the chain planner links them)."""
    nq = prev.spec.robot.nq
    q_end, v_end = prev.X[-1, :nq].T, prev.X[-1, nq:].T
    theta = nlp.parameter(f"edge{e}/theta", edge.theta_size, 1, edge.link_parameters())
    q_next, v_next = edge.parametric_function()(q_end, v_end, theta)
    w = nlp.parameter(f"edge{e}/wrap", nq, 1, wrap)
    nlp.constrain(f"edge{e}", block.X[0, :].T - ca.vertcat(q_next - w, v_next))
    edge.add_constraints(nlp, f"edge{e}", q_end, v_end, theta)


def _wrap(out: Any, start: np.ndarray) -> np.ndarray:
    """The whole turns [rad] between an edge's output angles and the next start."""
    turns = np.round((np.asarray(out, dtype=float).ravel() - start) / (2 * np.pi))
    return np.asarray(2 * np.pi * turns, dtype=float)


def _blocks(spec: TraverseSpec, plan: FlightPlan, edges: tuple[CatchEdge, CatchEdge],
            catches: list[FlightCatch]) -> tuple[NLP, list[Any]]:
    tr = spec.transcription
    nlp = NLP()
    blocks: list[Any] = []
    flights = iter(catches)
    for p, (res, kind) in enumerate(zip(plan.phases, plan.kinds, strict=True)):
        prefix = f"phase{p}"
        if kind == "flight":
            blocks.append(add_flight(nlp, res.spec, tr, prefix))
            _flight_guess(nlp, blocks[-1], _warm(res))
            link_release(nlp, blocks[-2], blocks[-1], f"release{p}")
            continue
        ph = res.spec if p == 0 else replace(res.spec, start=None)
        blocks.append(add_phase(nlp, ph, tr, prefix))
        warm_guess(nlp, blocks[-1], res.warm_start())
        if p == 0:
            continue
        prev, before = plan.phases[p - 1], plan.kinds[p - 1]
        if before == "flight":
            catch = next(flights)
            out = catch.apply(prev.q[-1], prev.v[-1])[0]
            _catch_link(nlp, blocks[-2], blocks[-1], catch, _wrap(out, res.q[0]), p - 1)
        else:
            edge = edges[0] if prev.spec.robot is spec.robot else edges[1]
            out = edge.position_map(prev.q[-1])
            _swing_link(nlp, blocks[-2], blocks[-1], edge, _wrap(out, res.q[0]), p - 1)
    return nlp, blocks


def _warm(res: Any) -> Any:

    return WarmStart(np.hstack([res.q, res.v]), res.tau, res.tau_mid, res.h, res.a, res.stages)


def solve_graph(spec: TraverseSpec, plan: FlightPlan, edges: tuple[CatchEdge, CatchEdge],
                solver: SolverOptions) -> tuple[FlightPlan, SolveReport] | None:
    """The plan re-solved as one NLP from its steps, or ``None`` if IPOPT fails.

    Args:
        spec: The traverse.
        plan: Its step-by-step solution (the meshes and the initial guess).
        edges: The traverse's catch edges (source to twin, twin to source).
        solver: IPOPT options (warm-start settings).
    """
    catches = [u.catch for u in plan.units]
    nlp, blocks = _blocks(spec, plan, edges, catches)
    try:
        w, report = solve_nlp(nlp, solver, name="traverse")
    except PlanningFailed:
        return None
    phases: list[Any] = []
    for block, kind in zip(blocks, plan.kinds, strict=True):
        if kind == "flight":
            phases.append(flight_result(nlp, block, w, report, spec.solver.verify))
            continue
        res = result_from(nlp, block, w, report, spec.solver.verify)
        if kind == "release" and res.verification is not None:
            res = replace(res, verification=replace(res.verification, hand_error=0.0))
        phases.append(res)
    units, k = [], 0
    for p, kind in enumerate(plan.kinds):
        if kind == "flight":
            units.append(finish_unit(phases[p - 1], phases[p], report, catches[k]))
            k += 1
    return replace(plan, phases=tuple(phases), units=tuple(units), graph_report=report), report
