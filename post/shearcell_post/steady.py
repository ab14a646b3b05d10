"""Steady-state check (MODEL.md "Reaching steady state").

For each of H, phi and the bulk P: the window is cut into drift blocks
(half periods in oscillatory runs with an even samples_per_period, else
periods; strain windows in steady runs), the block means m_b are regressed
linearly on the block centre times t_b, and

    drift     D     = slope * T_window          (change over the window)
    drift_err s_D   = se(slope) * T_window      (OLS standard error, nb-2 dof)

The quantity drifts if |D| > t_crit * s_D with t_crit the two-sided
Student-t quantile at alpha = 0.01 and nb-2 degrees of freedom, and |D| is
above a tolerance DRIFT_TOL * |mean| (1e-4 for H and phi, 1e-3 for P: below
it the window's averages move by less than the precision they are quoted to,
and a packing that retraces itself each period, whose block errors are 1e-8,
would fail the t-test alone; docs/model.md "Automatic equilibration").
The block-average error of the mean (std(m_b)/sqrt(nb)) is reported alongside.

The bulk P matches P_ext when |<P> - P_ext| <= max(3 * err(<P>), p_tol),
p_tol = 0.01 by default (relative to P_ext = 1).

A test needs at least MIN_BLOCKS drift blocks; with fewer the run cannot be
shown to be steady and is reported steady_state = false.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

ALPHA = 0.01
MIN_BLOCKS = 4
P_Z = 3.0
P_TOL = 0.01
ROUNDING_FLOOR = 1e-10
QUANTITIES = ("H", "phi", "P")
DRIFT_TOL = {"H": 1e-4, "phi": 1e-4, "P": 1e-3}  # as EQUIL_DRIFT_TOL_* in include/equilibrate.h


def drift_test(values, times, blocks, alpha=ALPHA, rel_tol=0.0):
    """Linear drift of block means over the window; passes when its t is within the limit or
    |drift| <= rel_tol |mean|; see module docstring."""
    nb = len(blocks)
    m = np.array([values[a:b].mean() for a, b in blocks])
    t = np.array([times[a:b].mean() for a, b in blocks])
    span = float(times[-1] - times[0] + (times[1] - times[0] if len(times) > 1 else 0.0))
    mean = float(values.mean())
    out = {"mean": mean, "n_blocks": nb, "window": span}
    out["block_err"] = float(m.std(ddof=1) / np.sqrt(nb)) if nb > 1 else None
    if nb < MIN_BLOCKS:
        out.update(drift=None, drift_err=None, t_ratio=None, t_crit=None, tol=rel_tol * abs(mean), ok=False,
                   reason=f"only {nb} drift blocks (need >= {MIN_BLOCKS})")
        return out
    tc = t - t.mean()
    sxx = float(np.sum(tc ** 2))
    slope = float(np.sum(tc * (m - m.mean())) / sxx)
    resid = m - m.mean() - slope * tc
    dof = nb - 2
    se = float(np.sqrt(np.sum(resid ** 2) / dof / sxx))
    drift, drift_err = slope * span, se * span
    tcrit = float(stats.t.ppf(1.0 - alpha / 2.0, dof))
    if abs(drift) <= ROUNDING_FLOOR * max(abs(mean), 1e-300):
        ratio = 0.0
    elif drift_err == 0.0:
        ratio = float("inf")
    else:
        ratio = abs(drift) / drift_err
    out.update(drift=drift, drift_err=drift_err, t_ratio=ratio, t_crit=tcrit)
    out.update(drift_verdict(out, rel_tol))
    return out


def drift_verdict(st, rel_tol):
    """The drift rule on drift_test's statistics -> {"tol", "ok", "reason"}: a drift passes when its
    t is within the limit or |drift| <= tol = rel_tol |mean|. Kept apart from the statistics so that
    a record written under an earlier rule can be judged again from what it stored (recheck)."""
    mean = st["mean"]
    tol = rel_tol * abs(mean)
    if st.get("drift") is None:
        return {"tol": tol, "ok": False, "reason": st.get("reason") or "no drift statistics"}
    drift, tcrit = st["drift"], st["t_crit"]
    ratio = float("inf") if st.get("t_ratio") is None else st["t_ratio"]  # JSON stores inf as null
    ok = ratio <= tcrit or abs(drift) <= tol
    return {"tol": tol, "ok": bool(ok), "reason": None if ok else
            f"drift {drift:+.3g} over the window ({abs(drift) / max(abs(mean), 1e-300) * 100:.2g}% of the mean, "
            f"tolerance {rel_tol * 100:.2g}%) is {ratio:.3g} x its error {st['drift_err']:.2g} (limit {tcrit:.3g})"}


def pressure_test(mean_p, err_p, p_ext=1.0, z=P_Z, tol=P_TOL):
    dev = mean_p - p_ext
    if err_p is None or not np.isfinite(err_p):
        return {"mean": mean_p, "err": None, "deviation": dev, "limit": None, "ok": False,
                "reason": f"bulk P = {mean_p:.4g}: no error bar (too few blocks) to compare with P_ext"}
    limit = max(z * err_p, tol * p_ext)
    ok = abs(dev) <= limit
    return {"mean": mean_p, "err": err_p, "deviation": dev, "limit": limit, "ok": bool(ok),
            "reason": None if ok else
            f"bulk P = {mean_p:.4g} +- {err_p:.2g} differs from P_ext = {p_ext:g} by "
            f"{dev:+.3g} (limit {limit:.2g})"}


def steady_state(run, win, p_tol=P_TOL, alpha=ALPHA):
    """-> (steady_state: bool, reason: str | None, checks: dict)."""
    r = win.rows
    times = run.data["time"][r]
    checks = {q: drift_test(run.data[q][r], times, win.drift_blocks, alpha=alpha, rel_tol=DRIFT_TOL[q])
              for q in QUANTITIES}
    checks["P_ext_match"] = pressure_test(checks["P"]["mean"], checks["P"]["block_err"], tol=p_tol)
    return verdict(checks)


def verdict(checks):
    """-> (steady_state, reason, checks) from the checks' statistics under the current rule."""
    reasons = [f"{q}: {checks[q]['reason']}" for q in QUANTITIES if not checks[q]["ok"]]
    if not checks["P_ext_match"]["ok"]:
        reasons.append(checks["P_ext_match"]["reason"])
    return not reasons, ("; ".join(reasons) or None), checks


def recheck(checks):
    """A record's stored steady_checks judged again under the current drift rule (DRIFT_TOL),
    the statistics unchanged -> (steady_state, reason, checks). Records extracted before the
    tolerance (session 17) store the same statistics, so they follow the same rule as new ones."""
    checks = {k: dict(v) for k, v in checks.items()}
    for q in QUANTITIES:
        checks[q].update(drift_verdict(checks[q], DRIFT_TOL[q]))
    return verdict(checks)
