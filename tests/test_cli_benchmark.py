"""scripts/cli_benchmark.py's check and table, on given runs (no timing here: the
script itself measures, in fresh processes)."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


@pytest.fixture(scope="module")
def bench():
    sys.path.insert(0, str(SCRIPTS))
    try:
        spec = importlib.util.spec_from_file_location("cli_benchmark", SCRIPTS / "cli_benchmark.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules["cli_benchmark"] = module  # its dataclass looks itself up there
        spec.loader.exec_module(module)
        yield module
    finally:
        sys.modules.pop("cli_benchmark", None)
        sys.path.remove(str(SCRIPTS))


def test_check_holds_only_at_or_below_the_target(bench) -> None:
    Run = bench.Run
    fast = [Run("cold", 3.0, 3.0, True), *(Run("warm", w, 2.0, True) for w in (1.0, 1.1, 1.3))]
    assert all(c.holds for c in bench.claims(fast))  # median warm 1.1 s; the cold run is not held
    slow = [*fast, Run("warm", 1.4, 2.0, True), Run("warm", 1.5, 2.0, True)]
    assert [c.holds for c in bench.claims(slow)] == [True, False]  # median 1.3 s
    broken = [*fast, Run("warm", 1.0, 1.0, False, "missing animation.html")]
    held = bench.claims(broken)
    assert not held[0].holds and "missing animation.html" in held[0].text
    assert bench.verdict([], say=lambda _: None) == 1
    other = [*fast, Run("warm", 9.0, 9.0, True, source="before")]  # --against: not held
    assert all(c.holds for c in bench.claims(other))
    rows = bench.table(other)
    assert rows[2].startswith("| cold | 1 |") and any(r.startswith("| warm (before) | 1 | 9.00")
                                                      for r in rows)


def test_outputs_are_checked(bench, tmp_path: Path) -> None:
    assert bench._outputs_ok(tmp_path).startswith("missing trajectory.npz")
    for name in bench.OUTPUTS:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("x")
    record = {"success": True, "verification": {"max_state_error": 5e-4, "tolerance": 1e-3}}
    (tmp_path / "summary.json").write_text(json.dumps(record))
    assert bench._outputs_ok(tmp_path) == ""
    record["verification"]["max_state_error"] = 2e-3
    (tmp_path / "summary.json").write_text(json.dumps(record))
    assert bench._outputs_ok(tmp_path) == "summary not verified"
