"""The examples of docs/terms.md run, in order, in one namespace; the scenario form of
the minimum-work traverse gives the same plan as the Python form."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

from monkeybar_pin.io.scenario import scenario_from_dict
from monkeybar_pin.ocp.planning.planner import plan_traverse

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

DOC = Path(__file__).resolve().parents[1] / "docs" / "terms.md"


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", DOC.read_text(), flags=re.S)


def test_the_user_term_is_five_lines() -> None:
    first = _blocks("python")[0].strip().splitlines()
    assert len(first) == 5 and "Term(" in first[-1]


@pytest.mark.slow
def test_docs_examples_run() -> None:
    namespace: dict[str, object] = {}
    for code in _blocks("python"):
        exec(compile(code, str(DOC), "exec"), namespace)  # noqa: S102 - the page's own code
    (toml,) = _blocks("toml")
    spec = scenario_from_dict(tomllib.loads(toml))
    from_file = plan_traverse(spec)
    work_of = namespace["work_of"]
    assert work_of(from_file) == pytest.approx(work_of(namespace["frugal"]), rel=1e-9)
