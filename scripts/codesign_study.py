"""Co-design study: best arm-length split and mass distribution for the paper's ladders.

For the paper's 6-bar ladder at 1.5 m and its mixed spacing, the nominal
brachiator's arm lengths (total 2 m fixed) and point masses at the hands and the
shoulder (total 3 kg fixed) are optimised jointly with the whole traverse
(``optimize_design``, objective: effort). The optimum is exported as a URDF and
re-planned from scratch. Then a grid sweep of the arm lengths around the 1.5 m
optimum shows the landscape. Writes docs/codesign.md and its figures.

``--check`` exits 1 when a claim of the report no longer holds (:func:`claims`): each
optimum's saving holds on an independent re-plan of its exported URDF, and every case
of the landscape is planned and verified. ``--quick`` is a smoke run (3 bars, a 2 x 2
landscape in this process, the 1.5 m ladder only).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from study_checks import Claim, count_claim, guard_line, verdict

from monkeybar_pin.design.codesign import REPLAN_TOL, DesignResult, optimize_design
from monkeybar_pin.design.params import apply_design
from monkeybar_pin.design.runner import sweep
from monkeybar_pin.design.sweep import SweepSpec
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import PAPER_MIXED_SPACINGS, BarLayout
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.transcription.problem import Transcription
from monkeybar_pin.robot.model import load_robot, nominal_robot

FREE = {"arm1.length": (0.7, 1.3), "arm2.length": (0.7, 1.3), "hand1.mass": (0.4, 1.6),
        "shoulder.mass": (0.4, 1.6), "hand2.mass": (0.4, 1.6)}
CONSTRAINTS = {"total_length": None, "total_mass": None}
SPAN = 0.1
"""Half-width of the landscape around the optimum's arm lengths [m]."""
EFFORT = Transcription(objective="effort")
"""The objective of the co-design and of every re-plan."""


def independent_replan(result: DesignResult, layout: BarLayout, folder: Path,
                       ) -> dict[str, float]:
    """The optimum's saving measured apart from ``optimize_design``.

    The optimum's URDF is written to ``folder`` and loaded back; it and the nominal
    robot are planned from scratch with the same objective by :func:`plan_traverse`.

    Returns:
        ``effort`` and ``nominal`` [N^2 m^2 s] of those plans, ``saving``
        (``1 - effort / nominal``) and ``success`` (both plans verified, 1.0 or 0.0).
    """
    robot = load_robot(result.write_urdf(folder / "optimum.urdf"))
    optimum = plan_traverse(TraverseSpec(robot, layout, transcription=EFFORT))
    nominal = plan_traverse(TraverseSpec(nominal_robot(), layout, transcription=EFFORT))
    effort, base = (float(t.stats["total_effort"]) for t in (optimum, nominal))
    return {"effort": effort, "nominal": base, "saving": 1.0 - effort / base,
            "success": float(bool(optimum.stats["success"] and nominal.stats["success"]))}


def claims(results: dict[str, DesignResult], replans: dict[str, dict[str, float]],
           rows: list[dict[str, Any]]) -> list[Claim]:
    """The report's claims, from its results.

    Per ladder: the optimum's URDF, re-planned from scratch, is a verified plan that
    saves effort against the nominal robot planned the same way, and its effort is
    the co-design effort to :data:`~monkeybar_pin.design.codesign.REPLAN_TOL`; every
    case of the landscape is planned and verified.
    """
    out = []
    for name, res in results.items():
        rep = replans[name]
        claimed = 1.0 - res.effort / res.nominal_effort
        out += [Claim(f"{name}: the re-plans of the exported URDF and of the nominal robot "
                      "verify", bool(rep["success"])),
                Claim(f"{name}: the re-planned optimum saves {100 * rep['saving']:.0f}% "
                      f"(co-design: {100 * claimed:.0f}%)", rep["saving"] > 0.0),
                Claim(f"{name}: re-planned effort {rep['effort']:.2f} against the co-design's "
                      f"{res.effort:.2f}, within {100 * REPLAN_TOL:g}%",
                      abs(rep["effort"] - res.effort) <= REPLAN_TOL * abs(res.effort))]
    out.append(count_claim("landscape cases planned and verified",
                           sum(r["status"] == "ok" for r in rows), len(rows)))
    return out


def ladders(bars: int, quick: bool = False) -> dict[str, BarLayout]:
    """The paper's equal 1.5 m ladder and its mixed spacing (``quick``: the first only)."""
    out = {"1.5 m": BarLayout.equal(1.5, bars),
           "mixed": BarLayout.from_spacings(PAPER_MIXED_SPACINGS[:bars - 1])}
    return dict(list(out.items())[:1]) if quick else out


def torque_figure(results: dict[str, DesignResult], path: Path) -> None:
    """Shoulder torque of the nominal and the optimised robot, per ladder."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(results), 1, figsize=(8, 3.2 * len(results)), squeeze=False)
    for ax, (name, res) in zip(axes[:, 0], results.items(), strict=True):
        for label, traj in (("nominal", res.nominal_plan), ("optimised", res.replanned)):
            ax.plot(traj.time, traj.tau[:, 0], label=f"{label}: effort "
                    f"{traj.stats['total_effort']:.1f} N$^2$m$^2$s")
        ax.set_title(f"{name} ladder")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("shoulder torque [N m]")
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def design_figure(results: dict[str, DesignResult], path: Path) -> None:
    """Design values of the nominal and the optimised robots, side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(FREE)
    fig, ax = plt.subplots(figsize=(8, 3.6))
    width = 0.8 / (len(results) + 1)
    first = next(iter(results.values()))
    x = np.arange(len(names))
    ax.bar(x, [first.nominal[n] for n in names], width, label="nominal")
    for i, (name, res) in enumerate(results.items(), start=1):
        ax.bar(x + i * width, [res.values[n] for n in names], width, label=f"optimum, {name}")
    ax.set_xticks(x + width * len(results) / 2, names)
    ax.set_ylabel("m (lengths), kg (masses)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def landscape(res: DesignResult, layout: BarLayout, out: Path, steps: int,
              workers: int) -> list[dict[str, Any]]:
    """Grid sweep of both arm lengths around the optimum (its masses kept)."""
    masses = {n: v for n, v in res.values.items() if n.endswith(".mass")}
    robot = apply_design(nominal_robot(), masses)
    grid = {n: tuple(np.round(np.linspace(res.values[n] - SPAN, res.values[n] + SPAN, steps),
                              4))
            for n in ("arm1.length", "arm2.length")}
    spec = SweepSpec(TraverseSpec(robot, layout, transcription=EFFORT), grid)
    return sweep(spec, out, workers=workers, progress=False)


def _row(name: str, res: DesignResult) -> str:
    v = res.values
    return (f"| {name} | {v['arm1.length']:.3f} / {v['arm2.length']:.3f} | "
            f"{v['hand1.mass']:.2f} / {v['shoulder.mass']:.2f} / {v['hand2.mass']:.2f} | "
            f"{res.nominal_effort:.1f} | {res.effort:.1f} | {res.replanned_effort:.1f} | "
            f"{100 * res.replan_difference:.2f} % | "
            f"{100 * (1 - res.effort / res.nominal_effort):.0f} % | {res.rounds} | "
            f"{res.wall_time:.0f} |")


def _nominal_text() -> tuple[str, float, float]:
    """The nominal robot in words, its total arm length [m] and total point mass [kg]."""
    robot = nominal_robot()
    arms = sorted({round(v, 6) for v in robot.link_lengths.values()})
    masses = {k: robot.masses[k] for k in ("hand1", "shoulder", "hand2")}
    arm_text = (f"two {arms[0]:g} m arms" if len(arms) == 1
                else "arms of " + " and ".join(f"{a:g}" for a in arms) + " m")
    mass_text = (f"{masses['hand1']:g} kg at each hand and at the shoulder"
                 if len(set(masses.values())) == 1
                 else ", ".join(f"{v:g} kg at the {k}" for k, v in masses.items()))
    return (f"{arm_text}, {mass_text}", sum(robot.link_lengths.values()),
            sum(masses.values()))


def markdown(results: dict[str, DesignResult], rows: list[dict[str, Any]], argv: list[str],
             bars: int, replans: dict[str, dict[str, float]] | None = None) -> str:
    """docs/codesign.md."""
    best = min((r for r in rows if r["status"] == "ok"), key=lambda r: r["effort"])
    ok = sum(r["status"] == "ok" for r in rows)
    robot, length, mass = _nominal_text()
    check = ("python scripts/codesign_study.py " + " ".join(
        a for a in argv if a != "--check") + " --check").replace("  ", " ")
    independent = [] if not replans else [
        "Checked apart from `optimize_design`: each exported URDF loaded back and planned "
        "from scratch, against the nominal robot planned the same way: "
        + "; ".join(f"{n}: {r['effort']:.1f} against {r['nominal']:.1f}, saving "
                    f"{100 * r['saving']:.0f} %" for n, r in replans.items()) + ".", ""]
    return "\n".join([
        "# Co-design: arm-length split and mass distribution", "",
        "Generated by `python scripts/codesign_study.py " + " ".join(argv) + "`; do not edit. "
        + guard_line(check, "python scripts/codesign_study.py --quick --check"), "",
        f"The nominal brachiator ({robot}) on the "
        f"paper's {bars}-bar ladder at 1.5 m and on its mixed spacing "
        f"{list(PAPER_MIXED_SPACINGS[:bars - 1])} m. `optimize_design` makes the arm lengths "
        f"(total {length:g} m fixed) and the three masses (total {mass:g} kg fixed) decision "
        "variables of the "
        "whole traverse NLP (objective: effort, the integral of the squared torque); bounds "
        + ", ".join(f"{n} in [{a}, {b}]" for n, (a, b) in FREE.items()) + ".",
        "The optimum is exported as an edited URDF and re-planned from scratch; when the "
        f"re-plan differs by more than {100 * REPLAN_TOL:g} % (the planner refined other "
        "phases), the co-design "
        "is solved again from that plan and its knots (rounds).", "",
        "| ladder | arm1 / arm2 [m] | hand1 / shoulder / hand2 [kg] | nominal effort | "
        "co-design effort | re-planned effort | re-plan difference | saving | rounds | "
        "wall [s] |", "|" + "---|" * 10,
        *(_row(n, r) for n, r in results.items()), "", *independent,
        "Efforts in N^2 m^2 s. Designs:", "", "![designs](figures/codesign_designs.png)", "",
        "Shoulder torque of the nominal robot and of the re-planned optimum:", "",
        "![torques](figures/codesign_torques.png)", "",
        "## Landscape around the 1.5 m optimum", "",
        f"A {int(np.sqrt(len(rows)))} x {int(np.sqrt(len(rows)))} grid sweep "
        "(`monkeybar_pin.design.sweep`) "
        f"of both arm lengths, +-{SPAN:g} m around the optimum, the optimum's masses kept (so "
        "the total length varies; the co-design optimum sits on the diagonal of total "
        f"{length:g} m). "
        f"{ok} of {len(rows)} cases planned and verified; the lowest effort "
        f"{best['effort']:.1f} at arm1 {best['arm1.length']:.3f} m, arm2 "
        f"{best['arm2.length']:.3f} m.", "",
        "![landscape](figures/codesign_landscape.png)", "",
        "![success](figures/codesign_success.png)", ""])


def main(argv: list[str] | None = None) -> int:
    """Run the study and write the report (and check its claims with ``--check``)."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--bars", type=int, default=6, help="bars per ladder (paper: 6)")
    parser.add_argument("--steps", type=int, default=5, help="grid steps per arm length")
    parser.add_argument("--workers", type=int, default=2, help="Dask workers of the sweep")
    parser.add_argument("--markdown", default=None,
                        help="report path (default docs/codesign.md; none with --quick)")
    parser.add_argument("--quick", action="store_true",
                        help="smoke run: the 1.5 m ladder of 3 bars, a 2 x 2 landscape in "
                        "this process")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 when a claim of the report no longer holds")
    args = parser.parse_args(argv)
    if args.quick:
        args.bars, args.steps, args.workers = 3, 2, 0
    markdown_path = args.markdown or (None if args.quick else "docs/codesign.md")
    report = None if markdown_path is None else Path(markdown_path)
    figures = None if report is None else report.parent / "figures"
    if figures is not None:
        figures.mkdir(parents=True, exist_ok=True)
    results, replans = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, layout in ladders(args.bars, args.quick).items():
            t0 = time.perf_counter()
            results[name] = optimize_design(TraverseSpec(nominal_robot(), layout), FREE,
                                            objective="effort", constraints=CONSTRAINTS)
            folder = Path(tmp) / name.replace(" ", "_")
            folder.mkdir()
            replans[name] = independent_replan(results[name], layout, folder)
            print(f"{name}: {results[name].values}, effort "
                  f"{results[name].nominal_effort:.1f} -> {results[name].effort:.1f} "
                  f"(re-planned {results[name].replanned_effort:.1f}, independently "
                  f"{replans[name]['effort']:.1f}), {time.perf_counter() - t0:.0f} s")
        sweep_dir = Path(tmp) / "landscape"
        rows = landscape(results["1.5 m"], ladders(args.bars)["1.5 m"], sweep_dir, args.steps,
                         args.workers)
        if figures is not None:
            torque_figure(results, figures / "codesign_torques.png")
            design_figure(results, figures / "codesign_designs.png")
            for src, dst in (("heatmap_effort.png", "codesign_landscape.png"),
                             ("success.png", "codesign_success.png")):
                shutil.copyfile(sweep_dir / src, figures / dst)
    given = sys.argv[1:] if argv is None else list(argv)
    if report is not None:
        report.write_text(markdown(results, rows, given, args.bars, replans))
        print(f"wrote {report}")
    return verdict(claims(results, replans, rows)) if args.check else 0


if __name__ == "__main__":
    raise SystemExit(main())
