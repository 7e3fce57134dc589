"""Route choice on seeded handhold fields: the route found against every feasible route.

For each of ten seeded fields of 6 to 8 bars (``seeded_field``, the nominal robot,
bars about 0.45 reach apart along a corridor 0.5 reach high), the route search
(:func:`monkeybar_pin.ocp.planning.route.plan_route`) chooses a route and plans it as one
DIRCOL, verified. Then every simple route of feasible steps from the start to the
goal is planned the same way (exhaustive search), and the route found is compared
with the cheapest verified one by the final plan's objective. Writes ``docs/route.md``
(``--out`` to choose another file).

    python scripts/route_study.py            # the ten fields, about a minute
    python scripts/route_study.py --check    # the same, exit 1 when a claim fails
    python scripts/route_study.py --quick --check --out /tmp/route.md  # one 6-bar field
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from study_checks import Claim, count_claim, guard_line, verdict  # scripts/, beside this

from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.ocp.planning.field import HandholdField, seeded_field, step_refusal
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.planning.route import (
    STEP_KINDS,
    PrimitiveCache,
    Route,
    plan_cost,
    plan_route,
    primitive_cost,
    route_spec,
)
from monkeybar_pin.robot.model import Robot, nominal_robot
from monkeybar_pin.robot.rerooting import reroot

TOLERANCE = 0.01
"""The claim: the route found costs at most 1 % more than the best feasible route."""
SPACING, BAND = 0.45, 0.5


@dataclass(frozen=True)
class FieldResult:
    """One field: the route found and the exhaustive reference."""

    seed: int
    n_bars: int
    route: tuple[int, ...]
    search_cost: float
    cost: float
    max_error: float
    wall: float
    routes: int
    verified_routes: int
    best_route: tuple[int, ...]
    best_cost: float
    best_search_cost: float

    @property
    def gap(self) -> float:
        """Relative excess of the route found over the best verified route."""
        return self.cost / self.best_cost - 1.0


def simple_routes(robot: Robot, field: HandholdField) -> list[tuple[int, ...]]:
    """Every route of feasible swings from start to goal visiting no bar twice."""
    steps = {i: [j for j in range(len(field)) if j != i
                 and step_refusal(robot, field, i, j) is None] for i in range(len(field))}
    out: list[tuple[int, ...]] = []

    def extend(path: tuple[int, ...]) -> None:
        if path[-1] == field.goal:
            out.append(path)
            return
        for j in steps[path[-1]]:
            if j not in path:
                extend((*path, j))

    extend((field.start,))
    return out


def summed_cost(spec: TraverseSpec, field: HandholdField, bars: tuple[int, ...],
                cache: PrimitiveCache) -> float:
    """The search's objective for ``bars``: its phases' primitive costs summed (or inf)."""
    arr, robots, total = field.array, (spec.robot, reroot(spec.robot)), 0.0
    for p in range(len(bars) - 1):
        behind = None if p == 0 else arr[bars[p - 1]] - arr[bars[p]]
        c = primitive_cost(spec, STEP_KINDS["swing"], robots[p % 2], behind,
                           arr[bars[p + 1]] - arr[bars[p]], cache, last=p == len(bars) - 2)
        if c is None:
            return float("inf")
        total += c
    return total


def study_field(seed: int, n_bars: int, robot: Robot, cache: PrimitiveCache) -> FieldResult:
    """Plan one field by the search and every route exhaustively."""
    field = seeded_field(robot, n_bars, seed, spacing=SPACING, band=BAND)
    spec = TraverseSpec(robot, BarLayout((field.bars[field.start], field.bars[field.goal])))
    t0 = time.perf_counter()
    found = plan_route(field, spec, cache=cache)
    wall = time.perf_counter() - t0
    best, best_cost, verified = found.route.bars, found.cost, 0
    routes = simple_routes(robot, field)
    for bars in routes:
        try:
            traj = plan_traverse(route_spec(field, spec, Route(bars, ("swing",) * (len(bars) - 1),
                                                               ())))
        except PlanningFailed:
            continue
        verified += 1
        if plan_cost(traj) < best_cost:
            best, best_cost = bars, plan_cost(traj)
    best_search = min(summed_cost(spec, field, bars, cache) for bars in routes)
    ver = found.trajectory.verification
    return FieldResult(seed, n_bars, found.route.bars, found.route.cost, found.cost,
                       float(ver["max_state_error"]), wall, len(routes), verified, best,
                       best_cost, best_search)


def claims(results: list[FieldResult]) -> list[Claim]:
    """The report's claims, from its results."""
    within = sum(r.gap <= TOLERANCE for r in results)
    exact = sum(abs(r.search_cost - r.best_search_cost) <= 1e-9 * r.best_search_cost
                for r in results)
    worst = max(r.gap for r in results)
    return [count_claim("routes found and verified", len(results), len(results)),
            count_claim(f"fields whose route found costs within {100 * TOLERANCE:g} % of the "
                        f"best verified route (worst {100 * worst:+.3f} %)", within,
                        len(results)),
            count_claim("fields where the search's summed phase cost is the least of every "
                        "simple route's", exact, len(results))]


def report(results: list[FieldResult], quick: bool, wall: float) -> str:
    """The markdown report (the prose of docs/route.md and the study's table)."""
    rows = "\n".join(
        f"| {r.seed} | {r.n_bars} | {r.routes} ({r.verified_routes}) | "
        f"{'-'.join(map(str, r.route))} | {r.cost:.3f} | {'-'.join(map(str, r.best_route))} | "
        f"{r.best_cost:.3f} | {100 * r.gap:+.3f} | {r.max_error:.1e} | {r.wall:.1f} |"
        for r in results)
    command = "python scripts/route_study.py" + (" --quick" if quick else "") + " --check"
    text = Path(__file__).with_name("route_doc.md").read_text()
    return text.format(table=rows, guard=guard_line(command, "python scripts/route_study.py "
                                                    "--quick --check"),
                       claims="\n".join(f"- {c.text}: {'holds' if c.holds else 'does NOT hold'}"
                                        for c in claims(results)),
                       wall=f"{wall:.0f}", fields=len(results))


def main(argv: list[str] | None = None) -> int:
    """Run the study; write the report; with ``--check``, the claims' exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one 6-bar field")
    parser.add_argument("--check", action="store_true", help="exit 1 when a claim fails")
    parser.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "docs"
                                             / "route.md"))
    args = parser.parse_args(argv)
    robot, cache = nominal_robot(), PrimitiveCache()
    fields = [(3, 6)] if args.quick else [(s, 6 + s % 3) for s in range(10)]
    t0 = time.perf_counter()
    results = []
    for seed, n in fields:
        results.append(study_field(seed, n, robot, cache))
        r = results[-1]
        print(f"field {seed} ({n} bars): route {r.route} cost {r.cost:.3f}, best of "
              f"{r.verified_routes}/{r.routes} routes {r.best_route} {r.best_cost:.3f} "
              f"({100 * r.gap:+.3f} %), {r.wall:.1f} s")
    Path(args.out).write_text(report(results, args.quick, time.perf_counter() - t0))
    print(f"wrote {args.out}")
    return verdict(claims(results)) if args.check else 0


if __name__ == "__main__":
    sys.exit(main())
