"""The example scripts run end to end in their --quick mode."""

from __future__ import annotations

import json
import runpy
import sys
from pathlib import Path

import pytest

from monkeybar_pin.ocp.verify import DEFAULT_TOLERANCE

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
    """The robustness benchmark's quick run with --check plans its generated layouts
    for both catches, every run a success within the tolerance it records, checks its
    claims (exit 0), and writes a report whose counts match the runs (two layouts x
    one seed x two catches), whose quality rows name the case studied and which names
    the command that checks it."""
    report = tmp_path / "robustness.md"
    raw_json = tmp_path / "raw.json"
    code = _run_script("robustness.py", ["--quick", "--markdown", str(report), "--json",
                                         str(raw_json), "--check"], monkeypatch)
    assert code == 0
    raw = json.loads(raw_json.read_text())
    assert len(raw["rows"]) == 4
    assert {r["catch"] for r in raw["rows"]} == {"rest", "impact"}
    assert all(r["verified"] and r["max_state_error"] <= r["tolerance"] == DEFAULT_TOLERANCE
               for r in raw["rows"])
    text = report.read_text()
    assert "| runs (layout, seed, catch) | 4 |" in text
    assert "| planned and verified | 4 (100.0 %) |" in text
    assert "| spacing_1.5 | 2 |" in text
    assert "`python scripts/robustness.py --quick --check`" in text
    out = capsys.readouterr().out
    assert "holds: runs planned and verified: 4 of 4" in out
    # The same results read back, with one run turned into a failure: the check fails.
    raw["rows"][0].update(verified=False, success=False, reason="verification")
    raw_json.write_text(json.dumps(raw))
    assert _run_script("robustness.py", ["--from-json", str(raw_json), "--check"],
                       monkeypatch) == 1
    assert "DOES NOT HOLD: runs planned and verified: 3 of 4" in capsys.readouterr().out


def _run_script(name: str, args: list[str], monkeypatch) -> int:  # noqa: ANN001
    """Run ``scripts/<name>`` as ``__main__`` with ``args``; its exit code."""
    monkeypatch.syspath_prepend(str(SCRIPTS))
    monkeypatch.setattr(sys, "argv", [name, *args])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(SCRIPTS / name), run_name="__main__")
    return int(done.value.code or 0)
