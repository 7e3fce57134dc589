"""Receding-horizon re-planning (MPC) of the current swing and its catch.

Every :attr:`MPCOptions.period` the controller re-plans the rest of the current
swing from the (estimated) state: the phase's own DIRCOL problem
(:func:`~monkeybar_pin.ocp.planning.phase.build_phase`, built once per phase and reused, so
every re-plan is the same solver, optionally compiled to C) with the start state
fixed to the measurement, the catch at the target bar as the end constraint (the
free hand arriving no faster than :attr:`MPCOptions.catch_speed`, or at rest) and
the nominal step ``dt_goal`` set so that the knots span the remaining time. The
solve is warm-started from the previous re-plan (or the plan) and capped at
:attr:`MPCOptions.max_iter` iterations; an iterate at the cap is used if it is
feasible to :attr:`MPCOptions.max_violation`. Between re-plans the torque is the
re-plan's feedforward plus the TVLQR gain of the plan, aligned so that both end at
the catch. A solve that fails, or that takes longer than :attr:`MPCOptions.budget`
(the real-time fallback), is discarded: the controller keeps tracking the last
adopted re-plan of the phase, or, before the first one, TVLQR on the plan. (Falling
back to the plan after a re-plan had moved the catch switched between two
references that end at different times and states, which missed catches under model
error that either alone made.)

Behind a state filter (:class:`~monkeybar_pin.tracking.estimation.Filtered`, which
passes the estimate's covariance ``P``) a re-plan is triggered only when the estimate
has left the tracked reference by far more than its uncertainty: when the squared
Mahalanobis distance ``e^T P^-1 e`` of the deviation ``e`` from the reference (the
last re-plan, or the plan) exceeds :attr:`MPCOptions.trigger`. Under sensor noise
alone the closed loop wanders from the plan by more than the estimate's own
uncertainty, by deviations that the TVLQR feedback absorbs; re-plans from those noisy
estimates hit the iteration cap far more often and missed catches that TVLQR on the
same estimate made. A model error moves the state much further (see
:attr:`MPCOptions.trigger`) and still re-plans. Without a covariance every period
re-plans.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin._checks import check_fields, check_nonneg, check_positive
from monkeybar_pin.errors import InvalidParameter, PlanningFailed
from monkeybar_pin.ocp.planning.guess import WarmStart, warm_guess
from monkeybar_pin.ocp.planning.phase import PhaseResult, build_phase, sample_result
from monkeybar_pin.ocp.transcription.dircol import PhaseBlock, PhaseSpec
from monkeybar_pin.ocp.transcription.edges import CATCH_EDGES
from monkeybar_pin.ocp.transcription.nlp import NLP
from monkeybar_pin.ocp.transcription.problem import CostWeights, SolverOptions, Transcription
from monkeybar_pin.ocp.transcription.solve import SolveReport, solve_nlp
from monkeybar_pin.tracking.recovery import constrain_catch_speed
from monkeybar_pin.tracking.tvlqr import TVLQRController, wrap_angle

_NO_COST = CostWeights(q=0.0, v=0.0, tau=0.0, dt=0.0)


@dataclass(frozen=True)
class MPCOptions:
    """Settings of the receding-horizon controller.

    Attributes:
        period: Re-plan period [s] (0.02: 50 Hz).
        knots: Knots of each re-planned swing; None: as many as the plan's phase.
        max_iter: Iteration cap of each re-plan.
        tol: Solver tolerance.
        max_violation: An iterate at the cap is used if its constraint violation is
            below this.
        budget: A re-plan taking longer than this wall time [s] is discarded (the
            controller keeps the last re-plan, or TVLQR on the plan before the first);
            None disables the check (reproducible runs).
        min_horizon: No re-plan when less than this time [s] remains to the catch.
        window: Re-plan only when at most this time [s] remains to the catch (the
            approach to the bar); TVLQR before. None: over the whole swing.
        codegen: Compile the re-plan NLP to C (cached on disk).
        catch: The plan's catch edge (``"rest"``: the swing ends at rest).
        catch_speed: None: a re-plan of a rest plan ends at rest, as the plan does; a
            bound [m/s]: it may arrive moving, the free hand no faster than this (the
            gripper of a rest plan stops the robot either way). A short horizon can
            seldom bring the whole robot to rest from a perturbed state within the
            iteration cap; reaching the bar slowly it can.
        trigger: Re-plan only when the squared Mahalanobis distance of the estimate
            from the tracked reference, under the estimate's covariance, exceeds this;
            None: re-plan every period. Needs a covariance
            (:meth:`MPCController.observe_covariance`); without one every period
            re-plans. The default (about 32 standard deviations) is measured on the
            6-bar plan behind the scores' filters: with velocity noise alone
            (0.04-0.24 rad/s) the distance stays below 40-80 in 90 % of the re-plan
            instants, with a 15-30 % model error its median is 600-2500. (The
            chi-square 99 % point, 13.3, re-planned on noise and lowered the
            velocity-noise score below TVLQR's.)
    """

    period: float = 0.02
    knots: int | None = None
    max_iter: int = 15
    tol: float = 1e-6
    max_violation: float = 1e-4
    budget: float | None = 0.02
    min_horizon: float = 0.1
    window: float | None = 0.5
    codegen: bool = True
    catch: str = "rest"
    catch_speed: float | None = 0.5
    trigger: float | None = 1000.0

    def __post_init__(self) -> None:
        check_fields(self, ("period", "tol", "max_violation"), check_positive)
        check_fields(self, ("min_horizon",), check_nonneg)
        if self.budget is not None:
            check_positive("MPCOptions", "budget", self.budget)
        knots = 3 if self.knots is None else self.knots
        if not isinstance(knots, int) or knots < 3 or self.max_iter < 1:
            raise InvalidParameter("MPCOptions needs knots >= 3 and max_iter >= 1")
        if self.catch_speed is not None:
            check_nonneg("MPCOptions", "catch_speed", self.catch_speed)
        if self.trigger is not None:
            check_nonneg("MPCOptions", "trigger", self.trigger)
        if self.catch not in CATCH_EDGES:
            raise InvalidParameter(f"catch must be one of {tuple(CATCH_EDGES)}, "
                                   f"got {self.catch!r}")

    def solver(self) -> SolverOptions:
        """The solver options of a re-plan."""
        return SolverOptions(max_iter=self.max_iter, tol=self.tol, verify=False,
                             codegen=self.codegen,
                             ipopt={"mu_init": 1e-3, "acceptable_tol": 1e-5,
                                    "acceptable_iter": 2})


@dataclass
class MPCStats:
    """Re-plan counts and wall times.

    Attributes:
        solve_times: Wall time of every re-plan [s].
        iterations: Iterations of every re-plan.
        failures: Re-plans that failed (no feasible iterate).
        late: Re-plans discarded for exceeding the budget.
        skipped: Periods without a re-plan because the estimate was within its
            uncertainty of the reference (:attr:`MPCOptions.trigger`).
    """

    solve_times: list[float] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)
    failures: int = 0
    late: int = 0
    skipped: int = 0


class MPCController:
    """Re-plans the current swing at a fixed rate; TVLQR gains between re-plans.

    Attributes:
        plan: The last adopted re-plan of the current phase (None: TVLQR on the plan).

    Args:
        tvlqr: The plan's TVLQR controller (references, gains, fallback).
        options: Re-plan settings.
    """

    def __init__(self, tvlqr: TVLQRController, options: MPCOptions | None = None) -> None:
        if tvlqr.open_loop:
            raise InvalidParameter("MPC needs the closed-loop TVLQR controller of the plan")
        self.tvlqr, self.opt = tvlqr, options or MPCOptions()
        self.stats = MPCStats()
        self._nlps: dict[int, tuple[NLP, PhaseBlock, NDArray[np.float64],
                                    NDArray[np.float64]]] = {}
        self._phase, self._s, self._next = -1, np.inf, 0.0
        self.plan: PhaseResult | None = None
        self._t0 = 0.0
        self._covariance: NDArray[np.float64] | None = None

    def observe_covariance(self, covariance: NDArray[np.float64]) -> None:
        """Take the covariance of the next state estimate [rad^2, (rad/s)^2].

        Called by :class:`~monkeybar_pin.tracking.estimation.Filtered` before every
        :meth:`control`; it gates the re-plans (:attr:`MPCOptions.trigger`).
        """
        self._covariance = np.asarray(covariance, dtype=float)

    @property
    def n_phases(self) -> int:
        """Number of phases."""
        return self.tvlqr.n_phases

    def start_state(self, p: int = 0) -> NDArray[np.float64]:
        """Planned state at the start of phase ``p``."""
        return self.tvlqr.start_state(p)

    def _problem(self, p: int) -> tuple[NLP, PhaseBlock, NDArray[np.float64],
                                        NDArray[np.float64]]:
        """The re-plan NLP of phase ``p`` (built once) and its state bounds."""
        if p not in self._nlps:
            ref = self.tvlqr.phases[p]
            x0 = ref(0.0)[0]
            nq = ref.robot.nq
            rest = CATCH_EDGES[self.opt.catch].rest_required
            spec = PhaseSpec(ref.robot, tuple(ref.target), self._knots(p),
                             (x0[:nq], x0[nq:]),
                             end_at_rest=rest and self.opt.catch_speed is None, index=p)
            nlp, block = build_phase(spec, Transcription(weights=_NO_COST))
            if rest and self.opt.catch_speed is not None:
                constrain_catch_speed(nlp, block, self.opt.catch_speed, "mpc")
            self._tracking_cost(nlp, block)
            b, blk = nlp.bounds(), nlp.block(f"{block.prefix}/x")
            self._nlps[p] = (nlp, block, blk.take(b["lbx"]).copy(), blk.take(b["ubx"]).copy())
        return self._nlps[p]

    def _tracking_cost(self, nlp: NLP, block: PhaseBlock) -> None:
        """Add ``1/2 sum |x_k - x_ref|^2_Q + |u_k - u_ref|^2_R`` (the TVLQR weights)."""
        n, pre, w = block.spec.knots, block.prefix, self.tvlqr.weights
        nx, nu = block.X.shape[1], block.U.shape[1]
        wq, wr = ca.DM(np.tile(w.q, (n, 1))), ca.DM(np.tile(w.r, (n, 1)))
        p_x = nlp.parameter(f"{pre}/x_ref", n, nx)
        p_u = nlp.parameter(f"{pre}/u_ref", n, nu)
        cost = ca.sum1(ca.sum2(wq * (block.X - p_x) ** 2)) + ca.sum1(ca.sum2(
            wr * (block.U - p_u) ** 2))
        if block.Um is not None:
            p_um = nlp.parameter(f"{pre}/um_ref", n - 1, nu)
            cost += ca.sum1(ca.sum2(wr[1:, :] * (block.Um - p_um) ** 2))
        nlp.minimize(0.5 * cost)
        nlp.structure.append(("mpc_tracking", n, tuple(w.q), tuple(w.r)))

    def _knots(self, p: int) -> int:
        """Knots of the re-plans of phase ``p``."""
        return self.opt.knots or len(self.tvlqr.phases[p].knots)

    def _guess(self, p: int, s: float, x: NDArray[np.float64], remaining: float) -> WarmStart:
        """Warm start on the new knots: the last re-plan, or the plan, shifted to ``s``."""
        n = self._knots(p)
        t = np.linspace(0.0, remaining, n)
        mid = 0.5 * (t[:-1] + t[1:])
        plan = self.plan
        if plan is not None:
            def at(tau: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
                assert plan is not None
                q, v, u = sample_result(plan, min(s - self._t0 + tau, plan.duration))
                return np.concatenate([q, v]), u
        else:
            def at(tau: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
                return self.tvlqr.phases[p](s + tau)
        pts = [at(tk) for tk in t]
        X = np.array([xk for xk, _ in pts])
        X[0] = x
        return WarmStart(X, np.array([uk for _, uk in pts]), np.array([at(m)[1] for m in mid]),
                         np.diff(t))

    def _reference(self, p: int, s: float, remaining: float) -> tuple[NDArray[np.float64], ...]:
        """The plan at the re-plan's knots and midpoints: ``(x_ref, u_ref, um_ref)``."""
        ref = self.tvlqr.phases[p]
        t = s + np.linspace(0.0, remaining, self._knots(p))
        pts = [ref(tk) for tk in np.r_[t, 0.5 * (t[:-1] + t[1:])]]
        n = len(t)
        return (np.array([x for x, _ in pts[:n]]), np.array([u for _, u in pts[:n]]),
                np.array([u for _, u in pts[n:]]))

    def _solve(self, nlp: NLP) -> tuple[NDArray[np.float64], SolveReport] | None:
        """Solve with the cap; the capped iterate if feasible enough; None on failure."""
        try:
            return solve_nlp(nlp, self.opt.solver(), name="mpc")
        except PlanningFailed as err:
            report = SolveReport(**err.stats["report"])
            if report.max_violation <= self.opt.max_violation:
                return np.asarray(err.best_iterate, dtype=float), report
            return None

    def _remaining(self, p: int, s: float) -> float:
        """Time [s] from phase time ``s`` to the catch of the tracked reference."""
        end = (self._t0 + self.plan.duration if self.plan is not None
               else self.tvlqr.phases[p].duration)
        return end - s

    def _in_window(self, remaining: float) -> bool:
        """Whether a re-plan is due with ``remaining`` [s] to the catch."""
        return remaining >= self.opt.min_horizon and (self.opt.window is None
                                                      or remaining <= self.opt.window)

    def replan(self, p: int, s: float, x: ArrayLike) -> bool:
        """Re-plan phase ``p`` from state ``x`` at phase time ``s`` [s]; True if adopted."""
        x = np.asarray(x, dtype=float)
        remaining = self._remaining(p, s)
        if not self._in_window(remaining):
            return False
        nlp, block, lb, ub = self._problem(p)
        n, pre = self._knots(p), block.prefix
        dt = remaining / (n - 1)
        lb, ub = lb.copy(), ub.copy()
        lb[0] = ub[0] = x
        nlp.set_bounds(f"{pre}/x", lb, ub)
        nlp.set_bounds(f"{pre}/h", dt / 2, 2 * dt)
        nlp.set_parameter(f"{pre}/dt_goal", dt)
        nlp.set_parameter(f"{pre}/steps", np.full(n - 1, dt))
        warm = self._guess(p, s, x, remaining)
        warm_guess(nlp, block, warm)
        reference = self._reference(p, s, remaining)
        for name, value in zip(("x_ref", "u_ref", "um_ref"), reference, strict=False):
            nlp.set_parameter(f"{pre}/{name}", value)
        t0 = time.perf_counter()
        solved = self._solve(nlp)
        wall = time.perf_counter() - t0
        self.stats.solve_times.append(wall)
        if solved is None:
            self.stats.failures += 1
            return False
        w, report = solved
        self.stats.iterations.append(report.iterations)
        if self.opt.budget is not None and wall > self.opt.budget:
            self.stats.late += 1
            return False
        self.plan, self._t0 = self._result(nlp, block, w, report), s
        return True

    def _result(self, nlp: NLP, block: PhaseBlock, w: NDArray[np.float64],
                report: SolveReport) -> PhaseResult:
        """The re-plan as a :class:`PhaseResult` (knot accelerations by ABA)."""
        robot, pre = block.spec.robot, block.prefix
        X, U = nlp.block(f"{pre}/x").take(w), nlp.block(f"{pre}/u").take(w)
        Um = nlp.block(f"{pre}/um").take(w) if block.Um is not None else None
        h = nlp.block(f"{pre}/h").take(w).ravel()
        nq, data = robot.nq, robot.model.createData()
        A = np.array([pin.aba(robot.model, data, xk[:nq], xk[nq:], robot.actuation @ uk)
                      for xk, uk in zip(X, U, strict=True)])
        return PhaseResult(block.spec, block.scheme.name, np.r_[0.0, np.cumsum(h)], X[:, :nq],
                           X[:, nq:], A, U, Um, h, report, None)

    def _deviation(self, p: int, s: float, x: NDArray[np.float64],
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(e, u)``: the state minus the tracked reference at ``s``, and its torque."""
        if self.plan is None:
            xr, u = self.tvlqr.phases[p](s)
        else:
            q, v, u = sample_result(self.plan, min(max(s - self._t0, 0.0),
                                                   self.plan.duration))
            xr = np.concatenate([q, v])
        e = x - xr
        nq = self.tvlqr.phases[p].robot.nq
        e[:nq] = wrap_angle(e[:nq])
        return e, u

    def _significant(self, p: int, s: float, x: NDArray[np.float64]) -> bool:
        """Whether the estimate is further from the reference than its uncertainty."""
        P, trigger = self._covariance, self.opt.trigger
        if P is None or trigger is None:
            return True
        e = self._deviation(p, s, x)[0]
        return float(e @ np.linalg.solve(P, e)) > trigger

    def control(self, p: int, s: float, x: ArrayLike) -> NDArray[np.float64]:
        """Torque [N m] at phase time ``s`` [s] and (estimated) state ``x``."""
        x = np.asarray(x, dtype=float)
        if p != self._phase or s < self._s:
            self.plan, self._next, self._t0 = None, 0.0, 0.0
        self._phase, self._s = p, s
        if s >= self._next - 1e-9:
            if self._in_window(self._remaining(p, s)):
                if self._significant(p, s, x):
                    self.replan(p, s, x)
                else:
                    self.stats.skipped += 1
            self._next = s + self.opt.period
        if self.plan is None:
            return self.tvlqr.control(p, s, x)
        plan, ref = self.plan, self.tvlqr.phases[p]
        e, u = self._deviation(p, s, x)
        s_nominal = max(ref.duration - (self._t0 + plan.duration - s), 0.0)
        return u - self.tvlqr.gain(p, s_nominal) @ e
