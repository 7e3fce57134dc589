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
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from monkeybar_pin.design.params import parse_parameters
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.edges import CATCH_EDGES
from monkeybar_pin.ocp.graph import TraverseSpec
from monkeybar_pin.ocp.layout import BarLayout

SweepKind = Literal["grid", "list", "random"]
SWEEP_KINDS = ("grid", "list", "random")


@dataclass(frozen=True)
class Case:
    """One planning case of a sweep.

    Attributes:
        index: Position in the sweep's case order.
        values: Design values, ``((name, value), ...)`` [kg, m, kg m^2].
        layout: Index into :attr:`SweepSpec.layouts`.
        catch: Catch edge kind.
        case_id: Stable id (index and a hash of the content), used for file names.
    """

    index: int
    values: tuple[tuple[str, float], ...]
    layout: int
    catch: str
    case_id: str = ""

    def __post_init__(self) -> None:
        text = repr((self.values, self.layout, self.catch))
        digest = hashlib.sha256(text.encode()).hexdigest()[:8]
        object.__setattr__(self, "case_id", f"case{self.index:05d}-{digest}")


def _floats(name: str, values: object) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in values)  # type: ignore[attr-defined]
    except (TypeError, ValueError) as err:
        raise InvalidParameter(f"values of {name} must be numbers, got {values!r}") from err
    return out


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
        seed: Seed of the random samples.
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
        if self.kind not in SWEEP_KINDS:
            raise InvalidParameter(f"sweep kind must be one of {SWEEP_KINDS}, got {self.kind!r}")
        if not self.parameters:
            raise InvalidParameter("a sweep needs at least one design parameter")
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
        object.__setattr__(self, "layouts", tuple(self.layouts) or (self.base.layout,))
        object.__setattr__(self, "catches", tuple(self.catches) or (self.base.catch,))
        for layout in self.layouts:
            if not isinstance(layout, BarLayout):
                raise InvalidParameter("layouts must be BarLayout objects")
        for catch in self.catches:
            if catch not in CATCH_EDGES:
                raise InvalidParameter(f"catch must be one of {tuple(CATCH_EDGES)}, got {catch!r}")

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
        for li in range(len(self.layouts)):
            for catch in self.catches:
                for values in self.design_points():
                    out.append(Case(len(out), values, li, catch))
        return out
