"""``monkeybar track``: --controller (MPC from the command line), --sweeps, progress, set-up."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from monkeybar_pin import MPCController, MPCOptions, cli
from monkeybar_pin.tracking import MPCController as FromTracking


@pytest.fixture(scope="module")
def plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A three-bar plan written by ``monkeybar plan``."""
    out = tmp_path_factory.mktemp("plan")
    assert cli.main(["plan", "--bars", "1.5,1.4", "--knots", "20", "--no-html",
                     "--out", str(out)]) == 0
    return out / "trajectory.npz"


def test_mpc_from_the_command_line(plan: Path, tmp_path: Path) -> None:
    """The acceptance run: MPC at 30 % mass error, 5 trials, a progress bar, the set-up."""
    out = tmp_path / "mpc"
    res = subprocess.run([sys.executable, "-m", "monkeybar_pin", "track", str(plan),
                          "--controller", "mpc", "--mass-error", "0.3", "--trials", "5",
                          "--out", str(out)], capture_output=True, text=True, timeout=900)
    assert res.returncode in (0, 1), res.stderr
    assert "6/6" in res.stderr and "run" in res.stderr  # tqdm: 1 exact + 5 perturbed runs
    assert "exact model, mpc" in res.stdout
    assert "peak |u| median / max [N m]" in res.stdout
    doc = json.loads((out / "tracking.json").read_text())
    setup = doc["setup"]
    assert setup["controllers"] == ["mpc"] and setup["trials"] == 5
    assert setup["perturbation"]["mass_error"] == 0.3
    assert setup["control_dt"] == 0.005 and setup["sim_options"]["control_dt"] == 0.005
    assert setup["filter"] is False and setup["filter_options"] is None
    assert setup["mpc"]["budget"] is None and setup["mpc"]["period"] == 0.02
    assert list(doc["modes"]) == ["mpc"] and list(doc["exact"]) == ["mpc"]
    assert len(doc["modes"]["mpc"]["caught"]) == 5
    assert res.returncode == (0 if doc["exact"]["mpc"]["success"] else 1)


def test_filtered_run_records_its_filter(plan: Path, tmp_path: Path) -> None:
    """A filtered and an unfiltered run no longer look the same in tracking.json."""
    outs = {}
    for name, extra in (("plain", []), ("filtered", ["--filter"])):
        outs[name] = tmp_path / name
        assert cli.main(["track", str(plan), "--controller", "tvlqr", "--trials", "1",
                         "--quiet", "--out", str(outs[name]), *extra]) == 0
    plain, filtered = (json.loads((outs[n] / "tracking.json").read_text())["setup"]
                       for n in ("plain", "filtered"))
    assert plain["filter"] is False and plain["control_dt"] == 0.0
    assert filtered["filter"] is True and filtered["control_dt"] == 0.005
    assert filtered["filter_options"]["period"] == 0.005
    assert plain["mpc"] is None and plain["weights_name"] == "default"


def test_robustness_sweeps_option(plan: Path, tmp_path: Path) -> None:
    """--sweeps picks the sweeps scored; the others are not run."""
    out = tmp_path / "robust"
    assert cli.main(["track", str(plan), "--robustness", "--levels", "2", "--trials", "1",
                     "--controller", "tvlqr", "--sweeps", "delay,torque_lag", "--quiet",
                     "--out", str(out)]) == 0
    doc = json.loads((out / "robustness.json").read_text())
    assert doc["options"]["sweeps"] == ["delay", "torque_lag"]
    assert set(doc["results"]["tvlqr"]) == {"delay", "torque_lag"}


@pytest.mark.parametrize("extra, word", [
    (["--controller", "pid"], "--controller"),
    (["--controller", ""], "--controller"),
    (["--robustness", "--sweeps", "torque"], "--sweeps"),
    (["--sweeps", "delay"], "--robustness"),
])
def test_bad_names_refused_before_any_run(plan: Path, tmp_path: Path, capsys, extra,
                                          word) -> None:
    out = tmp_path / "bad"
    assert cli.main(["track", str(plan), "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and word in err[0], err
    assert not out.exists()


def test_mpc_exported() -> None:
    assert MPCController is FromTracking and MPCOptions().period == 0.02


def test_docs_tracking_example_runs() -> None:
    """The runnable example of docs/tracking.md runs as written."""
    text = (Path(__file__).parents[1] / "docs" / "tracking.md").read_text()
    start = text.index("<!-- example: mpc -->")
    block = text[start:].split("```python\n", 1)[1].split("```", 1)[0]
    scope: dict[str, object] = {}
    exec(compile(block, "docs/tracking.md", "exec"), scope)  # noqa: S102
    result = scope["result"]
    assert result.success, result.summary()  # type: ignore[attr-defined]
