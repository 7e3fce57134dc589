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
