"""What planning a traverse cost: the solves behind it, typed.

:class:`PlanStats` is filled by the planner and turned into the ``stats`` mapping
stored with every :class:`~monkeybar_pin.ocp.result.trajectory.Trajectory` (and its
``.npz``), whose keys are listed in ``docs/file_formats.md``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal

from monkeybar_pin.ocp.transcription.solve import SolveReport


@dataclass(frozen=True)
class SeedStats:
    """The phase-by-phase rest-catch solves that seed a graph-mode NLP.

    Attributes:
        phases: One report per seeded phase (continuation and refinement solves
            included).
        refinements: Refinement rounds per seeded phase.
    """

    phases: tuple[SolveReport, ...]
    refinements: tuple[int, ...]

    @property
    def solve_time(self) -> float:
        """Solver wall time of all seed solves [s]."""
        return float(sum(r.solve_time for r in self.phases))


@dataclass(frozen=True)
class PlanStats:
    """How a traverse was solved.

    Attributes:
        mode: ``"graph"`` (one NLP) or ``"sequential"`` (phase by phase).
        reports: Sequential: one report per phase. Graph: the report of the last
            whole-graph NLP solve.
        refinements: Sequential: refinement rounds per phase.
        refinement_rounds: Graph: whole-graph refinement rounds.
        earlier_reports: Graph: the whole-graph solves before the last one.
        seeding: Graph: the phase-by-phase seeding, or ``None`` (warm start or
            ``graph_seed="direct"``).
        warm_start: Whether the plan started from an earlier trajectory.
        wall_time: Wall time of the whole plan [s] (set last).
        attempts: Per phase, every solve of its retry ladder
            (:class:`~monkeybar_pin.ocp.planning.retry.Attempt`), in order (sequential
            mode; graph mode: of its phase-by-phase seeding).
        ladder_times: Per phase, wall time of its retry ladder [s].
        fallback: Graph mode: how the whole-graph NLP was finally solved when its
            first solve failed (``None``: it did not fail).
    """

    mode: Literal["graph", "sequential"]
    reports: tuple[SolveReport, ...]
    refinements: tuple[int, ...] = ()
    refinement_rounds: int = 0
    earlier_reports: tuple[SolveReport, ...] = ()
    seeding: SeedStats | None = None
    warm_start: bool = False
    wall_time: float = float("nan")
    attempts: tuple[tuple[Any, ...], ...] = ()
    ladder_times: tuple[float, ...] = ()
    fallback: str | None = None

    @classmethod
    def sequential(cls, reports: Sequence[SolveReport], refinements: Sequence[int]) -> PlanStats:
        """Stats of a phase-by-phase plan."""
        return cls("sequential", tuple(reports), tuple(refinements))

    @classmethod
    def graph(cls, report: SolveReport) -> PlanStats:
        """Stats of one whole-graph solve."""
        return cls("graph", (report,))

    def after_refinement(self, report: SolveReport, rounds: int,
                         earlier: Sequence[SolveReport]) -> PlanStats:
        """These stats with the last whole-graph report and the refinement rounds."""
        return replace(self, reports=(report,), refinement_rounds=rounds,
                       earlier_reports=tuple(earlier))

    @property
    def iterations(self) -> int:
        """IPOPT iterations behind the plan.

        Sequential: each phase's report already counts its continuation and
        refinement solves. Graph: the last NLP plus the rounds before refinement.
        """
        return int(sum(r.iterations for r in (*self.reports, *self.earlier_reports)))

    @property
    def solve_time(self) -> float:
        """Solver wall time, counted as :attr:`iterations` is [s]."""
        if self.mode == "sequential":
            return float(sum(r.solve_time for r in self.reports))
        return float(self.reports[0].solve_time
                     + sum(r.solve_time for r in self.earlier_reports))

    @property
    def seed_solve_time(self) -> float:
        """Solver wall time of the phase-by-phase seeding of a graph plan (0 without) [s]."""
        return 0.0 if self.seeding is None else self.seeding.solve_time

    @property
    def total_solve_time(self) -> float:
        """All solver wall time behind the plan: :attr:`solve_time` plus the seeding [s]."""
        return self.solve_time + self.seed_solve_time

    def to_dict(self) -> dict[str, Any]:
        """The ``stats`` mapping of a trajectory (before the plan's totals are added)."""
        out: dict[str, Any] = {"mode": self.mode}
        if self.mode == "sequential":
            out["refinements"] = list(self.refinements)
            out["phases"] = [r.to_dict() for r in self.reports]
        else:
            out["report"] = self.reports[0].to_dict()
            out["refinement_rounds"] = self.refinement_rounds
            out["earlier_reports"] = [r.to_dict() for r in self.earlier_reports]
            if self.seeding is not None:
                out["seed_phases"] = [r.to_dict() for r in self.seeding.phases]
                out["seed_solve_time"] = self.seeding.solve_time
                out["seed_refinements"] = list(self.seeding.refinements)
        out["warm_start"] = self.warm_start
        out["wall_time"] = self.wall_time
        out["phase_attempts"] = [[a.to_dict() for a in phase] for phase in self.attempts]
        out["ladder"] = self.ladder_summary()
        return out

    def ladder_summary(self) -> dict[str, Any]:
        """What the retry ladders spent: solves beyond one per phase and their time [s]."""
        extra = [max(len(phase) - 1, 0) for phase in self.attempts]
        spent = [sum(a.solve_time for a in phase[1:]) for phase in self.attempts]
        return {"extra_solves": int(sum(extra)), "extra_time": float(sum(spent)),
                "extra_solves_per_phase": extra, "wall_time_per_phase": list(self.ladder_times),
                "fallback": self.fallback}

