"""Frozen problem descriptions: cost weights, transcription and solver options.

All are validated on construction and raise :class:`InvalidParameter` with the
offending value, so a bad option fails before any NLP is built.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from monkeybar_pin._checks import check_fields, check_finite_nonneg
from monkeybar_pin._fields import check_types, shown
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.transcription.ipopt_options import check_ipopt_options
from monkeybar_pin.ocp.transcription.schemes import SCHEME_NAMES

MAX_NLP_VARIABLES = 50_000
"""Largest NLP a plan may build [decision variables] (documented in ``docs/usage.md``).

For scale: the default plan (6 bars, Hermite-Simpson) has 760 variables; a
3-bar plan with 2000 knots per phase (28,000 variables) takes 1.2 s and 40 MB to
transcribe before IPOPT starts, and the 1000-bar plan (140,000 variables) ran out
of memory after minutes.
"""

SchemeName = str
"""A collocation scheme's name: a key of :data:`monkeybar_pin.ocp.transcription.schemes.SCHEMES`."""
TimeMode = Literal["per_interval", "shared"]
Objective = Literal["quadratic", "min_time", "effort"]
DynamicsForm = Literal["explicit", "implicit"]
GuessKind = Literal["noise", "linear"]


@dataclass(frozen=True)
class CostWeights:
    """Weights of the paper's quadratic cost (eq. 12) and of the alternatives.

    A weight left ``None`` comes from the robot's scales when the plan is set up
    (:func:`monkeybar_pin.ocp.planning.scales.resolved`): the paper's weights (1, 0.1, 0.01,
    100, 0, 0) rescaled to the robot's step and torque scale, which gives exactly
    those numbers for the paper's 1 m, 25 N m robot. A number is used as given.

    The quadratic objective is
    ``sum_k 1/2 (q_k^T Q_q q_k + v_k^T Q_v v_k + R_tau |tau_k|^2 + R_dt (h_k - dt_goal)^2)
    + 1/2 x_N^T Q_f x_N``; ``min_time`` minimises the duration [s] plus
    ``R_tau`` times the effort; ``effort`` minimises ``int tau^2 dt`` plus the dt term.

    Attributes:
        q: State weight on joint angles [1/rad^2].
        v: State weight on joint velocities [s^2/rad^2].
        tau: Torque weight R_tau [1/(N m)^2].
        dt: Time-step drift weight R_dt [1/s^2].
        qf: Terminal weight on the final angles [1/rad^2].
        vf: Terminal weight on the final velocities [s^2/rad^2].
    """

    q: float | None = None
    v: float | None = None
    tau: float | None = None
    dt: float | None = None
    qf: float | None = None
    vf: float | None = None

    def __post_init__(self) -> None:
        check_types(self)
        given = tuple(n for n in ("q", "v", "tau", "dt", "qf", "vf")
                      if getattr(self, n) is not None)
        check_fields(self, given, check_finite_nonneg, "CostWeights")

    def values(self) -> list[float]:
        """``[q, v, tau, dt, qf, vf]`` as numbers.

        Raises:
            InvalidParameter: If a weight is still ``None`` (not yet resolved for a robot).
        """
        out = [self.q, self.v, self.tau, self.dt, self.qf, self.vf]
        if any(x is None for x in out):
            raise InvalidParameter("CostWeights has unset weights: resolve them for the "
                                   "robot first (monkeybar_pin.ocp.planning.scales.resolved)")
        return [float(x) for x in out if x is not None]


@dataclass(frozen=True)
class Transcription:
    """How a phase becomes an NLP.

    Attributes:
        scheme: ``"hermite_simpson"`` (the paper's DIRCOL), ``"trapezoidal"``
            or ``"lobatto5"`` (Hermite-Simpson's knots and torques, the dynamics
            collocated at five Lobatto nodes per interval: order 8 instead of 4);
            ``None`` (default): from the robot's scales (Hermite-Simpson unless
            the robot's fastest motion needs Lobatto, :mod:`monkeybar_pin.ocp.planning.scales`).
        time_mode: ``"per_interval"`` (a time step per interval, the paper) or
            ``"shared"`` (one phase duration split evenly).
        objective: ``"quadratic"`` (eq. 12), ``"min_time"`` or ``"effort"``.
        dynamics: ``"explicit"`` (ABA, ``xdot = f(x, u)``) or ``"implicit"``
            (accelerations as variables with ``M(q) a + b(q, v) = S tau``).
        dt_goal: Nominal time step [s]; steps are bounded to [dt_goal/2, 2 dt_goal].
            ``None`` (default): from the robot's pendulum period and torques
            (50 ms for the paper's robot, :mod:`monkeybar_pin.ocp.planning.scales`).
        weights: Cost weights.
        joint_limits: Enforce the URDF joint position limits (of the joints that have
            a range: ``lower = upper = 0`` reads as no limit).
        velocity_limits: Enforce the URDF joint velocity limits (``<limit velocity>``
            [rad/s]; a limit of 0 means none).
        max_speed: Bound on every joint speed [rad/s] (e.g. a motor's safe speed),
            or ``None``; with ``velocity_limits`` the tighter bound holds.
        clearance: Minimum distance between the moving hand and every bar except
            the target [m]; 0 disables the constraint.
    """

    scheme: SchemeName | None = None
    time_mode: TimeMode = "per_interval"
    objective: Objective = "quadratic"
    dynamics: DynamicsForm = "explicit"
    dt_goal: float | None = None
    weights: CostWeights = field(default_factory=CostWeights)
    joint_limits: bool = False
    velocity_limits: bool = False
    max_speed: float | None = None
    clearance: float = 0.0

    @property
    def step(self) -> float:
        """The nominal step [s] (``dt_goal``) of a transcription resolved for a robot.

        Raises:
            InvalidParameter: If ``dt_goal`` is still ``None``.
        """
        if self.dt_goal is None:
            raise InvalidParameter("Transcription.dt_goal is unset: resolve it for the robot "
                                   "first (monkeybar_pin.ocp.planning.scales.resolved)")
        return float(self.dt_goal)

    @property
    def scheme_name(self) -> str:
        """The collocation scheme of a transcription resolved for a robot.

        Raises:
            InvalidParameter: If ``scheme`` is still ``None``.
        """
        if self.scheme is None:
            raise InvalidParameter("Transcription.scheme is unset: resolve it for the robot "
                                   "first (monkeybar_pin.ocp.planning.scales.resolved)")
        return self.scheme

    def __post_init__(self) -> None:
        check_types(self)
        choices = {"scheme": SCHEME_NAMES,
                   "time_mode": ("per_interval", "shared"),
                   "objective": ("quadratic", "min_time", "effort"),
                   "dynamics": ("explicit", "implicit")}
        for name, allowed in choices.items():
            if name == "scheme" and self.scheme is None:
                continue
            if getattr(self, name) not in allowed:
                raise InvalidParameter(
                    f"Transcription.{name} must be one of {allowed}, got {getattr(self, name)!r}")
        if self.dt_goal is not None and not (
                isinstance(self.dt_goal, (int, float)) and math.isfinite(self.dt_goal)
                and self.dt_goal > 0):
            raise InvalidParameter(
                f"dt_goal must be a positive time step [s], got {self.dt_goal!r}")
        if not isinstance(self.weights, CostWeights):
            raise InvalidParameter("Transcription.weights must be a CostWeights")
        check_finite_nonneg("", "clearance", self.clearance)
        if self.max_speed is not None and not (isinstance(self.max_speed, (int, float))
                                               and self.max_speed > 0):
            raise InvalidParameter(
                f"max_speed must be a positive speed [rad/s] or None, got {self.max_speed!r}")


@dataclass(frozen=True)
class SolverOptions:
    """IPOPT settings passed through ``casadi.nlpsol``.

    Attributes:
        max_iter: IPOPT iteration limit.
        tol: IPOPT convergence tolerance.
        print_level: IPOPT verbosity (0 silent, 5 full log).
        ipopt: Further IPOPT options, checked against IPOPT's own option list (name,
            type, range, valid values) and then passed through.
        verify: Re-integrate every solution (``verify``) and store the report.
        codegen: Compile the NLP functions to C with the system compiler (cached on
            disk by content); falls back to the interpreted path without a compiler.
    """

    max_iter: int = 500
    tol: float = 1e-8
    print_level: int = 0
    ipopt: Mapping[str, Any] = field(default_factory=dict)
    verify: bool = True
    codegen: bool = False

    def __post_init__(self) -> None:
        check_types(self)
        if self.max_iter < 1:
            raise InvalidParameter(f"max_iter must be a positive integer, got {self.max_iter}")
        if not 0 < self.tol < math.inf:
            raise InvalidParameter(f"tol must be > 0 and finite, got {shown(self.tol)}")
        if not 0 <= self.print_level <= 12:
            raise InvalidParameter(
                f"print_level must be an integer from 0 (silent) to 12, got {self.print_level}")
        if self.ipopt:  # IPOPT's option list is read only when there is something to check
            checked = check_ipopt_options("SolverOptions.ipopt", self.ipopt)
            object.__setattr__(self, "ipopt", checked)

    def nlpsol_options(self) -> dict[str, Any]:
        """Options dictionary for ``casadi.nlpsol("ipopt")``."""
        ipopt = {"max_iter": self.max_iter, "tol": self.tol, "print_level": self.print_level,
                 "hessian_approximation": "exact", "sb": "yes", "mu_strategy": "adaptive"}
        ipopt.update(self.ipopt)
        return {"ipopt": ipopt, "print_time": False, "expand": True,
                "error_on_fail": False}
