"""Jamming fits (MODEL.md "Jamming fits") on a table of runs.

Per (mu_p, gamma0) group, over J' < 1e-2 (steady runs: J and mu in place of
J' and |mu*|):
    phi   = phi_c - a_phi J'^n_phi
    |mu*| = mu_c  + a_mu  J'^n_mu
    Z     = Z_c   - a_Z   J'^n_Z
Across gamma0 (per mu_p; steady runs count as gamma0 = infinity):
    |mu*|_c = mu_c^SS [1 - k_1 tanh(k_2/gamma0)]
    Z_c     = Z_c^SS  [1 - c_1 tanh(c_2/gamma0)]

Method: weighted least squares (scipy.optimize.curve_fit, trust-region with
bounds a >= 0, 0.01 <= n <= 3, k_2, c_2 > 0), weights 1/err^2 from the
per-run (or per-fit) error bars when all are finite and positive, else
unweighted. Parameter standard errors are sqrt(diag(cov)); with weights the
covariance is absolute and multiplied by chi2/dof when that exceeds 1 (the
scatter is larger than the error bars say), without weights it is scaled by
chi2/dof as usual. Initial values come from a grid over the exponent (or
k_2) with the linear parameters solved exactly. A fit needs at least
MIN_POINTS = 4 points (3 parameters + 1); with fewer it is refused with a
reason.

Over one decade of J' the free exponent is often not determined (phi hardly
moves, n runs away and phi_c with it), so every group is also fitted with the
exponent fixed at the steady-shear law's (STEADY_EXPONENTS, MODEL.md: 0.5, 0.5,
0.41): two linear parameters, at least MIN_POINTS_FIXED = 3 points; the tanh
fits are made from each set ("tanh", "tanh_steady_n").
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import curve_fit

J_MAX = 1e-2
MIN_POINTS = 4
MIN_POINTS_FIXED = 3
STEADY_EXPONENTS = {"phi": 0.5, "mu": 0.5, "Z": 0.41}
SIGNS = {"phi": -1.0, "mu": +1.0, "Z": -1.0}
NAMES = {"phi": ("phi_c", "a_phi", "n_phi"), "mu": ("mu_c", "a_mu", "n_mu"), "Z": ("Z_c", "a_Z", "n_Z")}
TANH_NAMES = {"mu": ("mu_c_SS", "k_1", "k_2"), "Z": ("Z_c_SS", "c_1", "c_2")}


def _weights(err, n):
    if err is None:
        return None
    err = np.asarray(err, dtype=float)
    if err.shape != (n,) or not np.all(np.isfinite(err)) or not np.all(err > 0):
        return None
    return err


def _finish(model, x, y, sig, p0, bounds, names):
    try:
        popt, pcov = curve_fit(model, x, y, p0=p0, sigma=sig, absolute_sigma=sig is not None,
                               bounds=bounds, maxfev=20000)
    except (RuntimeError, ValueError) as exc:
        return {"ok": False, "reason": f"fit did not converge: {exc}"}
    res = (y - model(x, *popt)) / (sig if sig is not None else 1.0)
    dof = len(x) - len(popt)
    chi2_red = float(np.sum(res ** 2) / dof)
    scaled = False
    if sig is not None and chi2_red > 1.0:
        pcov = pcov * chi2_red
        scaled = True
    perr = np.sqrt(np.diag(pcov)) if np.all(np.isfinite(pcov)) else np.full(len(popt), np.inf)
    if not np.all(np.isfinite(perr)):
        return {"ok": False, "reason": "parameters not determined by the data (singular covariance)"}
    return {
        "ok": True, "n_points": int(len(x)),
        "params": {n: float(v) for n, v in zip(names, popt)},
        "errors": {n: float(v) for n, v in zip(names, perr)},
        "chi2_red": chi2_red, "weighted": sig is not None, "errors_scaled_by_chi2": scaled,
    }


def power_fit(x, y, err=None, kind="phi", n=None):
    """y = c + s a x^n (s = -1 for phi, Z; +1 for mu) -> result dict; n given: the
    exponent fixed there (a linear fit of c and a; params and errors hold n, error 0)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    names = NAMES[kind]
    need = MIN_POINTS if n is None else MIN_POINTS_FIXED
    if len(x) < need:
        return {"ok": False, "n_points": int(len(x)),
                "reason": f"refused: {len(x)} point(s), need at least {need} for {need - 1} parameters"}
    s = SIGNS[kind]
    sig = _weights(err, len(x))
    wts = 1.0 / sig if sig is not None else np.ones_like(x)
    if n is not None:
        return _fixed_exponent_fit(x, y, sig, wts, s, n, names)
    best = None
    for n in np.linspace(0.05, 2.0, 79):
        A = np.column_stack([np.ones_like(x), s * x ** n]) * wts[:, None]
        coef, *_ = np.linalg.lstsq(A, y * wts, rcond=None)
        chi2 = float(np.sum((A @ coef - y * wts) ** 2))
        if best is None or chi2 < best[0]:
            best = (chi2, coef[0], max(coef[1], 1e-12), n)
    p0 = [best[1], best[2], best[3]]

    def model(x, c, a, n):
        return c + s * a * x ** n

    out = _finish(model, x, y, sig, p0, ([-np.inf, 0.0, 0.01], [np.inf, np.inf, 3.0]), names)
    out.setdefault("n_points", int(len(x)))
    out["J_range"] = [float(x.min()), float(x.max())]
    return out


def _fixed_exponent_fit(x, y, sig, wts, s, n, names):
    """Weighted linear least squares for c and a in y = c + s a x^n, errors as _finish's."""
    A = np.column_stack([np.ones_like(x), s * x ** n])
    Aw = A * wts[:, None]
    coef, *_ = np.linalg.lstsq(Aw, y * wts, rcond=None)
    res = Aw @ coef - y * wts
    dof = len(x) - 2
    chi2_red = float(np.sum(res ** 2) / dof)
    cov = np.linalg.pinv(Aw.T @ Aw)
    scaled = sig is None or chi2_red > 1.0
    if scaled:
        cov = cov * chi2_red
    perr = np.sqrt(np.maximum(np.diag(cov), 0.0))
    if not np.all(np.isfinite(perr)):
        return {"ok": False, "n_points": int(len(x)), "reason": "parameters not determined by the data"}
    c_name, a_name, n_name = names
    return {"ok": True, "n_points": int(len(x)), "exponent_fixed": float(n),
            "params": {c_name: float(coef[0]), a_name: float(coef[1]), n_name: float(n)},
            "errors": {c_name: float(perr[0]), a_name: float(perr[1]), n_name: 0.0},
            "chi2_red": chi2_red, "weighted": sig is not None, "errors_scaled_by_chi2": bool(sig is not None and scaled),
            "J_range": [float(x.min()), float(x.max())]}


def tanh_fit(gamma0, y, err=None, kind="mu"):
    """y = A [1 - k tanh(q/gamma0)], gamma0 may be inf (steady)."""
    g, y = np.asarray(gamma0, float), np.asarray(y, float)
    names = TANH_NAMES[kind]
    if len(g) < MIN_POINTS:
        return {"ok": False, "n_points": int(len(g)),
                "reason": f"refused: {len(g)} gamma0 value(s) with a fitted {names[0][:-3]}, need at least {MIN_POINTS}"}
    sig = _weights(err, len(g))
    u = np.where(np.isinf(g), 0.0, 1.0 / g)   # 1/gamma0; steady (gamma0 = inf) -> 0
    wts = 1.0 / sig if sig is not None else np.ones_like(u)
    best = None
    for q in np.logspace(-3, 3, 121):
        t = np.tanh(q * u)
        A = np.column_stack([np.ones_like(u), -t]) * wts[:, None]
        coef, *_ = np.linalg.lstsq(A, y * wts, rcond=None)
        chi2 = float(np.sum((A @ coef - y * wts) ** 2))
        if best is None or chi2 < best[0]:
            best = (chi2, coef[0], coef[1] / coef[0] if coef[0] != 0 else 0.0, q)
    p0 = [best[1], best[2], best[3]]

    def model(u, A, k, q):
        return A * (1.0 - k * np.tanh(q * u))

    out = _finish(model, u, y, sig, p0, ([-np.inf, -np.inf, 1e-6], [np.inf, np.inf, np.inf]), names)
    out.setdefault("n_points", int(len(g)))
    return out


def _num(v):
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) else None


def fit_table(rows, include_unsteady=False):
    """rows: dicts as written by `table`. -> JSON-ready result."""
    excluded = []
    groups = {}
    for row in rows:
        name = row.get("run") or row.get("file")
        if row.get("steady_state") is not True and not include_unsteady:
            excluded.append({"run": name, "reason": "steady_state is not true"})
            continue
        mode = row.get("mode")
        if mode == "oscillatory":
            xk, mk = "J_prime", "mu_abs"
        elif mode == "steady":
            xk, mk = "J", "mu"
        else:
            excluded.append({"run": name, "reason": f"unknown mode {mode!r}"})
            continue
        mu_p, g0 = _num(row.get("mu_p")), _num(row.get("gamma0"))
        if mu_p is None or g0 is None:
            excluded.append({"run": name, "reason": "no mu_p or gamma0"})
            continue
        x = _num(row.get(xk))
        if x is None or x <= 0:
            excluded.append({"run": name, "reason": f"no positive {xk}"})
            continue
        if x >= J_MAX:
            continue  # outside the low-J' branch; not an exclusion worth reporting
        key = (mu_p, g0 if mode == "oscillatory" else 0.0, mode)
        groups.setdefault(key, []).append({
            "x": x,
            "phi": (_num(row.get("phi")), _num(row.get("phi_err"))),
            "mu": (_num(row.get(mk)), _num(row.get(mk + "_err"))),
            "Z": (_num(row.get("Z")), _num(row.get("Z_err"))),
        })

    out_groups = []
    for (mu_p, g0, mode), pts in sorted(groups.items()):
        fits, fixed = {}, {}
        for kind in ("phi", "mu", "Z"):
            sel = [(p["x"], p[kind][0], p[kind][1]) for p in pts if p[kind][0] is not None]
            x = [s[0] for s in sel]
            y = [s[1] for s in sel]
            e = [s[2] if s[2] is not None else float("nan") for s in sel]
            fits[kind] = power_fit(x, y, e, kind)
            fixed[kind] = power_fit(x, y, e, kind, n=STEADY_EXPONENTS[kind])
        out_groups.append({"mu_p": mu_p, "gamma0": g0, "mode": mode, "n_runs": len(pts), "fits": fits,
                           "fits_steady_n": fixed})

    tanh = {variant: _tanh_fits(out_groups, variant) for variant in ("fits", "fits_steady_n")}
    n_ok = sum(f["ok"] for g in out_groups for f in g["fits"].values()) + \
        sum(t[k]["ok"] for t in tanh["fits"] for k in ("mu", "Z"))
    return {"J_max": J_MAX, "min_points": MIN_POINTS, "groups": out_groups, "tanh": tanh["fits"],
            "tanh_steady_n": tanh["fits_steady_n"], "steady_exponents": STEADY_EXPONENTS,
            "excluded": excluded, "n_fits_ok": n_ok}


def _tanh_fits(out_groups, variant):
    """The tanh fits across gamma0 of each mu_p from the groups' fits of one variant."""
    tanh = []
    for mu_p in sorted({g["mu_p"] for g in out_groups}):
        res = {"mu_p": mu_p}
        for kind, pname in (("mu", "mu_c"), ("Z", "Z_c")):
            gs = [g for g in out_groups if g["mu_p"] == mu_p and g[variant][kind]["ok"]]
            g0 = [g["gamma0"] if g["mode"] == "oscillatory" else math.inf for g in gs]
            y = [g[variant][kind]["params"][pname] for g in gs]
            e = [g[variant][kind]["errors"][pname] for g in gs]
            r = tanh_fit(g0, y, e, kind)
            r["gamma0"] = [None if math.isinf(v) else v for v in g0]
            res[kind] = r
        tanh.append(res)
    return tanh
