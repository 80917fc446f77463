"""Check a vsasim recording with Rerun's own tools (the Python rerun-sdk of the same minor
version as the Rust SDK):

1. `rerun rrd verify`;
2. the recording's name and properties (scenario, dampers, vehicle, road, vsasim version,
   git hash);
3. the active blueprint: a 3-D view whose camera tracks an entity of the recording, tabs
   named overview, damper internals, tyres, handling and one per corner of a full car, a
   text view of an entity of the recording, time-series views with titles, axis ranges
   and legends, each picking exactly one series of each run's entity (a plot titled with
   a corner, that corner's), and collapsed side panels; every entity a view overrides
   exists in the recording;
4. every plotted series equals the run's timeseries.csv: each plot entity names, in its
   static `vsasim.csv_columns` / `vsasim.csv_scale`, the CSV column of each of its series;
   they must agree to the last bits of an f64.

usage: check_rrd.py RECORDING.rrd TIMESERIES.csv|- [RUN]

TIMESERIES.csv "-": no CSV (e.g. a `compare` recording): steps 1–3 only.

RUN: the damper name of the run whose CSV it is (default: every plotted entity, for a
recording of one run).
"""
import csv
import os
import subprocess
import sys

import numpy as np
import rerun as rr

rrd, csv_path, *rest = sys.argv[1:]
run = rest[0] if rest else None
rerun_cli = os.path.join(os.path.dirname(sys.executable), "rerun")
subprocess.run([rerun_cli, "rrd", "verify", rrd], check=True)

reader = rr.experimental.RrdReader(rrd)
chunks = list(reader.stream().to_chunks())


def columns(chunk):
    """Component columns of a chunk by their short name (after the last ':')."""
    rb = chunk.to_record_batch()
    return {n.split(":")[-1]: rb.column(i) for i, n in enumerate(rb.schema.names)}


# Each plot entity's CSV column and scale per series.
meta = {}
for c in chunks:
    if c.is_static:
        cols = columns(c)
        if "vsasim.csv_columns" in cols:
            meta[c.entity_path] = (
                cols["vsasim.csv_columns"].to_pylist()[-1],
                cols["vsasim.csv_scale"].to_pylist()[-1],
            )
assert meta, "no plotted entity names its CSV columns"
# The corner ids, from the damper group's columns (`<corner>_damper_position_m`, …).
corners = sorted(
    {col.split("_")[0] for e, (cols, _) in meta.items() if e.startswith("/plots/damper/") for col in cols}
)


# --- 2. name and properties -------------------------------------------------------------
props = {}
name = None
for c in chunks:
    if c.entity_path == "/__properties/vsasim":
        for k, col in columns(c).items():
            if "RowId" not in k:
                props[k] = col.to_pylist()[-1][0]
    if c.entity_path == "/__properties":
        cols = columns(c)
        if "name" in cols:
            name = cols["name"].to_pylist()[-1][0]
assert name, "the recording has no name"
for key in ["scenario", "dampers", "vehicle", "road", "vsasim_version", "git_hash"]:
    assert props.get(key), f"recording property vsasim.{key} missing ({sorted(props)})"
assert props["git_hash"] != "unknown", "built outside a git checkout: no git hash"
print(f"recording name: {name!r}; properties: " + ", ".join(f"{k}={props[k]}" for k in sorted(props)))

# --- 3. the active (last) blueprint -----------------------------------------------------
blueprints = reader.blueprints()
assert blueprints, "no blueprint in the recording"


def sequence(entry):
    """The number vsasim puts in a blueprint's store id (vsasim-blueprint-N-UUID)."""
    parts = entry.recording_id.split("-")
    assert parts[:2] == ["vsasim", "blueprint"], f"not a vsasim blueprint: {entry.recording_id}"
    return int(parts[2])


# The viewer activates the blueprint it receives last: the highest number.
blueprints.sort(key=sequence)
bp = {}
for c in reader.stream(store=blueprints[-1]).to_chunks():
    cols = columns(c)
    entry = bp.setdefault(c.entity_path, {})
    for k, col in cols.items():
        if "RowId" in k or k in ("blueprint", "log_time"):
            continue
        entry[k] = col.to_pylist()[-1]
views = {p: e for p, e in bp.items() if "class_identifier" in e}
by_class = {}
for p, e in views.items():
    by_class.setdefault(e["class_identifier"][0], []).append((p, e))
assert "3D" in by_class, "no 3-D view"
# The chase view (a recording may also hold a top-down view of the paths, untracked).
chase = [p for p, _ in by_class["3D"] if (bp.get(f"{p}/EyeControls3D", {}).get("tracking_entity") or [""])[0]]
view3d = chase[0] if chase else by_class["3D"][0][0]
eye = bp.get(f"{view3d}/EyeControls3D", {})
tracked = (eye.get("tracking_entity") or [""])[0]
assert tracked.endswith("/camera_target"), f"the 3-D camera tracks nothing ({eye})"
assert eye.get("position") and eye.get("look_target"), "the 3-D camera has no chase position"
assert "TextDocument" in by_class, "no text view of the metrics"
series_views = by_class.get("TimeSeries", [])
assert len(series_views) >= 10, f"only {len(series_views)} time-series views"
for p, e in series_views:
    assert e.get("display_name", [""])[0], f"untitled view {p}"
    # The viewer shows a plot's legend unless told not to (vsasim leaves it at its default).
    legend = bp.get(f"{p}/PlotLegend", {})
    assert legend.get("visible") in (None, [True], True), f"view {e['display_name']} hides its legend"
ranged = [p for p, _ in series_views if bp.get(f"{p}/ScalarAxis", {}).get("range")]
assert len(ranged) == len(series_views), f"{len(series_views) - len(ranged)} plots have no axis range"
containers = {p: e for p, e in bp.items() if p.startswith("/container/")}
tabs = [e for e in containers.values() if e.get("container_kind") == [1] or e.get("container_kind") == 1]
assert tabs, "no tab container"
tab_names = []
for child in tabs[0].get("contents", []):
    child_entry = bp.get("/" + child.lstrip("/"), {})
    tab_names.append((child_entry.get("display_name") or [""])[0])
expected_tabs = ["overview", "damper internals", "tyres", "handling"] + (corners if len(corners) > 1 else [])
for t in expected_tabs:
    assert t in tab_names, f"tab {t!r} missing ({tab_names})"
# What a reviewer is told shows the whole run does: the viewer's own time window is a
# minute around the time cursor, so those views set the whole timeline (both ends open).
whole = {p for p, e in series_views if "whole run" in e["display_name"][0]}
for c in containers.values():
    if "whole run" in ((c.get("display_name") or [""])[0]):
        whole |= {"/" + ch.lstrip("/") for ch in c.get("contents", [])}
assert whole, "no whole-run view"
for p in whole:
    rng = (bp.get(f"{p}/TimeAxis", {}).get("view_range") or [None])[0]
    assert rng and rng.get("start") is None and rng.get("end") is None, f"{bp[p]['display_name']}: time window {rng}"
entities = {c.entity_path for c in chunks}
assert "/" + tracked.lstrip("/") in entities, f"the tracked entity {tracked} is not in the recording"
for p, e in by_class["TextDocument"]:
    origin = "/" + e["space_origin"][0].lstrip("/")
    assert origin in entities, f"the text view shows {origin}, which the recording lacks"
# Every plot picks exactly one series of each run's entity, and a plot titled with a
# corner picks that corner's series.
for p, e in series_views:
    title = e["display_name"][0]
    for q, o in bp.items():
        if not (q.startswith(p + "/ViewContents/overrides/") and "colors" in o):
            continue
        target = q.split("/ViewContents/overrides")[1].rsplit("/visualizers", 1)[0]
        if target not in meta:
            continue  # the groove span
        visible = [i for i, c in enumerate(o["colors"]) if c & 0xFF]
        assert len(visible) == 1, f"view {title!r} shows {len(visible)} series of {target}"
        # The legend names the run for the shown series and nothing for the hidden ones.
        names = o.get("names") or []
        assert len(names) == len(o["colors"]) and names[visible[0]], f"view {title!r}: legend {names}"
        assert not any(n for i, n in enumerate(names) if i != visible[0]), f"view {title!r}: legend {names}"
        column = meta[target][0][visible[0]]
        first = title.split()[0]
        if first in corners and column:  # (the damping fade has no CSV column)
            assert column.startswith(first + "_"), f"view {title!r} shows {column}"
for panel in ["/blueprint_panel", "/selection_panel", "/time_panel"]:
    assert bp.get(panel, {}).get("state"), f"{panel} state not set"
# Overrides sit at the path of the visualizer the viewer picks for the entity itself, whose
# instruction id is derived from the entity path and the visualizer's index (0: the
# entity's only one): a UUID whose low 64 bits are that index. An override anywhere else
# would be ignored and the view would draw every series of the entity.
overrides = [q for q, o in bp.items() if "/ViewContents/overrides/" in q and "colors" in o]
assert overrides, "no view overrides a series pick"
for q in overrides:
    target, instruction = q.split("/ViewContents/overrides")[1].rsplit("/visualizers/", 1)
    assert target in entities, f"a view overrides {target}, which the recording lacks"
    assert instruction.endswith("-0000-000000000000"), f"{q}: not the entity's first visualizer"
print(
    f"blueprint: 3-D camera tracks {tracked}; tabs {tab_names}; "
    f"{len(series_views)} plots, all with axis ranges and legends"
)

# --- 4. every plotted series equals the CSV ---------------------------------------------
if csv_path == "-":
    print("rrd verify passed; name, properties and blueprint as expected (no CSV given)")
    sys.exit(0)
with open(csv_path) as f:
    rows = list(csv.DictReader(f))
t_csv = np.array([float(r["time_s"]) for r in rows])
if run is not None:
    meta = {e: m for e, m in meta.items() if e.endswith("/" + run)}
assert meta, f"no plotted entity of run {run}"


def series(entity):
    """Times and values (rows × series) of `entity`, from Rerun's own reader."""
    t_list, v_list = [], []
    for c in chunks:
        if c.entity_path != entity or c.is_static:
            continue
        cols = columns(c)
        tcol = [k for k in cols if k.endswith("sim_time")]
        assert tcol and "scalars" in cols, f"{entity}: columns {list(cols)}"
        for t, v in zip(cols[tcol[0]].to_pylist(), cols["scalars"].to_pylist()):
            t_list.append(t.total_seconds() if hasattr(t, "total_seconds") else t / 1e9)
            v_list.append(v)
    order = np.argsort(t_list, kind="stable")
    return np.array(t_list)[order], np.array(v_list, dtype=float)[order]


checked = 0
derived = 0
for entity, (csv_columns, scales) in sorted(meta.items()):
    assert len(scales) == len(csv_columns), f"{entity}: {len(scales)} scales for {len(csv_columns)} columns"
    t_rrd, v_rrd = series(entity)
    assert v_rrd.ndim == 2 and v_rrd.shape[1] == len(csv_columns), f"{entity}: shape {v_rrd.shape}"
    # Rows at the times both hold: the CSV's rate, or a slow group's (oil temperature,
    # heat, fade at 10 Hz), whichever is lower; at least 90 % of the sparser side found.
    idx = np.clip(np.searchsorted(t_csv, t_rrd - 1e-9), 0, len(t_csv) - 1)
    mask = np.abs(t_csv[idx] - t_rrd) < 1e-6
    fewer = min(len(t_csv), len(t_rrd))
    assert mask.sum() > 0.9 * fewer, f"{entity}: only {mask.sum()} of {fewer} times found in both"
    for i, column in enumerate(csv_columns):
        if not column:
            derived += 1  # computed for the recording only (the damping fade): no CSV column
            finite = np.isfinite(v_rrd[:, i])
            assert finite.any(), f"{entity}[{i}]: no finite value"
            continue
        v_csv = np.array([float(r[column]) for r in rows])[idx][mask] * scales[i]
        err = np.abs(v_rrd[mask, i] - v_csv)
        # The CSV prints shortest round-trip f64; the recording holds f64 (a unit scale
        # such as 1e3 rounds once).
        tol = 1e-12 * np.abs(v_csv) + 1e-12 * np.max(np.abs(v_csv)) + 1e-15
        assert np.all(err <= tol), f"{entity}[{i}] vs {column}: max difference {err.max():.3g}"
        checked += 1
print(f"{checked} series in {len(meta)} entities equal {csv_path} ({derived} derived series without a CSV column)")
print("rrd verify passed; name, properties and blueprint as expected; every series read back equals the CSV")
