"""IPOPT through ``casadi.nlpsol``: one call, honest statistics, failure as an error."""

from __future__ import annotations

import functools
import hashlib
import os
import shutil
import subprocess
import tempfile
import time
from collections import OrderedDict
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.ocp.transcription.hessian import constraint_jacobian, lagrangian_hessian
from monkeybar_pin.ocp.transcription.nlp import NLP
from monkeybar_pin.ocp.transcription.problem import SolverOptions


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
        solver_source: ``"built"`` (new solver), ``"reused"`` (same structure solved
            before in this process), ``"codegen"`` (compiled C, possibly from the disk
            cache).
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
    solver_source: str = "built"

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form."""
        return asdict(self)


def _timing(stats: dict[str, Any], wall: float) -> tuple[float, float]:
    """(time in IPOPT itself, time in NLP function evaluations) [s]."""
    evals = sum(float(v) for k, v in stats.items()
                if k.startswith("t_wall_nlp_") and isinstance(v, (int, float)))
    return max(wall - evals, 0.0), evals


_SOLVERS: OrderedDict[str, ca.Function] = OrderedDict()
_MAX_SOLVERS = 128


def codegen_cache_dir() -> Path:
    """Directory of compiled NLPs (``$MONKEYBAR_CACHE_DIR/codegen`` or ``~/.cache``)."""
    env = os.environ.get("MONKEYBAR_CACHE_DIR")
    base = Path(env) if env else Path(os.environ.get("XDG_CACHE_HOME")
                                      or Path.home() / ".cache") / "monkeybar_pin"
    return base / "codegen"


def compiler() -> str | None:
    """The C compiler used for code generation (``$CC``, ``cc`` or ``gcc``), if any."""
    for cand in (os.environ.get("CC"), "cc", "gcc"):
        if cand and shutil.which(cand):
            return cand
    return None


@functools.lru_cache(maxsize=1)
def _source_fingerprint() -> str:
    """Hash of the package's NLP and robot code: a compiled NLP from other code is stale."""
    package = Path(__file__).resolve().parents[2]
    digest = hashlib.sha256()
    for path in sorted([*(package / "ocp").rglob("*.py"), *(package / "robot").glob("*.py")]):
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _structure_key(nlp: NLP, options: SolverOptions, name: str) -> str | None:
    if not nlp.structure:
        return None
    blocks = tuple((b.name, b.shape) for b in (*nlp.variables, *nlp.parameters,
                                                 *nlp.constraints))
    text = repr((tuple(nlp.structure), sorted(options.nlpsol_options()["ipopt"].items()),
                 name, getattr(ca, "__version__", ""), nlp.n_variables, nlp.n_constraints,
                 blocks, _source_fingerprint()))
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def _compiled(key: str, nlp: NLP, options: SolverOptions, name: str) -> ca.Function | None:
    """Solver on the NLP compiled to C, from the disk cache or compiled now."""
    cc = compiler()
    if cc is None:
        return None
    lib = codegen_cache_dir() / f"{name}_{key}.so"
    opts = {k: v for k, v in options.nlpsol_options().items() if k != "expand"}
    if not lib.is_file():
        lib.parent.mkdir(parents=True, exist_ok=True)
        solver = ca.nlpsol(name, "ipopt", nlp.problem(), options.nlpsol_options())
        with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
            cwd = os.getcwd()
            try:
                os.chdir(tmp)
                source = solver.generate_dependencies(f"{name}.c")
            finally:
                os.chdir(cwd)
            out = Path(tmp) / "lib.so"
            proc = subprocess.run([cc, "-fPIC", "-shared", "-O1", str(Path(tmp) / source),
                                   "-o", str(out)], capture_output=True, text=True, check=False)
            if proc.returncode != 0:
                return None
            os.replace(out, lib)
    return ca.nlpsol(name, "ipopt", str(lib), opts)


def _solver(nlp: NLP, options: SolverOptions, name: str) -> tuple[ca.Function, str]:
    key = _structure_key(nlp, options, name)
    cache_key = f"{key}:{options.codegen}"
    if key is not None and cache_key in _SOLVERS:
        _SOLVERS.move_to_end(cache_key)
        return _SOLVERS[cache_key], "reused"
    solver, source = None, "built"
    if options.codegen and key is not None:
        solver = _compiled(key, nlp, options, name)
        source = "codegen" if solver is not None else "built"
    if solver is None:
        opts = options.nlpsol_options()
        hess = (lagrangian_hessian(nlp) if opts["ipopt"]["hessian_approximation"] == "exact"
                else None)
        if hess is not None:
            opts["hess_lag"] = hess
        jac = constraint_jacobian(nlp)  # reused per-phase pieces, like the Hessian
        if jac is not None:
            opts["jac_g"] = jac
        solver = ca.nlpsol(name, "ipopt", nlp.problem(), opts)
    if key is not None:
        _SOLVERS[cache_key] = solver
        while len(_SOLVERS) > _MAX_SOLVERS:
            _SOLVERS.popitem(last=False)
    return solver, source


def solve_nlp(nlp: NLP, options: SolverOptions = SolverOptions(),
              name: str = "dircol") -> tuple[NDArray[np.float64], SolveReport]:
    """Solve ``nlp`` with IPOPT (exact Hessian, expanded SX graph).

    A solver is built once per problem structure (``nlp.structure``: everything
    except parameter values and bounds) and reused; with ``options.codegen`` it is
    compiled to C and cached on disk by content.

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
    solver, source = _solver(nlp, options, name)
    build = time.perf_counter() - t0
    b = nlp.bounds()
    t1 = time.perf_counter()
    sol = solver(**b)
    wall = time.perf_counter() - t1
    stats = dict(solver.stats())
    x = np.array(sol["x"]).ravel()
    ipopt_time, eval_time = _timing(stats, wall)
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
        solver_source=source,
    )
    if not report.success:
        clean: dict[str, Any] = {k: v for k, v in stats.items()
                                 if isinstance(v, (int, float, str, bool))}
        clean["report"] = report.to_dict()
        raise PlanningFailed(report.status, clean, x)
    return x, report
