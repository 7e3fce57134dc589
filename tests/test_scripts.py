"""The example scripts run end to end in their --quick mode."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


@pytest.mark.parametrize("name,extra", [("plan_traverse.py", ["--out", "{tmp}"]),
                                        ("swap_link_params.py", []), ("view_live.py", []),
                                        ("demo_dynamics.py", None),
                                        ("acromonk_study.py", [])])
def test_script_runs(name: str, extra, tmp_path, monkeypatch, capsys) -> None:
    """Each script exits 0 and prints its result."""
    args = [] if extra is None else ["--quick"] + [a.format(tmp=tmp_path) for a in extra]
    monkeypatch.setattr(sys, "argv", [name, *args])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(SCRIPTS / name), run_name="__main__")
    assert done.value.code == 0
    assert capsys.readouterr().out.strip()
    if name == "plan_traverse.py":
        assert (tmp_path / "trajectory.npz").is_file()
        assert (tmp_path / "plots" / "strobe.png").is_file()


@pytest.mark.slow
def test_robustness_benchmark_quick(tmp_path, monkeypatch, capsys) -> None:
    """The robustness benchmark's quick run plans its generated layouts for both
    catches, every run verifying below 1e-3, and writes a report whose counts match
    the runs (two layouts x one seed x two catches) and whose quality rows name the
    case studied."""
    report = tmp_path / "robustness.md"
    monkeypatch.syspath_prepend(str(SCRIPTS))
    monkeypatch.setattr(sys, "argv", ["robustness.py", "--quick", "--markdown", str(report),
                                      "--json", str(tmp_path / "raw.json")])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(SCRIPTS / "robustness.py"), run_name="__main__")
    assert done.value.code == 0
    import json

    raw = json.loads((tmp_path / "raw.json").read_text())
    assert len(raw["rows"]) == 4
    assert {r["catch"] for r in raw["rows"]} == {"rest", "impact"}
    assert all(r["verified"] and r["max_state_error"] < 1e-3 for r in raw["rows"])
    text = report.read_text()
    assert "| runs (layout, seed, catch) | 4 |" in text
    assert "| planned and verified | 4 (100.0 %) |" in text
    assert "| spacing_1.5 | 2 |" in text
    capsys.readouterr()
