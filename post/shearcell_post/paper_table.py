"""`paper`'s table: every point and every fit next to MODEL.md's published
values (published.py), with the deviation in units of the combined error,

    dev = (value - published) / sqrt(err^2 + err_published^2),

left empty where neither has an error (or there is no published value).
Published point values (the steady laws at the point's J') apply to mu_p =
0.4, gamma_0 >= 1 and steady shear, J' < 1e-2 (the range they were fitted
in); the J' error is not propagated into the law's value.

For an oscillatory point the structure (phi, Z) is also compared with the
quasi-steady law: the steady law at the instantaneous J(t) = eta_f |gdot|/P(t),
averaged over the record's last periods with the structure's own weights
(|gdot| + |omega gamma|, MODEL.md), against the point's average over its
whole window. phi(t) follows J(t) within a cycle, and those weights count the
slow reversals as much as the fastest shearing while J' weights by |gdot|, so
the law at J' is not what a packing following the steady law through the
cycle would average to (docs/paper.md, "phi at large amplitude").

Files: paper-table.md (readable Markdown, for docs/paper.md),
paper-table.csv (one row per point), paper-fits.csv (one row per fitted
parameter).
"""

from __future__ import annotations

import csv
import math
import os

import numpy as np

from . import published
from .averages import ETA_F, structure_weights
from .fabric import FOLDS, fold_amplitudes
from .io import _fmt as csv_fmt
from .paper import FABRIC_GAMMA0, same

OBS = ("J_prime", "eta_abs", "eta_prime", "eta_dprime", "mu_abs", "mu_prime", "mu_dprime",
       "phi", "Z", "Z_s", "chi_s")
LAW_OF = {"mu": "mu_abs", "phi": "phi", "Z": "Z"}


def deviation(v, e, pub, pub_e=None):
    if v is None or pub is None:
        return None
    comb = math.hypot(e or 0.0, pub_e or 0.0)
    return (v - pub) / comb if comb > 0 else None


def fmt_pm(v, e=None):
    """value +- error, the error to 2 significant digits."""
    if v is None:
        return "—"
    if not isinstance(e, (int, float)) or not e > 0 or not math.isfinite(e):
        return f"{v:.4g}"
    if v != 0 and e < 1e-6 * abs(v):  # an error below the printed digits (e.g. an exact ratio)
        return f"{v:.6g} ± {e:.1g}"
    if v != 0 and abs(v) < 1e-2:
        p = math.floor(math.log10(abs(v)))
        m, me = v / 10 ** p, e / 10 ** p
        d = max(0, 1 - math.floor(math.log10(me))) if me > 0 else 3
        return f"({m:.{d}f} ± {me:.{d}f})e{p}"
    d = max(0, 1 - math.floor(math.log10(e)))
    return f"{v:.{d}f} ± {e:.{d}f}"


def fmt_dev(d):
    if d is None:
        return "—"
    s = f"{d:+.1f}"
    return f"**{s}**" if abs(d) > 3 else s


def _g0(g0):
    return "steady" if g0 is None else f"{g0:g}"


def point_published(r):
    """{kind: (published value at the point's J', error)} where it applies."""
    x = r.x
    if not same(r.mu_p, published.MU_P) or x is None or not 0 < x < published.J_MAX:
        return {}
    if r.g0 is not None and r.g0 < published.COX_MERZ_GAMMA0:
        return {}
    return {k: (float(published.steady_law(k, x)), None) for k in LAW_OF}


QUASI_STEADY = ("phi", "Z")


def quasi_steady(r):
    """{kind: the steady law averaged over the record's time series at J(t)} (phi, Z), where
    it applies (as point_published) and the record has its time series."""
    ts = r.ts() if r.g0 is not None and point_published(r) else None
    if ts is None:
        return {}
    w = structure_weights(ts["gdot"], ts["gamma"], float(r.rec["omega"]))
    with np.errstate(divide="ignore", invalid="ignore"):
        J = ETA_F * np.abs(ts["gdot"]) / ts["P"]
    if not (np.all(np.isfinite(J)) and np.all(J >= 0) and w.sum() > 0):
        return {}
    return {k: float(np.sum(published.steady_law(k, J) * w) / w.sum()) for k in QUASI_STEADY}


def point_row(r):
    s = r.rec
    row = {"name": r.name, "mu_p": r.mu_p, "mode": s["mode"], "gamma0": _g0(r.g0)}
    for q in OBS:
        v, e = r.val(q)
        row[q], row[q + "_err"] = v, e
    eq = s.get("equilibration") or {}
    cost = s.get("cost") or {}
    start = eq.get("start_from") or {}
    row.update({
        "steady_state": r.ok, "steady_state_reason": r.steady_reason,
        "strain_used": s.get("strain_used"), "n_periods": s.get("n_periods"),
        "pre_strain": s.get("pre_strain"), "equilibration_strain": eq.get("strain"),
        "start_from_strain": start.get("start_from_strain"),
        "wall_s": cost.get("wall_s"), "cpu_s": cost.get("cpu_s"),
    })
    pub = point_published(r)
    for k, q in LAW_OF.items():
        p = pub.get(k)
        row[f"{k}_published"] = p[0] if p else None
        row[f"{k}_dev"] = deviation(row[q], row[q + "_err"], *p) if p else None
    qs = quasi_steady(r)
    for k in QUASI_STEADY:
        row[f"{k}_quasi_steady"] = qs.get(k)
        row[f"{k}_quasi_steady_dev"] = deviation(row[LAW_OF[k]], row[LAW_OF[k] + "_err"], qs[k]) if k in qs else None
    return row


POINT_COLUMNS = (["name", "mu_p", "mode", "gamma0"] + [c for q in OBS for c in (q, q + "_err")]
                 + ["steady_state", "steady_state_reason", "strain_used", "n_periods", "pre_strain",
                    "equilibration_strain", "start_from_strain", "wall_s", "cpu_s"]
                 + [c for k in LAW_OF for c in (f"{k}_published", f"{k}_dev")]
                 + [c for k in QUASI_STEADY for c in (f"{k}_quasi_steady", f"{k}_quasi_steady_dev")])
FIT_COLUMNS = ("section", "mu_p", "gamma0", "parameter", "value", "error", "n_points", "chi2_red", "ok",
               "reason", "published", "published_err", "deviation")


def fit_rows(study):
    """Every fitted parameter (jamming fits per gamma_0, steady laws, tanh fits,
    mu'/mu'' limits) with its published counterpart."""
    rows = []

    def add(section, mu_p, g0, name, f, pub=None):
        ok = bool(f and f.get("ok"))
        v = e = None
        if ok:
            v, e = (f["params"][name], f["errors"][name]) if "params" in f else (f[name], f.get(name + "_err"))
        pv, pe = pub if pub else (None, None)
        rows.append({"section": section, "mu_p": mu_p, "gamma0": _g0(g0), "parameter": name, "value": v,
                     "error": e, "n_points": (f or {}).get("n_points"), "chi2_red": (f or {}).get("chi2_red"),
                     "ok": ok, "reason": None if ok else (f or {}).get("reason", "no steady point with J' < 1e-2"),
                     "published": pv, "published_err": pe, "deviation": deviation(v, e, pv, pe) if ok else None})

    fric = sorted({r.mu_p for r in study.records}, reverse=True)
    pub_mu = lambda mu_p: same(mu_p, published.MU_P)  # noqa: E731
    for mu_p in fric:
        for g0 in study.groups(mu_p):
            names = [("phi", "phi_c", published.phi_c), ("mu", "mu_c", published.mu_c), ("Z", "Z_c", published.Z_c)]
            if g0 is None:  # the whole steady-shear laws
                for kind in ("phi", "mu", "Z"):
                    f = study.fit(mu_p, None, kind)
                    for name in ({"phi": ("phi_c", "a_phi", "n_phi"), "mu": ("mu_c", "a_mu", "n_mu"),
                                  "Z": ("Z_c", "a_Z", "n_Z")}[kind]):
                        add("steady law", mu_p, None, name, f,
                            published.STEADY_PARAMS[name] if pub_mu(mu_p) else None)
                for kind, name, _ in names:
                    add("steady law, steady exponent", mu_p, None, name, study.fit(mu_p, None, kind, "fits_steady_n"),
                        published.STEADY_PARAMS[name] if pub_mu(mu_p) else None)
                continue
            for kind, name, pubf in names:
                add("jamming fit", mu_p, g0, name, study.fit(mu_p, g0, kind), pubf(g0) if pub_mu(mu_p) else None)
            for kind, name, pubf in names:
                add("jamming fit, steady exponent", mu_p, g0, name, study.fit(mu_p, g0, kind, "fits_steady_n"),
                    pubf(g0) if pub_mu(mu_p) else None)
            for q, short in (("mu_prime", "mu'_c"), ("mu_dprime", "mu''_c")):
                f = study.component(mu_p, g0, q)
                row_f = dict(f, params={short: f["c"]}, errors={short: f["c_err"]}) if f and f.get("ok") else f
                add("J'->0 limit", mu_p, g0, short, row_f)
        for variant, section in (("tanh", "tanh across gamma_0"),
                                 ("tanh_steady_n", "tanh across gamma_0, steady exponents")):
            for kind, names in (("mu", ("mu_c_SS", "k_1", "k_2")), ("Z", ("Z_c_SS", "c_1", "c_2"))):
                t = study.tanh(mu_p, kind, variant)
                for name in names:
                    pv = published.TANH[name] if pub_mu(mu_p) else None
                    add(section, mu_p, None, name, t, pv if pv and pv[0] is not None else None)
    for row in rows:
        if row["section"].startswith("tanh across gamma_0"):
            row["gamma0"] = "all"
    return rows


# ---------------------------------------------------------------- Markdown

def _md_table(head, rows):
    out = ["| " + " | ".join(head) + " |", "|" + "|".join(" --- " for _ in head) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def _sort_key(r):
    return (-r.mu_p, 0 if r.g0 is None else 1, -(r.g0 or 0), r.x or 0)


EQUAL_J = (2e-4, 5e-4, 1e-3, 3e-3)   # J' at which the groups are compared without a fit
EQUAL_J_QUANTITIES = ("mu_abs", "mu_dprime", "phi", "Z")
EQUAL_J_LABELS = {"mu_abs": "\\|mu*\\|", "mu_dprime": "mu''", "phi": "phi", "Z": "Z"}


def at_equal_J(recs, target, q):
    """q of a group's steady points, interpolated linearly in log J' between the two nearest that
    bracket target (None where none do: no extrapolation). -> (value, error): the two points are
    independent runs, so their errors add in quadrature with the interpolation's weights (the
    error of J' itself is not carried)."""
    pts = sorted((r.x, *r.val(q)) for r in recs if r.ok and r.x and r.x > 0 and r.val(q)[0] is not None)
    for (x0, v0, e0), (x1, v1, e1) in zip(pts, pts[1:]):
        if x0 <= target <= x1 and x1 > x0:
            w = math.log(target / x0) / math.log(x1 / x0)
            err = None if e0 is None or e1 is None else math.hypot((1 - w) * e0, w * e1)
            return (1 - w) * v0 + w * v1, err
    return None, None


def equal_J_rows(study, mu_p):
    out = []
    for g0 in study.groups(mu_p):
        recs = study.of(mu_p, g0)
        cells = [_g0(g0)]
        for t in EQUAL_J:
            for q in EQUAL_J_QUANTITIES:
                v, e = at_equal_J(recs, t, q)
                cells.append("—" if v is None else fmt_pm(v, e))
        out.append(cells)
    return out


def fabric_rows(study, mu_p, target_J, J_factor):
    """The fabric figure's points (FABRIC_GAMMA0 and steady shear, each the point nearest
    target_J within J_factor): the n-fold harmonics of xi and xi' (fabric.fold_amplitudes)."""
    out = []
    for g0 in FABRIC_GAMMA0 + (None,):
        r = study.pick(mu_p, g0, target_J, J_factor)
        fab = r.rec.get("fabric") if r is not None else None
        if not fab:
            continue
        cells = [_g0(g0), fmt_pm(r.x), "yes" if r.ok else "**no**"]
        for key in ("xi", "xi_prime"):
            if fab.get(key) is None:
                cells += ["—"] * len(FOLDS)
                continue
            h = fold_amplitudes(fab[key], fab["theta_edges"])
            cells += [f"{h[m]['a']:.3f} ({h[m]['theta_deg']:.0f}°)" for m in FOLDS]
        out.append(cells)
    return out


def markdown(study, prow, frows, target_J=3e-3, J_factor=3.0):
    L = ["# Strain-amplitude sweep: points and fits", "",
         "Generated by `shearcell-post paper` from the extract records "
         "(docs/post.md, \"The study's figures and table\"). Values ± one standard error "
         "(jackknife over periods or strain blocks; fits: curve_fit standard errors). "
         "*dev* = (value − published)/(combined error), bold where |dev| > 3; — where there is no "
         "published value or no error. Steady shear: J, mu, eta in the J', \\|mu*\\|, \\|eta*\\| columns. "
         "Points not in steady state are listed (steady = **no**) and left out of every fit.", ""]
    for mu_p in sorted({r.mu_p for r in study.records}, reverse=True):
        recs = sorted(study.of(mu_p), key=_sort_key)
        rows = {p["name"]: p for p in prow}
        L += [f"## mu_p = {mu_p:g}", "", "### Rheology", ""]
        L += _md_table(["gamma_0", "J'", "\\|eta*\\|/eta_f", "eta'/eta_f", "eta''/eta_f", "\\|mu*\\|", "mu'",
                        "mu''", "steady"],
                       [[_g0(r.g0)] + [fmt_pm(rows[r.name][q], rows[r.name][q + "_err"])
                                       for q in ("J_prime", "eta_abs", "eta_prime", "eta_dprime", "mu_abs",
                                                 "mu_prime", "mu_dprime")]
                        + ["yes" if r.ok else "**no**"] for r in recs])
        L += ["", "### Structure", ""]
        L += _md_table(["gamma_0", "J'", "phi", "Z", "Z_s", "chi_s"],
                       [[_g0(r.g0)] + [fmt_pm(rows[r.name][q], rows[r.name][q + "_err"])
                                       for q in ("J_prime", "phi", "Z", "Z_s", "chi_s")] for r in recs])
        L += ["", "### Runs: strain, equilibration, cost", "",
              "strain = absolute strain of the measured window; pre-shear = absolute strain sheared "
              "before it in this run; equilibration = the run's `equilibration_strain` attribute "
              "(automatic equilibration), chained = strain of the run it started from; wall and "
              "core seconds (wall × ranks) from the run's attempts.jsonl and the runs by hand in its "
              "run-record.txt (or run-record.txt alone).", ""]
        tw = tc = 0.0
        run_rows = []
        for r in recs:
            p = rows[r.name]
            tw += p["wall_s"] or 0.0
            tc += p["cpu_s"] or 0.0
            run_rows.append([f"`{r.name}`", _g0(r.g0), fmt_pm(p["J_prime"]), "yes" if r.ok else "**no**",
                             fmt_pm(p["strain_used"]), fmt_pm(p["pre_strain"]), fmt_pm(p["equilibration_strain"]),
                             fmt_pm(p["start_from_strain"]), fmt_pm(p["wall_s"]), fmt_pm(p["cpu_s"]),
                             (p["steady_state_reason"] or "").replace("|", "/")])
        L += _md_table(["point", "gamma_0", "J'", "steady", "strain", "pre-shear", "equilibration", "chained",
                        "wall s", "core s", "why not steady"], run_rows)
        L += ["", f"In all: {len(recs)} point(s), {tw / 3600:.3g} h wall, {tc / 3600:.3g} core-h.", ""]
        cmp_rows = []
        for r in recs:
            p = rows[r.name]
            if p["mu_published"] is None:
                continue
            cmp_rows.append([_g0(r.g0), fmt_pm(p["J_prime"])]
                            + [c for k, q in LAW_OF.items()
                               for c in (fmt_pm(p[q], p[q + "_err"]), f"{p[k + '_published']:.4g}",
                                         fmt_dev(p[k + "_dev"]))])
        if cmp_rows:
            L += ["### Against MODEL.md's steady-shear laws (gamma_0 >= 1 and steady, J' < 1e-2)", "",
                  "mu = 0.28 + 2.5 J^0.5, phi = 0.812 - 0.79 J^0.5, Z = 3.18 - 5.2 J^0.41 at the point's J'.", ""]
            L += _md_table(["gamma_0", "J'", "\\|mu*\\|", "law", "dev", "phi", "law", "dev", "Z", "law", "dev"],
                           cmp_rows)
            L.append("")
            qs_rows = [[_g0(r.g0), fmt_pm(rows[r.name]["J_prime"])]
                       + [c for k in QUASI_STEADY
                          for c in (fmt_pm(rows[r.name][LAW_OF[k]], rows[r.name][LAW_OF[k] + "_err"]),
                                    f"{rows[r.name][k + '_quasi_steady']:.4g}",
                                    fmt_dev(rows[r.name][k + "_quasi_steady_dev"]))]
                       for r in recs if rows[r.name]["phi_quasi_steady"] is not None]
            if qs_rows:
                L += ["### Structure against the quasi-steady law (oscillatory points of the table above)", "",
                      "The law at the instantaneous J(t) = eta_f \\|gdot\\|/P(t), averaged over the record's "
                      "last periods with the structure's weights \\|gdot\\| + \\|omega gamma\\| "
                      "(dev: against the point's error only).", ""]
                L += _md_table(["gamma_0", "J'", "phi", "quasi-steady", "dev", "Z", "quasi-steady", "dev"], qs_rows)
                L.append("")
        eq = equal_J_rows(study, mu_p)
        if any(c != "—" for row in eq for c in row[1:]):
            L += ["### At equal J' (no fit)", "",
                  "Each gamma_0's steady points interpolated linearly in log J' between the two that "
                  "bracket the J' (— where none do: no extrapolation); the two runs' errors in quadrature with the same weights. "
                  "Steady shear: mu at J.", ""]
            L += _md_table(["gamma_0"] + [f"{EQUAL_J_LABELS[q]} at {t:g}" for t in EQUAL_J
                                          for q in EQUAL_J_QUANTITIES], eq)
            L.append("")
        fab = fabric_rows(study, mu_p, target_J, J_factor)
        if fab:
            L += [f"### Fabric at J' ~ {target_J:g} (the fabric figure's points)", "",
                  "n-fold harmonics a_m (theta_m) of the contact-angle density, "
                  "xi ~ (1/pi) [1 + sum_m a_m cos m(theta - theta_m)] (docs/post.md): a_4 measures a "
                  "four-fold fabric, a_6 a six-fold one; xi' is taken relative to the shear direction.", ""]
            L += _md_table(["gamma_0", "J'", "steady"] + [f"xi a_{m}" for m in FOLDS]
                           + [f"xi' a_{m}" for m in FOLDS], fab)
            L.append("")
        fr = [f for f in frows if same(f["mu_p"], mu_p)]
        L += ["### Fits", "",
              "Jamming fits phi = phi_c - a J'^n, \\|mu*\\| = mu_c + a J'^n, Z = Z_c - a J'^n over the "
              "steady points with J' < 1e-2 of each gamma_0; mu'_c, mu''_c: J' -> 0 limits of "
              "c ± a J'^n; tanh fits \\|mu*\\|_c = mu_c^SS [1 - k_1 tanh(k_2/gamma_0)], "
              "Z_c = Z_c^SS [1 - c_1 tanh(c_2/gamma_0)] (steady shear as gamma_0 = infinity). "
              "\"steady exponent\": the same with n fixed at the steady law's (0.5, 0.5, 0.41; at least "
              "3 points), and the tanh fits made from those.", ""]
        L += _md_table(["fit", "gamma_0", "parameter", "value", "n", "published", "dev"],
                       [[f["section"], f["gamma0"], f["parameter"],
                         fmt_pm(f["value"], f["error"]) if f["ok"] else f"not made: {f['reason']}",
                         f["n_points"] if f["n_points"] is not None else "—",
                         fmt_pm(f["published"], f["published_err"]) if f["published"] is not None else "—",
                         fmt_dev(f["deviation"])] for f in fr])
        L.append("")
    return "\n".join(L) + "\n"


def write(study, outdir, target_J=3e-3, J_factor=3.0):
    prow = [point_row(r) for r in sorted(study.records, key=_sort_key)]
    frows = fit_rows(study)
    paths = []
    for name, cols, rows in (("paper-table.csv", POINT_COLUMNS, prow), ("paper-fits.csv", FIT_COLUMNS, frows)):
        p = os.path.join(outdir, name)
        with open(p, "w", newline="") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(cols)
            for r in rows:
                w.writerow([csv_fmt(r.get(c)) for c in cols])
        paths.append(p)
    p = os.path.join(outdir, "paper-table.md")
    with open(p, "w") as fh:
        fh.write(markdown(study, prow, frows, target_J, J_factor))
    return [p] + paths
