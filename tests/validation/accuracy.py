#!/usr/bin/env python3
"""Speed against error (issue 6): vary dt/t_0, k_n/P, N and the Verlet skin
around one steady point (J = 1e-2, mu_p = 0.4) and one oscillatory point
(gamma_0 = 0.1, peak J = 3e-2) and report CPU time against the deviation of
mu (|mu*|, mu'), phi and Z from a converged reference.  docs/accuracy.md
describes the study and its results.

    .venv/bin/python tests/validation/accuracy.py run [--only GROUP,...] [--dry-run]
    .venv/bin/python tests/validation/accuracy.py report   # table + figure

Resumable: a run whose directory holds `result.json` is skipped; a run that
was interrupted is started again from scratch (its directory is replaced).
Every run is single-rank and started under `nice -n 10`, one at a time.
Outputs go to accuracy-runs/ (gitignored) unless --out says otherwise;
`report` writes accuracy-runs/table.md, accuracy-runs/results.json and
docs/figures/accuracy-cost-error.png.

Run lengths were chosen for a CPU budget of about one hour on one shared core
(docs/accuracy.md); they are in RUNS below.
"""
import argparse
import json
import math
import os
import resource
import re
import shutil
import subprocess
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SIM = os.path.join(ROOT, "bin", "shearcell")
POST = os.path.join(ROOT, "bin", "shearcell-post")

# ---------------------------------------------------------------- the study
STEADY = {"shear.mode": "steady", "shear.J": "1e-2", "contact.mu_p": "0.4",
          "run.sample_strain": "0.01"}
# phi_start 0.78: from the automatic start (phi(J) of steady shear, 0.68 here)
# the small-amplitude oscillation compacts by ~0.1 over tens of periods
# (docs/accuracy.md); starting near the dense oscillatory state avoids that.
OSC = {"shear.mode": "oscillatory", "shear.J": "3e-2", "shear.gamma0": "0.1",
       "contact.mu_p": "0.4", "run.samples_per_period": "60", "system.phi_start": "0.78"}
BASE = {"system.n_discs": "250", "system.length_x": "16", "system.seed": "1",
        "integrator.dt_over_t0": "0.1", "contact.kn_over_P": "3e4",
        "integrator.skin": "0.15", "output.snapshot_strain": "0",
        "run.progress_seconds": "0", "output.checkpoint_minutes": "0"}


def lx_for(n):
    """Channel length at the base aspect ratio (N = 1000 <-> L_x = 32)."""
    return "%.4g" % (32.0 * math.sqrt(n / 1000.0))


def make_runs():
    runs = []  # (name, point, scan, value, overrides)

    def add(point, scan, value, pre, strain, **over):
        proto = STEADY if point == "steady" else OSC
        o = dict(BASE)
        o.update(proto)
        o.update({k.replace("__", "."): str(v) for k, v in over.items()})
        o["run.pre_strain"] = str(pre)
        o["run.strain"] = str(strain)
        name = "%s-%s-%s" % (point, scan, value)
        runs.append({"name": name, "point": point, "scan": scan, "value": value, "set": o})

    # steady point: pre-strain 1, measured 3 (absolute strain)
    add("steady", "base", "ref", 1, 3)
    # the two references (most expensive) measure 2 instead of 3
    for dt in ("0.5", "0.4", "0.3", "0.25", "0.05", "0.02"):
        add("steady", "dt", dt, 1, 2 if dt == "0.02" else 3, integrator__dt_over_t0=dt)
    for kn in ("1e3", "3e3", "1e4", "1e5"):
        add("steady", "kn", kn, 1, 2 if kn == "1e5" else 3, contact__kn_over_P=kn)
    # skin: speed only (physics bitwise identical, checked on these runs)
    for sk in ("0.05", "0.1", "0.15", "0.3", "0.6"):
        add("steady", "skin", sk, 0, 0.5, integrator__skin=sk)
    # oscillatory point: pre-strain 2 (5 periods), 8 measured periods; the
    # references measure 6
    add("osc", "base", "ref", 2, 3.2)
    for dt in ("0.5", "0.4", "0.3", "0.25", "0.05", "0.02"):
        add("osc", "dt", dt, 2, 2.4 if dt == "0.02" else 3.2, integrator__dt_over_t0=dt)
    for kn in ("1e3", "3e3", "1e4", "1e5"):
        add("osc", "kn", kn, 2, 1.6 if kn == "1e5" else 3.2, contact__kn_over_P=kn)
    # system size at the base aspect ratio (L_x = 32 sqrt(N/1000)); the large
    # ones are short (CPU budget) and their error bars large
    for n, pre, strain in ((1000, 1, 1), (4000, 0.3, 0.3)):
        add("steady", "N", str(n), pre, strain, system__n_discs=n, system__length_x=lx_for(n))
    for n, pre, strain in ((1000, 1.2, 1.2), (4000, 0.4, 0.8)):
        add("osc", "N", str(n), pre, strain, system__n_discs=n, system__length_x=lx_for(n))
    return runs


def stability_runs():
    """dt/t_0 above the config cap needs a build with a larger DT_OVER_T0_MAX
    (include/config.h); --sim points at it.  Short steady runs from the same
    packing; 'eig' writes contact snapshots for the lambda_max estimate."""
    runs = []
    for dt in ("0.3", "0.35", "0.4", "0.45", "0.5", "0.6", "0.7", "0.8", "0.9", "1.0", "1.5"):
        o = dict(BASE)
        o.update(STEADY)
        o.update({"integrator.dt_over_t0": dt, "run.pre_strain": "0.5", "run.strain": "0.5"})
        runs.append({"name": "stab-dt-%s" % dt, "point": "steady", "scan": "stab", "value": dt, "set": o})
    o = dict(BASE)
    o.update(STEADY)
    o.update({"integrator.dt_over_t0": "0.4", "run.pre_strain": "1", "run.strain": "0.4",
              "output.snapshot_strain": "0.1", "output.contacts": "true"})
    runs.append({"name": "stab-eig", "point": "steady", "scan": "eig", "value": "0.4", "set": o})
    return runs


# ---------------------------------------------------------------- running
def run_one(r, out, dry, sim=SIM):
    d = os.path.join(out, r["name"])
    res_path = os.path.join(d, "result.json")
    if os.path.exists(res_path):
        print("skip (done): %s" % r["name"])
        return
    s = dict(r["set"])
    s["output.dir"] = d
    cmd = ["nice", "-n", "10", sim, "--force"] + [a for k, v in s.items() for a in ("--set", "%s=%s" % (k, v))]
    print("run: %s" % r["name"], flush=True)
    if dry:
        print("  " + " ".join(cmd))
        return
    if os.path.exists(d):
        shutil.rmtree(d)
    os.makedirs(d)
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.time()
    with open(os.path.join(d, "stdout.txt"), "w") as f:
        rc = subprocess.call(cmd, stdout=f, stderr=subprocess.STDOUT)
    wall = time.time() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    log = open(os.path.join(d, "stdout.txt")).read()
    pss = None
    nl_time = None
    for line in log.splitlines():
        w = line.split()
        try:
            if line.startswith("particle-steps/s:"):
                pss = float(w[1])
            if "time neighbour lists" in line:
                nl_time = float(w[w.index("avg") + 1])
        except (ValueError, IndexError):
            pass
    result = {"name": r["name"], "point": r["point"], "scan": r["scan"], "value": r["value"],
              "set": r["set"], "rc": rc, "cpu_s": cpu, "wall_s": wall,
              "particle_steps_per_s": pss, "neighbour_time_s": nl_time}
    if rc == 0:
        strain = float(r["set"]["run.strain"])
        bs = min(0.5, strain / 4.0) if r["point"] == "steady" else 0.5
        p = subprocess.run([POST, "summary", "--json", "--block-strain", str(bs), d],
                           capture_output=True, text=True)
        if p.returncode == 0:
            result["summary"] = json.loads(p.stdout)
        else:
            result["summary_error"] = p.stderr[-2000:]
    else:
        result["log_tail"] = log[-3000:]
    print("  rc %d, cpu %.1f s, wall %.1f s" % (rc, cpu, wall), flush=True)
    with open(res_path + ".tmp", "w") as f:
        json.dump(result, f, indent=1)
    os.replace(res_path + ".tmp", res_path)


# ---------------------------------------------------------------- report
OBS = {"steady": [("mu", "mu"), ("phi", "phi"), ("Z", "Z")],
       "osc": [("mu_abs", "abs(mu*)"), ("mu_prime", "mu'"), ("phi", "phi"), ("Z", "Z")]}


def load(out):
    res = {}
    for name in sorted(os.listdir(out)):
        p = os.path.join(out, name, "result.json")
        if os.path.exists(p):
            res[name] = json.load(open(p))
            res[name]["_dir"] = os.path.join(out, name)
    return res


def particle_steps(r):
    """Flowing discs x steps of the shear loop (from the log): the cost
    measure that does not depend on the machine's load or the build."""
    steps = None
    for line in open(os.path.join(r["_dir"], "stdout.txt")).read().splitlines():
        w = line.split()
        if len(w) > 3 and w[0] == "shearcell:" and w[2] == "steps" and w[3] == "in":
            steps = int(w[1])
    return None if steps is None else steps * int(r["set"]["system.n_discs"])


def strain_total(r):
    return float(r["set"]["run.pre_strain"]) + float(r["set"]["run.strain"])


def start_of(r):
    """(H, phi) of the prepared packing, from the run's log ("packing ready ... (H x, phi y")."""
    m = re.search(r"packing ready .*\(H ([0-9.]+), phi ([0-9.]+)",
                  open(os.path.join(r["_dir"], "stdout.txt")).read())
    return None if m is None else (float(m.group(1)), float(m.group(2)))


def other_start(res, r):
    """True when r's prepared packing differs from its point's base run (same N only): the
    packing preparation stops early at small dt/t_0 (phi_start 0.78 gives phi 0.755 at
    dt/t_0 = 0.02), and such a run is not compared (docs/accuracy.md)."""
    base = res.get("%s-base-ref" % r["point"])
    if base is None or r["set"]["system.n_discs"] != base["set"]["system.n_discs"]:
        return False
    a, b = start_of(r), start_of(base)
    return a is not None and b is not None and (abs(a[0] - b[0]) > 1e-3 or abs(a[1] - b[1]) > 1e-4)


def reference_for(res, point, scan):
    """The converged reference of a scan: the finished run with the smallest
    dt, the largest k_n, the largest N, among those from the base run's start;
    the base run for the skin scan (speed only)."""
    members = [r for r in scan_members(res, point, scan) if r["rc"] == 0 and r.get("summary")
               and not other_start(res, r)]
    if scan == "skin" or not members:
        return res.get("%s-base-ref" % point)
    return members[0] if scan == "dt" else members[-1]


def scan_members(res, point, scan):
    base = res.get("%s-base-ref" % point)
    members = [r for r in res.values() if r["point"] == point and r["scan"] == scan]
    if scan != "skin" and base is not None:
        b = dict(base)
        b["value"] = {"dt": "0.1", "kn": "3e4", "N": "250"}[scan]
        members.append(b)
    return sorted(members, key=lambda r: float(r["value"]))


def bitwise_skin(out):
    """Compare every sampled dataset of the skin runs with the base skin 0.15."""
    import h5py
    import numpy as np

    def datasets(path):
        out_ = {}
        with h5py.File(path, "r") as f:
            def visit(name, obj):
                if isinstance(obj, h5py.Dataset) and obj.dtype.kind in "fiu":
                    out_[name] = obj[()]
            f.visititems(visit)
        return out_

    ref_path = os.path.join(out, "steady-skin-0.15", "timeseries.h5")
    if not os.path.exists(ref_path):
        return None
    ref = datasets(ref_path)
    verdict = {}
    for sk in ("0.05", "0.1", "0.3", "0.6"):
        p = os.path.join(out, "steady-skin-%s" % sk, "timeseries.h5")
        if not os.path.exists(p):
            continue
        other = datasets(p)
        diff = [k for k in ref if k not in other or ref[k].shape != other[k].shape
                or not np.array_equal(ref[k].view(np.uint8) if ref[k].size else ref[k],
                                      other[k].view(np.uint8) if other[k].size else other[k])]
        verdict[sk] = {"n_datasets": len(ref), "differing": diff}
    return verdict


def size_table(res):
    """N = 1000 and 4000 against the mean of the equivalent N = 250 runs
    (error: their scatter / sqrt(n), combined with the run's block error)."""
    lines = ["| point | N | L_x | measured strain | " + " | ".join(
        "%s - mean(N=250)" % lab for _, lab in OBS["osc"]) + " |", "|" + " --- |" * (4 + len(OBS["osc"]))]
    for point in ("steady", "osc"):
        for n in ("1000", "4000"):
            r = res.get("%s-N-%s" % (point, n))
            if r is None or not r.get("summary"):
                continue
            cells = []
            for key, lab in OBS["osc"]:
                if key not in r["summary"]:
                    key = "mu" if key in ("mu_abs", "mu_prime") else key
                if lab == "mu'" and point == "steady":
                    cells.append("-")
                    continue
                v = [q["summary"][key] for nm, q in res.items() if q.get("summary")
                     and nm.startswith(point + "-") and nm[len(point) + 1:] in EQUIVALENT]
                m = sum(v) / len(v)
                sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1))
                d = r["summary"][key] - m
                e = math.sqrt(r["summary"][key + "_err"] ** 2 + sd * sd / len(v))
                cells.append("%+.4f +- %.4f%s (%s)" % (d, e, " *" if abs(d) > 2 * e else "", key))
            lines.append("| %s | %s | %s | %s | %s |" % (point, n, r["set"]["system.length_x"],
                                                         r["set"]["run.strain"], " | ".join(cells)))
    lines.append("")
    return lines if len(lines) > 3 else []


def stability_table(res):
    """Short runs across the stability limit (a build with a larger cap)."""
    stab = sorted((r for r in res.values() if r["scan"] == "stab"), key=lambda r: float(r["value"]))
    if not stab:
        return []
    lines = ["| dt/t_0 | rc | neighbour-list builds | mu | phi | Z | what happened |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in stab:
        log = open(os.path.join(r["_dir"], "stdout.txt")).read()
        builds = "-"
        what = "ran to the end"
        for line in log.splitlines():
            if "neighbour-list builds" in line and " steps in " in line:
                builds = line.split(",")[-1].split()[0]
            if "numerical trouble" in line:
                what = line.split(":", 2)[-1].strip()[:90]
        s = r.get("summary")
        cells = ["-", "-", "-"] if s is None else [
            "%.3f +- %.3f" % (s[k], s[k + "_err"]) for k in ("mu", "phi", "Z")]
        lines.append("| %s | %d | %s | %s | %s |" % (r["value"], r["rc"], builds, " | ".join(cells), what))
    lines.append("")
    return lines


# runs that should agree (below the dt stability limit, k_n/P >= 1e4, N = 250):
# their scatter is an empirical noise level, a check on the block errors
EQUIVALENT = ("dt-0.05", "dt-0.1", "dt-0.25", "dt-0.3", "base-ref", "kn-1e4", "kn-1e5")


def empirical_sigma(res, point, key):
    v = [r["summary"][key] for n, r in res.items() if r.get("summary")
         and n.startswith(point + "-") and n[len(point) + 1:] in EQUIVALENT]
    if len(v) < 3:
        return None, len(v)
    m = sum(v) / len(v)
    return math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)), len(v)


def report(out, fig_path):
    res = load(out)
    lines = []
    rows_json = []
    for point in ("steady", "osc"):
        obs = OBS[point]
        semp = {key: empirical_sigma(res, point, key) for key, _ in obs}
        hdr = "| point | scan | value | rc | steady | CPU s | particle-steps / strain | build | " + \
              " | ".join("%s (dev +- err)" % lab for _, lab in obs) + " |"
        lines.append(hdr)
        lines.append("|" + " --- |" * (8 + len(obs)))
        for scan in ("dt", "kn", "N", "skin"):
            ref = reference_for(res, point, scan)
            for r in scan_members(res, point, scan):
                cps = r["cpu_s"] / strain_total(r)
                ps = particle_steps(r)
                pss = None if ps is None else ps / strain_total(r)
                rev = (r.get("summary") or {}).get("code_revision", "-")
                cells = []
                row = {"point": point, "scan": scan, "value": r["value"], "rc": r["rc"],
                       "cpu_s": r["cpu_s"], "cpu_per_strain": cps, "psteps_per_strain": pss,
                       "code_revision": rev,
                       "particle_steps_per_s": r.get("particle_steps_per_s"),
                       "neighbour_time_s": r.get("neighbour_time_s")}
                s = r.get("summary")
                st = "-" if s is None else ("yes" if s.get("steady_state") else "no")
                for key, lab in obs:
                    if s is None or scan == "skin":
                        cells.append("-")
                        continue
                    v, e = s[key], s[key + "_err"]
                    row[key] = v
                    row[key + "_err"] = e
                    if ref is None or ref.get("summary") is None:
                        cells.append("%.4g +- %.2g" % (v, e))
                        continue
                    if other_start(res, r):
                        h0, p0 = start_of(r)
                        cells.append("%.4g +- %.2g" % (v, e) + (
                            " (other start: H %.5g, phi %.4g)" % (h0, p0) if key == obs[0][0] else ""))
                        continue
                    if ref is r or ref["name"] == r["name"]:
                        cells.append("(ref) %.4g +- %.2g" % (v, e))
                        row[key + "_dev"] = 0.0
                        row[key + "_dev_err"] = e
                        continue
                    rv, re_ = ref["summary"][key], ref["summary"][key + "_err"]
                    dv = v - rv
                    de = math.sqrt(e * e + re_ * re_)
                    row[key + "_dev"] = dv
                    row[key + "_dev_err"] = de
                    se = semp[key][0]
                    sig = " *" if abs(dv) > 2 * de else ""
                    if sig and se is not None and abs(dv) > 2 * math.sqrt(2) * se:
                        sig = " **"
                    cells.append("%+.4f +- %.4f%s" % (dv, de, sig))
                if scan == "skin":
                    extra = "%.3g Mps/s, nl %.2f s" % (
                        (r.get("particle_steps_per_s") or 0) / 1e6, r.get("neighbour_time_s") or 0)
                    cells[0] = extra
                rows_json.append(row)
                lines.append("| %s | %s | %s | %d | %s | %.1f | %s | %s | %s |" % (
                    point, scan, r["value"], r["rc"], st, r["cpu_s"],
                    "-" if pss is None else "%.3g" % pss, rev.replace("-dirty", "+"), " | ".join(cells)))
        lines.append("")
        lines.append("%s: scatter (standard deviation) of the runs that should agree (%s): %s. "
                     "`*`: |dev| > 2 sigma of the block errors; `**`: also > 2 sqrt(2) x that scatter."
                     % (point, ", ".join(EQUIVALENT), "; ".join(
                         "%s %s (%d runs)" % (lab, "-" if semp[k][0] is None else "%.3g" % semp[k][0], semp[k][1])
                         for k, lab in obs)))
        lines.append("")
    lines += size_table(res)
    lines += stability_table(res)
    bw = bitwise_skin(out)
    lines.append("skin bitwise check (vs skin 0.15): %s" % json.dumps(bw))
    text = "\n".join(lines)
    print(text)
    open(os.path.join(out, "table.md"), "w").write(text + "\n")
    json.dump({"rows": rows_json, "skin_bitwise": bw}, open(os.path.join(out, "results.json"), "w"), indent=1)
    bands = {(pt, k): empirical_sigma(res, pt, k)[0] for pt in OBS for k, _ in OBS[pt]}
    plot(rows_json, fig_path, bands)


def plot(rows, fig_path, bands=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
    marks = {"dt": ("o", "C0", "dt/t0"), "kn": ("s", "C1", "k_n/P"), "N": ("^", "C2", "N")}
    for i, point in enumerate(("steady", "osc")):
        keys = [("mu", "mu"), ("phi", "phi"), ("Z", "Z")] if point == "steady" else \
               [("mu_abs", "|mu*|"), ("phi", "phi"), ("Z", "Z")]
        for j, (key, lab) in enumerate(keys):
            ax = axes[i][j]
            for k, (scan, (m, c, sl)) in enumerate(marks.items()):
                pts = [r for r in rows if r["point"] == point and r["scan"] == scan
                       and key + "_dev" in r and r[key + "_dev"] != 0.0]
                if not pts:
                    continue
                # small multiplicative offsets so that points of equal cost stay apart
                x = [r["psteps_per_strain"] * (1 + 0.04 * k) for r in pts]
                y = [r[key + "_dev"] for r in pts]
                e = [r[key + "_dev_err"] for r in pts]
                ax.errorbar(x, y, yerr=e, fmt=m, color=c, label=sl, capsize=2)
                for xx, yy, r in zip(x, y, pts):
                    ax.annotate(r["value"], (xx, yy), textcoords="offset points", xytext=(4, 3), fontsize=7, color=c)
            ax.axhline(0, color="k", lw=0.8)
            se = (bands or {}).get((point, key))
            if se:
                # the strict resolution: 2 sqrt(2) x the scatter of equivalent runs
                ax.axhspan(-2 * math.sqrt(2) * se, 2 * math.sqrt(2) * se, color="0.85", zorder=0)
            ax.set_xscale("log")
            ax.set_xlabel("particle-steps per unit strain (/1.7e7: CPU s, quiet core)", fontsize=8)
            ax.set_ylabel("%s - %s_ref" % (lab, lab))
            ax.set_title("%s: %s" % ("steady J=1e-2" if point == "steady" else "osc gamma0=0.1, J=3e-2", lab))
            ax.grid(alpha=0.3)
            if i == 0 and j == 0:
                ax.legend(fontsize=8)
    fig.suptitle("shearcell: cost against deviation from the converged reference "
                 "(signed; bars: 1 sigma of the difference; grey: 2 sqrt(2) x scatter of equivalent runs; N=250 unless N varies)", fontsize=10)
    fig.tight_layout()
    os.makedirs(os.path.dirname(fig_path), exist_ok=True)
    fig.savefig(fig_path, dpi=110)
    print("wrote %s" % fig_path)


def lambda_max(snap, with_sliding_kt):
    """Largest eigenvalue of M^-1 K in units of k_n/zeta for one snapshot:
    K the linear stiffness of the contact network (normal k_n n n^T on the
    relative translation; tangential k_t on s = (x_i - x_j).t + a_i th_i +
    a_j th_j for sticking contacts, also for sliding ones if with_sliding_kt),
    the geometric (force/length) term neglected (delta/d ~ 1e-4); wall discs
    fixed; M = diag(zeta, zeta, zeta_r,i) with zeta_r,i = zeta d_i^2/3.
    Explicit Euler x += -dt M^-1 K x is stable iff dt lambda_max < 2."""
    import h5py
    import numpy as np
    import scipy.sparse as sp
    import scipy.sparse.linalg as sla

    with h5py.File(snap, "r") as f:
        pos = f["discs/position"][()]
        dia = f["discs/diameter"][()]
        wall = f["discs/wall"][()]
        pairs = f["contacts/pairs"][()]
        sliding = f["contacts/sliding"][()]
        lx = float(f.attrs["length_x"])
        cfg = f.attrs["config"]
    cfg = cfg.decode() if isinstance(cfg, bytes) else str(cfg)
    ktkn = 0.5
    for line in cfg.splitlines():
        if line.strip().startswith("kt_over_kn"):
            ktkn = float(line.split("=")[1])
    nf = int(np.sum(wall == 0))
    rows, cols, vals = [], [], []

    def add_form(idx, vec, k):
        # k * (vec . q)(vec . q) over the free coordinates idx
        for a_, va in zip(idx, vec):
            if a_ < 0:
                continue
            for b_, vb in zip(idx, vec):
                if b_ < 0:
                    continue
                rows.append(a_)
                cols.append(b_)
                vals.append(k * va * vb)

    for (i, j), sl in zip(pairs, sliding):
        d = pos[j] - pos[i]
        d[0] -= lx * round(d[0] / lx)
        n = d / np.linalg.norm(d)
        t = np.array([-n[1], n[0]])
        ai, aj = dia[i] / 2, dia[j] / 2
        fi = wall[i] == 0
        fj = wall[j] == 0
        ix = [3 * i, 3 * i + 1, 3 * i + 2] if fi else [-1, -1, -1]
        jx = [3 * j, 3 * j + 1, 3 * j + 2] if fj else [-1, -1, -1]
        add_form(ix[:2] + jx[:2], [n[0], n[1], -n[0], -n[1]], 1.0)
        if with_sliding_kt or not sl:
            add_form(ix + jx, [t[0], t[1], ai, -t[0], -t[1], aj], ktkn)
    K = sp.coo_matrix((vals, (rows, cols)), shape=(3 * nf, 3 * nf)).tocsr()
    minv = np.ones(3 * nf)
    minv[2::3] = 3.0 / dia[:nf] ** 2
    s = np.sqrt(minv)
    A = sp.diags(s) @ K @ sp.diags(s)
    lam = sla.eigsh(A, k=1, which="LA", return_eigenvectors=False)[0]
    zc = 2.0 * len(pairs) / nf
    return float(lam), zc


def lambda_report(out):
    import glob
    d = os.path.join(out, "stab-eig")
    snaps = sorted(glob.glob(os.path.join(d, "snapshot_*.h5")))
    res = []
    for sn in snaps:
        l1, zc = lambda_max(sn, False)
        l2, _ = lambda_max(sn, True)
        res.append({"snapshot": os.path.basename(sn), "contacts_per_disc_all": zc,
                    "lambda_max_sticking": l1, "lambda_max_all_kt": l2,
                    "dt_crit_over_t0_sticking": 2 / l1, "dt_crit_over_t0_all_kt": 2 / l2})
        print(json.dumps(res[-1]))
    json.dump(res, open(os.path.join(out, "lambda.json"), "w"), indent=1)
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", choices=("run", "report", "list", "stability", "lambda"))
    ap.add_argument("--sim", default=SIM, help="a shearcell built with a larger DT_OVER_T0_MAX (the dt 0.4 and 0.5 runs and the stability scan: the release cap is 0.3)")
    ap.add_argument("--out", default=os.path.join(ROOT, "accuracy-runs"))
    ap.add_argument("--only", default="", help="comma list of point-scan prefixes, e.g. steady-dt,osc-base")
    ap.add_argument("--dry-run", action="store_true")
    ap.add_argument("--figure", default=os.path.join(ROOT, "docs", "figures", "accuracy-cost-error.png"))
    a = ap.parse_args()
    runs = stability_runs() if a.command == "stability" else make_runs()
    if a.command == "lambda":
        return lambda_report(a.out)
    if a.only:
        pre = tuple(a.only.split(","))
        runs = [r for r in runs if r["name"].startswith(pre)]
    if a.command == "list":
        for r in runs:
            print(r["name"], r["set"]["run.pre_strain"], r["set"]["run.strain"])
        return 0
    if a.command == "stability":
        os.makedirs(a.out, exist_ok=True)
        for r in runs:
            run_one(r, a.out, a.dry_run, a.sim)
        return 0
    if a.command == "run":
        os.makedirs(a.out, exist_ok=True)
        for r in runs:
            run_one(r, a.out, a.dry_run, a.sim)
        return 0
    report(a.out, a.figure)
    return 0


if __name__ == "__main__":
    sys.exit(main())
