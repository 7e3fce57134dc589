"""RicMonk's BF maneuver (back to front) posed as its authors pose it, planned cold, verified.

The formulation is theirs (``tests/data/ricmonk/formulation.md``, the numbers from
``hyperparameters_BF.txt``; the box widths and bar clearances from their
``trajopt_utils.py``, BSD-3-Clause like the data): one swing of ``n = 40`` knots with
equal steps (``time_mode="shared"``) of 0.005-0.5 s, from their initial state, hanging
from the middle of three bars 0.34 m apart, to the front bar, minimising

    J = int R (T1 u1^2 + T2 u2^2) + K (V1 qd2^2 + V2 qd3^2) dt

(Drake's running cost: the trapezoid over the knots) within 4 N m, 12 rad/s on every
joint and their joint limits, the gripper's final position within 5 mm of (0.36, 0.03) m
and its velocity within 0.01 m/s of (0.9, -1.2) m/s, and gripper and tail clearances
from the three bars. The gripper and the tail tip are points of their planar kinematics
(arms of 0.314645 m, the tail 0.439 m, angles from the hanging pose), given to the
built-in terms as point functions; the dynamics are the URDF's (``robots/ricmonk.urdf``).

Every term is a built-in (:mod:`monkeybar_pin.ocp.transcription.builtin_terms`): ``joint_weights``,
``step_range``, ``catch_box`` (position and velocity) and ``frame_clearance``. The plan
starts cold (our straight-line guess over their 4 s guess duration; they warm-started
from earlier trajectories), is verified by re-integration (refined if needed) and its
cost is compared with the published trajectory's by the same formula on 100 Hz samples.

Prints Markdown; ``--markdown PATH`` writes it as the last section of ``PATH``
(``docs/ricmonk.md``: everything from its heading on is replaced). ``--check`` exits 1
when a claim no longer holds; ``--quick`` plans from the pump guess only.
"""

from __future__ import annotations

import argparse
import ast
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from study_checks import Claim, verdict

from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.ocp.planning.guess import WarmStart, warm_guess
from monkeybar_pin.ocp.planning.phase import (
    PhaseResult,
    build_phase,
    refine,
    result_from,
    solve_phase,
)
from monkeybar_pin.ocp.result.verify import DEFAULT_TOLERANCE, reintegrated_samples, verify_path
from monkeybar_pin.ocp.transcription.builtin_terms import (
    catch_box,
    frame_clearance,
    joint_weights,
    step_range,
)
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec, hand_in_plane
from monkeybar_pin.ocp.transcription.problem import CostWeights, SolverOptions, Transcription
from monkeybar_pin.ocp.transcription.solve import solve_nlp
from monkeybar_pin.ocp.transcription.terms import Node, Term
from monkeybar_pin.robot.model import RICMONK_OPTIONS, Robot, load_robot, robots_dir

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data" / "ricmonk"
HEADING = "## 4. BF as its authors pose it"
POSITION_BOX = 0.005
"""Half-width of their final gripper position box [m] (``trajopt_utils.py``)."""
VELOCITY_BOX = 0.01
"""Half-width of their final gripper velocity box [m/s]."""
CLEAR_GRIPPER = (0.003, 0.03, 0.09)
"""Their gripper clearances from the back, front and swing (gripped) bars [m]."""
CLEAR_TAIL = (0.02, 0.01)
"""Their tail-tip clearances from the back and front bars [m] (none from the swing bar)."""
ARM, ARM_BOX, TAIL = 0.314645, 0.313645, 0.439
"""Their kinematics' arm length, the second arm's in the final position box, the tail [m]."""
REFINEMENTS = 3


def hyperparameters() -> dict[str, Any]:
    """``hyperparameters_BF.txt`` as a dictionary of Python values."""
    out = {}
    for line in (DATA / "hyperparameters_BF.txt").read_text().splitlines():
        key, _, value = line.partition("=")
        out[key.strip()] = ast.literal_eval(value.strip())
    return out


@dataclass(frozen=True)
class PlanarTip:
    """A point of RicMonk's planar kinematics relative to the gripped bar (y, z) [m].

    ``l1`` along the hook arm at angle ``q0``, then ``l2`` at ``q0 + q1`` (the tail,
    ``through_phi=False``) or ``q0 + q1 + q2`` (the second arm), angles from hanging.
    """

    l1: float
    l2: float
    through_phi: bool = True

    def __call__(self, node: Node) -> ca.SX:
        """The point at ``node``."""
        return self.at(node.q)

    def at(self, q: Any) -> Any:
        """The point for angles ``q`` (symbols or numbers)."""
        a = q[0] + q[1] + (q[2] if self.through_phi else 0)
        return ca.vertcat(self.l1 * ca.sin(q[0]) + self.l2 * ca.sin(a),
                          -(self.l1 * ca.cos(q[0]) + self.l2 * ca.cos(a)))


@dataclass(frozen=True)
class MotorTorques:
    """The motor torques [N m] (their first knot's are zero)."""

    def __call__(self, node: Node) -> ca.SX:
        """The torques at ``node``."""
        return node.tau


GRIPPER = PlanarTip(ARM, ARM)
GRIPPER_BOX = PlanarTip(ARM, ARM_BOX)
TAIL_TIP = PlanarTip(ARM, TAIL, through_phi=False)


def bf_robot(hp: dict[str, Any]) -> Robot:
    """``robots/ricmonk.urdf`` with their torque limit and joint limits."""
    limits = np.asarray(hp["theta_limit"], dtype=float)
    joints = ("virtul_joint_hook_1", "Joint1", "Joint3")
    return load_robot(robots_dir() / "ricmonk.urdf",
                      **{**RICMONK_OPTIONS, "torque_limits": (hp["tau_limit"],) * 2,
                         "position_limits": {j: (-lim, lim)
                                             for j, lim in zip(joints, limits, strict=True)}})


def cost_weights(hp: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Their running-cost weights: per motor ``R T_j``, per joint ``(0, K V1, K V2)``."""
    r = hp["R"] * np.array([hp["torque1_multip"], hp["torque2_multip"]], dtype=float)
    k = hp["K"] * np.array([0.0, hp["theta2VelMultip"], hp["theta3VelMultip"]])
    return r, k


def bf_terms(hp: dict[str, Any]) -> tuple[Term, ...]:
    """Their cost and constraints as built-in terms."""
    r, k = cost_weights(hp)
    fin = np.asarray(hp["final_state"][:4], dtype=float)
    target = np.array([hp["ladder_distance"], 0.0])
    pos = fin[:2] - target
    return (joint_weights(tuple(r), tuple(k), weight=2.0, name="their_cost"),
            step_range(hp["min_timestep"], hp["max_timestep"]),
            Term("first_torque", "start", MotorTorques(), lower=0.0, upper=0.0),
            catch_box(frame=GRIPPER_BOX, name="gripper_position",
                      position_lower=tuple(pos - POSITION_BOX),
                      position_upper=tuple(pos + POSITION_BOX)),
            catch_box(tuple(fin[2:] - VELOCITY_BOX), tuple(fin[2:] + VELOCITY_BOX),
                      frame=GRIPPER, name="gripper_velocity"),
            frame_clearance(GRIPPER, CLEAR_GRIPPER, include_target=True, include_grip=True,
                            name="gripper_clearance"),
            frame_clearance(TAIL_TIP, CLEAR_TAIL, include_target=True, name="tail_clearance"))


def bf_problem(hp: dict[str, Any]) -> tuple[PhaseSpec, Transcription]:
    """The BF swing as one phase, and its transcription (no cost but the terms')."""
    robot = bf_robot(hp)
    x0 = np.asarray(hp["initial_state"], dtype=float)
    d = float(hp["ladder_distance"])
    n = int(hp["n"])
    duration = float(hp["init_guess"][1])
    spec = PhaseSpec(robot, (d, 0.0), n, (x0[:3], x0[3:]), end_at_rest=False,
                     dt_goal=duration / (n - 1), terms=bf_terms(hp), bars=((-d, 0.0),))
    zero = CostWeights(q=0.0, v=0.0, tau=0.0, dt=0.0, qf=0.0, vf=0.0)
    tr = Transcription(scheme="hermite_simpson", time_mode="shared", weights=zero,
                       joint_limits=True, max_speed=float(hp["speed_limit"]),
                       dt_goal=duration / (n - 1))
    return spec, tr


def running_cost(hp: dict[str, Any], v: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Their integrand ``R (T1 u1^2 + T2 u2^2) + K (V1 qd2^2 + V2 qd3^2)`` per row."""
    r, k = cost_weights(hp)
    return (tau**2) @ r + (v**2) @ k


def trapezoid(t: np.ndarray, g: np.ndarray) -> float:
    """``int g dt`` by the trapezoid over the rows (Drake's rule for the running cost)."""
    return float(np.sum(0.5 * (g[1:] + g[:-1]) * np.diff(t)))


def published_rows() -> dict[str, np.ndarray]:
    """The published BF trajectory (100 Hz rows of their plan's interpolant)."""
    d = np.genfromtxt(DATA / "BF_traj_100Hz_decimated.csv", delimiter=",", names=True)
    cols = ("arm1_Ang", "tail_Ang", "phi")
    return {"t": d["time"], "q": np.column_stack([d[f"{c}_pos"] for c in cols]),
            "v": np.column_stack([d[f"{c}_vel"] for c in cols]),
            "tau": np.column_stack([d["tail_torque"], d["phi_torque"]])}


def constraint_margins(hp: dict[str, Any], q: np.ndarray, v: np.ndarray,
                       tau: np.ndarray) -> dict[str, float]:
    """How each of their constraints holds on rows ``q, v, tau`` (negative: violated)."""
    d = float(hp["ladder_distance"])
    bars = {"back": np.array([-d, 0.0]), "front": np.array([d, 0.0]), "swing": np.zeros(2)}
    grip = np.array([np.asarray(GRIPPER.at(x)).ravel() for x in q])
    tail = np.array([np.asarray(TAIL_TIP.at(x)).ravel() for x in q])
    fin = np.asarray(hp["final_state"][:4], dtype=float)
    end = np.asarray(GRIPPER_BOX.at(q[-1])).ravel()
    jac = np.asarray(ca.DM(ca.Function("j", [s := ca.SX.sym("q", 3)],
                                       [ca.jacobian(GRIPPER.at(s), s)])(q[-1])))
    end_v = jac @ v[-1]
    out = {"torque": float(hp["tau_limit"] - np.abs(tau).max()),
           "speed": float(hp["speed_limit"] - np.abs(v).max()),
           "joint limits": float(np.min(np.asarray(hp["theta_limit"]) - np.abs(q))),
           "final position": float(POSITION_BOX - np.abs(end - fin[:2]).max()),
           "final velocity": float(VELOCITY_BOX - np.abs(end_v - fin[2:]).max())}
    for (name, bound), bar in zip((("back", 0), ("front", 1), ("swing", 2)), bars.values(),
                                  strict=True):
        out[f"gripper - {name} bar"] = float(
            np.linalg.norm(grip - bar, axis=1).min() - CLEAR_GRIPPER[bound])
    for name, bound in (("back", 0), ("front", 1)):
        out[f"tail - {name} bar"] = float(
            np.linalg.norm(tail - bars[name], axis=1).min() - CLEAR_TAIL[bound])
    return out


GUESSES = (("linear", 1), ("pump", 1))
"""Cold guesses tried (our straight line; our pump guess with one swing); the cheapest
verified plan is kept."""
COST_RATIO = 1.25
"""The claim: the cheapest cold plan costs at most this many times the published one."""


@dataclass
class BFResult:
    """One plan of BF and its numbers."""

    label: str
    result: PhaseResult
    first_error: float
    wall: float
    refinements: int
    path_violation: float
    path_holds: bool
    cost_knots: float
    cost_100hz: float
    margins: dict[str, float]
    hook_end: np.ndarray

    @property
    def verified(self) -> bool:
        """Converged, re-integrated within the tolerance and every term holding."""
        ver = self.result.verification
        return (self.result.report.success and ver is not None and self.path_holds
                and ver.max_state_error <= DEFAULT_TOLERANCE)


def measured(hp: dict[str, Any], label: str, res: PhaseResult, tr: Transcription,
             solver: SolverOptions, t0: float) -> BFResult:
    """Refine ``res`` until verified (at most :data:`REFINEMENTS` rounds) and measure it."""
    rounds = 0
    first = res.verification.max_state_error if res.verification is not None else math.nan
    while (res.verification is not None and rounds < REFINEMENTS
           and res.verification.max_state_error > DEFAULT_TOLERANCE):
        res = refine(res, tr, solver, tolerance=DEFAULT_TOLERANCE)
        rounds += 1
    wall = time.perf_counter() - t0
    reports = verify_path(res.spec, res.scheme, res.q, res.v, res.tau, res.h, res.tau_mid)
    worst = max(reports, key=lambda r: r.worst_violation / r.tolerance)
    t, q, v, u, _ = reintegrated_samples(res.spec.robot, res.scheme, res.q, res.v, res.tau,
                                         res.h, res.tau_mid, step=0.01)
    hook = ca.evalf(hand_in_plane(res.spec.robot, ca.SX(ca.DM(res.q[-1]))))
    return BFResult(label, res, first, wall, rounds, worst.worst_violation,
                    all(r.holds for r in reports),
                    trapezoid(res.time, running_cost(hp, res.v, res.tau)),
                    trapezoid(t, running_cost(hp, v, u)),
                    constraint_margins(hp, q, v, u), np.asarray(hook).ravel())


def published_knots(hp: dict[str, Any]) -> dict[str, np.ndarray]:
    """The published rows at their plan's ``n`` equal-step knots (linear between rows)."""
    rows = published_rows()
    tk = np.linspace(rows["t"][0], rows["t"][-1], int(hp["n"]))
    return {"t": tk, **{k: np.column_stack([np.interp(tk, rows["t"], a[:, j])
                                            for j in range(a.shape[1])])
                        for k, a in rows.items() if k != "t"}}


def plan_cold(hp: dict[str, Any], solver: SolverOptions,
              guesses: tuple[tuple[str, int], ...] = GUESSES) -> list[BFResult]:
    """BF planned from each of ``guesses`` (no published data), refined and measured."""
    spec, tr = bf_problem(hp)
    out = []
    for guess, swings in guesses:
        t0 = time.perf_counter()
        try:
            res = solve_phase(spec, tr, solver, guess=guess, swings=swings)
        except PlanningFailed:
            continue
        out.append(measured(hp, f"cold, {guess} guess", res, tr, solver, t0))
    return out


def plan_from_published(hp: dict[str, Any], solver: SolverOptions) -> BFResult | None:
    """BF started from the published knots (for comparison: the same basin, our NLP)."""
    spec, tr = bf_problem(hp)
    k = published_knots(hp)
    t0 = time.perf_counter()
    nlp, block = build_phase(spec, tr)
    warm_guess(nlp, block, WarmStart(np.hstack([k["q"], k["v"]]), k["tau"],
                                     0.5 * (k["tau"][1:] + k["tau"][:-1]), np.diff(k["t"])))
    try:
        w, report = solve_nlp(nlp, solver)
    except PlanningFailed:
        return None
    res = result_from(nlp, block, w, report, solver.verify)
    return measured(hp, "from the published knots", res, tr, solver, t0)


def _row(r: BFResult, published_cost: float) -> str:
    res, ver = r.result, r.result.verification
    assert ver is not None
    h = np.diff(res.time) * 1e3
    return (f"| {r.label} | {res.spec.knots} | {res.time[-1]:.2f} | {h.min():.1f}-{h.max():.1f} | "
            f"{r.cost_knots:.0f} | {r.cost_100hz:.0f} | {r.cost_100hz / published_cost:.3f} | "
            f"{ver.max_state_error:.1e} | {r.path_violation:.1e} | "
            f"{res.report.iterations} | {r.refinements} | {r.wall:.1f} |")


def section(hp: dict[str, Any], cold: list[BFResult], warm: BFResult | None,
            load: str) -> list[str]:
    """The report's section (Markdown lines)."""
    rows, knots = published_rows(), published_knots(hp)
    pub_100 = trapezoid(rows["t"], running_cost(hp, rows["v"], rows["tau"]))
    pub_knots = trapezoid(knots["t"], running_cost(hp, knots["v"], knots["tau"]))
    pub_margins = constraint_margins(hp, rows["q"], rows["v"], rows["tau"])
    r, k = cost_weights(hp)
    best = min(cold, key=lambda b: b.cost_100hz) if cold else None
    pub_hook = np.asarray(ca.evalf(hand_in_plane(bf_robot(hp), ca.SX(ca.DM(rows["q"][-1]))))
                          ).ravel()
    out = [HEADING, "",
           "Generated by `python scripts/ricmonk_bf.py --markdown docs/ricmonk.md` (this "
           "section only); checked by `python scripts/ricmonk_bf.py --check`.", "",
           "RicMonk's own problem for its back-to-front swing (`formulation.md`, "
           "`hyperparameters_BF.txt`, the boxes and clearances of their `trajopt_utils.py`), "
           "posed with built-in terms on one phase of `robots/ricmonk.urdf` hanging from the "
           f"middle of three bars {hp['ladder_distance']} m apart, from their initial state:",
           "",
           "| theirs | here |", "|---|---|",
           f"| `J = sum R (T1 u1^2 + T2 u2^2) + K (V1 qd2^2 + V2 qd3^2)`, R = {hp['R']}, "
           f"T = ({hp['torque1_multip']}, {hp['torque2_multip']}), K = {hp['K']}, "
           f"V = ({hp['theta2VelMultip']}, {hp['theta3VelMultip']}), W = "
           f"{hp['time_panalization']} | `joint_weights(torque=({r[0]:g}, {r[1]:g}), "
           f"velocity=({k[0]:g}, {k[1]:g}, {k[2]:g}), weight=2)`, no other cost (all "
           "`CostWeights` 0) |",
           f"| {hp['n']} knots, equal steps, {hp['min_timestep']}-{hp['max_timestep']} s | "
           f"`knots={hp['n']}`, `time_mode=\"shared\"`, `step_range({hp['min_timestep']}, "
           f"{hp['max_timestep']})` |",
           "| zero torque at the first knot | `Term(\"first_torque\", \"start\", "
           "torques, lower=0, upper=0)` |",
           f"| `|u| <= {hp['tau_limit']}` N m, `|qd| <= {hp['speed_limit']}` rad/s, "
           f"`|q| <= {hp['theta_limit']}` | torque limits {hp['tau_limit']} N m, "
           f"`max_speed={hp['speed_limit']}`, `joint_limits=True` |",
           f"| gripper at ({hp['final_state'][0]}, {hp['final_state'][1]}) +- "
           f"{POSITION_BOX} m, velocity ({hp['final_state'][2]}, {hp['final_state'][3]}) +- "
           f"{VELOCITY_BOX} m/s | `catch_box(position_lower=..., position_upper=..., "
           "frame=gripper)` (replaces the hand-on-bar catch), `catch_box(velocity_lower, "
           "velocity_upper, frame=gripper)` |",
           f"| gripper from the back, front, swing bar >= {CLEAR_GRIPPER} m; tail tip from "
           f"back, front >= {CLEAR_TAIL} m | `frame_clearance(gripper, (...), "
           "include_target=True, include_grip=True)`, `frame_clearance(tail_tip, (...), "
           "include_target=True)` |", "",
           f"The gripper and the tail tip are points of their planar kinematics (arms {ARM} m "
           f"({ARM_BOX} m in the position box), tail {TAIL} m), given to the terms as point "
           "functions, since their constraints are posed on these points (the URDF's own "
           "`hook_2` frame lies up to a few cm from their gripper point). Their "
           "constraints hold at the knots; here the clearances and limits "
           "also hold at the midpoints and are checked between the knots on the "
           "re-integrated motion.", "",
           f"The cost J by their formula (the trapezoid): the published trajectory's "
           f"{pub_100:.0f} on its {len(rows['t'])} rows at 100 Hz ({pub_knots:.0f} on its "
           f"{hp['n']} equal-step knots, interpolated from the rows). Ours on 100 Hz samples "
           "of the re-integrated motion, and at the knots. Every plan below is verified "
           f"(state error <= {DEFAULT_TOLERANCE:g}, every term within its tolerance) "
           "unless marked.", "",
           "| plan | knots | duration [s] | steps [ms] | J, knots | J, 100 Hz | "
           "/ published | state error | worst term violation | IPOPT iterations | "
           "refinements | wall [s] |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|",
           f"| published (Drake, SNOPT, warm-started from their earlier plans) | {hp['n']} | "
           f"{rows['t'][-1]:.2f} | {1e3 * np.diff(knots['t'])[0]:.1f} | {pub_knots:.0f} | "
           f"{pub_100:.0f} | 1 | | | | | |"]
    for b in [*cold, *([warm] if warm is not None else [])]:
        out.append(_row(b, pub_100) + ("" if b.verified else " (not verified)"))
    names = list(pub_margins)
    out += ["", "Margins of their constraints (negative: violated) on the published rows and "
            "on the re-integrated motion of the cheapest cold plan, 100 Hz [N m, rad/s, rad, "
            "m, m/s]:", "",
            "| constraint | published | " + (best.label if best else "cold") + " |",
            "|---|---|---|"]
    for n in names:
        out.append(f"| {n} | {pub_margins[n]:.2g} | "
                   + (f"{best.margins[n]:.2g}" if best else "") + " |")
    if best is not None:
        ratio = best.cost_100hz / pub_100
        others = [b for b in cold if b is not best]
        out += ["", f"The cheapest cold plan ({best.label}) costs {ratio:.3f} times the "
                f"published one by the same formula, {best.result.time[-1]:.2f} s long "
                f"against {rows['t'][-1]:.2f} s"
                + "".join(f"; the {b.label.split(', ')[1]} ends in a "
                          f"{b.result.time[-1]:.2f} s swing costing {b.cost_100hz:.0f}"
                          for b in others)
                + f". On their {hp['n']} equal steps it re-integrates with a state error of "
                f"{best.first_error:.1e}, above the tolerance, so the mesh was refined "
                f"{best.refinements} time(s) where the error was (the steps keep their "
                "proportions under the shared duration, but are no longer equal)."
                + ("" if warm is None else
                   f" Started from the published knots instead (not cold), the same NLP "
                   f"ends at J = {warm.cost_100hz:.0f} ({warm.cost_100hz / pub_100:.3f} "
                   f"times the published), verified after {warm.refinements} refinement(s) "
                   f"(state error on the 40 knots {warm.first_error:.1e})"
                   + (": a cheaper local optimum than the cold guesses reach."
                      if warm.cost_100hz < best.cost_100hz - 1.0 else "."))
                + f" At the catch the URDF's own `hook_2` is at ({best.hook_end[0]:.3f}, "
                f"{best.hook_end[1]:.3f}) m, the published plan's at ({pub_hook[0]:.3f}, "
                f"{pub_hook[1]:.3f}) m, against their gripper point's "
                f"({hp['final_state'][0]}, {hp['final_state'][1]}) m."]
    return out + ["", f"Timings on the shared two-core machine ({load}).", ""]


def claims(hp: dict[str, Any], cold: list[BFResult]) -> list[Claim]:
    """The section's claims."""
    rows = published_rows()
    pub = trapezoid(rows["t"], running_cost(hp, rows["v"], rows["tau"]))
    pub_margins = constraint_margins(hp, rows["q"], rows["v"], rows["tau"])
    out = [Claim(f"the published BF meets their constraints at its rows (least margin "
                 f"{min(pub_margins.values()):.1e})", min(pub_margins.values()) >= -1e-6)]
    verified = [b for b in cold if b.verified]
    out.append(Claim(f"a cold plan is verified ({len(verified)} of {len(cold)} guesses)",
                     bool(verified)))
    if verified:
        best = min(verified, key=lambda b: b.cost_100hz)
        h = np.diff(best.result.time)
        out += [Claim(f"its steps within [{hp['min_timestep']}, {hp['max_timestep']}] s "
                      f"({h.min():.4f}-{h.max():.4f})",
                      hp["min_timestep"] - 1e-9 <= h.min() and h.max() <= hp["max_timestep"]
                      + 1e-9),
                Claim(f"its re-integrated motion meets their constraints within 1e-3 "
                      f"(least margin {min(best.margins.values()):.1e})",
                      min(best.margins.values()) >= -1e-3),
                Claim(f"its cost by their formula is at most {COST_RATIO} times the "
                      f"published ({best.cost_100hz:.0f} / {pub:.0f} = "
                      f"{best.cost_100hz / pub:.3f})", best.cost_100hz <= COST_RATIO * pub)]
    return out


def write_section(path: Path, lines: list[str]) -> None:
    """Replace ``path``'s section from :data:`HEADING` on (or append it)."""
    text = path.read_text() if path.exists() else ""
    head = text.split(HEADING)[0].rstrip("\n")
    path.write_text((head + "\n\n" if head else "") + "\n".join(lines))


def main(argv: list[str] | None = None) -> int:
    """Plan BF, print the section (and write it with ``--markdown``)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--markdown", type=Path, help="write the section into this file")
    ap.add_argument("--check", action="store_true",
                    help="exit 1 when a claim of the section no longer holds")
    ap.add_argument("--quick", action="store_true",
                    help="the pump guess only (no straight line, no start from the "
                         "published knots)")
    args = ap.parse_args(argv)
    lines, stated = run(args.quick)
    print("\n".join(lines))
    if args.markdown:
        write_section(args.markdown, lines)
    return verdict(stated) if args.check else 0


def run(quick: bool = False) -> tuple[list[str], list[Claim]]:
    """Plan BF (cold; and from the published knots unless ``quick``): section and claims."""
    import os

    hp = hyperparameters()
    solver = SolverOptions(max_iter=3000)
    cold = plan_cold(hp, solver, GUESSES[1:] if quick else GUESSES)
    warm = None if quick else plan_from_published(hp, solver)
    load = "load average {:.1f}, {:.1f}, {:.1f} at the end".format(*os.getloadavg())
    return section(hp, cold, warm, load), claims(hp, cold)


if __name__ == "__main__":
    sys.exit(main())
