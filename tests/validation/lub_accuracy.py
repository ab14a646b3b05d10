#!/usr/bin/env python3
"""Scheme 2 (lubrication): speed against error of the velocity solve's
tolerance (integrator.lub_tol) and of dt/t_0, issue 21.  Around one steady
point (J = 1e-2, mu_p = 0.4, St = 0.01; docs/accuracy.md's base: N = 250,
L_x = 16, seed 1, k_n/P = 3e4, skin 0.15) every run starts from the same
packing and differs only by the setting scanned; mu, phi and Z are compared
with the tightest run (lub_tol = 1e-6, dt/t_0 = 0.1), each deviation in units
of the two runs' combined error (their noise is independent: the dynamics
decorrelates within a fraction of a strain); the dt scan runs at
lub_tol = 1e-2 against dt/t_0 = 0.05 at that tolerance.  docs/lubrication.md,
"Tolerance and dt: speed against error", describes the results.

    .venv/bin/python tests/validation/lub_accuracy.py run [--only NAME,...] [--jobs K] [--sim BIN]
    .venv/bin/python tests/validation/lub_accuracy.py report   # markdown table on stdout

Resumable: a run whose directory holds result.json is skipped.  Every run is
one rank under `nice -n 10`; outputs go to lub-accuracy-runs/ (gitignored);
each run's result.json (the summary, CPU time, CG iterations) is kept in
tests/validation/lub-accuracy-results/ (`report --from` that folder redraws
the table without the runs).
"""
import argparse
import concurrent.futures
import json
import math
import os
import re
import resource
import shutil
import subprocess
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SIM = os.path.join(ROOT, "bin", "shearcell")
POST = os.path.join(ROOT, "bin", "shearcell-post")
OUT = os.path.join(ROOT, "lub-accuracy-runs")

BASE = {"system.n_discs": "250", "system.length_x": "16", "system.seed": "1",
        "integrator.dt_over_t0": "0.1", "contact.kn_over_P": "3e4", "integrator.skin": "0.15",
        "integrator.scheme": "lubrication", "integrator.stokes": "0.01",
        "shear.mode": "steady", "shear.J": "1e-2", "contact.mu_p": "0.4",
        "run.sample_strain": "0.01", "run.pre_strain": "1", "run.strain": "3",
        "output.snapshot_strain": "0", "run.progress_seconds": "0", "output.checkpoint_minutes": "0"}
REFERENCE = "tol-1e-6"
DT_REFERENCE = "dt-0.05"


def runs():
    """The tol-* and dt-* runs were made with the force-balance stop (lub_tol in P_ext d, builds
    before the velocity-error stop; docs/lubrication.md): their committed results are the record,
    and a build with the velocity-error stop reads their lub_tol as a velocity.  The vtol-* runs
    are the velocity-error stop (lub_tol in gdot_0 d), compared with the same reference."""
    out = []
    for tol in ("1e-6", "1e-4", "1e-3", "1e-2", "3e-2", "1e-1"):
        out.append(("tol-" + tol, "lub_tol (force stop, P_ext d)", tol, {"integrator.lub_tol": tol}))
    for tol in ("2e-3", "1e-2"):
        out.append(("vtol-" + tol, "lub_tol (velocity stop, gdot_0 d)", tol, {"integrator.lub_tol": tol}))
    # dt at lub_tol = 1e-2 (the tolerance scan's choice), against dt/t_0 = 0.05
    for dt in ("0.05", "0.2", "0.3"):
        out.append(("dt-" + dt, "dt_over_t0", dt, {"integrator.lub_tol": "1e-2", "integrator.dt_over_t0": dt}))
    return out



def run_one(name, over):
    d = os.path.join(OUT, name)
    if os.path.exists(os.path.join(d, "result.json")):
        return "skip (done): " + name
    if os.path.exists(d):
        shutil.rmtree(d)
    os.makedirs(d)
    s = dict(BASE)
    s.update(over)
    s["output.dir"] = d
    cmd = ["nice", "-n", "10", SIM] + [a for k, v in s.items() for a in ("--set", "%s=%s" % (k, v))]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.time()
    with open(os.path.join(d, "stdout.txt"), "w") as f:
        rc = subprocess.call(cmd, stdout=f, stderr=subprocess.STDOUT)
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    log = open(os.path.join(d, "stdout.txt")).read()
    res = {"name": name, "set": s, "rc": rc, "wall_s": time.time() - t0,
           "cpu_s": (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)}
    m = re.search(r"^particle-steps/s: (\S+)", log, re.M)
    res["particle_steps_per_s"] = float(m.group(1)) if m else None
    m = re.search(r"lubrication solver: (\S+) CG iterations per step \(mean\), (\d+) at most", log)
    res["cg_mean"], res["cg_max"] = (float(m.group(1)), int(m.group(2))) if m else (None, None)
    if rc == 0:
        p = subprocess.run([POST, "summary", "--json", "--block-strain", "0.5", d], capture_output=True, text=True)
        res["summary"] = json.loads(p.stdout) if p.returncode == 0 else None
    else:
        res["log_tail"] = log[-3000:]
    with open(os.path.join(d, "result.json"), "w") as f:
        json.dump(res, f, indent=1)
    return "%s: rc %d, cpu %.0f s, CG %s per step" % (name, rc, res["cpu_s"], res["cg_mean"])


def report(src=None):
    res = {}
    for name, scan, value, _ in runs():
        p = os.path.join(src, name + ".json") if src else os.path.join(OUT, name, "result.json")
        if os.path.exists(p):
            res[name] = json.load(open(p))
    print("| run | setting | CPU s | CG its/step (mean, max) | mu | phi | Z | steady | against |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    rows = [(n, sc, v) for n, sc, v, _ in runs()]
    rows.insert(len(rows) - 2, ("tol-1e-2", "dt_over_t0", "0.1 (tol-1e-2)"))  # the dt scan's base point
    for name, scan, value in rows:
        refname = DT_REFERENCE if scan == "dt_over_t0" else REFERENCE
        ref = res.get(refname, {}).get("summary")
        r = res.get(name)
        if not r or not r.get("summary"):
            print("| %s | %s = %s | not run | | | | | | |" % (name, scan, value))
            continue
        s = r["summary"]
        cells = []
        for k, fmt in (("mu", "%.4f"), ("phi", "%.4f"), ("Z", "%.3f")):
            v, e = s[k], s[k + "_err"]
            c = (fmt + " +- " + fmt) % (v, e)
            if ref and name != refname:
                dev, err = v - ref[k], math.hypot(e, ref[k + "_err"])
                c += " (%+.1f %%, %+.1f err)" % (100 * dev / ref[k], dev / err if err > 0 else float("nan"))
            cells.append(c)
        print("| %s | %s = %s | %.0f | %.2f, %d | %s | %s | %s |" % (
            name, scan, value, r["cpu_s"], r["cg_mean"], r["cg_max"], " | ".join(cells),
            "yes" if s.get("steady_state") else "no", refname if name != refname else "reference"))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=("run", "report"))
    ap.add_argument("--only", default="")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--sim", default=SIM, help="the shearcell binary (default bin/shearcell)")
    ap.add_argument("--from", dest="src", default=None, help="report: a folder of NAME.json results")
    a = ap.parse_args()
    globals()["SIM"] = a.sim
    if a.what == "report":
        return report(a.src)
    only = set(filter(None, a.only.split(",")))
    queue = [(n, o) for n, _, _, o in runs() if not only or n in only]
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as ex:
        for msg in ex.map(lambda t: run_one(*t), queue):
            print(msg, flush=True)


if __name__ == "__main__":
    main()
