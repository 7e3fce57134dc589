"""The phase graph: its NLP size estimate and the size guard."""

from __future__ import annotations

import pytest

from monkeybar_pin import BarLayout, Transcription, TraverseSpec, build_graph, build_traverse
from monkeybar_pin.errors import ProblemTooLarge
from monkeybar_pin.ocp.planning.graph import MAX_NLP_VARIABLES, nlp_size
from monkeybar_pin.robot.model import Robot


@pytest.mark.parametrize("scheme", ["hermite_simpson", "trapezoidal", "lobatto5"])
@pytest.mark.parametrize("time_mode", ["per_interval", "shared"])
def test_size_estimate_is_the_variable_count(scheme: str, time_mode: str, robot: Robot) -> None:
    """The estimate equals the decision variables build_traverse creates (explicit
    dynamics), and sequential mode counts its largest phase."""
    spec = TraverseSpec(robot, BarLayout.equal(1.5, 4), swing_up_knots=14, swing_knots=9,
                        transcription=Transcription(scheme=scheme, time_mode=time_mode))
    nlp, _ = build_traverse(spec)
    assert nlp_size(spec, [14, 9, 9]) == nlp.n_variables
    seq = TraverseSpec(robot, spec.layout, swing_up_knots=14, swing_knots=9, mode="sequential",
                       transcription=spec.transcription)
    single = TraverseSpec(robot, BarLayout.equal(1.5, 2), swing_up_knots=14,
                          transcription=spec.transcription)
    assert nlp_size(seq, [14, 9, 9]) == build_traverse(single)[0].n_variables


def test_too_large_is_refused_before_any_work(robot: Robot) -> None:
    """1000 bars in graph mode exceed the limit: ProblemTooLarge names size and limit."""
    spec = TraverseSpec(robot, BarLayout.equal(1.5, 1000))
    with pytest.raises(ProblemTooLarge) as err:
        build_graph(spec)
    assert err.value.variables == nlp_size(spec, [30] + [20] * 998) > MAX_NLP_VARIABLES
    assert err.value.limit == MAX_NLP_VARIABLES
    assert "mode = 'sequential'" in str(err.value)
    seq = TraverseSpec(robot, BarLayout.equal(1.5, 1000), mode="sequential")
    assert nlp_size(seq, [30] + [20] * 998) < MAX_NLP_VARIABLES  # one phase at a time
