"""Field-type checks of the frozen specs: a wrong type fails at construction, naming it."""

from __future__ import annotations

import numpy as np
import pytest

from monkeybar_pin import (
    BarLayout,
    CostWeights,
    InvalidParameter,
    PerturbationSpec,
    PhaseSpec,
    SimOptions,
    SolverOptions,
    Transcription,
    TraverseSpec,
)
from monkeybar_pin._fields import shown
from monkeybar_pin.robot.model import Robot

LAYOUT = BarLayout.equal(1.5, 3)


@pytest.mark.parametrize("make,message", [
    (lambda r: TraverseSpec("robot", LAYOUT),  # type: ignore[arg-type]
     "TraverseSpec.robot must be a Robot, got str 'robot'"),
    (lambda r: TraverseSpec(r, [(0, 0), (1.5, 0)]),  # type: ignore[arg-type]
     "TraverseSpec.layout must be a BarLayout, got list"),
    (lambda r: TraverseSpec(r, LAYOUT, transcription="lobatto5"),  # type: ignore[arg-type]
     "TraverseSpec.transcription must be a Transcription, got str 'lobatto5'"),
    (lambda r: TraverseSpec(r, LAYOUT, solver={"max_iter": 5}),  # type: ignore[arg-type]
     "TraverseSpec.solver must be a SolverOptions, got dict {'max_iter': 5}"),
    (lambda r: TraverseSpec(r, LAYOUT, swing_knots=20.5),  # type: ignore[arg-type]
     "TraverseSpec.swing_knots must be an integer, got float 20.5"),
    (lambda r: TraverseSpec(r, LAYOUT, max_impulse="2"),  # type: ignore[arg-type]
     "TraverseSpec.max_impulse must be a number or None, got str '2'"),
    (lambda r: TraverseSpec(r, LAYOUT, mode="parallel"),  # type: ignore[arg-type]
     "TraverseSpec.mode must be one of ('graph', 'sequential'), got 'parallel'"),
    (lambda r: SolverOptions(tol="1e-8"),  # type: ignore[arg-type]
     "SolverOptions.tol must be a number, got str '1e-8'"),
    (lambda r: SolverOptions(max_iter=True),
     "SolverOptions.max_iter must be an integer, got bool True"),
    (lambda r: SolverOptions(verify=1),  # type: ignore[arg-type]
     "SolverOptions.verify must be a boolean, got int 1"),
    (lambda r: Transcription(weights={"q": 1.0}),  # type: ignore[arg-type]
     "Transcription.weights must be a CostWeights, got dict"),
    (lambda r: Transcription(dt_goal="0.05"),  # type: ignore[arg-type]
     "Transcription.dt_goal must be a number or None, got str '0.05'"),
    (lambda r: CostWeights(q="1"),  # type: ignore[arg-type]
     "CostWeights.q must be a number or None, got str '1'"),
    (lambda r: PhaseSpec(r, (1.5, 0.0), knots="20"),  # type: ignore[arg-type]
     "PhaseSpec.knots must be an integer, got str '20'"),
    (lambda r: PhaseSpec("r", (1.5, 0.0)),  # type: ignore[arg-type]
     "PhaseSpec.robot must be a Robot, got str 'r'"),
    (lambda r: BarLayout("0 0 1.5 0"),  # type: ignore[arg-type]
     "BarLayout.bars must be an array, got str '0 0 1.5 0'"),
    (lambda r: PerturbationSpec(mass_error="10%"),  # type: ignore[arg-type]
     "PerturbationSpec.mass_error must be a number, got str '10%'"),
    (lambda r: SimOptions(method=45),  # type: ignore[arg-type]
     "SimOptions.method must be a string, got int 45"),
])
def test_wrong_type_fails_at_construction(make, message: str, robot: Robot) -> None:
    """Each frozen spec names the field, its expected type and the value given."""
    with pytest.raises(InvalidParameter) as err:
        make(robot)
    assert str(err.value).startswith(message)


def test_numpy_numbers_are_numbers(robot: Robot) -> None:
    """numpy scalars and arrays pass where plain numbers and sequences do."""
    spec = TraverseSpec(robot, BarLayout(np.array([[0.0, 0.0], [1.5, 0.0]])),
                        swing_up_knots=np.int64(25), max_impulse=np.float64(3.0))
    assert spec.swing_up_knots == 25
    assert PhaseSpec(robot, np.array([1.5, 0.0]), knots=np.int32(12)).knots == 12


@pytest.mark.parametrize("make,message", [
    (lambda: CostWeights(q=np.float64("nan")), "CostWeights.q must be a finite number >= 0, "
                                               "got nan"),
    (lambda: SimOptions(rtol=float("inf")), "SimOptions.rtol must be a finite number, got inf"),
    (lambda: PerturbationSpec(damping=float("inf")),
     "PerturbationSpec.damping must be a finite number, got inf"),
    (lambda: SolverOptions(tol=float("nan")), "tol must be > 0 and finite, got nan"),
    (lambda: SolverOptions(print_level=13), "print_level must be an integer from 0"),
])
def test_non_finite_values_are_refused(make, message: str) -> None:
    """NaN and inf are refused and shown as plain "nan" / "inf", never np.float64(nan)."""
    with pytest.raises(InvalidParameter) as err:
        make()
    assert str(err.value).startswith(message)
    assert "np.float64" not in str(err.value)


def test_negative_seed_is_refused(robot: Robot) -> None:
    """A negative noise seed fails at construction (numpy would refuse it mid-plan)."""
    with pytest.raises(InvalidParameter, match="seed must be an integer >= 0, got -5"):
        TraverseSpec(robot, LAYOUT, guess="noise", seed=-5)


def test_shown_prints_numpy_values_plainly() -> None:
    """Messages show numpy scalars as Python numbers and cut long values."""
    assert shown(np.float64("nan")) == "nan"
    assert shown((np.float64(1.5), [np.int64(2)])) == "(1.5, [2])"
    assert len(shown("x" * 500)) == 80
