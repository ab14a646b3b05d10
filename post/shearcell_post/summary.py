"""Analysis of one run: window, averages, steady-state check, harmonics, fabric."""

from __future__ import annotations

import math

import numpy as np

from . import averages, fabric, harmonics, steady
from .io import read_run

OSC_KEYS = ("J_prime", "eta_prime", "eta_dprime", "eta_abs", "mu_prime", "mu_dprime",
            "mu_abs", "phi", "Z", "Z_s", "chi_s")
STEADY_KEYS = ("J", "mu", "eta", "phi", "Z", "Z_s", "chi_s")
EXTRA_KEYS = ("P", "H")
MIN_STRAIN = 10.0  # MODEL.md: statistics cover at least 10 absolute strain


def _f(x):
    x = float(x)
    return x if math.isfinite(x) else None


def summarize(run_dir, block_strain=1.0, p_tol=steady.P_TOL, alpha=steady.ALPHA, run=None,
              from_strain=0.0):
    """-> summary dict (JSON-ready: NaN -> None). Raises io.BadInput."""
    run = run if run is not None else read_run(run_dir)
    a = run.attrs
    notes = list(run.notes)
    win = averages.select_window(run, block_strain=block_strain, from_strain=from_strain)
    notes.extend(win.notes)
    osc = run.mode == "oscillatory"
    s = {
        "file": run.path, "run": run.name,
        "schema_version": a["schema_version"],
        "code_version": a.get("code_version"), "code_revision": a.get("code_revision"),
        "mode": run.mode, "scheme": run.config("integrator.scheme", "overdamped"),
        "gamma0": a["gamma0"] if osc else 0.0,
        "J": a["J"], "J_input": a["J"], "mu_p": a["mu_p"], "N": a["n_discs"],
        "omega": a["omega"], "gdot0": a["gdot0"],
        "n_periods": win.n_periods, "strain_used": win.strain_used,
        "n_samples_measured": win.n_measured, "n_samples_used": win.n,
        "trimmed": win.trimmed, "trimmed_samples": win.trimmed_samples,
        "n_error_blocks": len(win.blocks), "from_strain": float(from_strain or 0.0),
        # oscillatory mu', mu'' and J' take sigma/P and gdot/P as 0 at these samples
        "n_samples_P_nonpositive": int(np.count_nonzero(run.data["P"][win.rows] <= 0)),
    }
    if osc:
        if s["n_samples_P_nonpositive"]:
            notes.append(f"{s['n_samples_P_nonpositive']} sample(s) with bulk P <= 0: "
                         "sigma/P and gdot/P taken as 0 there")
        vals, errs = averages.oscillatory_averages(run, win)
        keys = OSC_KEYS
    else:
        vals, errs = averages.steady_averages(run, win)
        keys = STEADY_KEYS
    for k in keys + EXTRA_KEYS:
        s[k] = _f(vals[k])
        s[k + "_err"] = _f(errs[k])
    if len(win.blocks) < 2:
        notes.append("fewer than 2 error blocks: error bars are null")
    if win.strain_used < MIN_STRAIN:
        notes.append(f"strain used {win.strain_used:.3g} < {MIN_STRAIN:g} (MODEL.md minimum)")

    ok, reason, checks = steady.steady_state(run, win, p_tol=p_tol, alpha=alpha)
    s["steady_state"] = ok
    s["steady_state_reason"] = reason
    s["steady_checks"] = checks
    s["harmonics"] = {k: _f(v) for k, v in harmonics.harmonics(run, win, notes).items()} if osc else None
    s["fabric"] = fabric.fabric(run, win, notes)
    s["notes"] = notes
    return sanitize(s)


def sanitize(obj):
    """numpy scalars -> python, non-finite floats -> None (strict JSON)."""
    if isinstance(obj, dict):
        return {k: sanitize(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [sanitize(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return sanitize(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return _f(obj)
    return obj


# ---------------------------------------------------------------- table rows

TABLE_COLUMNS = (
    ["run", "file", "mode", "mu_p", "N", "gamma0", "J_input", "J", "J_err",
     "n_periods", "strain_used", "n_samples_used", "trimmed", "trimmed_samples",
     "steady_state", "steady_state_reason"]
    + [c for k in ("J_prime", "eta_prime", "eta_dprime", "eta_abs", "mu_prime", "mu_dprime",
                   "mu_abs", "mu", "eta", "phi", "Z", "Z_s", "chi_s", "P", "H")
       for c in (k, k + "_err")]
    + [c for k in ("I1", "I3_I1", "I5_I1", "I7_I1", "I9_I1", "e1", "e3", "v1", "v3",
                   "e1_mu", "e3_mu", "v1_mu", "v3_mu") for c in (k, k + "_err")]
    + [f"fabric_{q}_{p}" for q in ("xi", "xi_prime", "fn_prime", "ft_prime") for p in ("a", "theta_deg")]
)


def table_row(s):
    row = {k: s.get(k) for k in TABLE_COLUMNS if k in s}
    if s["mode"] == "oscillatory":
        row["J_err"] = None  # J is the imposed value in oscillatory mode
    for k, v in (s.get("harmonics") or {}).items():
        row[k] = v
    fab = s.get("fabric")
    if fab:
        for q in ("xi", "xi_prime", "fn_prime", "ft_prime"):
            an = fab["anisotropy"].get(q) or {}
            row[f"fabric_{q}_a"] = an.get("a")
            row[f"fabric_{q}_theta_deg"] = an.get("theta_deg")
    return row
