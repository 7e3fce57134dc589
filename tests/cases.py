"""The traverse cases the tests share, defined once in ``scripts/paper/cases.py``.

The nine 6-bar traverses the planner is held to are also the cases of the paper's
studies (``scripts/paper``) and of ``scripts/benchmark.py``; their one definition
lives with the paper-reproduction code, outside the library, and is re-exported
here so a test imports it like the other test helpers (``from cases import ...``).
The repository root goes on ``sys.path`` for ``scripts.paper`` to import.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # repo root: ``scripts.paper``

from scripts.paper.cases import traverse_cases

__all__ = ["traverse_cases"]
