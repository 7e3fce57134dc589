"""Pinocchio's ``MeshcatVisualizer`` without its other visualisers' imports.

``import pinocchio.visualize`` imports every visualiser Pinocchio ships, and the
Viser one imports trimesh (and through it SciPy and NetworkX) whether or not Viser
is installed: about a second, most of the drawing worker's start. This module
imports the package's ``base_visualizer`` and ``meshcat_visualizer`` modules alone.
The package module is registered without running its ``__init__``; the first
attribute asked of it that is not there yet (another visualiser) runs the
``__init__`` then, so ``from pinocchio.visualize import GepettoVisualizer`` still
works afterwards.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import types
from typing import Any

_PACKAGE = "pinocchio.visualize"


def _finish_later(package: types.ModuleType, spec: Any) -> None:
    """Give ``package`` a module ``__getattr__`` that runs its ``__init__`` on first need."""
    def __getattr__(name: str) -> Any:  # noqa: N807  (the module hook)
        if name.startswith("__"):
            raise AttributeError(name)
        delattr(package, "__getattr__")  # run once
        spec.loader.exec_module(package)
        return getattr(package, name)

    setattr(package, "__getattr__", __getattr__)  # noqa: B010  (a module hook)


def meshcat_visualizer() -> type:
    """Pinocchio's ``MeshcatVisualizer`` class, imported without the other visualisers."""
    if _PACKAGE not in sys.modules:
        spec = importlib.util.find_spec(_PACKAGE)
        if spec is not None and spec.loader is not None and spec.submodule_search_locations:
            package = importlib.util.module_from_spec(spec)
            sys.modules[_PACKAGE] = package
            try:
                base = importlib.import_module(f"{_PACKAGE}.base_visualizer")
                package.BaseVisualizer = base.BaseVisualizer  # type: ignore[attr-defined]
                module = importlib.import_module(f"{_PACKAGE}.meshcat_visualizer")
            except Exception:  # noqa: BLE001  (another layout: the ordinary import)
                for name in [m for m in sys.modules if m.startswith(f"{_PACKAGE}.")]:
                    del sys.modules[name]
                del sys.modules[_PACKAGE]
            else:
                package.MeshcatVisualizer = module.MeshcatVisualizer  # type: ignore[attr-defined]
                _finish_later(package, spec)
                pinocchio = sys.modules["pinocchio"]
                pinocchio.visualize = package  # type: ignore[attr-defined]
                return module.MeshcatVisualizer  # type: ignore[no-any-return]
    from pinocchio.visualize import MeshcatVisualizer

    return MeshcatVisualizer  # type: ignore[no-any-return]
