"""Ctrl-C: a subprocess interrupted mid-solve exits 130 with one line, no partial files."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(not hasattr(signal, "pthread_sigmask"), reason="POSIX signals")
def test_sigint_mid_solve_exits_130_and_leaves_output_intact(tmp_path: Path) -> None:
    """SIGINT while IPOPT solves: exit 130, stderr is "monkeybar: interrupted", the old
    output is byte-identical and no partial new file or folder is left beside it."""
    out = tmp_path / "out"
    out.mkdir()
    old = {"summary.json": b'{"success": true}\n', "trajectory.npz": b"old plan"}
    for name, data in old.items():
        (out / name).write_bytes(data)
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "PYTHONPATH": str(ROOT)}
    # 150 knots per phase: each seed solve takes seconds, so the signal lands inside one
    proc = subprocess.Popen(
        [sys.executable, "-m", "monkeybar_pin", "plan", "--bars", "1.5,1.5,1.5",
         "--knots", "150", "--swing-up-knots", "150", "--no-html", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # not inherited SIG_IGN
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().startswith("planning 3 phases")
        time.sleep(1.5)
        assert proc.poll() is None
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130
    assert stderr == "monkeybar: interrupted\n"
    assert "seeded phase 1" not in stdout  # it stopped inside the planning
    assert time.perf_counter() - sent < 30
    assert {p.name: p.read_bytes() for p in out.iterdir()} == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
