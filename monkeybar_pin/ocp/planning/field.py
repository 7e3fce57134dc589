"""Handhold fields: bars anywhere in the plane, a start bar, a goal bar.

A :class:`HandholdField` is the input of the route search
(:mod:`monkeybar_pin.ocp.planning.route`): unlike a
:class:`~monkeybar_pin.ocp.planning.layout.BarLayout` its bars are not taken in
order; a route picks some of them. This module holds the field itself
and the geometric checks of one step between two of its bars, all from
the robot's own lengths (``docs/route.md``):

* **spacing**: no two bars closer than :func:`bar_clearance` (bars inside each other);
* **reach**: the step's distance between the robot's inner reach (unequal arms cannot
  fold the hands together) and :data:`REACH_FRACTION` of its full reach;
* **above the robot**: the target bar is higher than the centre of mass of the robot
  hanging still from the gripping bar (:func:`hang_depth`), so the free hand swings
  up to it rather than down past the robot's own body;
* **clearance**: in that pose no other bar of the field is within
  :func:`bar_clearance` of the robot's links.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from monkeybar_pin._fields import shown
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.planning.guess import goal_configuration, wrap_centre
from monkeybar_pin.ocp.planning.layout import MAX_BARS, MAX_COORDINATE, BarLayout
from monkeybar_pin.robot.model import Robot

CLEARANCE_FRACTION = 0.05
"""Bar size and clearance as a fraction of the robot's reach (0.1 m for a 2 m reach)."""
REACH_FRACTION = 0.95
"""Longest step as a fraction of the reach: a catch with the arms straight is singular."""


def bar_clearance(robot: Robot) -> float:
    """Smallest distance [m] between two bars, and between a bar and the robot's links."""
    return CLEARANCE_FRACTION * robot.reach


def inner_reach(robot: Robot) -> float:
    """Smallest hand-to-hand distance [m] of ``robot`` (0 unless one link outreaches the rest)."""
    lengths = list(robot.link_lengths.values())
    return max(0.0, 2 * max(lengths) - sum(lengths)) if lengths else 0.0


def _index(name: str, value: object, n_bars: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidParameter(f"{name} must be a bar index (an integer), got {shown(value)}")
    if not 0 <= int(value) < n_bars:
        raise InvalidParameter(f"{name} {int(value)} is not a bar of the field "
                               f"(bars 0 to {n_bars - 1})")
    return int(value)


@dataclass(frozen=True)
class HandholdField:
    """Bars anywhere in the plane, with the bar the robot starts on and the one to reach.

    Attributes:
        bars: Bar positions ``((x0, z0), (x1, z1), ...)`` in plane coordinates [m].
        start: Index of the start bar (the robot hangs still below it).
        goal: Index of the goal bar.
    """

    bars: tuple[tuple[float, float], ...]
    start: int = 0
    goal: int = -1

    def __post_init__(self) -> None:
        try:
            arr = np.asarray(self.bars, dtype=float)
        except (TypeError, ValueError):
            arr = np.zeros(0)
        if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) < 2 or not np.all(np.isfinite(arr)):
            raise InvalidParameter("a handhold field needs at least two finite (x, z) bar "
                                   f"positions [m], got {shown(self.bars)}")
        if len(arr) > MAX_BARS:
            raise InvalidParameter(f"a field of {len(arr):,} bars is above the limit of "
                                   f"{MAX_BARS:,} bars "
                                   "(monkeybar_pin.ocp.planning.layout.MAX_BARS)")
        if np.abs(arr).max() > MAX_COORDINATE:
            raise InvalidParameter(f"a bar is {np.abs(arr).max():.4g} m from the origin, "
                                   f"beyond {MAX_COORDINATE:g} m: are the bars in metres?")
        goal = self.goal + len(arr) if isinstance(self.goal, int) and self.goal < 0 else self.goal
        start = _index("start_bar", self.start, len(arr))
        goal = _index("goal_bar", goal, len(arr))
        if start == goal:
            raise InvalidParameter(f"start_bar and goal_bar are the same bar ({start}): "
                                   "there is nothing to traverse")
        object.__setattr__(self, "bars", tuple((float(x), float(z)) for x, z in arr))
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "goal", goal)
        i, j, d = self.closest_pair()
        if d < 1e-9:
            raise InvalidParameter(f"bars {i} and {j} are at the same position {self.bars[i]}")

    @property
    def array(self) -> NDArray[np.float64]:
        """Bars as a (B, 2) array [m]."""
        return np.asarray(self.bars, dtype=float)

    def __len__(self) -> int:
        return len(self.bars)

    def closest_pair(self) -> tuple[int, int, float]:
        """The two nearest bars ``(i, j, distance [m])``, ``i < j``."""
        arr = self.array
        d = np.linalg.norm(arr[:, None, :] - arr[None, :, :], axis=2)
        d[np.diag_indices(len(arr))] = np.inf
        i, j = np.unravel_index(int(np.argmin(d)), d.shape)
        return int(min(i, j)), int(max(i, j)), float(d[i, j])

    def check_spacing(self, robot: Robot) -> None:
        """Refuse bars inside each other for ``robot``.

        Raises:
            InvalidParameter: Two bars closer than :func:`bar_clearance` of the robot.
        """
        i, j, d = self.closest_pair()
        limit = bar_clearance(robot)
        if d < limit:
            raise InvalidParameter(
                f"bars {i} and {j} are {d:.4f} m apart, inside each other for robot "
                f"{robot.name!r} (bars must be at least {limit:.4f} m apart: "
                f"{CLEARANCE_FRACTION:g} x its {robot.reach:.4g} m reach)")

    def layout(self, route: tuple[int, ...]) -> BarLayout:
        """The bars of ``route`` (field indices, in order) as a chain layout."""
        return BarLayout(tuple(self.bars[i] for i in route))


@lru_cache(maxsize=64)
def hang_depth(robot: Robot) -> float:
    """Depth [m] of the centre of mass below the grip, the robot hanging still."""
    model = robot.model
    com = pin.centerOfMass(model, model.createData(), np.asarray(wrap_centre(robot)))
    return float(-(com - robot.plane.origin) @ robot.plane.vertical)


def _segment_distance(p: NDArray[np.float64], a: NDArray[np.float64],
                      b: NDArray[np.float64]) -> float:
    """Distance [m] from point ``p`` to the segment ``a``-``b``."""
    ab = b - a
    t = 0.0 if float(ab @ ab) == 0.0 else float(np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0))
    return float(np.linalg.norm(p - a - t * ab))


@lru_cache(maxsize=4096)
def catch_pose(robot: Robot, dx: float, dz: float) -> NDArray[np.float64]:
    """The hanging catch pose of a step by ``(dx, dz)`` [m] as chain points.

    Returns:
        The in-plane positions of the grip, every chain joint and the free hand (rows,
        relative to the gripping bar) [m].
    """
    q = goal_configuration(robot, (dx, dz))
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    rows = np.vstack([robot.plane.horizontal, robot.plane.vertical])
    joints = [model.getJointId(j) for j in robot.chain_joints]
    hand = data.oMf[robot.frame_id(robot.free_hand_frame)].translation
    pts = [rows @ (data.oMi[j].translation - robot.plane.origin) for j in joints]
    pts.append(rows @ (hand - robot.plane.origin))
    return np.vstack([np.zeros(2), *pts])


def step_refusal(robot: Robot, field: HandholdField, i: int, j: int) -> str | None:
    """Why a swing from bar ``i`` to bar ``j`` of ``field`` is infeasible, or ``None``.

    The reach, "above the robot" and clearance checks of the module docstring, on the
    robot gripping bar ``i`` (the hanging catch pose is the same physical pose for
    either hand).
    """
    bars = field.array
    offset = bars[j] - bars[i]
    distance = float(math.hypot(*offset))
    if distance > REACH_FRACTION * robot.reach:
        return f"{distance:.3f} m is beyond {REACH_FRACTION:g} x the reach {robot.reach:.3f} m"
    inner = inner_reach(robot)
    if distance < inner + bar_clearance(robot):
        return f"{distance:.3f} m is inside the inner reach {inner:.3f} m"
    try:
        pts = catch_pose(robot, float(offset[0]), float(offset[1]))
    except InvalidParameter:
        return "no catch pose reaches it"
    if float(offset[1]) <= -hang_depth(robot):
        return (f"it is {-float(offset[1]):.3f} m below the gripping bar, not above the "
                f"robot (its centre of mass hangs {hang_depth(robot):.3f} m below)")
    clear = bar_clearance(robot)
    for k in range(len(bars)):
        if k in (i, j):
            continue
        p = bars[k] - bars[i]
        if any(_segment_distance(p, a, b) < clear for a, b in zip(pts, pts[1:], strict=False)):
            return f"bar {k} is inside the robot's catch pose"
    return None



def seeded_field(robot: Robot, n_bars: int, seed: int, spacing: float = 0.6,
                 band: float = 0.5, attempts: int = 100) -> HandholdField:
    """A random field of ``n_bars`` bars along a corridor, scaled to ``robot``'s reach.

    Bar ``k`` is drawn near ``x = k x spacing`` reaches (jitter +-0.4 spacing) at a
    height uniform in a ``band`` reaches high corridor, at least 4 x :func:`bar_clearance`
    from the others. The start is bar 0 at the origin, the goal the last bar, at the
    start's height ``spacing x (n_bars - 1)`` reaches away. Draws are repeated
    (same seed stream) until some chain of feasible swings links start and goal.

    Raises:
        InvalidParameter: No such field in ``attempts`` draws.
    """
    reach, gap = robot.reach, 4 * bar_clearance(robot)
    rng = np.random.default_rng(seed)
    for _ in range(attempts):
        x = (np.arange(n_bars) + rng.uniform(-0.4, 0.4, n_bars)) * spacing * reach
        z = rng.uniform(-0.5, 0.5, n_bars) * band * reach
        x[0], z[0], x[-1], z[-1] = 0.0, 0.0, spacing * reach * (n_bars - 1), 0.0
        pts = np.column_stack([x, z])
        d = np.linalg.norm(pts[:, None] - pts[None], axis=2)
        if d[~np.eye(n_bars, dtype=bool)].min() < gap:
            continue
        field = HandholdField(tuple(map(tuple, pts)), 0, n_bars - 1)
        if _linked(robot, field):
            return field
    raise InvalidParameter(f"no linked field of {n_bars} bars in {attempts} draws")


def _linked(robot: Robot, field: HandholdField) -> bool:
    """Whether feasible swings (geometry only) chain the start to the goal."""
    seen, todo = {field.start}, [field.start]
    while todo:
        i = todo.pop()
        for j in range(len(field)):
            if j not in seen and step_refusal(robot, field, i, j) is None:
                seen.add(j)
                todo.append(j)
    return field.goal in seen
