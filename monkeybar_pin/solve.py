"""IPOPT through ``casadi.nlpsol``: one call, honest statistics, failure as an error."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.nlp import NLP
from monkeybar_pin.problem import SolverOptions


@dataclass(frozen=True)
class SolveReport:
    """What IPOPT did.

    Attributes:
        status: IPOPT return status (``"Solve_Succeeded"`` on success).
        success: Whether IPOPT converged.
        iterations: IPOPT iterations.
        build_time: Time to build the solver (symbolic derivatives) [s].
        solve_time: Wall time inside the solver call [s].
        ipopt_time: Wall time IPOPT spent outside function evaluations [s].
        eval_time: Wall time in NLP function evaluations [s].
        cost: Objective at the solution.
        max_violation: Largest constraint or bound violation at the solution.
        n_variables: Decision variables.
        n_constraints: Constraints.
    """

    status: str
    success: bool
    iterations: int
    build_time: float
    solve_time: float
    ipopt_time: float
    eval_time: float
    cost: float
    max_violation: float
    n_variables: int
    n_constraints: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form."""
        return asdict(self)


def _timing(stats: dict[str, Any]) -> tuple[float, float]:
    evals = sum(float(v) for k, v in stats.items()
                if k.startswith("t_wall_nlp_") and isinstance(v, (int, float)))
    total = float(stats.get("t_wall_total", 0.0))
    return max(total - evals, 0.0), evals


def solve_nlp(nlp: NLP, options: SolverOptions = SolverOptions(),
              name: str = "dircol") -> tuple[NDArray[np.float64], SolveReport]:
    """Solve ``nlp`` with IPOPT (exact Hessian, expanded SX graph).

    Args:
        nlp: The transcribed problem with bounds and initial guess.
        options: Solver options, passed through to IPOPT.
        name: Name of the CasADi solver object.

    Returns:
        The solution vector and the report.

    Raises:
        PlanningFailed: If IPOPT does not converge; carries its status, statistics
            and the last iterate.
    """
    t0 = time.perf_counter()
    solver = ca.nlpsol(name, "ipopt", nlp.problem(), options.nlpsol_options())
    build = time.perf_counter() - t0
    b = nlp.bounds()
    t1 = time.perf_counter()
    sol = solver(**b)
    wall = time.perf_counter() - t1
    stats = dict(solver.stats())
    x = np.array(sol["x"]).ravel()
    ipopt_time, eval_time = _timing(stats)
    report = SolveReport(
        status=str(stats.get("return_status", "unknown")),
        success=bool(stats.get("success", False)),
        iterations=int(stats.get("iter_count", -1)),
        build_time=build,
        solve_time=wall,
        ipopt_time=ipopt_time,
        eval_time=eval_time,
        cost=float(sol["f"]),
        max_violation=nlp.violation(np.array(sol["g"]).ravel(), x),
        n_variables=nlp.n_variables,
        n_constraints=nlp.n_constraints,
    )
    if not report.success:
        clean = {k: v for k, v in stats.items() if isinstance(v, (int, float, str, bool))}
        clean["report"] = report.to_dict()
        raise PlanningFailed(report.status, clean, x)
    return x, report
