"""monkeybar_pin: model-driven trajectory optimisation for brachiating robots.

Data flow: URDF -> :func:`load_robot` (``robot``) -> ``robot.dynamics.dynamics_of``
(Pinocchio on CasADi symbols through the compiled bridge) -> :func:`build_graph`
and :func:`build_traverse` (``ocp``: phase graph, NLP) -> IPOPT -> :class:`Trajectory`
(verified) -> tracking (``tracking``), viewer and plots (``viz``, imported on demand).
See ``docs/design.md``.
"""

from monkeybar_pin.errors import (
    BridgeError,
    FrameNotFound,
    InvalidParameter,
    MonkeybarError,
    PlanningFailed,
    RobotDescriptionError,
    ScenarioError,
    UnreachableBar,
)
from monkeybar_pin.io.scenario import load_scenario
from monkeybar_pin.ocp.planning.graph import TraverseSpec, build_graph, build_traverse
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.phase import PhaseResult, solve_phase
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.result.verify import VerificationReport, verify_phase, verify_trajectory
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.ocp.transcription.edges import ImpactCatch, RestCatch
from monkeybar_pin.ocp.transcription.problem import CostWeights, SolverOptions, Transcription
from monkeybar_pin.robot.editing import edit_robot, edit_urdf
from monkeybar_pin.robot.model import (
    Robot,
    acromonk_robot,
    load_robot,
    nominal_robot,
    ricmonk_robot,
)
from monkeybar_pin.robot.rerooting import RootSwap, reroot
from monkeybar_pin.tracking.mpc import MPCController, MPCOptions
from monkeybar_pin.tracking.perturb import PerturbationSpec, RobustnessReport, monte_carlo
from monkeybar_pin.tracking.simulate import Plant, SimOptions, SimResult, simulate
from monkeybar_pin.tracking.tvlqr import TrackingWeights, TVLQRController, open_loop_controller

__version__ = "0.1.0"

__all__ = [
    "BarLayout",
    "BridgeError",
    "CostWeights",
    "FrameNotFound",
    "ImpactCatch",
    "InvalidParameter",
    "MPCController",
    "MPCOptions",
    "MonkeybarError",
    "PerturbationSpec",
    "PhaseResult",
    "PhaseSpec",
    "PlanningFailed",
    "Plant",
    "RestCatch",
    "Robot",
    "RobotDescriptionError",
    "RobustnessReport",
    "RootSwap",
    "ScenarioError",
    "SimOptions",
    "SimResult",
    "SolverOptions",
    "TVLQRController",
    "TrackingWeights",
    "Trajectory",
    "Transcription",
    "TraverseSpec",
    "UnreachableBar",
    "VerificationReport",
    "__version__",
    "acromonk_robot",
    "ricmonk_robot",
    "build_graph",
    "build_traverse",
    "edit_robot",
    "edit_urdf",
    "load_robot",
    "load_scenario",
    "monte_carlo",
    "nominal_robot",
    "open_loop_controller",
    "plan_traverse",
    "reroot",
    "simulate",
    "solve_phase",
    "verify_phase",
    "verify_trajectory",
]
