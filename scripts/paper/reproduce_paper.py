"""Reproduce the paper's studies (mass ratio, bar spacing, cost function) and go past them.

Writes ``<out>/results.md`` (tables, claims checked against the measured numbers,
the command and versions), ``<out>/figures/*.png`` and every planned trajectory
as ``<data>/<case>.npz`` (plus ``cost_study.json``, one record per solve), so the
tables can be recomputed from the saved plans. Headless; ``--quick`` runs a
reduced set (fewer bars, ratios, spacings and seeds) in about a minute.
``--check`` exits 1 when a claim of the report no longer holds (:func:`claims`: every
traverse of every study planned and verified). The paper's own claims are measured,
not asserted: their verdicts are results.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # repo root: ``scripts.paper``

import argparse
import json
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from scripts.paper import studies as st
from scripts.paper.cases import FULL, QUICK, Config
from scripts.paper.figures import write_figures
from scripts.paper.report import REPO, write_report
from scripts.paper.studies import CaseResult
from scripts.study_checks import Claim, count_claim, verdict

TRAVERSE_STUDIES = ("mass", "spacing", "stairs", "asym", "catch", "mode")
"""Keys of the results that are lists of planned traverses."""


def run_studies(cfg: Config, data: Path, figs: Path) -> tuple[dict[str, Any], dict[str, float]]:
    """Run every study (plans saved under ``data``), then the figures; time each step [s]."""
    timings: dict[str, float] = {}
    res: dict[str, Any] = {}
    t_all = time.perf_counter()

    def timed(name: str, fn: Callable[[], Any]) -> Any:
        t0 = time.perf_counter()
        value = fn()
        timings[name] = time.perf_counter() - t0
        print(f"{name}: {timings[name]:.1f} s", flush=True)
        return value

    res["mass"] = timed("mass ratio", lambda: st.mass_ratio_study(cfg, data))
    res["spacing"] = timed("spacing", lambda: st.spacing_study(cfg, data))
    res["cost"] = timed("cost study", lambda: st.cost_study(cfg))
    (data / "cost_study.json").write_text(json.dumps(res["cost"], indent=1), encoding="utf-8")
    res["stairs"] = timed("staircase", lambda: st.staircase_study(cfg, data))
    res["asym"] = timed("asymmetric", lambda: st.asymmetric_study(cfg, data))
    res["catch"] = timed("catches", lambda: st.catch_study(cfg, data))
    res["mode"] = timed("modes", lambda: st.mode_study(cfg, data))
    res["bisection"] = timed("spacing bisection", lambda: st.spacing_bisection(cfg, data))
    res["torque"] = (timed("torque bisection", lambda: st.torque_bisection(cfg, data))
                     if cfg.torque_steps > 0 else None)
    timed("figures", lambda: write_figures(res, cfg, figs))
    timings["total"] = time.perf_counter() - t_all
    return res, timings


def claims(res: dict[str, Any]) -> list[Claim]:
    """The report's claims: every traverse of each study planned and verified."""
    out = []
    for key in TRAVERSE_STUDIES:
        cases: list[CaseResult] = res[key]
        failed = [c.label for c in cases if not c.ok]
        out.append(count_claim(f"{key} traverses planned and verified"
                               + (f" (not: {', '.join(failed)})" if failed else ""),
                               len(cases) - len(failed), len(cases)))
    return out


def main(argv: list[str] | None = None) -> int:
    """Run every study, save plans, write figures and results.md."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="reduced case set (~1 minute)")
    parser.add_argument("--out", type=Path, default=REPO / "docs",
                        help="folder of results.md and figures/ (default docs/)")
    parser.add_argument("--data", type=Path, default=None,
                        help="folder of the saved trajectories (default <out>/trajectories, "
                             "or out/reproduce_paper for docs/)")
    parser.add_argument("--seeds", type=int, default=None, help="cost-study seeds per case")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 when a claim of the report no longer holds")
    args = parser.parse_args(argv)
    argv_shown = sys.argv[1:] if argv is None else argv
    out = args.out.resolve()
    data = args.data or (REPO / "out" / "reproduce_paper" if out == (REPO / "docs").resolve()
                         else out / "trajectories")
    data = Path(data).resolve()
    cfg = QUICK if args.quick else FULL
    if args.seeds is not None:
        cfg = replace(cfg, seeds=args.seeds)
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    data.mkdir(parents=True, exist_ok=True)
    res, timings = run_studies(cfg, data, figs)
    path = write_report(out, data, res, timings, args.quick, argv_shown)
    n_cases = sum(len(res[k]) for k in TRAVERSE_STUDIES)
    failed = [c.label for k in TRAVERSE_STUDIES for c in res[k] if not c.ok]
    print(f"wrote {path} ({n_cases} traverses, {len(failed)} failed: {failed}; "
          f"{len(res['cost'])} cost-study solves) in {timings['total']:.0f} s")
    return verdict(claims(res)) if args.check else 0


if __name__ == "__main__":
    raise SystemExit(main())
