"""The example scripts run end to end in their --quick mode."""

from __future__ import annotations

import json
import runpy
import sys
from pathlib import Path

import pytest

from monkeybar_pin.ocp.result.verify import DEFAULT_TOLERANCE

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


@pytest.mark.parametrize("name,extra", [("plan_traverse.py", ["--out", "{tmp}"]),
                                        ("swap_link_params.py", []), ("view_live.py", []),
                                        ("demo_dynamics.py", None),
                                        ("acromonk_study.py", ["--check"])])
def test_script_runs(name: str, extra, tmp_path, monkeypatch, capsys) -> None:
    """Each script exits 0 and prints its result (the AcroMonk study with its claims
    checked)."""
    args = [] if extra is None else ["--quick"] + [a.format(tmp=tmp_path) for a in extra]
    monkeypatch.syspath_prepend(str(SCRIPTS))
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


QUICK_CHECKS = [
    pytest.param("benchmark.py", ["--smoke", "--check"], id="benchmark"),
    pytest.param("mpc_benchmark.py", ["--quick", "--check"], id="mpc_benchmark"),
    pytest.param("benchmark_design.py", ["--quick", "--check"], id="benchmark_design"),
    pytest.param("ricmonk_study.py", ["--quick", "--check"], id="ricmonk_study"),
    pytest.param("tracking_study.py", ["--quick", "--check"], id="tracking_study",
                 marks=pytest.mark.slow),
    pytest.param("robustness_study.py", ["--quick", "--check"], id="robustness_study",
                 marks=pytest.mark.slow),
    pytest.param("codesign_study.py", ["--quick", "--check"], id="codesign_study",
                 marks=pytest.mark.slow),
]
"""The quick variant of each study's --check (robustness.py, acromonk_study.py and
reproduce_paper.py have theirs above and in test_reproduce_paper.py)."""


@pytest.mark.parametrize("name,args", QUICK_CHECKS)
def test_study_check_quick(name: str, args: list[str], monkeypatch, capsys) -> None:
    """Each study's quick run checks its claims: every one holds (exit 0), and the
    verdicts are printed."""
    code = _run_script(name, args, monkeypatch)
    out = capsys.readouterr().out
    assert code == 0, out[-2000:]
    last = [line for line in out.splitlines() if line.startswith("check: ")][-1]
    held, total = (int(x) for x in last.split()[1:4:2])
    assert held == total > 0 and "DOES NOT HOLD" not in out


def _module(name: str, monkeypatch):  # noqa: ANN202, ANN001
    """``scripts/<name>.py`` imported as a module."""
    import importlib

    monkeypatch.syspath_prepend(str(SCRIPTS))
    return importlib.import_module(name)


def _holds(claims) -> list[bool]:  # noqa: ANN001
    return [c.holds for c in claims]


def test_a_check_with_a_failed_claim_exits_1(monkeypatch, capsys) -> None:
    """verdict: 0 when every claim holds, 1 when one does not or none is stated; the
    failing claim is named."""
    checks = _module("study_checks", monkeypatch)
    Claim = checks.Claim
    assert checks.verdict([Claim("a", True), Claim("b", True)]) == 0
    assert checks.verdict([Claim("a", True), Claim("b is 2", False)]) == 1
    assert checks.verdict([]) == 1
    out = capsys.readouterr().out
    assert "DOES NOT HOLD: b is 2" in out and "check: 1 of 2 claims hold" in out
    assert not checks.count_claim("x", 0, 0).holds and checks.count_claim("x", 3, 3).holds


def test_study_claims_fail_on_contrary_results(monkeypatch) -> None:
    """Each study's claims turn false when the results contradict them: a run above
    its tolerance or a diagnosis found wrong, a variant
    ratio above 1.3, MPC scoring below TVLQR, a missed run not recovered, a RicMonk
    residual median above 3e-3, an AcroMonk model mismatch above 0.15, a TVLQR miss
    on the exact model, a co-design saving its re-plan does not reproduce, a failed
    paper traverse, a refused benchmark case or a warm re-plan no faster than cold, an
    MPC re-plan solver that fails, disagrees or misses its budget."""
    from types import SimpleNamespace as NS

    rb = _module("robustness", monkeypatch)
    row = {"catch": "rest", "verified": True, "max_state_error": 2e-4, "tolerance": 1e-3,
           "bars": 6, "wall": 1.0, "cpu": 1.0, "warm": False, "layout": 0}
    data = {"cases": [{"index": 0}], "rows": [row], "checked": [{"feasible_after_all": False}],
            "constructed": [{"case": "starved", "reason": "torque",
                             "feasible_after_all": False}]}
    assert all(_holds(rb.claims(data)))
    assert not all(_holds(rb.claims({**data, "rows": [{**row, "max_state_error": 2e-3}]})))
    assert not all(_holds(rb.claims({**data, "checked": [{"feasible_after_all": True}]})))
    assert not all(_holds(rb.claims({**data, "constructed": [
        {"case": "starved", "reason": None}]})))
    assert all(_holds(rb.claims({**data, "constructed": [  # a step that plans is settled
        {"case": "plans", "reason": None, "diagnosis": "planned"}]})))

    bm = _module("benchmark", monkeypatch)
    case = {"mode": "graph", "verified": True}
    paper = [{"variant": v, "verified": True} for v in ("hermite_simpson + refinement",
                                                        "lobatto5")]
    perf = {"cases": [case, {"mode": "-", "verified": False, "max_solution_difference": 0.0}],
            "paper_knots": paper, "replanning": {"ratio": 0.4}}
    assert all(_holds(bm.claims(perf)))
    assert not all(_holds(bm.claims({**perf, "cases": [{**case, "verified": False}]})))
    assert not all(_holds(bm.claims({**perf, "replanning": {"ratio": 1.2}})))
    assert not all(_holds(bm.claims({**perf, "paper_knots": [{**paper[1], "verified": False}]})))
    assert not all(_holds(bm.claims({**perf, "cases": [
        case, {"mode": "-", "max_solution_difference": 1e-3}]})))

    mb = _module("mpc_benchmark", monkeypatch)
    solver = {"converged": 5, "replans": 5, "deviation": 1e-6, "median_ms": 6.0}
    assert all(_holds(mb.claims({"IPOPT, C code": solver}, 0.02)))
    assert not all(_holds(mb.claims({"IPOPT, C code": {**solver, "median_ms": 25.0}}, 0.02)))
    assert not all(_holds(mb.claims({"FATROP": {**solver, "converged": 4}}, 0.02)))
    assert not all(_holds(mb.claims({"FATROP": {**solver, "deviation": 1e-3}}, 0.02)))

    bd = _module("benchmark_design", monkeypatch)
    side, sweep = {"ratio": 0.9}, {"statuses": {"ok": 2}, "cases": 2}
    assert all(_holds(bd.claims(side, sweep, sweep)))
    assert _holds(bd.claims({"ratio": 1.31}, sweep, sweep)) == [False, True, True]
    assert not all(_holds(bd.claims(side, sweep, {"statuses": {"ok": 1, "failed": 1},
                                                    "cases": 2})))

    rs = _module("robustness_study", monkeypatch)

    def scores(mpc: float, tvlqr: float) -> NS:
        overall = {"mpc": mpc, "tvlqr": tvlqr, "open_loop": 0.3}
        return NS(results=dict.fromkeys(overall), overall=overall.__getitem__,
                  options=NS(threshold=0.9))

    row = dict.fromkeys(rs.ANGLES_ONLY, 0.95)
    recovered = [("plan", "tvlqr", "model_error", 3, 3)]
    assert all(_holds(rs.claims({"p": scores(0.87, 0.84)}, row, recovered)))
    assert not _holds(rs.claims({"p": scores(0.83, 0.84)}, row, recovered))[0]
    assert not _holds(rs.claims({"p": scores(0.87, 0.84)}, row,
                                [("plan", "tvlqr", "model_error", 3, 2)]))[-1]
    assert not all(_holds(rs.claims({"p": scores(0.87, 0.84)},
                                    {**row, rs.ANGLES_ONLY[1]: 0.85}, recovered)))

    rm = _module("ricmonk_study", monkeypatch)
    model = {m: {"median": 1e-3, **{f"heavier {k}": 1e-2 for k in rm.MOVING}}
             for m in rm.MANEUVERS}
    assert all(_holds(rm.claims(model, None)))
    model["ZB"]["median"] = 4e-3
    assert not all(_holds(rm.claims(model, None)))
    model["ZB"]["median"] = 1e-3
    ladder = {"success": 1.0, "torque_excess": 0.0, "speed_excess": 0.0,
              "limit_excess": -0.1, "caught": 3.0, "phases": 4.0}
    assert _holds(rm.claims(model, ladder))[-1] is False

    am = _module("acromonk_study", monkeypatch)
    good = [("lobatto5, rest", True), ("unrefined", True)]
    assert all(_holds(am.claims({"nominal": 0.1, "heavier": 2.0}, good)))
    assert not _holds(am.claims({"nominal": 0.2, "heavier": 4.0}, good))[0]
    assert not _holds(am.claims({"nominal": 0.1, "heavier": 2.0},
                                [("lobatto5, rest", True), ("unrefined", False)]))[-1]

    ts = _module("tracking_study", monkeypatch)
    report = NS(trials=2, modes={"tvlqr": NS(success_rate=1.0),
                                 "open_loop": NS(success_rate=0.0)})
    assert all(_holds(ts.claims({"tvlqr": NS(caught=[True, True], n_planned=2)}, report)))
    assert not _holds(ts.claims({"tvlqr": NS(caught=[True, False], n_planned=2)}, report))[0]

    cs = _module("codesign_study", monkeypatch)
    res = {"1.5 m": NS(effort=14.3, nominal_effort=69.8)}
    rows = [{"status": "ok"}] * 4
    fine = {"1.5 m": {"effort": 14.3, "nominal": 69.8, "saving": 0.79, "success": 1.0}}
    assert all(_holds(cs.claims(res, fine, rows)))
    off = {"1.5 m": {"effort": 20.0, "nominal": 69.8, "saving": 0.71, "success": 1.0}}
    assert _holds(cs.claims(res, off, rows)) == [True, True, False, True]
    worse = {"1.5 m": {"effort": 75.0, "nominal": 69.8, "saving": -0.07, "success": 1.0}}
    assert not _holds(cs.claims(res, worse, rows))[1]

    monkeypatch.syspath_prepend(str(SCRIPTS.parent))
    from scripts.paper.reproduce_paper import TRAVERSE_STUDIES, claims
    from scripts.paper.studies import CaseResult

    res = {k: [CaseResult(k, "a", "converged")] for k in TRAVERSE_STUDIES}
    assert all(_holds(claims(res)))
    res["mass"].append(CaseResult("mass", "5:1", "Unverified"))
    assert _holds(claims(res))[0] is False
