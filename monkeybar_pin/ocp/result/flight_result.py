"""A solved flight phase: its arrays and their re-integration on numeric Pinocchio.

:func:`flight_result` reads a flight out of a solution of the NLP
(:func:`~monkeybar_pin.ocp.transcription.flight.extract_flight`) and re-integrates it
(:func:`~monkeybar_pin.ocp.result.verify.verify_flight`: ``pinocchio.aba`` on the
free-root model).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.ocp.result.verify import VerificationReport, verify_flight
from monkeybar_pin.ocp.transcription.flight import FlightBlock, FlightSpec, extract_flight
from monkeybar_pin.ocp.transcription.nlp import NLP
from monkeybar_pin.ocp.transcription.schemes import effort_of


@dataclass(frozen=True, eq=False)
class FlightResult:
    """A solved flight (the arrays of a swing's ``PhaseResult``, free-root sized).

    Attributes:
        spec: The flight.
        scheme: Collocation scheme name.
        time: Knot times from the flight's start, N [s].
        q: Free-root configurations ``[x, z, q]``, N x (nq + 2) [m, m, rad...].
        v: Free-root velocities, N x (nv + 2).
        a: Free-root accelerations, N x (nv + 2).
        tau: Knot torques, N x nu [N m].
        tau_mid: Midpoint torques, (N - 1) x nu, or ``None``.
        h: Steps, N - 1 [s].
        report: The solve's report.
        verification: Re-integration report, or ``None``.
        stages: Interior node ``[q, v, a]`` (Lobatto), or ``None``.
    """

    spec: FlightSpec
    scheme: str
    time: NDArray[np.float64]
    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]
    tau: NDArray[np.float64]
    tau_mid: NDArray[np.float64] | None
    h: NDArray[np.float64]
    report: Any
    verification: VerificationReport | None
    stages: NDArray[np.float64] | None = None

    @property
    def duration(self) -> float:
        """Flight duration [s]."""
        return float(self.h.sum())

    @property
    def effort(self) -> float:
        """Integral of tau^2 dt by the scheme's quadrature [N^2 m^2 s]."""
        return effort_of(self.tau, self.tau_mid, self.h)


def flight_result(nlp: NLP, block: FlightBlock, w: NDArray[np.float64], report: Any,
                  verify: bool = True) -> FlightResult:
    """The solved flight of ``block`` (re-integrated if ``verify``)."""
    arr = extract_flight(nlp, block, w)
    ver = None
    if verify:
        ver = verify_flight(block.spec.robot, block.scheme.name, arr["q"], arr["v"], arr["tau"],
                            arr["h"], block.spec.target, arr["tau_mid"])
    return FlightResult(block.spec, block.scheme.name, arr["time"], arr["q"], arr["v"],
                        arr["a"], arr["tau"], arr["tau_mid"], arr["h"], report, ver,
                        arr["stages"])
