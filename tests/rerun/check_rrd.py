"""Check a vsasim recording with Rerun's own tools (the Python rerun-sdk of the same minor
version as the Rust SDK): `rerun rrd verify`, then a read-back of time series compared with
the run's timeseries.csv.

usage: check_rrd.py RECORDING.rrd TIMESERIES.csv ENTITY[:INSTANCE]=CSV_COLUMN[*SCALE] ...

ENTITY is a plot entity (e.g. /plots/fl/damper/force_n); INSTANCE picks one series of an
entity that holds several (e.g. /plots/fl/tire/force_n:2 is fz); SCALE multiplies the CSV
column first (e.g. *1e-6 for pressures logged in MPa).
"""
import csv
import os
import subprocess
import sys

import numpy as np
import rerun as rr

rrd, csv_path, *pairs = sys.argv[1:]
assert pairs, __doc__
rerun_cli = os.path.join(os.path.dirname(sys.executable), "rerun")
subprocess.run([rerun_cli, "rrd", "verify", rrd], check=True)

chunks = [c for c in rr.experimental.RrdReader(rrd).stream().to_chunks() if not c.is_static]
with open(csv_path) as f:
    rows = list(csv.DictReader(f))
t_csv = np.array([float(r["time_s"]) for r in rows])


def series(entity, instance):
    """Times and values of one series of `entity`, from Rerun's own reader."""
    mine = [c for c in chunks if c.entity_path == entity]
    assert mine, f"no chunks for {entity}"
    t_list, v_list = [], []
    for c in mine:
        rb = c.to_record_batch()
        names = rb.schema.names
        tcol = [n for n in names if n.endswith("sim_time")]
        vcol = [n for n in names if "scalar" in n.lower()]
        assert tcol and vcol, f"columns {names}"
        times = rb.column(names.index(tcol[0])).to_pylist()
        values = rb.column(names.index(vcol[0])).to_pylist()
        for t, v in zip(times, values):
            t_list.append(t.total_seconds() if hasattr(t, "total_seconds") else t / 1e9)
            v_list.append(v[instance] if isinstance(v, (list, tuple)) else v)
    order = np.argsort(t_list)
    return np.array(t_list)[order], np.array(v_list, dtype=float)[order]


for pair in pairs:
    target, column = pair.split("=", 1)
    entity, _, instance = target.partition(":")
    column, _, scale = column.partition("*")
    t_rrd, v_rrd = series(entity, int(instance or 0))
    v_csv = np.array([float(r[column]) for r in rows]) * float(scale or 1.0)
    idx = np.clip(np.searchsorted(t_rrd, t_csv - 1e-9), 0, len(t_rrd) - 1)
    mask = np.abs(t_rrd[idx] - t_csv) < 1e-6
    assert mask.sum() > 0.9 * len(t_csv), f"{entity}: only {mask.sum()} of {len(t_csv)} CSV times found"
    err = np.max(np.abs(v_rrd[idx][mask] - v_csv[mask]))
    ref = np.max(np.abs(v_csv))
    assert err <= 1e-9 * ref + 1e-9, f"{entity}: recording and CSV differ by {err} (scale {ref})"
    print(f"{target}: {mask.sum()} samples equal to {column} in {csv_path} (max difference {err:.3g})")
print("rrd verify passed; every series read back equals the CSV")
