"""monkeybar_pin: model-driven trajectory optimisation for brachiating robots.

Data flow: URDF -> :func:`load_robot` (``robot``) -> ``robot.dynamics.dynamics_of``
(Pinocchio on CasADi symbols through the compiled bridge) -> :func:`build_graph`
and :func:`build_traverse` (``ocp``: phase graph, NLP) -> IPOPT -> :class:`Trajectory`
(verified) -> tracking (``tracking``), viewer and plots (``viz``, imported on demand).
See ``docs/design.md``.
"""

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names below, for type checkers; at run time each loads on first use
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

_WHERE = {  # public name -> the module that defines it
    "BridgeError": "monkeybar_pin.errors",
    "FrameNotFound": "monkeybar_pin.errors",
    "InvalidParameter": "monkeybar_pin.errors",
    "MonkeybarError": "monkeybar_pin.errors",
    "PlanningFailed": "monkeybar_pin.errors",
    "RobotDescriptionError": "monkeybar_pin.errors",
    "ScenarioError": "monkeybar_pin.errors",
    "UnreachableBar": "monkeybar_pin.errors",
    "load_scenario": "monkeybar_pin.io.scenario",
    "PhaseSpec": "monkeybar_pin.ocp.transcription.dircol",
    "ImpactCatch": "monkeybar_pin.ocp.transcription.edges",
    "RestCatch": "monkeybar_pin.ocp.transcription.edges",
    "TraverseSpec": "monkeybar_pin.ocp.planning.graph",
    "build_graph": "monkeybar_pin.ocp.planning.graph",
    "build_traverse": "monkeybar_pin.ocp.planning.graph",
    "BarLayout": "monkeybar_pin.ocp.planning.layout",
    "PhaseResult": "monkeybar_pin.ocp.planning.phase",
    "solve_phase": "monkeybar_pin.ocp.planning.phase",
    "plan_traverse": "monkeybar_pin.ocp.planning.planner",
    "CostWeights": "monkeybar_pin.ocp.transcription.problem",
    "SolverOptions": "monkeybar_pin.ocp.transcription.problem",
    "Transcription": "monkeybar_pin.ocp.transcription.problem",
    "Trajectory": "monkeybar_pin.ocp.result.trajectory",
    "VerificationReport": "monkeybar_pin.ocp.result.verify",
    "verify_phase": "monkeybar_pin.ocp.result.verify",
    "verify_trajectory": "monkeybar_pin.ocp.result.verify",
    "edit_robot": "monkeybar_pin.robot.editing",
    "edit_urdf": "monkeybar_pin.robot.editing",
    "Robot": "monkeybar_pin.robot.model",
    "acromonk_robot": "monkeybar_pin.robot.model",
    "load_robot": "monkeybar_pin.robot.model",
    "nominal_robot": "monkeybar_pin.robot.model",
    "ricmonk_robot": "monkeybar_pin.robot.model",
    "RootSwap": "monkeybar_pin.robot.rerooting",
    "reroot": "monkeybar_pin.robot.rerooting",
    "MPCController": "monkeybar_pin.tracking.mpc",
    "MPCOptions": "monkeybar_pin.tracking.mpc",
    "PerturbationSpec": "monkeybar_pin.tracking.perturb",
    "RobustnessReport": "monkeybar_pin.tracking.perturb",
    "monte_carlo": "monkeybar_pin.tracking.perturb",
    "Plant": "monkeybar_pin.tracking.simulate",
    "SimOptions": "monkeybar_pin.tracking.simulate",
    "SimResult": "monkeybar_pin.tracking.simulate",
    "simulate": "monkeybar_pin.tracking.simulate",
    "TrackingWeights": "monkeybar_pin.tracking.tvlqr",
    "TVLQRController": "monkeybar_pin.tracking.tvlqr",
    "open_loop_controller": "monkeybar_pin.tracking.tvlqr",
}
"""Where each public name lives. ``import monkeybar_pin`` (and so ``python -m
monkeybar_pin``, the command line) loads none of them: a name's module is imported
the first time the name is asked for (``monkeybar_pin.plan_traverse``, ``from
monkeybar_pin import Robot``), so the command's start-up pays only for what its
subcommand uses."""


def __getattr__(name: str) -> Any:
    """Import the module of public ``name`` on first use (PEP 562)."""
    where = _WHERE.get(name)
    if where is None:
        raise AttributeError(f"module 'monkeybar_pin' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(where), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_WHERE])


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
