"""Command line: shearcell-sweep {expand,run,status,slurm,gather,cost,links}.

SWEEP is a sweep file (expanded into its `out` directory first, or --out) or an
already expanded sweep directory (holding sweep.json).

Exit codes: 0 success; 1 a point (run) or a post-processing step (gather)
failed; 2 bad sweep file, directory or usage; 75 the local queue was
interrupted: run the same command again to resume.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys

from . import EXIT_RUNTIME, EXIT_USAGE, __version__, links
from .local import ATTEMPTS, CHECKPOINT, RUN_JSON, read_json, run_queue, sweep_states
from .spec import CONFIG_NAME, EQ_CAP, Sweep, SweepDir, SweepError, parse_ini_text, post_command, resolve

# measured on the development machine (docs/workflow.md): 1 rank, N = 300..500
DEFAULT_SPEED = 6.0e6
# scheme 2 (integrator.scheme = lubrication) costs this many times scheme 1 a particle-step, each
# on its own steady state (docs/lubrication.md, "Session 24": 6.5 and 7.2 at J = 3e-3 and 1e-2,
# N = 1000, St = 0.01, in instructions; 4.2 .. 4.9 in seconds on the same packings, issue 21's measure)
LUBRICATION_COST_RATIO = 7.0


def _indices(text):
    if not text:
        return None
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += range(int(a), int(b) + 1)
        else:
            out.append(int(part))
    return out


def cmd_expand(a):
    sd = resolve(a.sweep, a.out)
    print(f"{sd.name}: {len(sd.points)} point(s) in {sd.path}")
    for p in sd.points:
        print(f"  [{p['index']}] {p['dir']}")
    return 0


def _status_rows(sd):
    rows = []
    states = sweep_states(sd)
    for p in sd.points:
        rec = read_json(os.path.join(p["path"], RUN_JSON)) or {}
        st = states[p["index"]]
        if rec.get("state") == "running" and _locked(p["path"]):
            st = "running"
        rows.append((p, st, rec))
    return rows


def _locked(d):
    import fcntl
    path = os.path.join(d, ".lock")
    if not os.path.exists(path):
        return False
    fd = os.open(path, os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return False
    except OSError:
        return True
    finally:
        os.close(fd)


def checkpoint_strain(d):
    """Absolute strain of the point's checkpoint.h5 (its root attribute strain), None when there is
    none or it cannot be read (e.g. being written)."""
    path = os.path.join(d, CHECKPOINT)
    if not os.path.isfile(path):
        return None
    try:
        import h5py  # only when a point has a checkpoint: status stays fast otherwise
        with h5py.File(path, "r") as f:
            return float(f.attrs["strain"])
    except (OSError, KeyError, ValueError, TypeError):
        return None


def cmd_status(a):
    sd = resolve(a.sweep, a.out, expand_file=False)
    rows = _status_rows(sd)
    # where a stopped or running point has got to: a run spanning sessions resumes from there
    at = {p["index"]: checkpoint_strain(p["path"]) for p, st, _ in rows if st in ("checkpointed", "running")}
    if a.json:
        print(json.dumps([{"index": p["index"], "name": p["name"], "state": st,
                           "exit_status": rec.get("exit_status"), "n_attempts": rec.get("n_attempts", 0),
                           "total_wall_s": rec.get("total_wall_s"), "chain": p.get("chain", p["index"]),
                           "link": p.get("link", 0), "previous": p.get("previous"),
                           "checkpoint_strain": at.get(p["index"])}
                          for p, st, rec in rows], indent=1))
        return 0
    counts = {}
    for p, st, rec in rows:
        counts[st] = counts.get(st, 0) + 1
        wall = rec.get("total_wall_s")
        prev = p.get("previous")
        strain = at.get(p["index"])
        print(f"  [{p['index']:3d}] {p['name']:<40s} {st:<12s} attempts {rec.get('n_attempts', 0)}"
              + (f"  wall {wall:.1f} s" if wall else "") + (f"  after [{prev}]" if prev is not None else "")
              + (f"  checkpoint at strain {strain:.4g}" if strain is not None else ""))
    print(f"{sd.name}: " + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())))
    return 0


def cmd_run(a):
    sd = resolve(a.sweep, a.out)
    return run_queue(sd, jobs=a.jobs, ranks=a.ranks, launcher=a.launcher, retry_failed=a.retry_failed,
                     only=_indices(a.only), max_points=a.max_points)


def cmd_slurm(a):
    from .slurm import submit, write_script
    sd = resolve(a.sweep, a.out)
    path, _rev = write_script(sd, a.output, ranks=a.ranks, relative=a.relative, time=a.time,
                              signal_lead=a.signal_lead, launcher=a.launcher, partition=a.partition,
                              account=a.account, max_parallel=a.max_parallel)
    chained = len(sd.chains) < len(sd.points)
    print(f"wrote {path} ({len(sd.chains)} array task(s)" + (f", one per chain of {len(sd.points)} points)"
                                                             if chained else ")"))
    if not a.submit:
        print(f"submit with: sbatch {path}")
        return 0
    indices = None
    if a.unfinished:  # array task c = chain c: the chains with a point still to run
        states = sweep_states(sd)
        indices = [c for c, members in enumerate(sd.chains)
                   if any(states[p["index"]] not in ("done", "failed", "blocked") for p in members)]
        if not indices:
            print("every point is done, failed or blocked: nothing to submit")
            return 0
    rc, out, err, cmd = submit(path, indices, sbatch=a.sbatch)
    print(" ".join(cmd))
    if out:
        print(out)
    if err:
        print(err, file=sys.stderr)
    if rc != 0:
        print(f"shearcell-sweep: sbatch failed (exit {rc})", file=sys.stderr)
        return EXIT_RUNTIME
    return 0


def cmd_gather(a):
    sd = resolve(a.sweep, a.out, expand_file=False)
    res = os.path.abspath(a.results or os.path.join(sd.path, "results"))
    os.makedirs(res, exist_ok=True)
    done, missing = [], []
    for p, st, _rec in _status_rows(sd):
        if st == "done" and os.path.exists(os.path.join(p["path"], "timeseries.h5")):
            done.append(p)
        else:
            missing.append({"index": p["index"], "name": p["name"], "state": st})
    report = {"sweep": sd.name, "results": res, "runs": [p["name"] for p in done], "not_finished": missing,
              "steps": []}
    rc_all = 0

    def start(name, args, stdout=None, ok=(0,)):
        cmd = [*post_command(), *map(str, args)]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                env=dict(os.environ, MPLBACKEND="Agg"))
        return name, cmd, proc, stdout, ok

    def finish(job):
        nonlocal rc_all
        name, cmd, proc, stdout, ok = job
        out, err = proc.communicate()
        if stdout:
            with open(stdout, "w") as f:
                f.write(out)
        report["steps"].append({"step": name, "command": cmd, "exit_status": proc.returncode})
        for line in err.strip().splitlines():
            if not line.startswith("shearcell-post: note:") or a.verbose:
                print(f"  {line}", file=sys.stderr)
        if proc.returncode not in ok:
            print(f"shearcell-sweep: gather: `{' '.join(cmd)}` failed (exit {proc.returncode})", file=sys.stderr)
            rc_all = EXIT_RUNTIME
        return out

    for m in missing:
        print(f"  not finished: [{m['index']}] {m['name']} ({m['state']})", file=sys.stderr)
    if not done:
        print(f"shearcell-sweep: gather: no finished run in {sd.path}", file=sys.stderr)
        return EXIT_USAGE
    table = os.path.join(res, "table.csv")
    extra = []
    if a.block_strain:
        extra += ["--block-strain", a.block_strain]
    if a.p_tol:
        extra += ["--p-tol", a.p_tol]
    finish(start("table", ["table", *[p["path"] for p in done], "-o", table, "--skip-bad", *extra]))
    if not os.path.exists(table):
        return EXIT_RUNTIME
    unsteady = ["--include-unsteady"] if a.include_unsteady else []
    figs = os.path.join(res, "figures")
    # fit and plot read only the table: run them side by side.  fit exit 3 = every fit refused
    # (too few steady points): reported in fit.json, not an error of the gather
    jobs = [start("fit", ["fit", table, "--json", *unsteady], stdout=os.path.join(res, "fit.json"), ok=(0, 3)),
            start("plot", ["plot", table, "-o", figs, "--format", a.format])]
    if a.per_run:
        jobs.append(start("plot runs", ["plot", *[p["path"] for p in done], "-o", os.path.join(figs, "runs"),
                                        "--format", a.format]))
    outs = [finish(j) for j in jobs]
    fit_out, plot_out = outs[0], outs[1]
    n_fits = None
    try:
        n_fits = json.loads(fit_out).get("n_fits_ok")
    except ValueError:
        pass
    report["n_fits_ok"] = n_fits
    report["figures"] = [line for line in plot_out.split() if line]
    with open(os.path.join(res, "gather.json"), "w") as f:
        json.dump(report, f, indent=1)
        f.write("\n")
    print(f"{sd.name}: {len(done)} run(s) gathered, {len(missing)} not finished -> {res}")
    print(f"  table   {table}")
    print(f"  fits    {os.path.join(res, 'fit.json')} ({n_fits} fit(s) ok)")
    print(f"  figures {figs} ({len(report['figures'])} file(s))")
    return rc_all


def cmd_links(a):
    # the sweep directory as the sweep file names it, expanded or not (restore comes before `run`,
    # which expands it with SHEARCELL_BIN; expanding here would take bin/shearcell's configuration)
    if os.path.isdir(a.sweep):
        sd = SweepDir(a.sweep)
        name, path = sd.name, sd.path
    else:
        sw = Sweep(a.sweep)
        name, path = sw.name, os.path.abspath(a.out or sw.out)
    if a.action == "restore":
        if not os.path.isdir(a.root):
            raise SweepError(f"links restore: ROOT {a.root!r} is not a directory (give the directory "
                             "`links save` wrote, e.g. run/campaigns/links)")
        restored = links.restore(name, path, a.root)
        print(f"{name}: {len(restored)} point(s) restored from {os.path.join(a.root, name)}")
        return 0
    if not os.path.isfile(os.path.join(path, "sweep.json")):
        print(f"{name}: not expanded in {path} (not run here): nothing to save")
        return 0
    sd = SweepDir(path)
    running = {p["index"] for p, st, _rec in _status_rows(sd) if st == "running"}
    saved = links.save(sd, a.root, ts_max_mb=a.ts_max_mb, running=running)
    print(f"{name}: {len(saved)} point(s) saved in {os.path.join(a.root, name)}")
    return 0


def _true(v):
    return str(v).strip().lower() in ("true", "1", "yes", "on")


def window_strain(cfg):
    """The measured window's strain: run.strain, oscillatory rounded up to whole periods of 4 gamma0."""
    strain = float(cfg["run.strain"])
    if cfg["shear.mode"] != "oscillatory":
        return strain
    per = 4 * float(cfg["shear.gamma0"])
    return math.ceil(strain / per - 1e-9) * per


def pre_shear_range(cfg):
    """(least, most) strain of pre-shear before the measured window.

    Without run.equilibrate both are run.pre_strain.  With it the run tests trailing windows
    (src/equilibrate.c): the first starts at run.pre_strain (oscillatory: rounded up to a whole
    period), the next ones every max(1, ceil(n/4)) units (n = units in the window; the unit is a
    period, or steady an error block of about 1 strain), the last one at the first start past
    run.pre_strain_max, which is then measured anyway."""
    pre = float(cfg["run.pre_strain"])
    if not _true(cfg.get("run.equilibrate", "false")):
        return pre, pre
    if cfg["shear.mode"] == "oscillatory":
        unit = 4 * float(cfg["shear.gamma0"])
        first = math.ceil(pre / unit - 1e-9) * unit
    else:
        ds = float(cfg.get("run.sample_strain", "0.01"))
        unit = max(1, round(1 / ds)) * ds
        first = pre
    every = unit * max(1, math.ceil(math.floor(window_strain(cfg) / unit + 1e-9) / 4))
    cap = max(float(cfg[EQ_CAP]), first)
    return first, first + math.ceil((cap - first) / every - 1e-9) * every


def _lubricated(cfg):
    return cfg.get("integrator.scheme", "overdamped") == "lubrication"


def _speeds(sd, a):
    """(scheme-1 speed, scheme-2 speed, the summary line's words for them) of `cost`: --speed, and
    --lubrication-speed or --speed / LUBRICATION_COST_RATIO."""
    speed = a.speed or DEFAULT_SPEED
    lub_speed = a.lubrication_speed or speed / LUBRICATION_COST_RATIO
    n_lub = sum(_lubricated(p["config"]) for p in sd.points)
    return speed, lub_speed, f"{speed:.3g}" + (f" ({n_lub} lubricated at {lub_speed:.3g})" if n_lub else "")


def point_cost(cfg, speed):
    """(steps, seconds) of a point at `speed` particle-steps/s, each a (least, most) pair.

    t_0 = 3 pi/((1 - phi0) k_n/P), dt = dt_over_t0 t_0; steady: steps = (pre + strain)/(J dt);
    oscillatory (J = peak): |gdot| averages (2/pi) J, so steps = (pi/2)(pre + strain)/(J dt),
    strain = window_strain, pre from pre_shear_range."""
    t0 = 3 * math.pi / ((1 - float(cfg["fluid.phi0"])) * float(cfg["contact.kn_over_P"]))
    dt = float(cfg["integrator.dt_over_t0"]) * t0
    J = float(cfg["shear.J"])
    factor = math.pi / 2 if cfg["shear.mode"] == "oscillatory" else 1.0
    steps = tuple(factor * (x + window_strain(cfg)) / (J * dt) for x in pre_shear_range(cfg))
    n = int(cfg["system.n_discs"])
    return steps, tuple(n * x / speed for x in steps)


def timeseries_rows_and_bytes(cfg):
    """(least, most) rows and bytes of a point's timeseries.h5 datasets, from its full configuration
    (config.ini: defaults filled in) and the time-series table of the schema (shearcell_post's
    schema.json, from bin/shearcell --print-schema; the optional diagnostics columns left out).
    Rows: the strain of pre_shear_range plus the window, at run.samples_per_period a period
    (oscillatory) or one every run.sample_strain (steady). None where the schema is not importable.
    At small amplitude the fabric columns dominate: 3 x measure.fabric_bins numbers a sample."""
    try:
        from shearcell_post.io import SCHEMA
    except ImportError:
        return None
    bins = int(cfg["measure.fabric_bins"])
    row = 0
    for d in SCHEMA["files"]["timeseries"]["datasets"]:
        if d["optional"] or d["once"]:  # not a row a sample (the bin edges)
            continue
        row += (bins if d["cols"] == "n_fabric_bins" else max(1, int(d["cols"]))) * (8 if d["type"] == "f64" else 1)
    if cfg["shear.mode"] == "oscillatory":
        per_strain = float(cfg["run.samples_per_period"]) / (4 * float(cfg["shear.gamma0"]))
    else:
        per_strain = 1 / float(cfg["run.sample_strain"])
    # as shear_schedule_init counts them: the pre-shear and the window each rounded up
    rows = tuple(math.ceil(x * per_strain - 1e-9) + math.ceil(window_strain(cfg) * per_strain - 1e-9)
                 for x in pre_shear_range(cfg))
    return rows, tuple(r * row for r in rows)


def _mb(b):
    return f"{b / 1e6:.3g} MB"


def _hms(s):
    if s < 120:
        return f"{s:.0f} s"
    if s < 7200:
        return f"{s / 60:.1f} min"
    if s < 3 * 86400:
        return f"{s / 3600:.1f} h"
    return f"{s / 86400:.1f} d"


def _range(lo, hi, fmt):
    return fmt(lo) if hi == lo else f"{fmt(lo)} .. {fmt(hi)}"


def cmd_cost(a):
    sd = resolve(a.sweep, a.out, expand_file=not a.measured)
    if a.measured:
        return cost_measured(sd, a)
    speed, lub_speed, speed_words = _speeds(sd, a)
    total, longest, disk = [0.0, 0.0], [0.0, 0.0], [0, 0]
    for p in sd.points:
        try:
            steps, sec = point_cost(p["config"], lub_speed if _lubricated(p["config"]) else speed)
        except KeyError as e:
            raise SweepError(f"{sd.path}: point {p['name']} lacks {e} in sweep.json: expand it again") from None
        try:
            with open(os.path.join(p["path"], CONFIG_NAME)) as f:
                size = timeseries_rows_and_bytes(parse_ini_text(f.read()))
        except (OSError, KeyError, ValueError):
            size = None
        for k in (0, 1):
            total[k] += sec[k]
            longest[k] = max(longest[k], sec[k])
            disk[k] += size[1][k] if size else 0
        if not a.quiet:
            print(f"  [{p['index']:3d}] {p['name']:<40s} {_range(*steps, lambda x: f'{x:.3g}'):>20s} steps  "
                  f"{_range(*sec, _hms):>20s}  time series {_range(*size[1], _mb) if size else '?'}")
    ranks = a.ranks or sd.ranks
    ranged = total[1] != total[0]
    print(f"{sd.name}: {len(sd.points)} point(s), {_range(*total, _hms)} at {speed_words} particle-steps/s per run "
          f"({ranks} rank(s) each: {_range(total[0] * ranks / 3600, total[1] * ranks / 3600, lambda x: f'{x:.3g}')}"
          f" core-h); longest point {_range(*longest, _hms)}; time series {_range(*disk, _mb)} in all")
    if ranged:
        print("  (a range: run.equilibrate stops pre-shear anywhere between run.pre_strain and the first "
              f"test past {EQ_CAP}; least .. most)")
    return 0


def _measured_row(p):
    """Measured cost of a finished point from its attempts.jsonl (and timeseries.h5)."""
    wall = cpu = 0.0
    n = 0
    speeds = []
    try:
        with open(os.path.join(p["path"], ATTEMPTS)) as f:
            for line in f:
                try:
                    at = json.loads(line)
                except ValueError:
                    continue
                n += 1
                w = float(at.get("wall_s") or 0.0)
                wall += w
                cpu += w * int(at.get("ranks") or 1)
                if at.get("particle_steps_per_s"):
                    speeds.append(float(at["particle_steps_per_s"]))
    except OSError:
        pass
    eq, source, equilibrated = None, None, None
    ts = os.path.join(p["path"], "timeseries.h5")
    try:
        import h5py  # a dependency of the tools (.venv from a checkout); only this report needs it
        with h5py.File(ts, "r") as f:
            if "equilibration_strain" in f.attrs:
                eq, source = float(f.attrs["equilibration_strain"]), "timeseries.h5"
            if "equilibrated" in f.attrs:
                equilibrated = bool(f.attrs["equilibrated"])
    except (ImportError, OSError):
        pass
    if eq is None:
        eq, source = float(p["config"].get("run.pre_strain", "nan")), "run.pre_strain"
    return {"index": p["index"], "name": p["name"], "attempts": n, "wall_s": round(wall, 3),
            "cpu_s": round(cpu, 3), "equilibration_strain": eq, "equilibration_source": source,
            "equilibrated": equilibrated, "particle_steps_per_s": speeds[-1] if speeds else None}


def _left(p, state, speed):
    """A point not done: its state and, when it has a checkpoint, the strain that has reached and the
    predicted time left at `speed` ((least, most): the rest of point_cost's strain range)."""
    m = {"index": p["index"], "name": p["name"], "state": state}
    at = checkpoint_strain(p["path"]) if state in ("checkpointed", "running") else None
    if at is None:
        return m
    m["checkpoint_strain"] = at
    try:
        _steps, sec = point_cost(p["config"], speed)
        totals = [pre + window_strain(p["config"]) for pre in pre_shear_range(p["config"])]
    except (KeyError, ValueError):
        return m
    m["left_s"] = [round(t_s * max(0.0, 1.0 - at / total), 3) for t_s, total in zip(sec, totals)]
    return m


def cost_measured(sd, a):
    """cost --measured: wall and CPU time (sum of wall_s x ranks over attempts.jsonl) and the
    equilibration strain of every done point, next to the prediction at --speed."""
    speed, lub_speed, speed_words = _speeds(sd, a)
    states = sweep_states(sd)
    rows, missing = [], []
    for p in sd.points:
        if states[p["index"]] != "done":
            missing.append(_left(p, states[p["index"]], lub_speed if _lubricated(p["config"]) else speed))
            continue
        r = _measured_row(p)
        try:
            _steps, sec = point_cost(p["config"], lub_speed if _lubricated(p["config"]) else speed)
            r["predicted_s"] = [round(x, 3) for x in sec]
            r["predicted_pre_strain"] = list(pre_shear_range(p["config"]))
        except (KeyError, ValueError):
            r["predicted_s"] = r["predicted_pre_strain"] = None
        rows.append(r)
    tot = {"wall_s": sum(r["wall_s"] for r in rows), "cpu_s": sum(r["cpu_s"] for r in rows),
           "predicted_s": [sum(r["predicted_s"][k] for r in rows if r["predicted_s"]) for k in (0, 1)]}
    if a.json:
        print(json.dumps({"sweep": sd.name, "speed": speed, "lubrication_speed": lub_speed, "points": rows,
                          "not_finished": missing, "total": tot}, indent=1))
        return 0
    for r in rows:
        eq = f"{r['equilibration_strain']:.4g}" + (" (run.pre_strain)" if r["equilibration_source"] != "timeseries.h5"
                                                   else "" if r["equilibrated"] is not False else " (cap reached)")
        pred = _range(*r["predicted_s"], _hms) if r["predicted_s"] else "?"
        print(f"  [{r['index']:3d}] {r['name']:<40s} wall {_hms(r['wall_s']):>9s}  cpu {_hms(r['cpu_s']):>9s}  "
              f"attempts {r['attempts']}  equilibration strain {eq}  predicted {pred}")
    for m in missing:
        at = m.get("checkpoint_strain")
        left = (f" at strain {at:.4g}: {_range(*m['left_s'], _hms)} left" if m.get("left_s") else
                f" at strain {at:.4g}" if at is not None else "")
        print(f"  [{m['index']:3d}] {m['name']:<40s} not finished ({m['state']}{left})")
    print(f"{sd.name}: {len(rows)} finished point(s): wall {_hms(tot['wall_s'])}, cpu {tot['cpu_s'] / 3600:.3g} "
          f"core-h; predicted {_range(*tot['predicted_s'], _hms)} at {speed_words} particle-steps/s per run; "
          f"{len(missing)} not finished")
    return 0


def build_parser():
    ap = argparse.ArgumentParser(prog="shearcell-sweep", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=f"shearcell-sweep {__version__}")
    sub = ap.add_subparsers(dest="cmd", required=True)

    def common(p):
        p.add_argument("sweep", help="sweep file (.ini/.toml) or expanded sweep directory")
        p.add_argument("--out", help="sweep directory (default: [sweep] out of the file, sweeps/NAME)")

    p = sub.add_parser("expand", help="write one directory and config.ini per point")
    common(p)
    p.set_defaults(func=cmd_expand)

    p = sub.add_parser("run", help="run the unfinished points in a local queue (resumable)")
    common(p)
    p.add_argument("-j", "--jobs", type=int, help="points at once (default: cores / ranks)")
    p.add_argument("--ranks", type=int, help="ranks per point (default: [sweep] ranks)")
    p.add_argument("--launcher", default="auto",
                   help="'auto' (1 rank: direct, else mpirun), 'mpirun' or a command prefix")
    p.add_argument("--retry-failed", action="store_true", help="also rerun points whose last run failed")
    p.add_argument("--only", help="point indices, e.g. 0,2-5")
    p.add_argument("--max-points", type=int, help="start at most this many points")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("status", help="state of every point")
    common(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_status)

    p = sub.add_parser("slurm", help="write (and optionally submit) a SLURM job-array script")
    common(p)
    p.add_argument("-o", "--output", help="script path (default: OUT/NAME.sbatch)")
    p.add_argument("--ranks", type=int)
    p.add_argument("--time", help="time limit per task (sbatch syntax)")
    p.add_argument("--signal-lead", help="seconds of warning before the limit (default 120)")
    p.add_argument("--launcher", choices=("srun", "mpirun"))
    p.add_argument("--partition")
    p.add_argument("--account")
    p.add_argument("--max-parallel", help="at most this many tasks at once")
    p.add_argument("--relative", action="store_true",
                   help="paths relative to the current directory (submit from it)")
    p.add_argument("--submit", action="store_true", help="run sbatch on the script")
    p.add_argument("--unfinished", action="store_true",
                   help="with --submit: --array of the points not yet done or failed")
    p.add_argument("--sbatch", default="sbatch", help="sbatch command (default: sbatch on PATH)")
    p.set_defaults(func=cmd_slurm)

    p = sub.add_parser("gather", help="table, fits and figures of every finished run (bin/shearcell-post)")
    common(p)
    p.add_argument("--results", help="output directory (default: OUT/results)")
    p.add_argument("--block-strain", help="passed to shearcell-post table")
    p.add_argument("--p-tol", help="passed to shearcell-post table")
    p.add_argument("--include-unsteady", action="store_true", help="passed to shearcell-post fit")
    p.add_argument("--format", default="png,pdf")
    p.add_argument("--per-run", action="store_true", help="also the per-run figures")
    p.add_argument("-v", "--verbose", action="store_true", help="show shearcell-post notes")
    p.set_defaults(func=cmd_gather)

    p = sub.add_parser("links", help="save the done and checkpointed points' small state (committable) into "
                                     "ROOT/NAME, or restore it into a new sweep directory")
    p.add_argument("action", choices=("save", "restore"))
    common(p)
    p.add_argument("root", help="links directory (e.g. run/campaigns/links)")
    p.add_argument("--ts-max-mb", type=float, default=16.0,
                   help="save: a checkpointed point's time series over this size is not saved (default 16)")
    p.set_defaults(func=cmd_links)

    p = sub.add_parser("cost", help="estimated (or with --measured, measured) run time of every point")
    common(p)
    p.add_argument("--speed", type=float, help=f"particle-steps/s of one run (default {DEFAULT_SPEED:g})")
    p.add_argument("--lubrication-speed", type=float,
                   help=f"particle-steps/s of one integrator.scheme = lubrication run (default --speed / "
                        f"{LUBRICATION_COST_RATIO:g}, docs/lubrication.md)")
    p.add_argument("--ranks", type=int)
    p.add_argument("-q", "--quiet", action="store_true")
    p.add_argument("--measured", action="store_true",
                   help="wall and CPU time and equilibration strain of every finished point (attempts.jsonl, "
                        "timeseries.h5), next to the estimate")
    p.add_argument("--json", action="store_true", help="with --measured: JSON")
    p.set_defaults(func=cmd_cost)
    return ap


def main(argv=None):
    a = build_parser().parse_args(argv)
    try:
        return a.func(a)
    except SweepError as e:
        print(f"shearcell-sweep: error: {e}", file=sys.stderr)
        return EXIT_USAGE
