"""`extract`: one run reduced to the small files the study's figures and table
are made from (docs/post.md, "Small records").

<name>.json    the `summary --json` of the run, plus `extract` (name, source,
               options), `samples_per_period`, `pre_strain`, `equilibration`
               (root attributes equilibr* and start_from* when present),
               `cost` (from attempts.jsonl and the runs by hand in run-record.txt) and
               `solver` (scheme 2's CG iterations from shearcell.log, else null);
<name>.ts.csv  the last TS_PERIODS whole periods of the window (steady: the last
               TS_STRAIN absolute strain) of TS_COLUMNS at every sample.
"""

from __future__ import annotations

import datetime
import json
import math
import os
import re

import numpy as np

from . import averages
from .io import BadInput, _norm_attr, read_run
from .summary import sanitize, summarize

SCHEMA = "shearcell-extract"
VERSION = 1
TS_COLUMNS = ("time", "gamma", "gdot", "strain_abs", "sigma_xy", "P", "phi", "Z", "H")
TS_PERIODS = 2
TS_STRAIN = 1.0
ATTR_PREFIXES = ("equilibr", "start_from")
ATTR_SKIP = ("start_from_config",)  # a whole configuration: not needed in the small record


def stable_name(s):
    """[lub_]mu<mu_p>_g<gamma0>|steady_J<J input>_N<N>, e.g. mu0.4_g0.33_J0.0038_N500; lub_ for
    integrator.scheme = lubrication (records of older summaries, without the key: overdamped)."""
    g = "steady" if s["mode"] == "steady" else f"g{s['gamma0']:g}"
    lub = "lub_" if s.get("scheme") == "lubrication" else ""
    return f"{lub}mu{s['mu_p']:g}_{g}_J{s['J_input']:.3g}_N{s['N']}"


def _point_info(run_dir):
    """(sweep name, point name) from the sweep tool's point.json, else (None, dir name)."""
    d = run_dir if os.path.isdir(run_dir) else os.path.dirname(os.path.abspath(run_dir))
    d = os.path.abspath(d)
    try:
        with open(os.path.join(d, "point.json")) as fh:
            p = json.load(fh)
        return p.get("sweep"), p.get("name") or os.path.basename(d), d
    except (OSError, ValueError):
        return None, os.path.basename(d), d


def _record_runs(d):
    """The runs in run-record.txt (written by shearcell itself on every start and
    restart): (start datetime, ranks, wall_s) for each that ended."""
    rec = os.path.join(d, "run-record.txt")
    runs, started = [], None
    if os.path.isfile(rec):
        with open(rec) as fh:
            for line in fh:
                m = re.match(r"(?:start|restart) (\S+) .*?\branks=(\d+)", line)
                if m:
                    started = (_when(m.group(1)), int(m.group(2)))
                    continue
                m = re.match(r"end \S+ exit=-?\d+ wall_s=([0-9.eE+-]+)", line)
                if m and started:
                    runs.append((started[0], started[1], float(m.group(1))))
                    started = None
    return runs


def _when(stamp):
    try:
        return datetime.datetime.fromisoformat(str(stamp).replace("Z", "+00:00"))
    except ValueError:
        return None


SOLVER_LINE = re.compile(r"lubrication solver: ([0-9.]+) CG iterations per step \(mean\), ([0-9]+) at most")


def solver_stats(d):
    """Scheme 2's CG iterations from the run's log (d/shearcell.log, where the sweep tool collects
    each run's stderr; bin/shearcell prints the line at the end of every run, a restart included):
    {"cg_per_step": [mean of each run], "cg_max": most in any step}, or None (no such line: scheme
    1, or a run by hand without that log)."""
    try:
        with open(os.path.join(d, "shearcell.log")) as fh:
            found = [(float(m.group(1)), int(m.group(2))) for m in map(SOLVER_LINE.search, fh) if m]
    except OSError:
        return None
    if not found:
        return None
    return {"cg_per_step": [x for x, _ in found], "cg_max": max(y for _, y in found)}


def run_cost(d):
    """Wall and core seconds of every finished attempt of the run in directory d:
    attempts.jsonl (the sweep tool's records), plus the runs of run-record.txt
    that no attempt accounts for (a run continued by hand, e.g. a longer
    window: an attempt accounts for a record run that started within 10 s of
    it); with no attempts.jsonl, run-record.txt alone. core_s = sum of wall_s x
    ranks (cores held, not CPU time measured). None when neither file exists."""
    att = os.path.join(d, "attempts.jsonl")
    have_attempts = os.path.isfile(att)
    if not have_attempts and not os.path.isfile(os.path.join(d, "run-record.txt")):
        return None
    wall = core = 0.0
    n = 0
    speed = None
    starts = []
    if have_attempts:
        with open(att) as fh:
            for line in fh:
                try:
                    a = json.loads(line)
                except ValueError:
                    continue
                w = a.get("wall_s")
                if not isinstance(w, (int, float)):
                    continue
                n += 1
                wall += w
                core += w * int(a.get("ranks") or 1)
                speed = a.get("particle_steps_per_s") or speed
                starts.append(_when(a.get("start")))
    # without attempts every record run counts; with them, those no attempt started beside
    # (a run whose start cannot be read is then taken as the tool's, not counted twice)
    by_hand = [r for r in _record_runs(d) if not have_attempts or (r[0] is not None and not any(
        t is not None and abs((t - r[0]).total_seconds()) <= 10 for t in starts))]
    for _, ranks, w in by_hand:
        n += 1
        wall += w
        core += w * ranks
    source = ("attempts.jsonl + run-record.txt" if by_hand else "attempts.jsonl") if have_attempts \
        else "run-record.txt"
    return {"source": source, "n_attempts": n, "wall_s": wall, "cpu_s": core, "particle_steps_per_s": speed}


def _optional_attrs(path):
    import h5py
    out = {}
    try:
        with h5py.File(path, "r") as f:
            for k, v in f.attrs.items():
                if k.startswith(ATTR_PREFIXES) and k not in ATTR_SKIP:
                    v = _norm_attr(v)
                    out[k] = v.tolist() if isinstance(v, np.ndarray) else v
    except (OSError, RuntimeError) as exc:  # read_run opened it already; unlikely
        raise BadInput(f"{path}: cannot read root attributes: {exc}") from None
    return out


def _ts_rows(run, win):
    r = win.rows
    if run.mode == "oscillatory":
        spp = run.attrs["samples_per_period"]
        k = min(TS_PERIODS, win.n_periods)
        return r[-k * spp:], {"periods": k}
    s = run.data["strain_abs"][r]
    keep = r[s >= s[-1] - TS_STRAIN + 0.5 * run.attrs["sample_strain"]]
    return keep, {"strain": float(len(keep) * run.attrs["sample_strain"])}


def build(run_dir, block_strain=1.0, p_tol=0.01, from_strain=0.0, name_from="params"):
    """-> (name, record dict, timeseries array (rows, TS_COLUMNS))."""
    run = read_run(run_dir)
    s = summarize(run_dir, block_strain=block_strain, p_tol=p_tol, from_strain=from_strain, run=run)
    sweep, point, d = _point_info(run_dir)
    if name_from == "params":
        name = stable_name(s)
    elif name_from == "dir":
        name = f"{sweep}_{point}" if sweep else point
    else:
        raise BadInput(f"--name: unknown value {name_from!r} (allowed: params, dir)")
    win = averages.select_window(run, block_strain=block_strain, from_strain=from_strain)
    rows, ts_info = _ts_rows(run, win)
    ts = np.column_stack([run.data[c][rows] for c in TS_COLUMNS])
    attrs = _optional_attrs(run.path)
    meas = np.flatnonzero(run.data["measuring"] != 0)
    rec = dict(s)
    rec["extract"] = {"schema": SCHEMA, "version": VERSION, "name": name, "sweep": sweep, "point": point,
                      "source": os.path.normpath(run_dir),
                      "options": {"block_strain": block_strain, "p_tol": p_tol, "from_strain": from_strain}}
    rec["samples_per_period"] = run.attrs["samples_per_period"]
    rec["sample_strain"] = run.attrs["sample_strain"]
    rec["pre_strain"] = float(run.data["strain_abs"][win.rows[0]])
    rec["pre_strain_note"] = "absolute strain sheared before the first sample of the window"
    eq = {k: v for k, v in attrs.items() if k.startswith("equilibr")}
    start = {k: v for k, v in attrs.items() if k.startswith("start_from")}
    rec["equilibration"] = {
        "attrs": eq or None, "start_from": start or None,
        "strain": eq.get("equilibration_strain") if isinstance(eq.get("equilibration_strain"), (int, float))
        else None,
        "measured_from_strain": float(run.data["strain_abs"][meas[0]]),
    }
    rec["cost"] = run_cost(d)
    rec["solver"] = solver_stats(d)
    rec["timeseries_csv"] = {"file": f"{name}.ts.csv", "columns": list(TS_COLUMNS), "rows": int(len(rows)),
                             **ts_info}
    return name, sanitize(rec), ts


def _same_source(old, new):
    a, b = old.get("extract") or {}, new["extract"]
    return (a.get("sweep"), a.get("point")) == (b.get("sweep"), b.get("point"))


def write(name, rec, ts, outdir, force=False):
    """Write <outdir>/<name>.json and .ts.csv. An existing record of another run
    (other sweep or point name) is refused unless force; the same run's is refreshed."""
    os.makedirs(outdir, exist_ok=True)
    jpath = os.path.join(outdir, f"{name}.json")
    cpath = os.path.join(outdir, f"{name}.ts.csv")
    if os.path.exists(jpath) and not force:
        try:
            with open(jpath) as fh:
                old = json.load(fh)
        except (OSError, ValueError):
            old = {}
        if not _same_source(old, rec):
            o = old.get("extract") or {}
            raise BadInput(
                f"{jpath} already holds the record of another run ({o.get('source')!r}, point "
                f"{o.get('point')!r}) with the same name {name!r}; use --name dir, another -o, "
                f"or --force to overwrite")
    with open(jpath + ".tmp", "w") as fh:
        json.dump(rec, fh, indent=1, allow_nan=False)
        fh.write("\n")
    os.replace(jpath + ".tmp", jpath)
    with open(cpath + ".tmp", "w") as fh:
        fh.write(",".join(TS_COLUMNS) + "\n")
        for row in ts:
            fh.write(",".join("" if not math.isfinite(v) else f"{v:.10g}" for v in row) + "\n")
    os.replace(cpath + ".tmp", cpath)
    return [jpath, cpath]


def read_ts(path):
    """<name>.ts.csv -> dict column -> array."""
    try:
        with open(path) as fh:
            cols = fh.readline().strip().split(",")
            arr = np.loadtxt(fh, delimiter=",", ndmin=2) if cols != [""] else None
    except (OSError, ValueError) as exc:
        raise BadInput(f"{path}: cannot read the time-series CSV: {exc}") from None
    if arr is None or arr.shape[1] != len(cols):
        raise BadInput(f"{path}: malformed time-series CSV (header {cols})")
    return {c: arr[:, i] for i, c in enumerate(cols)}
