"""Campaign results as a table: one row per episode, to CSV or Parquet."""

from __future__ import annotations

import csv
from pathlib import Path as FsPath
from typing import Any

from saferad.evaluation import COUNT_KEYS
from scenarios.campaign import iter_results
from scenarios.store import ResultStore

#: Column order of the export; the first twelve are the documented contract.
COLUMNS: tuple[str, ...] = (
    "scenario", "params", "stack", "planner", "seed", "status", "contact",
    "impact_speed_mps", "min_gap_m", "min_ttc_s", "false_brakes", "time_to_goal_s",
    "contact_time_s", "pet_s", "max_decel_mps2", "brake_events", "distance_m", "duration_s",
    "cycles", "wall_time_s", *(f"n_{k}" for k in COUNT_KEYS), "error",
)


def export_rows(store: ResultStore) -> list[dict[str, Any]]:
    rows = []
    for r in iter_results(store):
        out = {c: r.get(c) for c in COLUMNS}
        counts = r.get("set_counts") or {}
        for k in COUNT_KEYS:
            out[f"n_{k}"] = counts.get(k)
        rows.append(out)
    return rows


def export(store: ResultStore, out: str | FsPath, fmt: str) -> int:
    """Write the store's episodes to ``out`` as ``csv`` or ``parquet``; returns the row count."""
    rows = export_rows(store)
    out = FsPath(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if fmt == "csv":
        with out.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=COLUMNS)
            w.writeheader()
            for r in rows:
                w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    elif fmt == "parquet":
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise ValueError("parquet export needs pyarrow: pip install "
                             "'saferad-testbed[parquet]'") from None
        table = pa.table({c: [r[c] for r in rows] for c in COLUMNS})
        pq.write_table(table, out)
    else:
        raise ValueError(f"format must be 'csv' or 'parquet', got {fmt!r}")
    return len(rows)
