"""Read a sweep's results.parquet with pyarrow and compare it with results.csv.

Usage: check_parquet.py results.parquet results.csv. Exits non-zero on any difference.
"""
import csv
import json
import math
import sys

import pyarrow.parquet as pq


def main() -> int:
    table = pq.read_table(sys.argv[1])
    with open(sys.argv[2], newline="") as f:
        rows = list(csv.DictReader(f))
    header = list(rows[0].keys()) if rows else []
    if table.column_names != header:
        print(f"columns differ: {table.column_names} vs {header}")
        return 1
    if table.num_rows != len(rows):
        print(f"rows differ: {table.num_rows} vs {len(rows)}")
        return 1
    meta = table.schema.metadata or {}
    objectives = json.loads(meta[b"vsasim.objectives"])
    data = table.to_pydict()
    for name in header:
        for i, r in enumerate(rows):
            p, c = data[name][i], r[name]
            if p is None:
                if c != "":
                    print(f"{name} row {i}: null in parquet, {c!r} in csv")
                    return 1
            elif isinstance(p, float):
                if not (float(c) == p or (math.isnan(p) and math.isnan(float(c)))):
                    print(f"{name} row {i}: {p!r} vs {c!r}")
                    return 1
            elif str(p) != c:
                print(f"{name} row {i}: {p!r} vs {c!r}")
                return 1
    print(
        f"pyarrow read {table.num_rows} rows x {table.num_columns} columns, equal to the CSV; "
        f"objectives {[o['name'] for o in objectives]}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
