"""Robot-motion co-design: link parameters optimised jointly with a whole traverse.

:func:`optimize_design` plans the nominal robot, then solves one NLP whose decision
variables are the traverse's (every phase and catch of the phase graph) and the
free design parameters, within the user's bounds. The link parameters of every
rooting enter the traverse NLP as parameters; here they become exact expressions
of the design (:mod:`monkeybar_pin.design.designmap`). Optional equality
constraints fix the total mass or the total arm length. The optimum is written as
an edited URDF (yourdfpy) and re-planned from scratch on it, as a check.

The objective optimised is the traverse's own (``spec.transcription.objective``)
unless one is given; the result names it and reports, for the nominal and the
re-planned robot, both the effort and the objective's value, flags the parameters
that end at a bound (:attr:`DesignResult.at_bounds`), and
:meth:`DesignResult.write_urdf` writes beside the URDF the scenario that re-plans it
with the same objective (``monkeybar plan <stem>.toml``).
"""

from __future__ import annotations

import math
import numbers
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from monkeybar_pin._fields import shown
from monkeybar_pin._xml import indented
from monkeybar_pin.design.designmap import DesignMap, fit_design_maps
from monkeybar_pin.design.params import (
    apply_design,
    current_design,
    design_urdf,
    parse_parameters,
    write_text,
)
from monkeybar_pin.errors import InvalidParameter, PlanningFailed
from monkeybar_pin.io.scenario_toml import spec_toml
from monkeybar_pin.ocp.planning.graph import PhaseGraph, TraverseSpec, build_graph, build_traverse
from monkeybar_pin.ocp.planning.planner import plan_traverse, warm_arrays
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription.nlp import NLP
from monkeybar_pin.ocp.transcription.problem import Objective
from monkeybar_pin.robot.model import Robot, load_robot
from monkeybar_pin.robot.parametric import theta_mask
from monkeybar_pin.robot.rerooting import reroot

REPLAN_TOL = 0.01
"""Relative effort difference between co-design and re-plan that ends the rounds."""

BOUND_TOL = 1e-4
"""A value within this fraction of its bound range from a bound is reported at that bound."""

CONSTRAINTS = ("total_mass", "total_length")
"""Equality constraints of :func:`optimize_design`: the sum of the free masses [kg] or
of the free arm lengths [m], at a given value (``None``: the nominal robot's)."""


@dataclass(frozen=True, eq=False)
class DesignResult:
    """An optimised design.

    Attributes:
        values: Optimal design, by parameter name [kg, m, kg m^2].
        nominal: The nominal robot's values.
        effort: Traverse effort of the co-design NLP at the optimum [N^2 m^2 s].
        nominal_effort: Effort of the nominal robot's plan [N^2 m^2 s].
        replanned_effort: Effort of a plan from scratch on :attr:`urdf` [N^2 m^2 s].
        urdf: The edited URDF of the optimum.
        nominal_plan: The nominal robot's plan.
        replanned: The plan on :attr:`urdf`.
        status: IPOPT's status of the co-design NLP.
        iterations: Its iterations.
        wall_time: Wall time of :func:`optimize_design` [s].
        rounds: Co-design solves run (see ``rounds`` of :func:`optimize_design`).
        objective: The objective optimised (``"effort"``, ``"quadratic"`` or
            ``"min_time"``); :attr:`effort`, :attr:`nominal_effort` and
            :attr:`replanned_effort` are efforts whichever it is.
        bounds: ``(low, high)`` per parameter.
        spec: The traverse of the re-plan (the optimum robot, the same objective).
    """

    values: dict[str, float]
    nominal: dict[str, float]
    effort: float
    nominal_effort: float
    replanned_effort: float
    urdf: str
    nominal_plan: Trajectory
    replanned: Trajectory
    status: str
    iterations: int
    wall_time: float
    rounds: int = 1
    objective: str = "effort"
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    spec: TraverseSpec | None = None

    @property
    def nominal_cost(self) -> float:
        """The objective's value on the nominal robot's plan."""
        return plan_cost(self.nominal_plan)

    @property
    def replanned_cost(self) -> float:
        """The objective's value on the re-plan of the optimum."""
        return plan_cost(self.replanned)

    @property
    def at_bounds(self) -> dict[str, str]:
        """Parameters whose optimum sits at a bound: name -> ``"lower"`` or ``"upper"``.

        Within :data:`BOUND_TOL` of the bound range; the bound, not the traverse,
        then decides the value (widen it to learn more).
        """
        out = {}
        for name, (lo, hi) in self.bounds.items():
            tol = BOUND_TOL * max(hi - lo, 1e-12)
            v = self.values[name]
            if v - lo <= tol:
                out[name] = "lower"
            elif hi - v <= tol:
                out[name] = "upper"
        return out

    def report(self) -> dict[str, Any]:
        """Both objectives, which one was optimised, and the values at their bounds."""
        return {"objective": self.objective,
                "values": dict(self.values), "nominal": dict(self.nominal),
                "bounds": {k: list(v) for k, v in self.bounds.items()},
                "at_bounds": self.at_bounds,
                "effort": {"nominal": self.nominal_effort, "codesign": self.effort,
                           "replanned": self.replanned_effort},
                "cost": {"nominal": self.nominal_cost, "replanned": self.replanned_cost},
                "status": self.status, "iterations": self.iterations, "rounds": self.rounds,
                "wall_time": self.wall_time}

    def write_urdf(self, path: str | os.PathLike[str]) -> Path:
        """Write the optimum's URDF to ``path`` (atomically) and its scenario beside it.

        The scenario ``<stem>.toml`` (:func:`scenario_toml`) re-plans the URDF with the
        traverse and objective of the co-design, so ``monkeybar plan <stem>.toml``
        reproduces :attr:`replanned_effort`.

        Returns:
            The URDF's path.
        """
        out = write_text(path, indented(self.urdf))
        if self.spec is not None:
            write_text(out.with_suffix(".toml"), scenario_toml(self.spec, out.name, self))
        return out

    @property
    def replan_difference(self) -> float:
        """Relative difference of the re-planned effort from the co-design effort."""
        return abs(self.replanned_effort - self.effort) / abs(self.effort)


def _check(robot: Robot, free: Mapping[str, Sequence[float]],
           constraints: Mapping[str, float | None]) -> tuple[list[str], list[float], list[float]]:
    if not isinstance(free, Mapping):
        raise InvalidParameter(
            "free must be a mapping of parameter name to bounds (low, high), e.g. "
            f"{{'arm2.length': (0.6, 1.4)}}, got {type(free).__name__} {shown(free)}")
    if not isinstance(constraints, Mapping):
        raise InvalidParameter(
            f"constraints must be a mapping of constraint name to a value or None, e.g. "
            f"{{'total_mass': None}}, got {type(constraints).__name__} {shown(constraints)}")
    if not free:
        raise InvalidParameter("co-design needs at least one free parameter")
    params = parse_parameters(robot, free)
    low, high = [], []
    for p in params:
        given = free[p.name]
        if isinstance(given, (str, bytes)) or not isinstance(given, (Sequence, np.ndarray)):
            raise InvalidParameter(f"bounds of {p.name} must be (low, high), got "
                                   f"{type(given).__name__} {shown(given)}")
        bounds = tuple(given)
        if len(bounds) != 2:
            raise InvalidParameter(f"bounds of {p.name} must be (low, high), got {bounds!r}")
        lo, hi = (p.check(b) for b in bounds)
        if lo > hi:
            raise InvalidParameter(f"bounds of {p.name}: lower {lo} > upper {hi}")
        low.append(lo)
        high.append(hi)
    for name, target in constraints.items():
        if name not in CONSTRAINTS:
            raise InvalidParameter(f"unknown constraint {name!r}; known: {CONSTRAINTS}")
        if target is not None and (isinstance(target, (bool, np.bool_)) or not isinstance(
                target, numbers.Real) or not math.isfinite(target) or target <= 0):
            raise InvalidParameter(f"constraint {name} must be a number > 0 or None (the "
                                   f"nominal robot's), got {shown(target)}")
        field = name.removeprefix("total_")
        if not any(p.field == field for p in params):
            raise InvalidParameter(f"constraint {name} needs a free {field} parameter")
    return [p.name for p in params], low, high


def _roles(spec: TraverseSpec, graph: PhaseGraph) -> dict[str, tuple[Any, bool]]:
    """Parameter block name -> (rooting from an edited ``spec.robot``, free root)."""
    same = (lambda r: r), reroot
    roles: dict[str, tuple[Any, bool]] = {}
    for p, ph in enumerate(graph.phases):
        roles[f"phase{p}/theta"] = (same[0] if ph.robot is spec.robot else same[1], False)
    for e, edge in enumerate(graph.edges):
        if edge.theta_size:
            roles[f"edge{e}/theta"] = (same[0] if edge.source is spec.robot else same[1], True)
    return roles


def _masks(spec: TraverseSpec, graph: PhaseGraph) -> dict[str, tuple[bool, ...]]:
    """Parameter block name -> the entries of the full theta the NLP takes."""
    masks = {f"phase{p}/theta": theta_mask(ph.robot) for p, ph in enumerate(graph.phases)}
    masks |= {f"edge{e}/theta": theta_mask(edge.source, free_root=True)
              for e, edge in enumerate(graph.edges) if edge.theta_size}
    return masks


def _parameters(nlp: NLP, d: ca.SX, maps: Mapping[str, DesignMap],
                masks: Mapping[str, tuple[bool, ...]]) -> ca.SX:
    """The NLP's parameter vector with every theta block an expression of ``d``.

    Raises:
        InvalidParameter: The design makes a link parameter non-zero that the NLP
            holds as a structural zero (a bound at which it vanishes).
    """
    values = nlp.bounds()["p"]
    parts: list[Any] = []
    for block in nlp.parameters:
        if block.name in maps:
            mask = masks[block.name]
            if any(p and not m for p, m in zip(maps[block.name].pattern, mask, strict=True)):
                raise InvalidParameter(
                    "a link parameter vanishes at the current design but not over the box; "
                    "keep masses, lengths and inertias bounded away from 0")
            keep = [i for i, m in enumerate(mask) if m]
            parts.append(maps[block.name].expression(d)[keep])
        else:
            parts.append(ca.DM(values[block.start:block.stop]))
    return ca.vertcat(*parts) if parts else ca.SX(0, 1)


def _design_constraints(d: ca.SX, names: list[str], nominal: Mapping[str, float],
                        constraints: Mapping[str, float | None]) -> list[ca.SX]:
    out = []
    for name, target in constraints.items():
        field = name.removeprefix("total_")
        idx = [i for i, n in enumerate(names) if n.endswith(f".{field}")]
        value = sum(nominal[names[i]] for i in idx) if target is None else float(target)
        out.append(ca.sum1(ca.vertcat(*[d[i] for i in idx])) - value)
    return out


def _solve(nlp: NLP, maps: Mapping[str, DesignMap], masks: Mapping[str, tuple[bool, ...]],
           d: ca.SX, box: tuple[np.ndarray, np.ndarray], d0: np.ndarray, extra: list[ca.SX],
           spec: TraverseSpec) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """Solve the traverse NLP with the design ``d`` as extra decision variables."""
    prob, b = nlp.problem(), nlp.bounds()
    low, high = box
    f, g = ca.substitute([prob["f"], prob["g"]], [prob["p"]],
                         [_parameters(nlp, d, maps, masks)])
    g_all = ca.vertcat(g, *extra)
    solver = ca.nlpsol("codesign", "ipopt", {"x": ca.vertcat(prob["x"], d), "f": f, "g": g_all},
                       spec.solver.nlpsol_options())
    zeros = np.zeros(len(extra))
    sol = solver(x0=np.concatenate([b["x0"], d0]), lbx=np.concatenate([b["lbx"], low]),
                 ubx=np.concatenate([b["ubx"], high]), lbg=np.concatenate([b["lbg"], zeros]),
                 ubg=np.concatenate([b["ubg"], zeros]))
    x = np.array(sol["x"]).ravel()
    return x[:nlp.n_variables], x[nlp.n_variables:], dict(solver.stats())


def plan_cost(traj: Trajectory) -> float:
    """The objective value of a plan: its graph NLP's cost, or the sum of its phases'."""
    st = traj.stats
    if st.get("report"):
        return float(st["report"]["cost"])
    return float(sum(r["cost"] for r in st.get("phases", [])))


def scenario_toml(spec: TraverseSpec, urdf: str, result: DesignResult | None = None) -> str:
    """A scenario file that plans ``spec`` with the robot read from the file ``urdf``.

    Args:
        spec: The traverse (its robot's load options, layout, plan, transcription and
            solver settings are written).
        urdf: The URDF path as the scenario names it (relative to the scenario file).
        result: The co-design, summarised in the comment at the top.
    """
    lines = []
    if result is not None:
        lines += [f"# Co-design optimum, objective {result.objective!r}: re-plan with",
                  f"#   monkeybar plan <this file>   (effort {result.replanned_effort:.6g} "
                  f"N^2 m^2 s, objective {result.replanned_cost:.6g})"]
        for name, side in result.at_bounds.items():
            lines.append(f"# {name} = {result.values[name]:.6g} is at its {side} bound")
    lines += spec_toml(spec, urdf)
    return "\n".join(lines) + "\n"


def optimize_design(spec: TraverseSpec, free: Mapping[str, Sequence[float]],
                    objective: Objective | None = None,
                    constraints: Mapping[str, float | None] | None = None,
                    rounds: int = 3) -> DesignResult:
    """Optimise link parameters and the whole traverse in one NLP.

    Args:
        spec: The traverse of the nominal robot (``spec.robot``).
        free: Bounds ``(low, high)`` per design parameter ``"<link>.<field>"``
            [kg, m, kg m^2], e.g. ``{"arm2.length": (0.6, 1.4)}``.
        objective: The traverse objective (a :class:`Transcription` objective:
            ``"effort"``, ``"quadratic"`` or ``"min_time"``); default: the traverse's
            own (``spec.transcription.objective``), so the nominal plan is the one
            ``plan_traverse(spec)`` gives.
        constraints: Equality constraints by name (:data:`CONSTRAINTS`), each with its
            value or ``None`` for the nominal robot's, e.g. ``{"total_mass": None}``.
        rounds: Largest number of co-design solves. The first starts from the
            nominal plan (its knots); when a plan from scratch on the optimum differs
            from the co-design effort by more than :data:`REPLAN_TOL` (the planner
            refined other phases), the next starts from that plan and its knots.

    Returns:
        The optimum, its edited URDF, and a plan from scratch on that URDF.

    Raises:
        InvalidParameter: Bad parameters, bounds or constraints.
        PlanningFailed: IPOPT fails on the nominal plan or the co-design NLP.
        UnreachableBar: A bar is out of the nominal robot's reach.
    """
    t0 = time.perf_counter()
    if not isinstance(spec, TraverseSpec):
        raise InvalidParameter(f"spec must be a TraverseSpec, got {type(spec).__name__}")
    constraints = {} if constraints is None else constraints
    names, low, high = _check(spec.robot, free, constraints)
    constraints = dict(constraints)
    if isinstance(rounds, bool) or not isinstance(rounds, int) or rounds < 1:
        raise InvalidParameter(f"rounds must be an integer >= 1, got {rounds!r}")
    if objective is not None:
        spec = replace(spec, transcription=replace(spec.transcription, objective=objective))
    nominal_plan = plan_traverse(spec)
    nominal = current_design(spec.robot, names)
    box = (np.array(low), np.array(high))
    design = ca.SX.sym("design", len(names))
    extra = _design_constraints(design, names, nominal, constraints)
    values = dict(zip(names, np.clip([nominal[n] for n in names], *box), strict=True))
    # The first NLP is built for a generic design inside the box, so that no link
    # parameter the design can change is a structural zero of it.
    generic = np.random.default_rng(0).uniform(low, high)
    current = replace(spec, robot=apply_design(spec.robot, dict(zip(names, generic,
                                                                    strict=True))))
    plan, maps, done = nominal_plan, None, 0
    for _ in range(rounds):
        done += 1
        knots, dts, warm = warm_arrays(current, plan)
        graph = build_graph(current, knots, dts)
        nlp, _ = build_traverse(current, graph, warm)
        if maps is None:
            maps = fit_design_maps(spec.robot, names, low, high, _roles(current, graph))
        w, d, stats = _solve(nlp, maps, _masks(current, graph), design, box,
                             np.array(list(values.values())), extra, spec)
        if not stats.get("success", False):
            raise PlanningFailed(str(stats.get("return_status")), {}, w)
        values = {n: float(v) for n, v in zip(names, d, strict=True)}
        urdf = design_urdf(spec.robot, values)
        current = replace(spec, robot=load_robot(urdf, **dict(spec.robot.load_options)))
        effort = _effort_at(current, knots, dts, w)
        plan = plan_traverse(current)
        if abs(plan.stats["total_effort"] - effort) <= REPLAN_TOL * abs(effort):
            break
    return DesignResult(values, nominal, effort, float(nominal_plan.stats["total_effort"]),
                        float(plan.stats["total_effort"]), urdf, nominal_plan, plan,
                        str(stats.get("return_status")), int(stats.get("iter_count", -1)),
                        time.perf_counter() - t0, done, spec.transcription.objective,
                        dict(zip(names, zip(low, high, strict=True), strict=True)), current)


def _effort_at(spec: TraverseSpec, knots: list[int], dts: list[float], w: np.ndarray) -> float:
    """Total effort of the traverse variables ``w`` on ``spec.robot``'s NLP."""
    nlp, blocks = build_traverse(spec, build_graph(spec, knots, dts))
    prob = nlp.problem()
    total = ca.Function("effort", [prob["x"], prob["p"]], [sum(b.effort for b in blocks)])
    return float(total(w, nlp.bounds()["p"]))
