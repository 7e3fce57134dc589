"""Design sweeps: link parameters x layouts x catch, as a list of cases.

:class:`SweepSpec` describes the sweep (a grid, a list or seeded random samples of
design parameters, see :mod:`monkeybar_pin.design.params`), :meth:`SweepSpec.cases`
expands it into :class:`Case` objects in a fixed order with stable ids, and
:func:`monkeybar_pin.design.runner.run_sweep` plans them (serially, on local
processes or on a Dask cluster).
"""

from __future__ import annotations

import hashlib
import itertools
import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any, Literal

import numpy as np

from monkeybar_pin._fields import shown
from monkeybar_pin._files import package_versions
from monkeybar_pin.design.params import parse_parameters
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.transcription.edges import CATCH_EDGES

SweepKind = Literal["grid", "list", "random"]
SWEEP_KINDS = ("grid", "list", "random")

MAX_CASES = 100_000
"""Largest number of cases of a sweep (design points x layouts x catches).

Checked from the value counts before any case is built. At about a second per
case, 100,000 cases are a day on a four-process cluster; each case keeps a row
file, and the results table holds every row in memory.
"""


@dataclass(frozen=True)
class Case:
    """One planning case of a sweep.

    Attributes:
        index: Position in the sweep's case order.
        values: Design values, ``((name, value), ...)`` [kg, m, kg m^2].
        layout: Index into :attr:`SweepSpec.layouts`.
        catch: Catch edge kind.
        context: Digest of everything else that defines the case: the base robot
            (URDF and load options), the case's bar positions, the plan options and
            the package versions (see :meth:`SweepSpec.context`).
        case_id: Stable id (index and a hash of all the above), used for file names:
            a re-run into the same folder skips a case only if nothing defining it
            changed.
    """

    index: int
    values: tuple[tuple[str, float], ...]
    layout: int
    catch: str
    context: str = ""
    case_id: str = ""

    def __post_init__(self) -> None:
        text = repr((self.values, self.layout, self.catch, self.context))
        digest = hashlib.sha256(text.encode()).hexdigest()[:8]
        object.__setattr__(self, "case_id", f"case{self.index:05d}-{digest}")


def _floats(name: str, values: object) -> tuple[float, ...]:
    """The values of parameter ``name``: a sequence of real numbers (not booleans, not text)."""
    if isinstance(values, (str, bytes)) or not isinstance(values, (Sequence, np.ndarray)):
        raise InvalidParameter(f"values of {name} must be a sequence of numbers, got "
                               f"{type(values).__name__} {shown(values)}")
    for v in values:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
            raise InvalidParameter(f"values of {name} must be numbers, got "
                                   f"{type(v).__name__} {shown(v)} in {shown(values)}")
    return tuple(float(v) for v in values)


def _integer(name: str, value: Any, low: int) -> None:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral) \
            or value < low:
        raise InvalidParameter(f"SweepSpec.{name} must be an integer >= {low}, got "
                               f"{type(value).__name__} {shown(value)}")


def _sequence(name: str, value: Any) -> tuple[Any, ...]:
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise InvalidParameter(f"SweepSpec.{name} must be a sequence (tuple or list), got "
                               f"{type(value).__name__} {shown(value)}")
    return tuple(value)


@dataclass(frozen=True, eq=False)
class SweepSpec:
    """A design sweep.

    Attributes:
        base: The traverse every case starts from (robot, plan options; its layout
            and catch are the defaults of :attr:`layouts` and :attr:`catches`).
        parameters: Per design parameter (``"<link>.<field>"``): the values (grid,
            list) or the bounds ``(low, high)`` (random) [kg, m, kg m^2].
        kind: ``"grid"`` (Cartesian product), ``"list"`` (the i-th values of every
            parameter together) or ``"random"`` (uniform samples within the bounds).
        layouts: Bar layouts swept (default: the base layout).
        catches: Catch kinds swept (default: the base catch).
        samples: Number of random samples (``"random"`` only).
        seed: Seed of the random samples (an integer >= 0).

    Raises:
        InvalidParameter: Any argument of the wrong type or out of range (named),
            a repeated catch, or more than :data:`MAX_CASES` cases.
        LinkNotFound: A parameter names an unknown link.
    """

    base: TraverseSpec
    parameters: Mapping[str, tuple[float, ...]]
    kind: SweepKind = "grid"
    layouts: tuple[BarLayout, ...] = ()
    catches: tuple[str, ...] = ()
    samples: int = 0
    seed: int = 0
    names: tuple[str, ...] = field(init=False, default=())

    def __post_init__(self) -> None:
        if not isinstance(self.base, TraverseSpec):
            raise InvalidParameter(f"SweepSpec.base must be a TraverseSpec, got "
                                   f"{type(self.base).__name__} {shown(self.base)}")
        if not isinstance(self.parameters, Mapping):
            raise InvalidParameter(
                "SweepSpec.parameters must be a mapping of parameter name to values, e.g. "
                f"{{'arm2.length': (0.9, 1.1)}}, got {type(self.parameters).__name__} "
                f"{shown(self.parameters)}")
        if self.kind not in SWEEP_KINDS:
            raise InvalidParameter(f"sweep kind must be one of {SWEEP_KINDS}, got {self.kind!r}")
        if not self.parameters:
            raise InvalidParameter("a sweep needs at least one design parameter")
        _integer("seed", self.seed, 0)
        _integer("samples", self.samples, 0)
        object.__setattr__(self, "layouts", _sequence("layouts", self.layouts))
        object.__setattr__(self, "catches", _sequence("catches", self.catches))
        params = parse_parameters(self.base.robot, self.parameters)
        table = {p.name: _floats(p.name, self.parameters[p.name]) for p in params}
        for p in params:
            values = table[p.name]
            if not values:
                raise InvalidParameter(f"{p.name} has no values: the sweep would be empty")
            for v in values:
                p.check(v)
        if self.kind == "random":
            self._check_random(table)
        if self.kind == "list" and len({len(v) for v in table.values()}) > 1:
            raise InvalidParameter(
                "a list sweep takes the same number of values for every parameter, got "
                + ", ".join(f"{k}: {len(v)}" for k, v in table.items()))
        object.__setattr__(self, "parameters", table)
        object.__setattr__(self, "names", tuple(table))
        object.__setattr__(self, "layouts", self.layouts or (self.base.layout,))
        object.__setattr__(self, "catches", self.catches or (self.base.catch,))
        for layout in self.layouts:
            if not isinstance(layout, BarLayout):
                raise InvalidParameter(f"layouts must be BarLayout objects, got "
                                       f"{type(layout).__name__} {shown(layout)}")
        for catch in self.catches:
            if not isinstance(catch, str) or catch not in CATCH_EDGES:
                raise InvalidParameter(f"catch must be one of {tuple(CATCH_EDGES)}, got {catch!r}")
        if len(set(self.catches)) != len(self.catches):
            raise InvalidParameter(f"a catch kind is given twice: {list(self.catches)}")
        self._check_size()

    def size(self) -> int:
        """Number of cases (design points x layouts x catches), counted without building them."""
        if self.kind == "grid":
            points = math.prod(len(v) for v in self.parameters.values())
        elif self.kind == "list":
            points = len(next(iter(self.parameters.values())))
        else:
            points = self.samples
        return points * len(self.layouts) * len(self.catches)

    def _check_size(self) -> None:
        n = self.size()
        if n > MAX_CASES:
            raise InvalidParameter(
                f"the sweep has {n:,} cases ({self.kind}: design points x {len(self.layouts)} "
                f"layout(s) x {len(self.catches)} catch(es)); the limit is {MAX_CASES:,} "
                "(monkeybar_pin.design.sweep.MAX_CASES): sweep fewer values or samples")

    def context(self, layout: int) -> str:
        """Digest of what defines a case besides its values and catch.

        The base robot (URDF text and load options), the bar positions of layout
        ``layout``, every other plan option of :attr:`base` (transcription, solver,
        knots...) and the versions of the package and its solvers.
        """
        plan = tuple((f.name, getattr(self.base, f.name)) for f in fields(TraverseSpec)
                     if f.name not in ("robot", "layout", "catch"))
        robot = self.base.robot
        text = repr((robot.urdf, sorted(robot.load_options.items()),
                     self.layouts[layout].bars, plan, sorted(package_versions().items())))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def _check_random(self, table: Mapping[str, tuple[float, ...]]) -> None:
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or self.samples < 1:
            raise InvalidParameter(
                f"a random sweep needs samples >= 1, got {self.samples!r}")
        for name, bounds in table.items():
            if len(bounds) != 2:
                raise InvalidParameter(
                    f"a random sweep takes bounds [low, high] for {name}, got {list(bounds)}")
            if bounds[0] > bounds[1]:
                raise InvalidParameter(
                    f"bounds of {name}: lower {bounds[0]} > upper {bounds[1]}")

    def design_points(self) -> list[tuple[tuple[str, float], ...]]:
        """The design values of the sweep, in order (without layouts and catches)."""
        names, table = self.names, self.parameters
        if self.kind == "grid":
            combos = list(itertools.product(*(table[n] for n in names)))
        elif self.kind == "list":
            combos = list(zip(*(table[n] for n in names), strict=True))
        else:
            rng = np.random.default_rng(self.seed)
            low = np.array([table[n][0] for n in names])
            high = np.array([table[n][1] for n in names])
            combos = [tuple(row) for row in rng.uniform(low, high, (self.samples, len(names)))]
        return [tuple((n, float(v)) for n, v in zip(names, c, strict=True)) for c in combos]

    def cases(self) -> list[Case]:
        """Every case: each layout, each catch, each design point (in that nesting)."""
        out: list[Case] = []
        points = self.design_points()
        for li in range(len(self.layouts)):
            context = self.context(li)
            for catch in self.catches:
                for values in points:
                    out.append(Case(len(out), values, li, catch, context))
        return out
