"""Run the compiled ``mbp_bridge`` executable and read back its CasADi functions.

The executable (built from ``bridge/`` at install time) instantiates Pinocchio's
algorithms on ``casadi::SX`` and writes each result as a serialized
``casadi.Function``. This module finds it, runs it on a URDF file, and caches the
output on disk keyed by the URDF content, so a robot is generated once per machine.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path

import casadi as ca

from monkeybar_pin.errors import BridgeError

_EXE = "mbp_bridge"
_ENV_EXE = "MONKEYBAR_BRIDGE"
_ENV_CACHE = "MONKEYBAR_CACHE_DIR"
_SAFE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_FRAME_FUNCTIONS = ("p_", "pdot_", "J_")


class CacheRebuilt(UserWarning):
    """A damaged bridge cache entry was found and generated again."""


def safe_names(urdf_text: str, frames: Sequence[str]) -> tuple[str, list[str], dict[str, str]]:
    """The URDF and frames with every frame name the bridge cannot carry renamed.

    CasADi function names must be identifiers and the bridge takes the frames as a
    comma-separated list, so a link called ``"arm 1"``, ``"hand,2"`` or ``"händ"``
    becomes ``mbp_frame<i>`` (links, and the joints' parent and child references).

    Returns:
        The URDF text, the frame names to pass to the bridge, and the map from
        each renamed frame to its own name.
    """
    unsafe = [f for f in frames if not _SAFE.fullmatch(f) or not f.isascii()]
    if not unsafe:
        return urdf_text, list(frames), {}
    root = ET.fromstring(urdf_text)
    taken = {e.get("name") for e in root.iter("link")}
    renamed: dict[str, str] = {}
    for i, name in enumerate(unsafe):
        safe = f"mbp_frame{i}"
        while safe in taken:
            safe += "_"
        taken.add(safe)
        renamed[name] = safe
    for elem in root.iter():
        if elem.tag == "link" and elem.get("name") in renamed:
            elem.set("name", renamed[elem.get("name", "")])
        elif elem.tag in ("parent", "child") and elem.get("link") in renamed:
            elem.set("link", renamed[elem.get("link", "")])
    return (ET.tostring(root, encoding="unicode"), [renamed.get(f, f) for f in frames],
            {safe: name for name, safe in renamed.items()})


def bridge_executable() -> Path:
    """Locate the installed ``mbp_bridge`` executable.

    Looks at ``$MONKEYBAR_BRIDGE``, then ``monkeybar_pin/_bin/`` beside this file
    (regular install), then ``monkeybar_pin/_bin/`` in every ``sys.path`` entry
    (editable install, where the compiled parts live in site-packages).

    Returns:
        Path of the executable.

    Raises:
        BridgeError: If it is not found.
    """
    override = os.environ.get(_ENV_EXE)
    if override:
        path = Path(override)
        if path.is_file():
            return path
        raise BridgeError(f"${_ENV_EXE} points to {override!r}, which is not a file")
    candidates = [Path(__file__).resolve().parents[1] / "_bin" / _EXE]
    candidates += [Path(p) / "monkeybar_pin" / "_bin" / _EXE for p in sys.path if p]
    for path in candidates:
        if path.is_file() and os.access(path, os.X_OK):
            return path
    raise BridgeError(
        "the compiled bridge 'mbp_bridge' is not installed; reinstall the package "
        "with `pip install -e .` (it builds the bridge with CMake), see docs/bridge.md"
    )


@lru_cache(maxsize=1)
def _bridge_fingerprint() -> str:
    """Hash of the bridge executable, so a rebuilt bridge invalidates the cache."""
    return hashlib.sha256(bridge_executable().read_bytes()).hexdigest()[:16]


def cache_dir() -> Path:
    """Directory holding generated functions (``$MONKEYBAR_CACHE_DIR`` overrides)."""
    env = os.environ.get(_ENV_CACHE)
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "monkeybar_pin" / "bridge"


def _run(urdf_text: str, frames: Sequence[str], planar_root: Sequence[float] | None,
         out: Path, parametric: bool = False) -> None:
    with tempfile.TemporaryDirectory(prefix="mbp-urdf-") as tmp:
        urdf_path = Path(tmp) / "robot.urdf"
        urdf_path.write_text(urdf_text, encoding="utf-8")
        cmd = [str(bridge_executable()), "--urdf", str(urdf_path), "--out", str(out),
               "--frames", ",".join(frames)]
        if planar_root is not None:
            cmd += ["--planar-root", ",".join(repr(float(x)) for x in planar_root)]
        if parametric:
            cmd += ["--parametric", "1"]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise BridgeError(
            f"mbp_bridge failed (exit {proc.returncode}): {proc.stderr.strip()}"
        )


def generate(urdf_text: str, frames: Sequence[str],
             planar_root: Sequence[float] | None = None,
             parametric: bool = False) -> dict[str, ca.Function]:
    """Symbolic dynamics of a URDF as CasADi functions, cached by content.

    Args:
        urdf_text: The URDF document.
        frames: Frame names to get position, velocity and Jacobian functions for.
        planar_root: ``None`` to weld the URDF root link to the world, or nine
            numbers (horizontal, vertical, normal unit vectors in the world) for a
            free planar root: translation along the first two, rotation about the third.
        parametric: Also generate every function with the link parameters as a
            last input ``theta`` (names ending in ``_p``; layout in
            :mod:`monkeybar_pin.robot.parametric`).

    Returns:
        Mapping from function name (``M``, ``b``, ``g``, ``ddq``, ``p_<frame>``,
        ``pdot_<frame>``, ``J_<frame>``, and with ``parametric`` the same names
        with ``_p``) to the deserialized ``casadi.Function``. Frame names that are
        not ASCII identifiers are carried through :func:`safe_names` and keyed by
        their own names here.

    Raises:
        BridgeError: If the bridge is missing or fails on this URDF.
    """
    urdf_text, frames, original = safe_names(urdf_text, frames)
    funcs = _generate(urdf_text, frames, planar_root, parametric)
    if not original:
        return funcs
    out = dict(funcs)
    for safe, name in original.items():
        for prefix in _FRAME_FUNCTIONS:
            for suffix in ("", "_p"):
                if prefix + safe + suffix in out:
                    out[prefix + name + suffix] = out.pop(prefix + safe + suffix)
    return out


def _generate(urdf_text: str, frames: Sequence[str], planar_root: Sequence[float] | None,
              parametric: bool) -> dict[str, ca.Function]:
    key_src = "\n".join([_bridge_fingerprint(), urdf_text, ",".join(frames),
                         repr(None if planar_root is None else tuple(map(float, planar_root)))]
                        + (["parametric"] if parametric else []))
    key = hashlib.sha256(key_src.encode()).hexdigest()[:32]
    return _load_or_generate(key, urdf_text, tuple(frames),
                             None if planar_root is None else tuple(planar_root), parametric)


@lru_cache(maxsize=64)
def _load_or_generate(key: str, urdf_text: str, frames: tuple[str, ...],
                      planar_root: tuple[float, ...] | None,
                      parametric: bool = False) -> dict[str, ca.Function]:
    target = cache_dir() / key
    if (target / "manifest.txt").is_file():
        try:
            return _read_entry(target)
        except (OSError, RuntimeError, UnicodeDecodeError) as err:
            shutil.rmtree(target, ignore_errors=True)
            warnings.warn(CacheRebuilt(
                f"the bridge cache entry {str(target)!r} was damaged ({_first_line(err)}); "
                "generating it again"), stacklevel=4)
    _build_entry(key, target, urdf_text, frames, planar_root, parametric)
    try:
        return _read_entry(target)
    except (OSError, RuntimeError, UnicodeDecodeError) as err:
        raise BridgeError(f"mbp_bridge wrote an unreadable cache entry {str(target)!r}: "
                          f"{_first_line(err)}") from None


def _first_line(err: BaseException) -> str:
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    return lines[-1][:200] if lines else type(err).__name__


def _read_entry(target: Path) -> dict[str, ca.Function]:
    """The functions of a cache entry.

    Raises:
        OSError: A missing file.
        RuntimeError: A file CasADi cannot deserialise (truncated or damaged).
    """
    names = [line.strip() for line in (target / "manifest.txt").read_text().splitlines()
             if line.strip() and not line.startswith("#")]
    if not names:
        raise RuntimeError("empty manifest")
    return {name: ca.Function.deserialize((target / f"{name}.casadi").read_text())
            for name in names}


def _build_entry(key: str, target: Path, urdf_text: str, frames: tuple[str, ...],
                 planar_root: tuple[float, ...] | None, parametric: bool) -> None:
    """Run the bridge into a staging folder and move it to ``target``."""
    if not (target / "manifest.txt").is_file():
        target.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{key}-", dir=target.parent))
        try:
            _run(urdf_text, frames, planar_root, staging, parametric)
            try:
                staging.rename(target)
            except OSError:  # another process won the race: use its copy
                pass
        finally:
            shutil.rmtree(staging, ignore_errors=True)
