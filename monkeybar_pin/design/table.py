"""The results table of a sweep: one row per case, as CSV and as Parquet (pyarrow)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq

from monkeybar_pin.errors import InvalidParameter

LEADING = ("case_id", "index")
TRAILING = ("layout", "catch", "status", "effort", "duration", "peak_torque", "verified_error",
            "iterations", "solver_builds", "wall_time", "peak_rss_mb", "trajectory", "message")
"""Column order around the design parameters (which sit between the two)."""


def to_table(rows: Sequence[dict[str, Any]]) -> pa.Table:
    """The rows as an Arrow table: id, design parameters, then :data:`TRAILING` columns.

    Raises:
        InvalidParameter: No rows.
    """
    if not rows:
        raise InvalidParameter("a results table needs at least one row")
    known = set(LEADING) | set(TRAILING)
    params = [k for k in rows[0] if k not in known]
    extra = sorted({k for r in rows for k in r} - known - set(params))
    names = [*LEADING, *params, *extra, *(c for c in TRAILING if any(c in r for r in rows))]
    return pa.table({n: [r.get(n) for r in rows] for n in names})


def _replace(path: Path, write: Any) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    write(tmp)
    os.replace(tmp, path)


def write_results(rows: Sequence[dict[str, Any]], out: str | os.PathLike[str],
                  stem: str = "results") -> tuple[Path, Path]:
    """Write ``<stem>.csv`` and ``<stem>.parquet`` into ``out`` (each atomically).

    Returns:
        The CSV and Parquet paths.
    """
    table = to_table(rows)
    root = Path(out)
    csv_path, parquet_path = root / f"{stem}.csv", root / f"{stem}.parquet"
    _replace(csv_path, lambda p: pa_csv.write_csv(table, p))
    _replace(parquet_path, lambda p: pq.write_table(table, p))
    return csv_path, parquet_path


def read_results(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Rows of a results table written by :func:`write_results` (CSV or Parquet)."""
    p = Path(path)
    table = pq.read_table(p) if p.suffix == ".parquet" else pa_csv.read_csv(p)
    return table.to_pylist()  # type: ignore[no-any-return]
