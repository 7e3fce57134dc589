"""Plan one phase: build the DIRCOL NLP, seed it, solve it with IPOPT, verify it."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.ocp.planning.guess import WarmStart, seed_guess, warm_guess
from monkeybar_pin.ocp.planning.scales import resolved
from monkeybar_pin.ocp.result.verify import (
    VerificationReport,
    hand_target,
    path_excess,
    verify_phase,
    with_path_ratios,
)
from monkeybar_pin.ocp.transcription.dircol import (
    PhaseBlock,
    PhaseSpec,
    add_phase,
    nominal_steps,
    phase_numbers,
    phase_structure,
)
from monkeybar_pin.ocp.transcription.nlp import NLP, Templates
from monkeybar_pin.ocp.transcription.problem import SolverOptions, Transcription
from monkeybar_pin.ocp.transcription.schemes import (
    cubic_hermite,
    effort_of,
    get_scheme,
    uniform_steps,
)
from monkeybar_pin.ocp.transcription.solve import SolveReport, solve_nlp


@dataclass(frozen=True, eq=False)
class PhaseResult:
    """A solved phase.

    Attributes:
        spec: The phase.
        scheme: Collocation scheme name.
        time: Knot times from the phase start, N [s].
        q: Knot angles, N x nq [rad].
        v: Knot velocities, N x nv [rad/s].
        a: Knot accelerations, N x nv [rad/s^2].
        tau: Knot torques, N x nu [N m].
        tau_mid: Midpoint torques, (N - 1) x nu [N m], or ``None`` (trapezoidal).
        h: Interval durations, N - 1 [s].
        report: IPOPT report.
        verification: Re-integration report (``None`` if disabled).
        stages: ``[q, v, a]`` at the interior nodes of each interval,
            (N - 1) x m x (nq + 2 nv) (Lobatto IIIA), or ``None``.
    """

    spec: PhaseSpec
    scheme: str
    time: NDArray[np.float64]
    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]
    tau: NDArray[np.float64]
    tau_mid: NDArray[np.float64] | None
    h: NDArray[np.float64]
    report: SolveReport
    verification: VerificationReport | None
    stages: NDArray[np.float64] | None = None

    @property
    def duration(self) -> float:
        """Phase duration [s]."""
        return float(self.h.sum())

    @property
    def effort(self) -> float:
        """Integral of tau^2 dt by the scheme's quadrature [N^2 m^2 s]."""
        return effort_of(self.tau, self.tau_mid, self.h)

    def warm_start(self) -> WarmStart:
        """This solution as the initial guess of a solve with the same knots."""
        return WarmStart(np.hstack([self.q, self.v]), self.tau, self.tau_mid, self.h, self.a,
                         self.stages)


def sample_result(result: PhaseResult, t: float,
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(q, v, tau)`` of a solved phase at phase time ``t`` [s], by its own interpolants.

    States by cubic Hermite interpolation (q with slopes v, v with slopes a), torques
    by the scheme's torque interpolant; ``t`` outside the phase extrapolates its
    first or last interval.
    """
    scheme = get_scheme(result.scheme)
    k = int(np.clip(np.searchsorted(result.time, t, side="right") - 1, 0, len(result.h) - 1))
    h, s = result.h[k], t - result.time[k]
    r = s / h
    q = cubic_hermite(r, h, result.q[k], result.q[k + 1], result.v[k], result.v[k + 1])
    v = cubic_hermite(r, h, result.v[k], result.v[k + 1], result.a[k], result.a[k + 1])
    um = result.tau_mid[k] if result.tau_mid is not None else None
    return q, v, scheme.torque(s, h, result.tau[k], result.tau[k + 1], um)


def resample(result: PhaseResult, knots: int | NDArray[np.float64]) -> WarmStart:
    """The result on new knots, by :func:`sample_result`.

    Args:
        result: A solved phase.
        knots: A knot count (equally spaced over the phase) or the new knot times
            from the phase start [s] (first 0, last the duration).

    Used to warm-start a refined phase.
    """
    t_new = (np.linspace(0.0, result.duration, int(knots)) if isinstance(knots, int)
             else np.asarray(knots, dtype=float))
    h_new = np.diff(t_new)

    def at(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return sample_result(result, t)

    knots_vals = [at(t) for t in t_new]
    x = np.array([np.concatenate([q, v]) for q, v, _ in knots_vals])
    x[0] = np.concatenate([result.q[0], result.v[0]])
    x[-1] = np.concatenate([result.q[-1], result.v[-1]])
    u = np.array([u for _, _, u in knots_vals])
    um = np.array([at(t + h / 2)[2] for t, h in zip(t_new[:-1], h_new, strict=True)])
    a = np.array([np.interp(t_new, result.time, result.a[:, j])
                  for j in range(result.a.shape[1])]).T
    return WarmStart(x, u, um, h_new, a)


REFINE_SAFETY = 4.0
"""A split interval aims at ``tolerance / REFINE_SAFETY``; merged ones stay below it too."""
MAX_SPLIT = 8
"""Most pieces one interval is split into in one refinement round."""
SPLIT_ORDER = 3
"""Largest error order assumed when splitting. Near a switching torque or an active
speed bound the error of a collocated solution shrinks far more slowly than the
scheme's smooth-solution order (measured on RicMonk's swing-up: Lobatto's errors
of 2e-2 fell by only 2-4x per halving), and the solver moves such corners between
rounds, so the split count is sized for cubic convergence."""
MERGE_MARGIN = 100.0
"""A merge must be predicted (at the scheme's own order) this far below the target:
coarsening lets the solver move the motion, so only stretches resolved far beyond
the tolerance are merged."""


def remesh(result: PhaseResult, tolerance: float, nominal: NDArray[np.float64],
           ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A new mesh for ``result`` from its re-integrated interval errors.

    Error equidistribution: interval ``k`` of error ``e_k`` above ``tol / S``
    (:data:`REFINE_SAFETY`) is split into ``m = ceil((S e_k / tol) ** (1 / p))``
    equal pieces, ``p`` the scheme's local order capped at :data:`SPLIT_ORDER`
    (at most :data:`MAX_SPLIT`), so each piece is predicted at ``tol / S``; a pair
    of neighbouring intervals whose merged error is predicted (``2**p max(e)``, the
    scheme's own order) :data:`MERGE_MARGIN` times below ``tol / S``, and neither
    within two intervals of a split, becomes one interval. Nothing else changes.

    Args:
        result: The verified phase (its ``verification`` holds the interval errors).
        tolerance: The tolerance [rad, rad/s].
        nominal: The phase's nominal steps [s], one per interval.

    Returns:
        The new knot times from the phase start [s] and the new nominal steps [s].
    """
    assert result.verification is not None
    errors = np.asarray(result.verification.interval_errors, dtype=float)
    order = get_scheme(result.scheme).local_order
    split_order = min(order, SPLIT_ORDER)
    target = tolerance / REFINE_SAFETY
    errors = np.maximum(errors, target * path_excess(result.verification))  # path terms
    pieces = np.ones(len(errors), dtype=int)
    bad = errors > target
    pieces[bad] = np.minimum(MAX_SPLIT, np.maximum(2, np.ceil(
        (errors[bad] / target) ** (1.0 / split_order)).astype(int)))
    split = pieces > 1
    near = split.copy()
    for shift in (1, 2):  # merges stay two intervals away from any split
        near[shift:] |= split[:-shift]
        near[:-shift] |= split[shift:]
    times, steps = [0.0], []
    k = 0
    t = result.time
    while k < len(errors):
        m = pieces[k]
        if (m == 1 and k + 1 < len(errors) and not near[k] and not near[k + 1]
                and 2.0**order * max(errors[k], errors[k + 1]) < target / MERGE_MARGIN):
            times.append(float(t[k + 2]))
            steps.append(float(nominal[k] + nominal[k + 1]))
            k += 2
            continue
        h = t[k + 1] - t[k]
        times += [float(t[k] + h * j / m) for j in range(1, m)] + [float(t[k + 1])]
        steps += [float(nominal[k] / m)] * m
        k += 1
    return np.array(times), np.array(steps)


SPREAD_FRACTION = 0.1
"""A uniform mesh with at least this fraction of its intervals above the split target
has its error spread over the phase, not at a few corners: it is refined uniformly
(:data:`UNIFORM_FACTOR` times the intervals, the nominal step shrunk alike), as
equidistributing such an error would refine nearly every interval anyway, and the
mesh stays uniform (in later rounds too: a uniformly refined phase is refined
uniformly until it verifies)."""
UNIFORM_FACTOR = 1.5
"""Interval factor of one step of a uniform refinement (:data:`SPREAD_FRACTION`)."""


def refined_spec(result: PhaseResult, tolerance: float, transcription: Transcription,
                 ) -> tuple[PhaseSpec, WarmStart]:
    """The phase of ``result`` on the mesh its re-integration errors ask for, and its guess.

    A uniform mesh whose error is spread (:data:`SPREAD_FRACTION` of its intervals
    above ``tolerance / REFINE_SAFETY``), or one refined uniformly before, gets
    :data:`UNIFORM_FACTOR` times its intervals, that many times over as its largest
    error asks (:func:`uniform_steps`), the nominal step shrunk by the same factor
    (the duration bounds stay); otherwise the mesh is refined where the
    error is (:func:`remesh`). The guess is ``result`` resampled on the new knots.
    """
    spec = result.spec
    assert result.verification is not None
    errors = np.asarray(result.verification.interval_errors, dtype=float)
    dt = spec.dt_goal or transcription.step
    spread = np.mean(errors > tolerance / REFINE_SAFETY) >= SPREAD_FRACTION
    once = dt <= transcription.step / UNIFORM_FACTOR * (1 + 1e-9)  # refined uniformly before
    if spec.steps is None and (spread or once):
        intervals = spec.knots - 1
        order = get_scheme(result.scheme).local_order
        for _ in range(uniform_steps(float(errors.max(initial=0.0)), tolerance, order,
                                     UNIFORM_FACTOR)):
            intervals = int(np.ceil(UNIFORM_FACTOR * intervals))
        new = replace(spec, knots=intervals + 1, dt_goal=dt * (spec.knots - 1) / intervals)
        return new, resample(result, intervals + 1)
    times, steps = remesh(result, tolerance, nominal_steps(spec, transcription))
    return (replace(spec, knots=len(times), steps=tuple(steps), dt_goal=dt),
            resample(result, times))


def refine(result: PhaseResult, transcription: Transcription = Transcription(),
           solver: SolverOptions = SolverOptions(), factor: float = 1.5,
           tolerance: float | None = None) -> PhaseResult:
    """Re-plan a phase on a finer mesh, warm-started from it.

    With ``tolerance`` [rad, rad/s] the mesh is refined as its re-integration
    errors ask (:func:`refined_spec`: uniformly where the error is spread, else
    intervals split by their own error and needless ones merged; the phase's
    duration bounds stay). Without it every interval is split: ``factor`` times
    as many, the nominal step shrunk by the same factor. The previous solution,
    resampled, keeps the solver in the same local optimum. The returned report
    also counts the solves that produced ``result``.
    """
    transcription = resolved(transcription, result.spec.robot)
    spec = result.spec
    if tolerance is not None and result.verification is not None:
        new, warm = refined_spec(result, tolerance, transcription)
    else:
        intervals = int(np.ceil(factor * (spec.knots - 1)))
        dt = (spec.dt_goal or transcription.step) * (spec.knots - 1) / intervals
        new = replace(spec, knots=intervals + 1, dt_goal=dt, steps=None)
        warm = resample(result, intervals + 1)
    nlp, block = build_phase(new, transcription)
    warm_guess(nlp, block, warm)
    w, report = solve_nlp(nlp, solver)
    return result_from(nlp, block, w, combined(report, result.report), solver.verify)


TEMPLATES = Templates()
"""One-phase NLPs by structure: a phase of a known structure only rewrites numbers."""


def build_phase(spec: PhaseSpec, transcription: Transcription = Transcription(),
                ) -> tuple[NLP, PhaseBlock]:
    """Transcribe one phase into an inspectable NLP (no solve).

    The expressions are built once per
    :func:`~monkeybar_pin.ocp.transcription.dircol.phase_structure`;
    a later phase of the same structure (another target, start, robot variant...)
    gets a copy with its own numbers.
    """
    transcription = resolved(transcription, spec.robot)
    key = phase_structure(spec, transcription)
    hit = TEMPLATES.get(key)
    if hit is not None:
        nlp, block = hit[0], replace(hit[1], spec=spec)
        phase_numbers(nlp, spec, transcription, "phase0")
        return nlp, block
    nlp = NLP()
    block = add_phase(nlp, spec, transcription, "phase0")
    TEMPLATES.put(key, nlp, block)
    return nlp, block


def extract(nlp: NLP, block: PhaseBlock, w: NDArray[np.float64]) -> dict[str, Any]:
    """Numeric arrays of a phase out of a solution vector ``w``."""
    nq = block.spec.robot.nq
    outs = [block.X, block.U, block.H, block.A]
    if block.Um is not None:
        outs.append(block.Um)
    outs += [ca.horzcat(z, a) for z, a in zip(block.Z, block.Az, strict=True)]
    f = nlp.memo.get(("extract", block.prefix))
    if f is None:
        prob = nlp.problem()
        f = ca.Function("extract", [prob["x"], prob["p"]], outs)  # accelerations use theta
        nlp.memo[("extract", block.prefix)] = f
    vals = [np.array(v) for v in f(w, nlp.bounds()["p"])]
    X, U, H, A = vals[:4]
    h = H.ravel()
    first = 5 if block.Um is not None else 4
    stages = np.stack(vals[first:], axis=1) if block.Z else None
    return {"q": X[:, :nq], "v": X[:, nq:], "tau": U, "h": h, "a": A,
            "tau_mid": vals[4] if block.Um is not None else None, "stages": stages,
            "time": np.concatenate([[0.0], np.cumsum(h)])}


def result_from(nlp: NLP, block: PhaseBlock, w: NDArray[np.float64], report: SolveReport,
                verify: bool = True) -> PhaseResult:
    """Assemble (and verify) the result of one phase of a solved NLP."""
    arr = extract(nlp, block, w)
    ver = None
    if verify:
        ver = verify_phase(block.spec.robot, block.scheme.name, arr["q"], arr["v"], arr["tau"],
                           arr["h"], hand_target(block.spec, arr["q"][-1]), arr["tau_mid"])
        ver = with_path_ratios(ver, block.spec, block.scheme.name, arr)
    return PhaseResult(block.spec, block.scheme.name, arr["time"], arr["q"], arr["v"], arr["a"],
                       arr["tau"], arr["tau_mid"], arr["h"], report, ver, arr["stages"])


def solve_phase(spec: PhaseSpec, transcription: Transcription = Transcription(),
                solver: SolverOptions = SolverOptions(), *, guess: str = "auto",
                seed: int = 0, warm: PhaseResult | None = None,
                goal: NDArray[np.float64] | None = None, swings: int = 1) -> PhaseResult:
    """Plan one phase with IPOPT and verify the result.

    Args:
        spec: The phase.
        transcription: Scheme, time mode, objective, weights.
        solver: IPOPT options.
        guess: ``"auto"`` (noise for a swing-up, straight line otherwise),
            ``"noise"`` (zeros + seeded noise, the paper) or ``"linear"``.
        seed: Seed of the noise.
        warm: A previous result with the same knot count to start from.
        goal: Catch pose [rad] of the linear and pump guesses (default: hanging).
        swings: Oscillation periods of the pump guess.

    Without a warm start, two objectives and one scheme are solved by continuation:
    the minimum-time problem starts from the quadratic cost's solution, and a scheme
    with a :attr:`~monkeybar_pin.ocp.transcription.schemes.Scheme.continuation_from` (Lobatto IIIA)
    from that scheme's solution (same knots, same torque variables). The returned
    report then counts both solves (iterations, build, solve, IPOPT and evaluation
    times).

    Returns:
        The verified phase.

    Raises:
        PlanningFailed: If IPOPT fails.
        UnreachableBar: Raised by :class:`PhaseSpec` before any solve.
    """
    transcription = resolved(transcription, spec.robot)
    first: PhaseResult | None = None
    seed_scheme = get_scheme(transcription.scheme_name).continuation_from
    if seed_scheme is not None and warm is None:
        first = solve_phase(spec, replace(transcription, scheme=seed_scheme),
                            replace(solver, verify=False), guess=guess, seed=seed,
                            goal=goal, swings=swings)
    elif transcription.objective == "min_time" and warm is None:
        # Continuation: the quadratic cost's solution is a feasible, smooth start
        # from which the minimum-time problem converges reliably.
        first = solve_phase(spec, replace(transcription, objective="quadratic"),
                            replace(solver, verify=False), guess=guess, seed=seed,
                            goal=goal, swings=swings)
    warm = first if first is not None else warm
    nlp, block = build_phase(spec, transcription)
    if warm is not None:
        warm_guess(nlp, block, warm.warm_start())
    else:
        seed_guess(nlp, block, guess, seed, goal=goal, swings=swings)
    w, report = solve_nlp(nlp, solver)
    if first is not None:
        report = combined(report, first.report)
    return result_from(nlp, block, w, report, solver.verify)


def combined(report: SolveReport, earlier: SolveReport) -> SolveReport:
    """``report`` with the iterations and times of an ``earlier`` solve added.

    Used where a result is reached through several solves (continuation,
    refinement), so that its report accounts for all of them.
    """
    return replace(report, iterations=report.iterations + earlier.iterations,
                   **{k: getattr(report, k) + getattr(earlier, k)
                      for k in ("build_time", "solve_time", "ipopt_time", "eval_time")})
