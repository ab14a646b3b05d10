#!/usr/bin/env python3
"""Validation driver: steady-shear sweep against MODEL.md's reference laws,
Cox-Merz check of large-amplitude oscillation, quick tier with pass/fail
tolerances (docs/validation.md).

    .venv/bin/python tests/validation/validate.py quick [--out DIR]
    .venv/bin/python tests/validation/validate.py full  [--out DIR] [--deadline HH:MM]

Runs one simulation at a time (1 MPI rank: bin/shearcell directly), points
one after another in the order of the tier's list (the most expensive first),
and is resumable: a point with `point.json` state "done" is skipped, a point
whose run was interrupted continues from its checkpoint.

Equilibration method (per steady point): start at MODEL.md's phi(J)
(system.phi_start = 0), pre-shear `pre` strain with run.pre_shear_compaction
= true, measure `strain`. If shearcell_post's steady-state check (drift of H,
phi, P and bulk P = P_ext) fails, continue the same run with `--restart` by
`extend` more strain and measure only on the continuation (summarize(...,
from_strain=<strain measured before>)); at most `max_ext` times and only if
the deadline allows. The equilibration cost of a point is the strain (and the
wall time) sheared before its measured window.

All averages, errors, steady-state checks and fits come from shearcell_post.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import math
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(REPO, "post"))
os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402

from shearcell_post import fits  # noqa: E402
from shearcell_post.averages import select_window  # noqa: E402
from shearcell_post.io import read_run  # noqa: E402
from shearcell_post.plots import Z_ref, mu_ref, phi_ref  # noqa: E402
from shearcell_post.summary import summarize  # noqa: E402

# ------------------------------------------------------------------ tiers
# Steady points: (J, pre-shear strain, measured strain, extension, max extensions).
# Oscillatory points: (gamma0, peak J, pre-shear strain, measured periods[, extension
# periods, max extensions]); bin/shearcell pre-shears the fewest samples that reach the
# pre-shear strain (docs/model.md).
# Cost: one strain unit at J is N/(J dt S) s, S the speed in particle-steps/s and
# dt = (dt/t_0) 3 pi/((1 - phi_0) k_n) (dt_of below), x pi/2 in oscillation (J the peak value).
TIERS = {
    "quick": {
        "base": {"system.n_discs": 250, "system.length_x": 16, "contact.mu_p": 0.4,
                 "system.seed": 1},
        # cheapest first, so that --fail-fast (make validate-mutants) stops early
        # >= 10 measured strain at every point (MODEL.md); a point whose drift test fails is
        # continued once and measured on the continuation; every point must end steady
        # (quick_checks). No J = 0.1: at N = 250 it still dilated after 72 strain (H +8 %,
        # drift 8 err), the relaxation of hundreds of strain MODEL.md describes there
        "steady": [(3e-2, 2.0, 10.0, 10.0, 1), (1e-2, 2.0, 10.0, 5.0, 1)],
        # gamma_0 = 3 at peak J = 3e-2 (J' ~ 0.02): one period of pre-shear, four measured
        # (48 absolute strain: the drift test needs >= 4 blocks of one period); at peak
        # J = 0.1 the packing cannot follow the rate (the full tier's counter-example)
        "osc": [(3.0, 3e-2, 12.0, 4, 0, 0)],
    },
    "full": {
        # k_n/P = 1e4, dt/t_0 = 0.25: docs/accuracy.md ("Recommendations"; steady J = 1e-2:
        # mu, phi, Z as the k_n/P = 1e5 and dt/t_0 = 0.05 references within their errors),
        # 1/7.5 of the cost of the defaults. docs/validation.md "Numerical settings".
        "base": {"system.n_discs": 500, "system.length_x": 20, "contact.mu_p": 0.4,
                 "system.seed": 1, "contact.kn_over_P": 1e4, "integrator.dt_over_t0": 0.25},
        # Lowest J first. One strain unit costs about 0.05/J s at 1e7 particle-steps/s.
        # >= 10 measured strain everywhere (MODEL.md); more where the previous run's error
        # (2.1-2.3 % after 2.25-5 strain at 8e-3, 3e-2) needs it for ~1 %. Long pre-shear
        # at J >= 3e-2, where the relaxation grows to hundreds of strain units at 0.1
        # (MODEL.md) and a strain unit is cheap. J = 2e-3 and 4e-3 measure 30 and 20:
        # with 15 and 10 their errors were 1.5 and 1.4 % (mu wanders over several strain).
        "steady": [(1e-3, 1.0, 10.0, 4.0, 1), (2e-3, 1.0, 30.0, 5.0, 1), (4e-3, 1.5, 20.0, 5.0, 1),
                   (8e-3, 2.0, 15.0, 8.0, 1), (2e-2, 5.0, 20.0, 10.0, 2), (3e-2, 20.0, 25.0, 15.0, 2),
                   (5e-2, 50.0, 25.0, 25.0, 2), (1e-1, 300.0, 25.0, 100.0, 3)],
        # peak J = 1e-2 (J' ~ 7e-3): relaxation short against a period; peak J = 0.1
        # (J' ~ 0.08): where the packing cannot follow the rate (kept as the counter-example).
        # One pre-shear period (4 gamma0), 2-3 measured (error bars, drift test). gamma0 = 3
        # at peak J = 3e-3 (~1e3 s at 1e7 particle-steps/s) did not fit the CPU budget.
        "osc": [(3.0, 1e-2, 12.0, 3, 1, 1), (10.0, 1e-2, 40.0, 2, 1, 1), (3.0, 1e-1, 12.0, 3, 1, 1),
                (10.0, 1e-1, 40.0, 3, 1, 1)],
    },
    # the full tier's J = 8e-3 point at the default k_n/P = 3e4, dt/t_0 = 0.1 (7.5x the cost):
    # checks the full tier's cheaper settings at N = 500 below J = 1e-2 (docs/validation.md)
    "defaults-check": {
        "base": {"system.n_discs": 500, "system.length_x": 20, "contact.mu_p": 0.4,
                 "system.seed": 1},
        "steady": [(8e-3, 2.0, 10.0, 0.0, 0)],
        "osc": [],
    },
}
# Quick-tier tolerances (justified in docs/validation.md "Quick tier").  A law check at
# J = 1e-2 passes when |value - law| <= N_SIGMA err + SYS: err the value's block error over
# its window, SYS the offset of the small systems from the laws (fitted at N ~ 1000)
# measured at N = 250 and 500 (mu +5 %, +6 %; phi +0.0003, -0.005; Z +0.17, +0.12).
N_SIGMA = 3.0
SYS = {"mu_rel": 0.06, "phi_abs": 0.005, "Z_abs": 0.17, "P_abs": 0.0}
TOL = {"cm_rel": 0.10, "inst_rel": 0.20, "visc": 0.10}
# ((observable, J), low, high): regression bands at J = 0.03, above the laws' range (quick
# tier, N = 250, seed 1), centred on this code's values at commit faf20f6 after 2 + 10 strain
# (mu 0.670 +- 0.011, phi 0.6580 +- 0.0018, Z 2.007 +- 0.022, chi_s 0.395 +- 0.006), half-widths
# max(4 err, 0.05 mu / 0.012 phi / 0.08 Z / 0.06 chi_s): docs/validation.md "Quick tier".
HIGHJ_BANDS = ((("mu", 3e-2), 0.620, 0.720), (("phi", 3e-2), 0.646, 0.670), (("Z", 3e-2), 1.92, 2.09),
               (("chi_s", 3e-2), 0.335, 0.455))
SPEED_GUESS = 6.0e6  # particle-steps/s, replaced by the measured speed after the first point


def dt_of(conf):
    """Time step of a configuration: (dt/t_0) 3 pi eta_f/((1 - phi_0) k_n), phi_0 = 0.76
    (1.309e-4 at the defaults dt/t_0 = 0.1, k_n/P = 3e4)."""
    return (float(conf.get("integrator.dt_over_t0", 0.1)) * 3 * math.pi
            / ((1 - 0.76) * float(conf.get("contact.kn_over_P", 3e4))))


def steady_name(J):
    return f"steady_J{J:g}"


def osc_name(g0, J):
    return f"osc_g{g0:g}_J{J:g}"


def est_seconds(conf, J, strain, osc=False):
    steps = strain / (J * dt_of(conf)) * (math.pi / 2 if osc else 1.0)
    return conf["system.n_discs"] * steps / SPEED_GUESS



# ------------------------------------------------------------------ running

def log(msg):
    print(f"[{dt.datetime.utcnow():%H:%M:%S}] {msg}", flush=True)


def run_sim(args, pdir, logname="shearcell.log"):
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    t0 = time.time()
    with open(os.path.join(pdir, logname), "a") as fh:
        fh.write("=== " + " ".join(args) + "\n")
        fh.flush()
        rc = subprocess.call(args, stdout=fh, stderr=subprocess.STDOUT, env=env, cwd=REPO)
    wall = time.time() - t0
    speed = None
    try:
        with open(os.path.join(pdir, logname)) as fh:
            for line in fh:
                if line.startswith("particle-steps/s:"):
                    speed = float(line.split(":")[1])
    except (OSError, ValueError):
        pass
    return rc, wall, speed


def record_wall(pdir):
    """Sum of the simulator's own wall seconds over its runs (run-record.txt 'end' lines)."""
    tot = 0.0
    try:
        with open(os.path.join(pdir, "run-record.txt")) as fh:
            for line in fh:
                if line.startswith("end ") and "wall_s=" in line:
                    tot += float(line.split("wall_s=")[1].split()[0])
    except (OSError, ValueError):
        return None
    return tot


def load_state(pdir):
    try:
        with open(os.path.join(pdir, "point.json")) as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return None


def save_state(pdir, st):
    tmp = os.path.join(pdir, "point.json.tmp")
    with open(tmp, "w") as fh:
        json.dump(st, fh, indent=1)
    os.replace(tmp, os.path.join(pdir, "point.json"))


def sets(d):
    out = []
    for k, v in d.items():
        out += ["--set", f"{k}={v}"]
    return out


class Driver:
    def __init__(self, tier, out, binary, deadline, block_strain_max=1.0):
        self.tier, self.out, self.bin, self.deadline = tier, out, binary, deadline
        self.cfg = TIERS[tier]
        self.block_strain_max = block_strain_max
        self.reserve = 0.0  # estimated seconds of the points after the current one
        self.analyse_only = False
        os.makedirs(out, exist_ok=True)

    def time_left(self):
        return math.inf if self.deadline is None else self.deadline - time.time()

    def measure(self, pdir, st):
        """Window rule: the measured stretch from its start if it passes the steady-state
        test, else (a continued run) from the start of the last continuation. Blocks:
        min(1, window/8) strain, so at least 8 blocks. Sets st's summary, from_strain,
        block_strain, equilibration figures; -> summary. An oscillation (st["window"], its
        measured strain as planned) that was continued is measured, if its whole stretch
        fails, over its last `window` strain (as many whole periods as first planned)."""
        cont = st.get("cont_from") or (st["from_strain"] if st.get("extensions") else None)
        if cont and st.get("window"):
            cont = st["strain"] - st["window"]
        starts = [0.0] + ([cont] if cont else [])
        for fs in starts:
            bs = min(self.block_strain_max, (st["strain"] - fs) / 8.0)
            s = summarize(pdir, block_strain=bs, from_strain=fs)
            if s["steady_state"]:
                break
        st.update(summary=s, from_strain=fs, block_strain=bs, cont_from=cont)
        st["wall_s"] = round(record_wall(pdir) or sum(a["wall_s"] for a in st["attempts"]), 1)
        total = st["pre_strain"] + st["strain"]
        st["equilibration_strain"] = st["pre_strain"] + fs
        st["equilibration_wall_s"] = round(st["wall_s"] * st["equilibration_strain"] / total, 1)
        return s

    def point(self, name, conf, pre, strain, ext, max_ext, osc=False, J=None, period_strain=None):
        """Run (or resume) one point; -> state dict (with 'summary' when measured)."""
        global SPEED_GUESS
        pdir = os.path.join(self.out, name)
        os.makedirs(pdir, exist_ok=True)
        st = load_state(pdir) or {"name": name, "state": "pending", "attempts": [], "conf": conf,
                                  "pre_strain": pre, "strain": strain, "from_strain": 0.0,
                                  "extensions": 0, **({"window": strain} if osc else {})}
        if st["state"] in ("done", "not_steady", "failed"):
            log(f"{name}: {st['state']} (skipped)")
            if self.analyse_only and st["state"] != "failed" and not osc:
                self.measure(pdir, st)  # the current window rule on the stored run
                st["state"] = "done" if st["summary"]["steady_state"] else "not_steady"
            return st
        if self.analyse_only:
            if not st.get("summary"):
                st["state"] = "not_run"
                st.setdefault("reason", "not run")
            return st
        total_strain = pre + st["strain"]
        need = est_seconds(conf, J, total_strain, osc)
        if st["state"] in ("pending", "not_run") and need > self.time_left():
            log(f"{name}: not run (estimated {need:.0f} s > {self.time_left():.0f} s left)")
            st["state"] = "not_run"
            st["reason"] = f"estimated {need:.0f} s, {max(0, self.time_left()):.0f} s left before the deadline"
            save_state(pdir, st)
            return st
        ck = os.path.join(pdir, "checkpoint.h5")
        ts = os.path.join(pdir, "timeseries.h5")
        while True:
            if st["state"] in ("pending", "not_run"):
                args = [self.bin] + sets(conf) + sets({
                    "run.pre_strain": pre, "run.strain": st["strain"], "system.phi_start": 0,
                    "run.pre_shear_compaction": "true", "output.dir": pdir,
                    "output.snapshot_strain": 0, "output.checkpoint_minutes": 3,
                    "run.progress_seconds": 60})
                if os.path.exists(ts):
                    args.append("--force")
                st["state"] = "running"
            elif st["state"] in ("running", "extending"):
                if not os.path.exists(ck):  # killed before any checkpoint: start again
                    st["state"] = "pending"
                    st["extensions"], st["from_strain"], st["strain"] = 0, 0.0, strain
                    continue
                args = [self.bin, "--restart", ck] + sets({"run.strain": st["strain"], "output.dir": pdir})
            else:
                break
            log(f"{name}: {' '.join(args[1:])}  (estimate {need:.0f} s)")
            save_state(pdir, st)
            rc, wall, speed = run_sim(args, pdir)
            st["attempts"].append({"args": args, "rc": rc, "wall_s": round(wall, 1),
                                   "particle_steps_per_s": speed,
                                   "end": dt.datetime.utcnow().isoformat(timespec="seconds")})
            if speed:
                SPEED_GUESS = speed
            if rc != 0:
                st["state"] = "failed" if rc != 75 else "running"
                st["reason"] = f"bin/shearcell exit {rc}"
                save_state(pdir, st)
                log(f"{name}: exit {rc} after {wall:.0f} s")
                if rc == 75:
                    sys.exit(75)
                return st
            s = self.measure(pdir, st)
            log(f"{name}: {wall:.0f} s, steady={s['steady_state']} "
                + (f"mu={s['mu']:.4f}+-{s['mu_err'] or float('nan'):.4f}" if not osc else
                   f"|eta*|={s['eta_abs']:.3f} J'={s['J_prime']:.4g}"))
            if s["steady_state"] or (osc and max_ext == 0):
                st["state"] = "done"
                break
            more = est_seconds(conf, J, ext, osc)
            if st["extensions"] >= max_ext or ext <= 0 or more + self.reserve > self.time_left():
                st["state"] = "not_steady"
                st["reason"] = s["steady_state_reason"]
                break
            st["extensions"] += 1
            st["cont_from"] = st["strain"]
            st["strain"] = st["strain"] + ext
            st["state"] = "extending"
            need = more
            log(f"{name}: not steady ({s['steady_state_reason']}); continuing to {st['strain']:g} measured strain")
        save_state(pdir, st)
        return st

    def run_all(self, stop=None):
        """Every point in order; stop(res) -> True ends the tier early (--fail-fast)."""
        base = self.cfg["base"]
        costs = [est_seconds(base, J, pre + strain) for (J, pre, strain, _, _) in self.cfg["steady"]]
        costs += [est_seconds(base, J, pre + 4 * g0 * k, True) for (g0, J, pre, k, *_) in self.cfg["osc"]]
        res = {"steady": [], "osc": []}
        for i, (J, pre, strain, ext, max_ext) in enumerate(self.cfg["steady"]):
            self.reserve = sum(costs[i + 1:])  # a continuation must leave time for the rest
            conf = dict(base, **{"shear.mode": "steady", "shear.J": J})
            res["steady"].append((J, self.point(steady_name(J), conf, pre, strain, ext, max_ext, J=J)))
            if stop and stop(res):
                return res
        for i, (g0, J, pre, periods, *more) in enumerate(self.cfg["osc"]):
            self.reserve = sum(costs[len(self.cfg["steady"]) + i + 1:])
            ext_periods, max_ext = more or (0, 0)
            conf = dict(base, **{"shear.mode": "oscillatory", "shear.J": J, "shear.gamma0": g0})
            res["osc"].append(((g0, J), self.point(osc_name(g0, J), conf, pre, 4.0 * g0 * periods,
                                                   4.0 * g0 * ext_periods, max_ext, osc=True, J=J)))
            if stop and stop(res):
                return res
        return res


# ------------------------------------------------------------------ analysis

def steady_curve(steady_pts):
    """Measured steady mu(J) (sorted by J) from measured points -> (J, mu, mu_err)."""
    pts = [(s["J"], s["mu"], s["mu_err"] or 0.0) for _, st in steady_pts if (s := st.get("summary"))]
    pts.sort()
    return tuple(np.array([p[k] for p in pts]) for k in range(3))


def mu_interp_err(Jc, muc, mue, J):
    """(mu_ss(J), its error, d mu_ss/d ln J) of mu_interp's interpolation between the two
    neighbouring points (or the two end points when extrapolating), independent errors."""
    lj, lJ = np.log(Jc), math.log(J)
    i = int(np.clip(np.searchsorted(lj, lJ) - 1, 0, len(lj) - 2))
    w = (lJ - lj[i]) / (lj[i + 1] - lj[i])
    err = math.hypot((1 - w) * mue[i], w * mue[i + 1])
    return float(mu_interp(Jc, muc, J)), err, float((muc[i + 1] - muc[i]) / (lj[i + 1] - lj[i]))


def mu_interp(Jc, muc, J):
    """mu(J) from the measured steady curve: linear in log J between points,
    linear extrapolation in log J beyond the ends."""
    lj, lJ = np.log(Jc), np.log(np.maximum(np.asarray(J, float), 1e-12))
    out = np.interp(lJ, lj, muc)
    lo, hi = lJ < lj[0], lJ > lj[-1]
    if len(lj) >= 2:
        s0 = (muc[1] - muc[0]) / (lj[1] - lj[0])
        s1 = (muc[-1] - muc[-2]) / (lj[-1] - lj[-2])
        out = np.where(lo, muc[0] + s0 * (lJ - lj[0]), out)
        out = np.where(hi, muc[-1] + s1 * (lJ - lj[-1]), out)
    return np.maximum(out, 0.0)


def cox_merz(pdir, st, Jc, muc, mue=None):
    """Compare the oscillation with the steady curve; -> dict of numbers and arrays.
    Error of eta_ss(J') = mu_ss(J')/J': the interpolated steady error and J''s error through
    d ln eta_ss/d ln J' = (d mu_ss/d ln J)/mu_ss - 1; the deviation's error adds it to
    |eta*|'s in quadrature (treated as independent; |eta*| and J' both follow P(t), with
    correlated errors that this overestimates)."""
    s = st["summary"]
    run = read_run(pdir)
    win = select_window(run, from_strain=st.get("from_strain", 0.0))
    r = win.rows
    sig, P, gdot, gamma, t = (run.data[k][r] for k in ("sigma_xy", "P", "gdot", "gamma", "time"))
    gdot0, g0, w = s["gdot0"], s["gamma0"], s["omega"]
    mu_t = np.where(P > 0, sig / np.where(P > 0, P, 1.0), 0.0)
    J_t = np.abs(gdot) / np.where(P > 0, P, np.inf)
    pred_ss = np.sign(gdot) * mu_interp(Jc, muc, J_t)
    pred_ref = np.sign(gdot) * mu_ref(J_t)
    wt = np.abs(gdot)
    # quasi-steady prediction of mu' (MODEL.md's definition applied to the prediction)
    mu_p_pred = float(np.sum(pred_ss * gdot) / np.sum(wt))
    mu_pp_pred = float(np.sum(pred_ss * gamma) / np.sum(np.abs(gamma)))
    # the same with the stress sigma_pred(t) = mu_ss(J(t)) P(t): the oscillation's own P(t)
    sig_pred = pred_ss * P
    eta_p_pred = float(np.sum(sig_pred * gdot) / np.sum(gdot ** 2))
    eta_pp_pred = float(np.sum(sig_pred * gamma) / np.sum(gamma ** 2) / w)
    eta_pred = math.hypot(eta_p_pred, eta_pp_pred)
    mu_abs_pred = math.hypot(mu_p_pred, mu_pp_pred)
    Jp = s["J_prime"]
    eta_ss = float(mu_interp(Jc, muc, Jp) / Jp)
    eta_ss_err = dev_err = mu_ss = mu_ss_err = dev_mu_ss = dev_mu_ss_err = None
    if mue is not None and len(Jc) >= 2:
        m, me, slope = mu_interp_err(Jc, muc, mue, Jp)
        # |mu*| against mu_ss(J'): J''s error enters through d ln mu_ss/d ln J'
        mu_ss = m
        mu_ss_err = math.hypot(me, abs(slope) * (s.get("J_prime_err") or 0.0) / Jp)
        dev_mu_ss = 100 * (s["mu_abs"] / m - 1)
        if s["mu_abs_err"]:
            dev_mu_ss_err = 100 * s["mu_abs"] / m * math.hypot(s["mu_abs_err"] / s["mu_abs"], mu_ss_err / m)
        rel_j = (s.get("J_prime_err") or 0.0) / Jp * abs(slope / m - 1)
        eta_ss_err = eta_ss * math.hypot(me / m, rel_j)
        if s["eta_abs_err"]:
            dev_err = 100 * s["eta_abs"] / eta_ss * math.hypot(s["eta_abs_err"] / s["eta_abs"], eta_ss_err / eta_ss)
    eta_ref = float(mu_ref(Jp) / Jp)
    # instantaneous agreement: |gdot|-weighted RMS of sigma/P - prediction, relative to |mu*|
    rms = float(np.sqrt(np.sum(wt * (mu_t - pred_ss) ** 2) / np.sum(wt)))
    return {
        "gamma0": g0, "J_peak": s["J"], "J_prime": Jp, "n_periods": s["n_periods"],
        "strain_used": s["strain_used"],
        "eta_abs": s["eta_abs"], "eta_abs_err": s["eta_abs_err"],
        "eta_prime": s["eta_prime"], "eta_dprime": s["eta_dprime"],
        "mu_abs": s["mu_abs"], "mu_abs_err": s["mu_abs_err"], "mu_prime": s["mu_prime"],
        "mu_dprime": s["mu_dprime"],
        "eta_ss_at_Jp": eta_ss, "eta_ss_err": eta_ss_err, "dev_eta_ss_err_pct": dev_err,
        "J_prime_err": s.get("J_prime_err"), "eta_ref_at_Jp": eta_ref,
        "mu_ss_at_Jp": mu_ss, "mu_ss_err": mu_ss_err, "dev_mu_ss_pct": dev_mu_ss,
        "dev_mu_ss_err_pct": dev_mu_ss_err,
        "dev_eta_ss_pct": 100 * (s["eta_abs"] / eta_ss - 1), "dev_eta_ref_pct": 100 * (s["eta_abs"] / eta_ref - 1),
        "mu_prime_pred": mu_p_pred, "dev_mu_prime_pct": 100 * (s["mu_prime"] / mu_p_pred - 1),
        "mu_abs_pred": mu_abs_pred, "dev_mu_abs_pct": 100 * (s["mu_abs"] / mu_abs_pred - 1),
        "eta_abs_pred": eta_pred, "dev_eta_pred_pct": 100 * (s["eta_abs"] / eta_pred - 1),
        "P_mean": float(np.mean(P)), "P_min": float(np.min(P)), "P_max": float(np.max(P)),
        "rms_inst": rms, "rms_inst_rel_pct": 100 * rms / s["mu_abs"],
        "steady_state": s["steady_state"], "steady_state_reason": s.get("steady_state_reason"),
        "_series": {"stem": osc_name(g0, s["J"]), "t": t, "gdot": gdot, "gamma": gamma, "mu_t": mu_t, "pred_ss": pred_ss,
                    "pred_ref": pred_ref, "omega": w, "gdot0": gdot0, "gamma0": g0},
    }


def jamming_fits(steady_pts, include_unsteady=False):
    """fits.power_fit over the steady points with measured J < 1e-2 (by default only
    those that passed the steady-state test, as `shearcell-post fit` does)."""
    rows = [st["summary"] for _, st in steady_pts
            if st.get("summary") and (st["state"] == "done" or include_unsteady)]
    low = [s for s in rows if 0 < s["J"] < fits.J_MAX]
    J = np.array([s["J"] for s in low])
    out = {}
    for kind, key in (("phi", "phi"), ("mu", "mu"), ("Z", "Z")):
        y = np.array([s[key] for s in low])
        e = np.array([s[key + "_err"] if s[key + "_err"] else np.nan for s in low])
        out[kind] = fits.power_fit(J, y, e, kind=kind)
    out["n_points"] = len(low)
    out["include_unsteady"] = include_unsteady
    # with few points over one decade the free exponent is poorly determined: also the
    # two-parameter weighted linear fit with the exponent fixed at MODEL.md's value
    fixed = {}
    for kind, key, n_ref in (("mu", "mu", 0.5), ("phi", "phi", 0.5), ("Z", "Z", 0.41)):
        if len(low) < 3:
            continue
        y = np.array([s[key] for s in low])
        e = np.array([s[key + "_err"] or 1.0 for s in low])
        A = np.column_stack([np.ones_like(J), fits.SIGNS[kind] * J ** n_ref]) / e[:, None]
        coef, *_ = np.linalg.lstsq(A, y / e, rcond=None)
        cov = np.linalg.inv(A.T @ A)
        chi2 = float(np.sum((A @ coef - y / e) ** 2) / (len(J) - 2))
        cov = cov * max(chi2, 1.0)
        c_name, a_name, n_name = fits.NAMES[kind]
        fixed[kind] = {"params": {c_name: float(coef[0]), a_name: float(coef[1])},
                       "errors": {c_name: float(np.sqrt(cov[0, 0])), a_name: float(np.sqrt(cov[1, 1]))},
                       n_name: n_ref, "chi2_red": chi2}
    out["fixed_exponent"] = fixed
    return out


REF = {"mu_c": 0.28, "a_mu": 2.5, "n_mu": 0.5, "phi_c": 0.812, "a_phi": 0.79, "n_phi": 0.5,
       "Z_c": 3.18, "a_Z": 5.2, "n_Z": 0.41}


# ------------------------------------------------------------------ figures

def figures(steady_pts, cms, figdir):
    """mu(J), phi(J), Z(J), eta(phi) with MODEL.md's laws; per oscillation sigma(t)/P
    against mu(J(t)) and the Lissajous curves. -> list of PNG paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(figdir, exist_ok=True)
    rows = [st["summary"] for _, st in steady_pts if st.get("summary")]
    made = []

    def new():
        return plt.subplots(figsize=(3.4, 2.6))

    def finish(fig, ax, xlabel, ylabel, name, title=None):
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        if title:
            ax.set_title(title, fontsize=8)
        ax.legend(fontsize=6)
        fig.tight_layout()
        path = os.path.join(figdir, name + ".png")
        fig.savefig(path, dpi=200)
        plt.close(fig)
        made.append(path)

    def col(key):
        return np.array([s[key] for s in rows]), np.array([s[key + "_err"] or 0.0 for s in rows])

    if rows:
        J = np.array([s["J"] for s in rows])
        Jr = np.logspace(np.log10(min(J.min(), 1e-3) * 0.7), np.log10(max(J.max(), 1e-1) * 1.3), 200)
        ok = np.array([s["steady_state"] for s in rows])
        for key, ref, ylab in (("mu", mu_ref, r"$\mu$"), ("phi", phi_ref, r"$\phi$"), ("Z", Z_ref, r"$Z$")):
            y, e = col(key)
            fig, ax = new()
            ax.plot(Jr, ref(Jr), "k-", lw=0.8, label="MODEL.md law")
            ax.axvspan(1e-2, Jr[-1], color="0.92", lw=0)  # outside the laws' range
            ax.errorbar(J[ok], y[ok], e[ok], fmt="o", ms=3, capsize=2, label="steady")
            if (~ok).any():
                ax.errorbar(J[~ok], y[~ok], e[~ok], fmt="x", ms=4, capsize=2, label="flagged not steady")
            for c in cms:
                if key == "mu":
                    ax.errorbar([c["J_prime"]], [c["mu_abs"]], [c["mu_abs_err"] or 0.0], fmt="s", ms=3,
                                mfc="none", label=rf"$|\mu^*|$ vs $J'$, $\gamma_0$ = {c['gamma0']:g}, $J_0$ = {c['J_peak']:g}")
            ax.set_xscale("log")
            finish(fig, ax, r"$J$", ylab, f"{key}_J")
        fig, ax = new()
        ax.plot(phi_ref(Jr), mu_ref(Jr) / Jr, "k-", lw=0.8, label=r"$\mu(J)/J$ vs $\phi(J)$ (laws)")
        (eta, eta_e), (phi, phi_e) = col("eta"), col("phi")
        ax.errorbar(phi, eta, eta_e, phi_e, fmt="o", ms=3, capsize=2, label="steady")
        ax.set_yscale("log")
        finish(fig, ax, r"$\phi$", r"$\eta/\eta_f$", "eta_phi")
    several = {g for g in (c["gamma0"] for c in cms) if sum(d["gamma0"] == g for d in cms) > 1}
    for c in cms:
        sr = c["_series"]
        g0 = sr["gamma0"]
        # osc_g3_*.png, or osc_g3_J0.01_*.png where the tier has several peak J at that gamma0
        stem = sr["stem"] if g0 in several else f"osc_g{g0:g}"
        tt = (sr["t"] - sr["t"][0]) * sr["omega"] / (2 * np.pi)
        fig, ax = new()
        ax.plot(tt, sr["mu_t"], "-", lw=0.6, label=r"$\sigma(t)/P(t)$")
        ax.plot(tt, sr["pred_ss"], "--", lw=0.9, label=r"$\mu(J(t))$, steady sweep")
        ax.plot(tt, sr["pred_ref"], ":", lw=0.9, label=r"$\mu(J(t))$, MODEL.md law")
        finish(fig, ax, r"$t/T$", r"$\sigma/P$", f"{stem}_sigma_t",
               rf"$\gamma_0$ = {g0:g}, peak $J$ = {c['J_peak']:g}")
        fig, axs = plt.subplots(1, 2, figsize=(6.0, 2.6), sharey=True)
        for ax, x, lab in ((axs[0], sr["gdot"] / sr["gdot0"], r"$\dot\gamma/\dot\gamma_0$"),
                           (axs[1], sr["gamma"] / g0, r"$\gamma/\gamma_0$")):
            ax.plot(x, sr["mu_t"], "-", lw=0.6, label=r"$\sigma/P$")
            ax.plot(x, sr["pred_ss"], "--", lw=0.8, label=r"$\mu(J(t))$, steady sweep")
            ax.set_xlabel(lab)
        axs[0].set_ylabel(r"$\sigma/P$")
        axs[0].legend(fontsize=6)
        axs[0].set_title(rf"Lissajous, $\gamma_0$ = {g0:g}, peak $J$ = {c['J_peak']:g}", fontsize=8)
        fig.tight_layout()
        path = os.path.join(figdir, f"{stem}_lissajous.png")
        fig.savefig(path, dpi=200)
        plt.close(fig)
        made.append(path)
    return made


# ------------------------------------------------------------------ quick-tier checks

def quick_checks(steady_pts, cms, osc_pts=()):
    """-> list of (name, ok, text) over the points measured so far.
    Tolerances: docs/validation.md "Quick tier"."""
    by = {J: st.get("summary") for J, st in steady_pts}
    out = []

    def chk(name, ok, text):
        out.append((name, bool(ok), text))

    for J, st in list(steady_pts) + [(k, st) for k, st in osc_pts]:
        if st["state"] == "failed":
            chk(f"run {st['name']}", False, st.get("reason", "failed"))
    for J, st in list(steady_pts) + [(k, st) for k, st in osc_pts]:
        sm = st.get("summary")  # a point flagged not steady is refused, never averaged silently
        if sm is not None:
            chk(f"{st['name']} steady", sm["steady_state"],
                "passes the steady-state test over its window" if sm["steady_state"]
                else f"NOT steady: {sm.get('steady_state_reason')}")
    s1, s3 = by.get(1e-2), by.get(3e-2)
    if s1 is not None:
        J = s1["J"]

        def law(name, value, err, ref, sys_abs):
            dev = value - ref
            err = err if err else math.nan  # no error estimate: the check cannot pass
            tol = N_SIGMA * err + sys_abs
            chk(f"{name}(J=1e-2) vs law" if name != "P" else "P(J=1e-2) = P_ext", abs(dev) <= tol,
                f"{name} = {fmt(value, err)} at J = {J:.4g}; {'law' if name != 'P' else 'P_ext'} {ref:.4g}; "
                f"{dev:+.4g} = {dev / err:+.1f} err "
                f"(tol {N_SIGMA:g} err + {sys_abs:.3g} = {tol:.3g})")

        law("mu", s1["mu"], s1["mu_err"], mu_ref(J), SYS["mu_rel"] * mu_ref(J))
        law("phi", s1["phi"], s1["phi_err"], phi_ref(J), SYS["phi_abs"])
        law("Z", s1["Z"], s1["Z_err"], Z_ref(J), SYS["Z_abs"])
        law("P", s1["P"], s1["P_err"], 1.0, SYS["P_abs"])
    if s1 is not None and s3 is not None:
        for q, word, sign in (("mu", "rises", 1), ("phi", "falls", -1)):
            d, e = s3[q] - s1[q], math.hypot(s3[q + "_err"] or 0, s1[q + "_err"] or 0)
            chk(f"{q} {word} with J", sign * d > N_SIGMA * e,
                f"{q}(1e-2, 3e-2) = {s1[q]:.4g}, {s3[q]:.4g}: difference {d:+.4g} = {d / e if e else math.inf:+.1f} err "
                f"(must be beyond {N_SIGMA:g} err)")
    for key, lo, hi in HIGHJ_BANDS:
        sJ = by.get(key[1])
        if sJ is not None:
            v = sJ[key[0]]
            chk(f"{key[0]}(J={key[1]:g}) in band", lo <= v <= hi,
                f"{key[0]} = {fmt(v, sJ[key[0] + '_err'])}, band [{lo:g}, {hi:g}]")
    for c in cms:
        chk(f"quasi-steady |eta*| gamma0={c['gamma0']:g}", abs(c["dev_eta_pred_pct"]) <= 100 * TOL["cm_rel"],
            f"|eta*| = {c['eta_abs']:.3f} vs quasi-steady {c['eta_abs_pred']:.3f} (sigma = mu_ss(J(t)) P(t)): "
            f"{c['dev_eta_pred_pct']:+.1f}% (tol {100 * TOL['cm_rel']:g}%); steady eta(J'={c['J_prime']:.4g}) = "
            f"{c['eta_ss_at_Jp']:.3f} ({c['dev_eta_ss_pct']:+.1f}%, not checked: P(t) varies)")
        chk(f"quasi-steady |mu*| gamma0={c['gamma0']:g}", abs(c["dev_mu_abs_pct"]) <= 100 * TOL["cm_rel"],
            f"|mu*| = {c['mu_abs']:.4f} vs quasi-steady {c['mu_abs_pred']:.4f}: {c['dev_mu_abs_pct']:+.1f}% "
            f"(tol {100 * TOL['cm_rel']:g}%)")
        chk(f"instantaneous sigma/P gamma0={c['gamma0']:g}", c["rms_inst_rel_pct"] <= 100 * TOL["inst_rel"],
            f"|gdot|-weighted RMS of sigma/P - mu(J(t)) = {c['rms_inst']:.4f} = {c['rms_inst_rel_pct']:.1f}% "
            f"of |mu*| (tol {100 * TOL['inst_rel']:g}%)")
        chk(f"viscous response gamma0={c['gamma0']:g}", abs(c["mu_dprime"]) <= TOL["visc"] * c["mu_abs"],
            f"mu'' = {c['mu_dprime']:+.4f}, |mu*| = {c['mu_abs']:.4f} (tol |mu''| <= {TOL['visc']:g} |mu*|)")
    return out


# ------------------------------------------------------------------ report

def coarse_mu_err(pdir, st):
    """Relative error of mu from 4 blocks over the point's window (None if unavailable)."""
    try:
        s = summarize(pdir, block_strain=st["summary"]["strain_used"] / 4.0, from_strain=st["from_strain"])
    except Exception:  # noqa: BLE001 - a missing or unreadable run only drops this figure
        return None
    return s["mu_err"] / s["mu"] if s.get("mu_err") else None


def pct(d, e):
    """'+5.6% (±2.6%)' or without an error bar."""
    if d is None:
        return "-"
    return f"{d:+.1f}% ({'±' + format(e, '.1f') + '%' if e else 'no error bar'})"


def fmt(v, e=None, p=4):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if e is None:
        return f"{v:.{p}g}"
    return f"{v:.{p}g} ± {e:.2g}"


def report(tier, res, cms, fitres, checks, made, out, t_start, t_end, binary=None):
    L = [f"# shearcell validation, tier `{tier}`", "",
         f"Generated by `tests/validation/validate.py {tier}` ({t_start:%Y-%m-%d %H:%M}–{t_end:%H:%M} UTC), "
         f"base configuration {TIERS[tier]['base']}, one rank, points one after another.", ""]
    revs = sorted({str(st["summary"].get("code_revision")) for _, st in res["steady"] + res["osc"]
                   if st.get("summary")})
    L += [f"Binary: `{binary}`, code revision(s) recorded in the runs: {', '.join(revs) or '-'}.", ""]
    L += ["## Steady shear: every point against MODEL.md's laws at its measured J", "",
          "Deviations in units of the point's error (n_sigma = (x - law)/err); the laws are fits "
          "for J < 1e-2 (N ~ 1000): points above J = 1e-2 are outside their range.", "",
          "| J imposed | J measured | mu | law | dev % (n_sigma) | phi | law | dev | Z | law | dev | P | steady | "
          "strain pre+eq / meas | eq. cost s | wall s |",
          "|" + "---|" * 16]
    for J, st in res["steady"]:
        s = st.get("summary")
        if not s:
            L.append(f"| {J:g} | not run: {st.get('reason', st['state'])} |" + " |" * 14)
            continue
        Jm = s["J"]
        mr, pr, zr = mu_ref(Jm), phi_ref(Jm), Z_ref(Jm)

        def dev(x, e, r, rel=False):
            d = (x / r - 1) * 100 if rel else x - r
            ns = (x - r) / e if e else float("nan")
            return (f"{d:+.1f}% ({ns:+.1f})" if rel else f"{d:+.4f} ({ns:+.1f})")
        L.append(f"| {J:g} | {Jm:.4g} | {fmt(s['mu'], s['mu_err'])} | {mr:.4f} | {dev(s['mu'], s['mu_err'], mr, True)} "
                 f"| {fmt(s['phi'], s['phi_err'])} | {pr:.4f} | {dev(s['phi'], s['phi_err'], pr)} "
                 f"| {fmt(s['Z'], s['Z_err'])} | {zr:.3f} | {dev(s['Z'], s['Z_err'], zr)} "
                 f"| {fmt(s['P'], s['P_err'], 3)} | {'yes' if s['steady_state'] else 'NO: ' + str(s['steady_state_reason'])} "
                 f"| {st['pre_strain']:g}+{st['from_strain']:g} / {s['strain_used']:.3g} "
                 f"| {st['equilibration_wall_s']:.0f} | {st['wall_s']:.0f} |")
    L += ["", "Relative statistical error on mu reached per point: " + ", ".join(
        f"J={J:g}: {100 * st['summary']['mu_err'] / st['summary']['mu']:.1f}%"
        for J, st in res["steady"] if st.get("summary") and st["summary"]["mu_err"]), ""]
    coarse = [(J, coarse_mu_err(os.path.join(out, steady_name(J)), st)) for J, st in res["steady"]
              if st.get("summary") and st["summary"]["mu_err"]]
    L += ["The same with 4 blocks over the window (correlations longer than the blocks above "
          "show as a larger error here): " + ", ".join(
              f"J={J:g}: {100 * e:.1f}%" for J, e in coarse if e is not None), ""]
    for fr in fitres or []:
        L += ["## Jamming fits of the low-J branch (J < 1e-2, shearcell_post.fits.power_fit)"
              + (", including points flagged not steady" if fr["include_unsteady"] else ""), "",
              f"{fr['n_points']} points with measured J < 1e-2"
              + (" (any steady-state flag)." if fr["include_unsteady"] else " that passed the steady-state test."),
              "", "| parameter | fit | reference | dev (n_sigma) |", "|---|---|---|---|"]
        for kind in ("mu", "phi", "Z"):
            f = fr[kind]
            if not f.get("ok"):
                L.append(f"| {kind} | {f.get('reason')} | | |")
                continue
            for name in fits.NAMES[kind]:
                v, e, r = f["params"][name], f["errors"][name], REF[name]
                L.append(f"| {name} | {fmt(v, e)} | {r:g} | {v - r:+.3g} ({(v - r) / e if e else float('nan'):+.1f}) |")
            L.append(f"| ({kind}: chi2_red {f['chi2_red']:.2g}, weighted {f['weighted']}) | | | |")
        for kind, f in fr.get("fixed_exponent", {}).items():
            n_name = fits.NAMES[kind][2]
            for name, v in f["params"].items():
                e, r = f["errors"][name], REF[name]
                L.append(f"| {name} ({n_name} fixed at {f[n_name]:g}) | {fmt(v, e)} | {r:g} | "
                         f"{v - r:+.3g} ({(v - r) / e if e else float('nan'):+.1f}) |")
            L.append(f"| ({kind}, fixed exponent: chi2_red {f['chi2_red']:.2g}) | | | |")
        L.append("")
    if cms:
        L += ["## Cox-Merz: large-amplitude oscillation against the steady curve", "",
              "eta_ss(J') interpolates the measured steady mu(J) linearly in log J (extrapolated "
              "linearly in log J outside the sweep); instantaneous: sigma(t)/P(t) against "
              "sign(gdot) mu_ss(J(t)), J(t) = |gdot(t)|/P(t), RMS weighted by |gdot|.", "",
              "| gamma0 | peak J | J' | periods (strain) | abs(eta*) | eta_ss(J') | dev (error) | eta_law(J') | dev | "
              "quasi-steady abs(eta*) | dev | abs(mu*) | mu_ss(J') | dev (error) | quasi-steady | dev | mu' | predicted | dev | mu'' | "
              "RMS inst. (% of abs(mu*)) | P mean [min, max] | steady |",
              "|" + "---|" * 23]
        for c in cms:
            L.append(f"| {c['gamma0']:g} | {c['J_peak']:g} | {fmt(c['J_prime'], c['J_prime_err'])} | {c['n_periods']} ({c['strain_used']:g}) "
                     f"| {fmt(c['eta_abs'], c['eta_abs_err'])} | {fmt(c['eta_ss_at_Jp'], c['eta_ss_err'])} "
                     f"| {pct(c['dev_eta_ss_pct'], c['dev_eta_ss_err_pct'])} "
                     f"| {c['eta_ref_at_Jp']:.4g} | {c['dev_eta_ref_pct']:+.1f}% "
                     f"| {c['eta_abs_pred']:.4g} | {c['dev_eta_pred_pct']:+.1f}% | {fmt(c['mu_abs'], c['mu_abs_err'])} "
                     f"| {fmt(c['mu_ss_at_Jp'], c['mu_ss_err'])} | {pct(c['dev_mu_ss_pct'], c['dev_mu_ss_err_pct'])} "
                     f"| {c['mu_abs_pred']:.4f} | {c['dev_mu_abs_pct']:+.1f}% | {c['mu_prime']:.4f} "
                     f"| {c['mu_prime_pred']:.4f} | {c['dev_mu_prime_pct']:+.1f}% | {c['mu_dprime']:+.4f} "
                     f"| {c['rms_inst']:.4f} ({c['rms_inst_rel_pct']:.1f}%) "
                     f"| {c['P_mean']:.3f} [{c['P_min']:.2f}, {c['P_max']:.2f}] "
                     f"| {'yes' if c['steady_state'] else 'NO: ' + str(c['steady_state_reason'])} |")
        L.append("")
    for (g0, J), st in res["osc"]:
        if not st.get("summary"):
            L.append(f"- oscillation gamma0 = {g0:g}, peak J = {J:g}: not run ({st.get('reason', st['state'])})")
    if checks is not None:
        npass = sum(ok for _, ok, _ in checks)
        L += ["## Quick-tier checks", "", f"{npass}/{len(checks)} passed.", "", "| check | result | detail |",
              "|---|---|---|"]
        L += [f"| {n.replace('|', chr(92) + '|')} | {'PASS' if ok else 'FAIL'} | {t.replace('|', chr(92) + '|')} |"
              for n, ok, t in checks]
        L.append("")
    tot = sum(st.get("wall_s", 0) or 0 for _, st in res["steady"] + res["osc"])
    L += ["## Cost", "", f"Simulation wall time in all: {tot:.0f} s ({tot / 60:.1f} min) on one core of the shared "
          "2-core machine; per point in the tables (`wall s`; equilibration = pre-shear + strain "
          "skipped before the window, pro rata).", ""]
    speeds = [a["particle_steps_per_s"] for _, st in res["steady"] + res["osc"] for a in st.get("attempts", [])
              if a.get("particle_steps_per_s")]
    if speeds:
        L.append(f"Speed: {min(speeds):.3g} to {max(speeds):.3g} particle-steps/s per run.")
        L.append("")
    if made:
        L += ["## Figures", ""] + [f"- `{os.path.relpath(p, out)}`" for p in made] + [""]
    with open(os.path.join(out, "report.md"), "w") as fh:
        fh.write("\n".join(L) + "\n")
    return "\n".join(L)


def strip(obj):
    if isinstance(obj, dict):
        return {k: strip(v) for k, v in obj.items() if not k.startswith("_")}
    if isinstance(obj, list):
        return [strip(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    return obj


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("tier", choices=sorted(TIERS))
    ap.add_argument("--out", help="output directory (default validation-out/TIER)")
    ap.add_argument("--bin", default=os.path.join(REPO, "bin", "shearcell"))
    ap.add_argument("--deadline", help="UTC HH:MM: start no point or continuation estimated to end after it")
    ap.add_argument("--analyse-only", action="store_true", help="run nothing, analyse what is there")
    ap.add_argument("--fresh", action="store_true", help="remove the output directory first (no resumption)")
    ap.add_argument("--fail-fast", action="store_true",
                    help="quick tier: stop at the first failed check (make validate-mutants)")
    a = ap.parse_args(argv)
    out = os.path.abspath(a.out or os.path.join(REPO, "validation-out", a.tier))
    deadline = None
    if a.deadline:
        now = dt.datetime.utcnow()
        h, m = map(int, a.deadline.split(":"))
        d = now.replace(hour=h, minute=m, second=0, microsecond=0)
        if d < now:
            d += dt.timedelta(days=1)
        deadline = time.time() + (d - now).total_seconds()
    if a.fresh and os.path.isdir(out):
        import shutil
        shutil.rmtree(out)
    t_start = dt.datetime.utcnow()
    drv = Driver(a.tier, out, a.bin, 0 if a.analyse_only else deadline)
    drv.analyse_only = a.analyse_only

    def analyse(res):
        Jc, muc, mue = steady_curve(res["steady"])
        cms = []
        for (g0, J), st in res["osc"]:
            if st.get("summary") and len(Jc) >= 2:
                cms.append(cox_merz(os.path.join(out, osc_name(g0, J)), st, Jc, muc, mue))
        checks = quick_checks(res["steady"], cms, res["osc"]) if a.tier == "quick" else None
        return cms, checks

    def stop(res):
        _, checks = analyse(res)
        bad = [n for n, ok, _ in checks if not ok]
        if bad:
            log(f"fail-fast: {', '.join(bad)} failed; the remaining points are not run")
        return bool(bad)

    res = drv.run_all(stop=stop if (a.fail_fast and a.tier == "quick") else None)
    cms, checks = analyse(res)
    fitres = [jamming_fits(res["steady"]), jamming_fits(res["steady"], True)] if a.tier == "full" else None
    made = figures(res["steady"], cms, os.path.join(out, "figures"))
    text = report(a.tier, res, cms, fitres, checks, made, out, t_start, dt.datetime.utcnow(), a.bin)
    with open(os.path.join(out, "results.json"), "w") as fh:
        json.dump(strip({"tier": a.tier, "steady": [{"J": J, **{k: v for k, v in st.items() if k != "summary"},
                                                      "summary": {k: v for k, v in (st.get("summary") or {}).items()
                                                                  if k not in ("fabric", "steady_checks")}}
                                                     for J, st in res["steady"]],
                         "cox_merz": cms, "fits": fitres,
                         "checks": checks}), fh, indent=1, default=str)
    print(text)
    if checks is not None:
        bad = [n for n, ok, _ in checks if not ok]
        if bad:
            print(f"validate quick: FAILED: {', '.join(bad)}", file=sys.stderr)
            return 1
        print("validate quick: all checks passed", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
