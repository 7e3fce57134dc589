"""Design sweeps: case expansion, serial against Dask, resume, results table, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from monkeybar_pin import cli
from monkeybar_pin.design.params import DesignParameter, apply_design, current_design
from monkeybar_pin.design.runner import RESULT_COLUMNS, run_sweep, sweep
from monkeybar_pin.design.sweep import SweepSpec
from monkeybar_pin.design.sweep_file import load_sweep
from monkeybar_pin.design.table import read_results
from monkeybar_pin.errors import InvalidParameter, LinkNotFound
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription import solve as solve_mod
from monkeybar_pin.robot.model import nominal_robot

SWEEP_TOML = """
[bars]
spacing = 1.5
count = 3
[plan]
max_state_error = 0.01
[sweep]
kind = "grid"
[sweep.parameters]
"arm2.length" = [0.9, 1.1]
"shoulder.mass" = [2.0, 3.5]
"""


def _spec() -> SweepSpec:
    base = TraverseSpec(nominal_robot(), BarLayout.equal(1.5, 3), max_state_error=0.01)
    return SweepSpec(base, {"arm2.length": (0.9, 1.1), "shoulder.mass": (2.0, 3.5)})


@pytest.fixture(scope="module")
def serial(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[dict]]:
    """The 2 x 2 sweep run serially in this process, with no solver built before it."""
    out = tmp_path_factory.mktemp("serial")
    solve_mod._SOLVERS.clear()  # whatever ran before in this process
    return out, sweep(_spec(), out, progress=False)


def test_cases_of_grid_list_and_random() -> None:
    """A grid is the Cartesian product, a list zips, random samples are seeded and in
    bounds; layouts and catches multiply the cases; ids are stable across expansions."""
    base = TraverseSpec(nominal_robot(), BarLayout.equal(1.5, 3))
    grid = SweepSpec(base, {"arm1.length": (0.9, 1.0, 1.1), "hand2.mass": (0.1, 0.5)},
                     layouts=(BarLayout.equal(1.5, 3), BarLayout.equal(1.4, 3)),
                     catches=("rest", "impact"))
    assert len(grid.cases()) == 3 * 2 * 2 * 2
    assert [c.case_id for c in grid.cases()] == [c.case_id for c in grid.cases()]
    listed = SweepSpec(base, {"arm1.length": (0.9, 1.1), "hand2.mass": (0.1, 0.5)}, kind="list")
    assert [dict(c.values) for c in listed.cases()] == [
        {"arm1.length": 0.9, "hand2.mass": 0.1}, {"arm1.length": 1.1, "hand2.mass": 0.5}]
    rand = SweepSpec(base, {"shoulder.mass": (1.0, 4.0)}, kind="random", samples=50, seed=3)
    values = [dict(c.values)["shoulder.mass"] for c in rand.cases()]
    again = SweepSpec(base, {"shoulder.mass": (1.0, 4.0)}, kind="random", samples=50, seed=3)
    assert values == [dict(c.values)["shoulder.mass"] for c in again.cases()]
    assert min(values) >= 1.0 and max(values) <= 4.0 and len(set(values)) == 50


def test_design_values_are_applied_to_the_urdf() -> None:
    """apply_design writes mass, length and inertia; reading them back gives the values."""
    robot = nominal_robot()
    wanted = {"shoulder.mass": 2.25, "arm2.length": 0.85, "arm1.inertia": 0.2}
    edited = apply_design(robot, wanted)
    assert current_design(edited, wanted) == pytest.approx(wanted, abs=1e-12)
    assert edited.link_lengths["arm2"] == pytest.approx(0.85)
    assert DesignParameter.parse("shoulder.mass", robot).value_of(robot) == pytest.approx(
        robot.masses["shoulder"])


@pytest.mark.parametrize("parameters, kwargs, error, match", [
    ({"elbow.mass": (1.0,)}, {}, LinkNotFound, "elbow"),
    ({"arm1.colour": (1.0,)}, {}, InvalidParameter, "field must be one of"),
    ({"shoulder.mass": (-1.0, 2.0)}, {}, InvalidParameter, ">= 0 kg"),
    ({"shoulder.mass": ()}, {}, InvalidParameter, "no values"),
    ({"shoulder.mass": (4.0, 1.0)}, {"kind": "random", "samples": 3}, InvalidParameter,
     "lower 4.0 > upper 1.0"),
])
def test_bad_sweep_spec_is_rejected(parameters, kwargs, error, match) -> None:
    """Unknown links or fields, negative masses, empty grids and inverted bounds raise."""
    base = TraverseSpec(nominal_robot(), BarLayout.equal(1.5, 3))
    with pytest.raises(error, match=match):
        SweepSpec(base, parameters, **kwargs)


@pytest.mark.parametrize("table, match", [
    ('"elbow.mass" = [1.0]', "unknown link 'elbow'"),
    ('"arm1.colour" = [1.0]', "field must be one of"),
    ('"shoulder.mass" = [-1.0]', "must be >= 0 kg"),
    ('"shoulder.mass" = []', "has no values"),
    ('"shoulder.mass" = [4.0, 1.0]\n[sweep.extra]', "unknown key"),
])
def test_bad_sweep_file_exits_2(table: str, match: str, tmp_path: Path,
                                capsys: pytest.CaptureFixture[str]) -> None:
    """monkeybar sweep exits 2 with one clear line on stderr for a bad sweep file."""
    path = tmp_path / "bad.toml"
    path.write_text(f"[sweep]\nkind = \"grid\"\n[sweep.parameters]\n{table}\n")
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1


def test_bounds_lower_above_upper_exits_2(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """A random sweep whose lower bound exceeds the upper one exits 2 naming both."""
    path = tmp_path / "bad.toml"
    path.write_text('[sweep]\nkind = "random"\nsamples = 4\n[sweep.parameters]\n'
                    '"shoulder.mass" = [4.0, 1.0]\n')
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert "lower 4.0 > upper 1.0" in capsys.readouterr().err


def test_serial_sweep_writes_table_maps_and_trajectories(serial) -> None:
    """Every case is planned and verified; the CSV and Parquet tables hold one row per
    case with its trajectory, and the heat and success maps are written."""
    out, rows = serial
    assert [r["status"] for r in rows] == ["ok"] * 4
    assert len({r["effort"] for r in rows}) == 4  # the parameters change the plan
    for name in ("results.csv", "results.parquet", "heatmap_effort.png", "success.png"):
        assert (out / name).is_file()
    table = read_results(out / "results.parquet")
    assert [r["case_id"] for r in table] == [r["case_id"] for r in rows]
    assert read_results(out / "results.csv")[0]["effort"] == pytest.approx(rows[0]["effort"])
    traj = Trajectory.load(out / rows[0]["trajectory"])
    assert abs(traj.stats["total_effort"] - rows[0]["effort"]) < 1e-12
    assert rows[0]["solver_builds"] > 0 and all(r["solver_builds"] == 0 for r in rows[1:])


def test_dask_local_cluster_equals_serial(serial, tmp_path: Path) -> None:
    """The same sweep on a Dask LocalCluster with 2 worker processes gives the serial
    rows and trajectories bit for bit."""
    _, rows = serial
    parallel = run_sweep(_spec(), tmp_path, workers=2, progress=False)
    for a, b in zip(rows, parallel, strict=True):
        assert {k: a[k] for k in ("case_id", *RESULT_COLUMNS)} == {
            k: b[k] for k in ("case_id", *RESULT_COLUMNS)}
        ta, tb = (Trajectory.load(p) for p in (serial[0] / a["trajectory"],
                                               tmp_path / b["trajectory"]))
        np.testing.assert_array_equal(ta.q, tb.q)
        np.testing.assert_array_equal(ta.tau, tb.tau)


def test_resume_after_interrupted_sweep(serial, tmp_path: Path) -> None:
    """A sweep interrupted after two cases keeps those rows (no partial files); the
    re-run plans only the other two and ends with the serial results."""
    done: list[str] = []

    def stop_after_two(row: dict) -> None:
        done.append(row["case_id"])
        if len(done) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(_spec(), tmp_path, progress=False, on_case=stop_after_two)
    assert len(list((tmp_path / "cases").glob("*.json"))) == 2
    assert not list(tmp_path.rglob(".*tmp"))
    again: list[str] = []
    rows = run_sweep(_spec(), tmp_path, progress=False,
                     on_case=lambda r: again.append(r["case_id"]))
    assert len(again) == 2 and not set(again) & set(done)
    assert [r["effort"] for r in rows] == [r["effort"] for r in serial[1]]


def test_sweep_file_cli_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """monkeybar sweep on a sweep file plans every case, writes the table and exits 0."""
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP_TOML)
    spec = load_sweep(path)
    assert spec.names == ("arm2.length", "shoulder.mass") and len(spec.cases()) == 4
    out = tmp_path / "out"
    assert cli.main(["sweep", str(path), "--out", str(out), "--quiet"]) == 0
    assert len(read_results(out / "results.csv")) == 4


def test_shipped_sweep_file_loads() -> None:
    """scenarios/sweeps/arms.toml is a valid 6 x 4 grid sweep of the nominal robot."""
    path = Path(__file__).resolve().parents[1] / "scenarios" / "sweeps" / "arms.toml"
    spec = load_sweep(path)
    assert spec.names == ("arm2.length", "shoulder.mass") and len(spec.cases()) == 24
