"""The package layout: imports point down the pipeline, modules and functions stay small."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from monkeybar_pin.ocp.transcription.edges import CATCH_EDGES
from monkeybar_pin.ocp.transcription.schemes import SCHEMES

PACKAGE = Path(__file__).resolve().parents[1] / "monkeybar_pin"
LAYERS = ("errors", "_files", "_fields", "_checks", "_xml", "robot", "ocp.transcription",
          "ocp.result", "ocp.planning", "ocp", "io", "design", "tracking", "viz", "cli")
"""Pipeline order: a module may import its own layer and the ones before it.

The rooms of ``ocp/`` are sub-layers (transcription < result < planning); ``ocp`` itself
(its ``__init__.py``) comes after them so that it may re-export from any room.
"""
OCP_ROOMS = ("transcription", "result", "planning")
REGISTRIES = {"ocp/transcription/schemes.py", "ocp/transcription/edges.py"}


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).with_suffix("")
        parts = [p for p in rel.parts if p != "__init__"]
        out[".".join(["monkeybar_pin", *parts])] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """Project modules imported anywhere in the file (functions included)."""
    tree = ast.parse(path.read_text())
    found: set[str] = set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1]
                                + ([base] if base else []))
            names = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        found |= {n for n in names if n in MODULES and n != name}
    return found


def _layer(module: str) -> int:
    parts = module.split(".")
    part = parts[1] if len(parts) > 1 else ""
    if part in ("", "__main__"):
        return len(LAYERS)
    if part == "ocp" and len(parts) > 2 and f"ocp.{parts[2]}" in LAYERS:
        return LAYERS.index(f"ocp.{parts[2]}")
    return LAYERS.index(part)


def test_no_import_cycle() -> None:
    """The project's import graph (top-level and function-level imports) is acyclic."""
    graph = {m: _imports(m, p) for m, p in MODULES.items()}
    state: dict[str, int] = {}

    def visit(m: str, stack: list[str]) -> None:
        state[m] = 1
        for n in graph[m]:
            if state.get(n) == 1:
                pytest.fail("import cycle: " + " -> ".join([*stack[stack.index(n):], n]))
            if n not in state:
                visit(n, [*stack, n])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [m])


def test_imports_point_down_the_pipeline() -> None:
    """No module imports a stage after its own (robot < ocp rooms < ocp < io < ... < cli)."""
    bad = [(m, n) for m, p in MODULES.items() for n in _imports(m, p)
           if m != "monkeybar_pin" and _layer(n) > _layer(m)]
    assert bad == []


def test_ocp_rooms_import_only_rooms_before_them() -> None:
    """Inside ``ocp/``, transcription imports no result or planning module, result no planning."""
    bad = []
    for m, p in MODULES.items():
        parts = m.split(".")
        if parts[1:2] != ["ocp"] or len(parts) < 3:
            continue
        for n in _imports(m, p):
            other = n.split(".")
            if other[1:2] == ["ocp"] and len(other) > 2 and (
                    OCP_ROOMS.index(other[2]) > OCP_ROOMS.index(parts[2])):
                bad.append(f"{m} -> {n}")
    assert bad == []


def test_ocp_modules_live_in_rooms() -> None:
    """``ocp/`` holds only its ``__init__.py`` and the room packages; every room has one.

    A new optimal-control module goes into the room whose imports it needs: the
    transcription (written into an NLP), the result (read out of a solution and checked)
    or the planning (choosing and solving phases); never directly into ``ocp/``.
    """
    ocp = PACKAGE / "ocp"
    loose = sorted(p.name for p in ocp.iterdir()
                   if p.name != "__init__.py" and p.name != "__pycache__"
                   and (p.is_file() or p.name not in OCP_ROOMS))
    assert loose == []
    assert all((ocp / room / "__init__.py").is_file() for room in OCP_ROOMS)
    assert not any(p.is_dir() and p.name != "__pycache__"
                   for room in OCP_ROOMS for p in (ocp / room).iterdir())


def test_modules_and_functions_are_small() -> None:
    """No module over 400 lines, no function over 80 lines."""
    long_modules = [m for m, p in MODULES.items() if len(p.read_text().splitlines()) > 400]
    long_functions = []
    for m, p in MODULES.items():
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = (node.end_lineno or node.lineno) - node.lineno + 1
                if length > 80:
                    long_functions.append(f"{m}.{node.name} ({length} lines)")
    assert long_modules == [] and long_functions == []


def test_schemes_and_edges_are_never_compared_by_name() -> None:
    """Outside their registries, no code compares a value with a scheme or catch name."""
    names = set(SCHEMES) | set(CATCH_EDGES)
    hits = []
    for m, p in MODULES.items():
        if str(p.relative_to(PACKAGE)) in REGISTRIES:
            continue
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.Compare):
                operands = [node.left, *node.comparators]
                if any(isinstance(o, ast.Constant) and o.value in names for o in operands):
                    hits.append(f"{m}:{node.lineno}")
            if isinstance(node, ast.Call) and getattr(node.func, "id", "") in ("isinstance",
                                                                                 "getattr"):
                text = ast.unparse(node)
                if any(k in text for k in ("Lobatto5", "HermiteSimpson", "Trapezoidal",
                                           "ImpactCatch", "RestCatch", "max_impulse")):
                    hits.append(f"{m}:{node.lineno}")
    assert hits == []
