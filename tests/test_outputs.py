"""Plan output: built beside its place and swapped in whole; failures leave it untouched."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import pytest

from monkeybar_pin import cli
from monkeybar_pin.io.outputs import PLAN_OUTPUTS, failure_dir, publish, staging_dir


def _tree(path: Path) -> dict[str, bytes]:
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*"))
            if p.is_file()}


def _stage(out: Path, files: dict[str, str]) -> Path:
    stage = staging_dir(out)
    for name, text in files.items():
        (stage / name).parent.mkdir(parents=True, exist_ok=True)
        (stage / name).write_text(text)
    return stage


def test_publish_replaces_an_output_folder_whole(tmp_path: Path) -> None:
    """A folder of plan outputs is replaced as a whole: the stale failed_iterate.npy goes."""
    out = tmp_path / "out"
    publish(_stage(out, {"summary.json": "old", "failed_iterate.npy": "x"}), out)
    publish(_stage(out, {"summary.json": "new", "plots/strobe.png": "p"}), out)
    assert _tree(out) == {"summary.json": b"new", "plots/strobe.png": b"p"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging or trash left


def test_publish_keeps_foreign_files(tmp_path: Path) -> None:
    """In a folder that also holds the user's files, only the plan outputs are swapped."""
    out = tmp_path / "work"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "animation.html").write_text("old animation")
    publish(_stage(out, {"summary.json": "new"}), out)
    assert _tree(out) == {"notes.txt": b"mine", "summary.json": b"new"}
    assert set(PLAN_OUTPUTS) >= {"summary.json", "animation.html", "failed_iterate.npy"}


def _plan(*argv: str) -> int:
    with contextlib.redirect_stdout(io.StringIO()):
        return cli.main(["plan", "--bars", "1.5,1.4", "--knots", "20", "--no-html", *argv])


@pytest.mark.slow
def test_failed_plan_leaves_good_output_byte_identical(tmp_path: Path) -> None:
    """A good plan, then a failing plan into the same folder: the good output is
    byte-identical and the failure's report is in OUT.failed/; a later success replaces
    the output and removes the stale report."""
    out = tmp_path / "out"
    assert _plan("--out", str(out)) == 0
    before = _tree(out)
    assert {"trajectory.npz", "summary.json", "plots/strobe.png"} <= set(before)
    assert _plan("--out", str(out), "--max-iter", "1", "--retry-budget", "0") == 3
    assert _tree(out) == before
    report = failure_dir(out)
    assert json.loads((report / "summary.json").read_text())["success"] is False
    assert (report / "failed_iterate.npy").is_file()
    assert _plan("--out", str(out), "--seed", "1", "--guess", "noise") == 0
    assert not report.exists()
    assert json.loads((out / "summary.json").read_text())["scenario"]["seed"] == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_output_path_that_is_a_file_is_refused(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    """--out naming a file is bad input before any planning (exit 2, one line)."""
    target = tmp_path / "out"
    target.write_text("keep")
    assert cli.main(["plan", "--out", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"monkeybar: error: output {str(target)!r} exists and is not a directory"]
    assert target.read_text() == "keep"
