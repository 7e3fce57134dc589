"""Path and catch terms checked on the re-integrated motion, and where a hand caught.

:func:`verify_path` re-integrates a phase interval by interval (as
:func:`~monkeybar_pin.ocp.result.verify.verify_phase`) and evaluates its path terms at samples
1 ms apart and its catch terms at the re-integrated catch; :func:`path_ratios` gives the
worst violation per interval, which mesh refinement splits. :func:`hand_target` and
:func:`catch_offset` say where a phase's hand must end and where it caught when a
catch box on position replaced ``hand = bar``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin.ocp.result.reintegrate import reintegrate
from monkeybar_pin.ocp.transcription.schemes import get_scheme
from monkeybar_pin.ocp.transcription.term_nlp import term_function
from monkeybar_pin.ocp.transcription.terms import CATCH_KINDS, CONSTRAINT_KINDS, Term, grip_terms
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.parametric import link_parameters


def phase_arrays(q: ArrayLike, v: ArrayLike, tau: ArrayLike, h: ArrayLike,
                 tau_mid: ArrayLike | None) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                     NDArray[np.float64], NDArray[np.float64],
                                                     NDArray[np.float64] | None]:
    """A phase's knot arrays as float arrays.

    ``q``, ``v``, ``tau`` and ``tau_mid`` 2-D (one row per knot or interval), ``h`` 1-D.
    """
    q, v, tau = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, v, tau))
    um = None if tau_mid is None else np.atleast_2d(np.asarray(tau_mid, dtype=float))
    return q, v, tau, np.asarray(h, dtype=float).ravel(), um

def hand_target(spec: Any, q_end: ArrayLike) -> NDArray[np.float64]:
    """Where a phase's free hand must end, relative to its gripping bar (x, z) [m].

    The target bar, unless a ``"grip"`` term (a catch box on position) replaces the
    phase's ``hand = target``: then the planned hand itself, whose box is checked on
    the re-integrated catch by :func:`verify_path`.
    """
    if not grip_terms(spec.terms):
        return np.asarray(spec.target, dtype=float)
    robot = spec.robot
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.asarray(q_end, dtype=float))
    hand = data.oMf[robot.frame_id(robot.free_hand_frame)].translation
    return np.asarray(robot.plane.to_plane(hand), dtype=float)


def catch_offset(spec: Any, q_end: ArrayLike) -> NDArray[np.float64]:
    """Where a phase's hand caught relative to its target bar (x, z) [m] (0 on the bar)."""
    if not grip_terms(spec.terms):
        return np.zeros(2)
    return hand_target(spec, q_end) - np.asarray(spec.target, dtype=float)


PATH_SAMPLE = 1e-3
"""Spacing of the samples at which path constraints are checked between knots [s]."""


@dataclass(frozen=True)
class PathReport:
    """A path (or catch) constraint checked on a phase's re-integrated motion.

    Attributes:
        term: The term's name.
        phase: The phase index.
        worst_violation: Largest distance outside the bounds over all samples and
            outputs [units of the term's output] (0 when it holds).
        time: Phase time of the worst sample [s].
        tolerance: The violation tolerated at that output.
        samples: Number of samples checked.
    """

    term: str
    phase: int
    worst_violation: float
    time: float
    tolerance: float
    samples: int

    @property
    def holds(self) -> bool:
        """Whether the constraint holds within its tolerance everywhere."""
        return self.worst_violation <= self.tolerance

    def to_dict(self) -> dict[str, object]:
        """JSON-serialisable form."""
        return {**asdict(self), "holds": self.holds}


def reintegrated_samples(robot: Robot, scheme: str, q: ArrayLike, v: ArrayLike, tau: ArrayLike,
                         h: ArrayLike, tau_mid: ArrayLike | None = None,
                         step: float = PATH_SAMPLE, rtol: float = 1e-10, atol: float = 1e-10,
                         ) -> tuple[NDArray[np.float64], ...]:
    """The phase re-integrated interval by interval, sampled (see :func:`_samples`).

    Returns:
        ``(t, q, v, tau, h)``: sample times from the phase start [s], angles [rad],
        velocities [rad/s], torques [N m] and the sample's interval step [s], one
        row per sample.
    """
    return _samples(robot, scheme, q, v, tau, h, tau_mid, step, rtol, atol)[:5]


def _samples(robot: Robot, scheme: str, q: ArrayLike, v: ArrayLike, tau: ArrayLike,
             h: ArrayLike, tau_mid: ArrayLike | None = None, step: float = PATH_SAMPLE,
             rtol: float = 1e-10, atol: float = 1e-10) -> tuple[NDArray[np.float64], ...]:
    """The phase re-integrated interval by interval (as :func:`verify_phase`), sampled.

    Each interval starts from its knot and is integrated with the planned torque on
    ``pinocchio.aba``; samples are at most ``step`` [s] apart, both ends included.

    Returns:
        ``(t, q, v, tau, h, k)``: as :func:`reintegrated_samples`, and each sample's
        interval index.
    """
    sch = get_scheme(scheme)
    q, v, tau, h, um = phase_arrays(q, v, tau, h, tau_mid)
    x = np.hstack([q, v])
    nq = robot.nq
    run = reintegrate(robot.model, np.asarray(robot.actuation, dtype=float), sch, x, tau, h, um,
                      rtol, atol, dense=True)
    assert run.state is not None
    out: list[list[Any]] = [[], [], [], [], [], []]
    t0 = 0.0
    for k in range(len(h)):
        umk = um[k] if um is not None else None
        s = np.linspace(0.0, h[k], max(2, math.ceil(h[k] / step) + 1))
        xs = run.state(k, s)
        torque = np.asarray(sch.torque(s[:, None], h[k], tau[k], tau[k + 1], umk))
        for col, vals in zip(out, (t0 + s, xs[:, :nq], xs[:, nq:], torque,
                                   np.full(len(s), h[k]), np.full(len(s), k)), strict=True):
            col.append(vals)
        t0 += h[k]
    return tuple(np.concatenate(c) for c in out)


def verify_path(spec: Any, scheme: str, q: ArrayLike, v: ArrayLike, tau: ArrayLike, h: ArrayLike,
                tau_mid: ArrayLike | None = None, step: float = PATH_SAMPLE) -> list[PathReport]:
    """Check ``spec``'s path and catch terms on the re-integrated motion.

    Path terms are evaluated at samples at most ``step`` [s] apart on every interval
    (re-integrated from its knot, as :func:`verify_phase`); catch terms at the end
    of the re-integrated last interval.

    Args:
        spec: The phase (a :class:`~monkeybar_pin.ocp.transcription.dircol.PhaseSpec` with
            ``terms``).
        scheme: Collocation scheme name.
        q: Knot angles, N x nq [rad].
        v: Knot velocities, N x nv [rad/s].
        tau: Knot torques, N x nu [N m].
        h: Interval durations, N - 1 [s].
        tau_mid: Midpoint torques, (N - 1) x nu [N m], or ``None``.
        step: Largest sample spacing [s].

    Returns:
        One report per path or catch term of the phase (none without such terms).
    """
    terms: list[Term] = [t for t in spec.terms if t.kind in CONSTRAINT_KINDS]
    if not terms:
        return []
    samples = _samples(spec.robot, scheme, q, v, tau, h, tau_mid, step)
    reports = []
    for term, t, viol, tol in _violations(spec, terms, samples):
        row, col = np.unravel_index(int(np.argmax(viol / tol[:, None])), viol.shape)
        reports.append(PathReport(term.name, spec.index, float(viol[row, col]), float(t[col]),
                                  float(tol[row]), len(t)))
    return reports


def _violations(spec: Any, terms: Sequence[Term], samples: tuple[NDArray[np.float64], ...],
                signed: bool = False,
                ) -> list[tuple[Term, NDArray[np.float64], NDArray[np.float64],
                                NDArray[np.float64]]]:
    """Per term: its sample times, violations (rows x samples) and tolerances per row.

    Path terms at every sample, catch terms at the last one, start terms at the
    first; ``signed`` keeps the
    distances inside the bounds as negative numbers.
    """
    t, qs, vs, us, hs = samples[:5]
    bars = np.asarray(spec.bars, dtype=float).reshape(len(spec.bars), 2)
    fixed = [link_parameters(spec.robot), np.asarray(spec.origin, dtype=float), bars,
             np.asarray(spec.target, dtype=float)]
    out = []
    for term in terms:
        f, rows = term_function(term, spec.robot, len(spec.bars))
        if rows == 0:
            continue
        rng = (slice(-1, None) if term.kind in CATCH_KINDS
               else slice(0, 1) if term.kind == "start" else slice(None))
        n = len(t[rng])
        g = np.asarray(f.map(n)(qs[rng].T, vs[rng].T, us[rng].T, hs[rng][None, :], *fixed))
        lo, hi = term.bounds(rows)
        viol = np.maximum(lo[:, None] - g, g - hi[:, None])
        viol = viol if signed else np.maximum(viol, 0.0)
        out.append((term, t[rng], np.where(np.isnan(g), np.inf, viol),
                    term.tolerance_for(rows)))
    return out


def path_ratios(spec: Any, scheme: str, q: ArrayLike, v: ArrayLike, tau: ArrayLike,
                h: ArrayLike, tau_mid: ArrayLike | None = None) -> tuple[float, ...]:
    """Per interval, the worst signed path-term violation over its tolerance.

    ``max(lower - f, f - upper) / tolerance`` on the re-integrated motion: negative
    inside the bounds, above 1 where a term is violated beyond its tolerance; ``()``
    for a phase without path terms. Mesh refinement splits the phase's intervals where
    a term is violated or active (:func:`~monkeybar_pin.ocp.result.verify.path_excess`): a
    constraint that holds at the nodes but not between them is refined, not refused.
    """
    terms = [t for t in spec.terms if t.kind == "path"]
    if not terms:
        return ()
    samples = _samples(spec.robot, scheme, q, v, tau, h, tau_mid)
    k = samples[5].astype(int)
    out = np.full(len(np.asarray(h).ravel()), -np.inf)
    for _, _, signed, tol in _violations(spec, terms, samples, signed=True):
        np.maximum.at(out, k, np.max(signed / tol[:, None], axis=0))
    return tuple(float(x) for x in out)
