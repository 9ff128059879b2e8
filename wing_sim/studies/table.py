"""Study results as a table: one row per run, its inputs next to its outputs, in CSV and Parquet.

Columns: index, status, reason; the run's inputs (every scalar option of its spec, the wing name
and wing-file values, the aerodynamic options); the task's outputs; run_wall_s and worker (the
only columns that differ between two executions of the same study); spec_json (the whole spec,
enough to re-run that one run). List-valued cells (e.g. Poincare peaks) are Parquet lists and
JSON text in the CSV; missing values are empty in the CSV and null in Parquet.
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

__all__ = ["spec_inputs", "table_rows", "write_table", "table_paths"]


def spec_inputs(spec: dict) -> dict:
    """The scalar inputs of a run spec, flattened: options, wing name and keys, aerodynamic options."""
    out = {}
    for key, value in spec.items():
        if key == "wing":
            out["wing"] = value.get("name", "wing")
            out.update({k: v for k, v in value.items() if isinstance(v, (int, float)) and not isinstance(v, bool)})
        elif key == "aero_options":
            out.update({f"aero_{k}": v for k, v in value.items()})
        elif isinstance(value, (list, tuple, dict)):
            out[key] = json.dumps(value)
        else:
            out[key] = value
    return out


def table_rows(specs: list[dict], records: list[dict], timings: list[dict]) -> list[dict]:
    """One row per record (its index picks the spec); the column set is the union over the rows."""
    rows = []
    for record, timing in zip(records, timings):
        spec = specs[record["index"]]
        head = {k: record[k] for k in ("index", "status", "reason")}
        outputs = {k: v for k, v in record.items() if k not in head}
        rows.append({**head, **spec_inputs(spec), **outputs, "run_wall_s": timing.get("wall_s"),
                     "worker": timing.get("worker"), "spec_json": json.dumps(spec, sort_keys=True)})
    columns = list(dict.fromkeys(k for row in rows for k in row))
    return [{k: row.get(k) for k in columns} for row in rows]


def table_paths(stem: str | Path) -> tuple[Path, Path]:
    """(STEM.csv, STEM.parquet); a given .csv or .parquet suffix is dropped first."""
    path = Path(stem)
    if path.suffix in (".csv", ".parquet"):
        path = path.with_suffix("")
    return path.with_name(path.name + ".csv"), path.with_name(path.name + ".parquet")


def _csv_cell(value):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "" if value is None else "nan"
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value)
    return value


def write_table(rows: list[dict], stem: str | Path) -> tuple[Path, Path]:
    """Write the rows to STEM.csv and STEM.parquet (parent folders created); returns both paths."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    csv_path, parquet_path = table_paths(stem)
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    columns = list(rows[0]) if rows else ["index", "status", "reason"]
    with open(csv_path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(columns)
        writer.writerows([_csv_cell(row[k]) for k in columns] for row in rows)
    table = pa.Table.from_pydict({k: pa.array([row[k] for row in rows]) for k in columns}) if rows else \
        pa.table({k: pa.array([], pa.string()) for k in columns})
    pq.write_table(table, parquet_path)
    return csv_path, parquet_path
