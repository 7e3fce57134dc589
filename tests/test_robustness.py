"""Robustness scores: level 0 of every sweep is the exact model, the pass rule, the command."""

from __future__ import annotations

import json

import numpy as np
import pytest

from monkeybar_pin import BarLayout, TraverseSpec, cli, plan_traverse
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.tracking.robustness import SWEEPS, ScoreOptions, recover_misses, score


@pytest.fixture(scope="module")
def traj(robot) -> Trajectory:  # noqa: ANN001
    """The nominal 3-bar plan."""
    return plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 3)))


def test_level_zero_is_unperturbed() -> None:
    """Every sweep's level 0 is no perturbation and no delay or lag."""
    for sweep in SWEEPS:
        spec, sim = sweep.setup(0.0, 0.005)
        draws = [v for k, v in vars(spec).items() if k != "noise_dt"]
        assert not any(draws) and not any(sim.values()), sweep.name
        spec, sim = sweep.setup(sweep.maximum, 0.005)
        assert any(v for k, v in vars(spec).items() if k != "noise_dt") or any(sim.values())


def test_perfect_controller_scores_one_at_level_zero(traj) -> None:  # noqa: ANN001
    """TVLQR on the exact model passes level 0 of every sweep: scores 1.0."""
    scores = score(traj, ("tvlqr",), ScoreOptions(levels=1, trials=1, recover=False))
    res = scores.results["tvlqr"]
    assert set(res) == {s.name for s in SWEEPS}
    assert all(r.score == 1.0 and r.success == [1.0] for r in res.values())
    assert scores.overall("tvlqr") == 1.0
    assert scores.rows()[1][-1] == "1.000"


def test_severe_level_fails_and_stops_early(traj) -> None:  # noqa: ANN001
    """At 50 % model error open loop misses; the level stops after its first failed trial."""
    opts = ScoreOptions(levels=2, trials=5, sweeps=("model_error",), recover=False)
    res = score(traj, ("open_loop",), opts).results["open_loop"]["model_error"]
    assert res.passed == [True, False] and res.score == 0.5
    assert res.success[1] == 0.0 and res.missed == 1


def test_misses_rerun_with_recovery_as_in_the_scoring(traj) -> None:  # noqa: ANN001
    """The misses recorded without recovery, re-run with it, complete as many runs as a
    scoring with recovery does; the misses are the same either way."""
    opts = ScoreOptions(levels=2, trials=2, sweeps=("model_error",), recover=False)
    plain = score(traj, ("tvlqr",), opts).results["tvlqr"]["model_error"]
    assert plain.missed == len(plain.misses) >= 1 and plain.recovered == 0
    assert all(value == 0.5 for value, _ in plain.misses)
    again = score(traj, ("tvlqr",), ScoreOptions(levels=2, trials=2, sweeps=("model_error",))
                  ).results["tvlqr"]["model_error"]
    assert again.misses == plain.misses and again.passed == plain.passed
    assert recover_misses(traj, "tvlqr", "model_error", plain.misses, opts) == again.recovered
    with pytest.raises(InvalidParameter):
        recover_misses(traj, "tvlqr", "wind", plain.misses, opts)


def test_options_are_validated(traj) -> None:  # noqa: ANN001
    """Unknown sweeps or controllers and a threshold above 1 are refused."""
    with pytest.raises(InvalidParameter):
        ScoreOptions(sweeps=("wind",))
    with pytest.raises(InvalidParameter):
        ScoreOptions(threshold=1.5)
    with pytest.raises(InvalidParameter):
        score(traj, ("pid",), ScoreOptions(levels=1))


def test_track_robustness_command(traj, tmp_path, capsys) -> None:  # noqa: ANN001
    """monkeybar track --robustness prints the table, writes robustness.json and the plot."""
    path = tmp_path / "plan.npz"
    traj.save(path)
    out = tmp_path / "out"
    rc = cli.main(["track", str(path), "--robustness", "--levels", "1", "--trials", "1",
                   "--controllers", "open_loop", "--out", str(out)])
    assert rc == 0
    assert "overall" in capsys.readouterr().out
    data = json.loads((out / "robustness.json").read_text())
    assert np.isclose(data["overall"]["open_loop"], 1.0)
    assert (out / "robustness.png").is_file()
    assert cli.main(["track", str(path), "--robustness", "--controllers", "pid",
                     "--out", str(out)]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_track_filter_command(traj, tmp_path) -> None:  # noqa: ANN001
    """monkeybar track --filter under 0.2 rad/s + 1 deg sensor noise on the exact model:
    TVLQR behind the angle-only EKF with the noise weights catches more bars than with
    the raw measurement fed to the default gains, both sampled every 5 ms."""
    path = tmp_path / "plan.npz"
    traj.save(path)
    noisy = ["--velocity-noise", "0.2", "--angle-noise-deg", "1", "--noise-dt", "0.005",
             "--mass-error", "0", "--inertia-error", "0", "--initial-error-deg", "0",
             "--trials", "2", "--controller", "tvlqr", "--control-dt", "0.005", "--quiet"]
    rates = {}
    for flag in ([], ["--filter"]):
        out = tmp_path / ("filtered" if flag else "raw")
        assert cli.main(["track", str(path), *noisy, *flag, "--out", str(out)]) == 0
        data = json.loads((out / "tracking.json").read_text())
        rates[bool(flag)] = np.mean(data["modes"]["tvlqr"]["catch_rates"])
    assert rates[True] == 1.0 > rates[False]
