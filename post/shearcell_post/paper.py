"""`paper`: every figure and the table of the strain-amplitude study (MODEL.md,
"Reference results: the strain-amplitude sweep") from `extract` records.

The records are read (`load`), fitted once (`Study`: fits.fit_table for the
jamming and tanh fits, fits.power_fit for the J' -> 0 limits of mu' and
mu''), then paper_figures.FIGURES draws each figure per friction and
paper_table writes the table. Points flagged not steady are drawn with open
markers and left out of every fit (fit_table's default). A figure without
any data is listed in paper.json as "not made: no data"; one with part of
its data carries a note (on the figure, in paper.json and on stderr) naming
what is missing.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np

from . import extract, steady
from .fits import J_MAX, NAMES, SIGNS, fit_table, power_fit
from .io import BadInput
from .summary import sanitize, table_row

STUDY_GAMMA0 = (10.0, 3.3, 1.0, 0.33, 0.1, 0.033, 0.0033)
FRICTIONS = (0.4, 0.0)
LISSAJOUS_GAMMA0 = (10.0, 0.33, 0.033, 0.0033)
FABRIC_GAMMA0 = (10.0, 0.33, 0.033)
STEADY_ALIASES = {"J_prime": "J", "eta_abs": "eta", "mu_abs": "mu"}
OSC_ONLY = ("eta_prime", "eta_dprime", "mu_prime", "mu_dprime")


def same(a, b):
    """gamma0 / mu_p equality (None = steady shear)."""
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= 1e-9 * max(abs(a), abs(b), 1e-300)


def g0_label(g0, tex=True):
    if g0 is None:
        return "steady"
    return rf"$\gamma_0={g0:g}$" if tex else f"gamma_0 = {g0:g}"


class Record:
    """One point: the extract record, with accessors that treat steady runs
    (J, mu, eta) like oscillatory ones (J', |mu*|, |eta*|)."""

    def __init__(self, rec, directory):
        self.rec = rec
        self.dir = directory
        self.name = rec["extract"]["name"]
        self.mu_p = float(rec["mu_p"])
        self.steady_shear = rec["mode"] == "steady"
        self.g0 = None if self.steady_shear else float(rec["gamma0"])
        # judged again from the stored drift statistics, so that every record follows the
        # current rule (steady.recheck), whichever rule was current when it was extracted
        if rec.get("steady_checks"):
            self.ok, self.steady_reason, _ = steady.recheck(rec["steady_checks"])
        else:
            self.ok, self.steady_reason = rec.get("steady_state") is True, rec.get("steady_state_reason")
        self._ts = None

    def val(self, q):
        """-> (value, error); (None, None) where q does not apply."""
        if self.steady_shear:
            if q in OSC_ONLY:
                return None, None
            q = STEADY_ALIASES.get(q, q)
        return self.rec.get(q), self.rec.get(q + "_err")

    @property
    def x(self):
        return self.val("J_prime")[0]

    def ts(self):
        """The last periods' time series (dict of arrays), or None without the CSV."""
        if self._ts is None:
            info = self.rec.get("timeseries_csv") or {}
            path = os.path.join(self.dir, info.get("file", f"{self.name}.ts.csv"))
            self._ts = extract.read_ts(path) if os.path.isfile(path) else False
        return self._ts or None


def load(dirs, log=lambda m: None):
    """Every extract record (<name>.json) in the directories -> [Record]."""
    recs, where = [], {}
    for d in dirs:
        if not os.path.isdir(d):
            raise BadInput(f"{d}: no such directory (give directories written by `extract`)")
        for fn in sorted(os.listdir(d)):
            if not fn.endswith(".json"):
                continue
            path = os.path.join(d, fn)
            try:
                with open(path) as fh:
                    rec = json.load(fh)
            except (OSError, ValueError) as exc:
                raise BadInput(f"{path}: not readable as JSON: {exc}") from None
            ex = rec.get("extract") if isinstance(rec, dict) else None
            if not isinstance(ex, dict) or ex.get("schema") != extract.SCHEMA:
                log(f"note: {path}: not an extract record; ignored")
                continue
            if ex.get("version") != extract.VERSION:
                raise BadInput(f"{path}: extract record version {ex.get('version')!r} "
                               f"(this tool reads version {extract.VERSION})")
            r = Record(rec, d)
            if r.name in where:
                raise BadInput(f"record {r.name!r} is in both {where[r.name]} and {d}; "
                               "give each point once")
            where[r.name] = d
            recs.append(r)
    if not recs:
        raise BadInput(f"no extract record (<name>.json from `shearcell-post extract`) in {', '.join(dirs)}")
    return recs


def limit_fit(x, y, e):
    """J' -> 0 limit of y(J') by fits.power_fit: c + a J'^n and c - a J'^n are
    both tried and the one with the lower chi2/dof kept (mu' and mu'' may rise
    or fall with J')."""
    best, first = None, None
    for kind in ("mu", "phi"):
        r = power_fit(x, y, e, kind)
        first = first or r
        if r["ok"] and (best is None or r["chi2_red"] < best[1]["chi2_red"]):
            best = (kind, r)
    if best is None:
        return {"ok": False, "reason": first.get("reason"), "n_points": first.get("n_points")}
    kind, r = best
    c, a, n = NAMES[kind]
    return {"ok": True, "c": r["params"][c], "c_err": r["errors"][c], "a": r["params"][a],
            "a_err": r["errors"][a], "n": r["params"][n], "n_err": r["errors"][n], "sign": SIGNS[kind],
            "n_points": r["n_points"], "chi2_red": r["chi2_red"], "J_range": r["J_range"]}


class Study:
    """All records and their fits."""

    def __init__(self, records):
        self.records = records
        self.fits = sanitize(fit_table([self._row(r) for r in records]))
        self.components = []
        for mu_p, g0 in sorted({(r.mu_p, r.g0) for r in records if r.g0 is not None}, reverse=True):
            pts = self.fit_points(mu_p, g0)
            out = {"mu_p": mu_p, "gamma0": g0}
            for q in ("mu_prime", "mu_dprime"):
                sel = [(p.x, *p.val(q)) for p in pts if p.val(q)[0] is not None]
                e = [s[2] if s[2] is not None else math.nan for s in sel]
                out[q] = sanitize(limit_fit([s[0] for s in sel], [s[1] for s in sel], e))
            self.components.append(out)

    @staticmethod
    def _row(r):
        row = table_row(r.rec)
        row["run"] = r.name
        return row

    def of(self, mu_p, g0="any"):
        return [r for r in self.records if same(r.mu_p, mu_p) and (g0 == "any" or same(r.g0, g0))]

    def groups(self, mu_p):
        """gamma0 values present (None = steady first, then decreasing gamma0)."""
        gs = {r.g0 for r in self.of(mu_p)}
        return ([None] if None in gs else []) + sorted((g for g in gs if g is not None), reverse=True)

    def fit_points(self, mu_p, g0):
        """The points a fit of this group uses: steady state, 0 < J' < J_MAX."""
        return [r for r in self.of(mu_p, g0) if r.ok and r.x is not None and 0 < r.x < J_MAX]

    def fit(self, mu_p, g0, kind, variant="fits"):
        """variant "fits": the free exponent; "fits_steady_n": the steady law's (fits.py)."""
        for g in self.fits["groups"]:
            if same(g["mu_p"], mu_p) and ((g["mode"] == "steady") == (g0 is None)) and \
                    (g0 is None or same(g["gamma0"], g0)):
                return g[variant][kind]
        return None

    def tanh(self, mu_p, kind, variant="tanh"):
        """variant "tanh" (from the free-exponent fits) or "tanh_steady_n"."""
        for t in self.fits[variant]:
            if same(t["mu_p"], mu_p):
                return t[kind]
        return None

    def component(self, mu_p, g0, q):
        for c in self.components:
            if same(c["mu_p"], mu_p) and same(c["gamma0"], g0):
                return c[q]
        return None

    def mu_law(self, mu_p):
        """Steady-shear mu(J) for the quasi-steady prediction: MODEL.md's for
        mu_p = 0.4, else this campaign's steady fit; (function, label) or None."""
        from . import published
        if same(mu_p, published.MU_P):
            return published.mu_ref, r"$\mu(J)=0.28+2.5J^{1/2}$ (MODEL.md)"
        f = self.fit(mu_p, None, "mu")
        if f and f["ok"]:
            c, a, n = (f["params"][k] for k in NAMES["mu"])
            return (lambda J: c + a * np.asarray(J) ** n), rf"steady fit $\mu={c:.3g}+{a:.3g}J^{{{n:.2g}}}$"
        return None

    def pick(self, mu_p, g0, target, factor):
        """The point of the group nearest target in log J', if within the factor."""
        best = None
        for r in self.of(mu_p, g0):
            if r.x is None or r.x <= 0:
                continue
            d = abs(math.log(r.x / target))
            if d <= math.log(factor) + 1e-12 and (best is None or d < best[0]):
                best = (d, r)
        return best[1] if best else None

    def missing_groups(self, mu_p):
        have = self.groups(mu_p)
        miss = [g for g in STUDY_GAMMA0 if not any(same(g, h) for h in have if h is not None)]
        out = [g0_label(g, tex=False) for g in miss]
        if None not in have:
            out.append("steady shear")
        return out


def _notes_text(notes, width_in):
    import textwrap
    chars = max(40, int(width_in * 72 / 2.7))
    lines = []
    for n in notes:
        lines += textwrap.wrap(n, chars)
    if len(lines) > 8:
        lines = lines[:7] + ["... (all notes in paper.json)"]
    return "\n".join(lines)


def make(dirs, outdir, formats, ts_gamma0=(10.0, 0.33, 0.0033), target_J=3e-3, J_factor=3.0,
         log=lambda m: None):
    """Write every figure, paper-table.md/.csv, paper-fits.csv and paper.json
    into outdir. -> the paper.json content (with "files": every file written)."""
    from . import paper_figures, paper_table
    if not target_J > 0 or not J_factor >= 1:
        raise BadInput(f"--target-J {target_J!r} must be > 0 and --J-factor {J_factor!r} >= 1")
    records = load(dirs, log)
    # the study's fits pool every record of a (mu_p, gamma_0): one integrator's, never two
    schemes = {}
    for r in records:
        schemes.setdefault(r.rec.get("scheme", "overdamped"), []).append(r)
    if len(schemes) > 1:
        raise BadInput("records of more than one integrator.scheme ("
                       + "; ".join(f"{k}: {len(v)}, e.g. {v[0].dir}/{v[0].name}.json"
                                   for k, v in sorted(schemes.items()))
                       + "): the study's fits would pool them; give one scheme's directories")
    study = Study(records)
    os.makedirs(outdir, exist_ok=True)
    opts = paper_figures.Options(ts_gamma0=tuple(ts_gamma0), target_J=target_J, J_factor=J_factor)
    frictions = list(FRICTIONS) + sorted({r.mu_p for r in study.records
                                          if not any(same(r.mu_p, m) for m in FRICTIONS)}, reverse=True)
    figures, files = [], []
    for mu_p in frictions:
        for fname, func in paper_figures.FIGURES:
            stem = f"mu{mu_p:g}_{fname}"
            res = func(study, mu_p, opts) if study.of(mu_p) else None
            if res is None:
                figures.append({"name": stem, "mu_p": mu_p, "figure": fname, "made": False,
                                "status": "not made: no data"})
                log(f"note: {stem}: not made: no data")
                for fmt in paper_figures.FORMATS:  # an earlier call's figure would contradict paper.json
                    stale = os.path.join(outdir, f"{stem}.{fmt}")
                    if os.path.isfile(stale):
                        os.remove(stale)
                        log(f"note: removed {stale} (left by an earlier call; no data now)")
                continue
            fig, notes, used = res
            if notes:
                fig.text(0.0, 0.0, _notes_text(notes, fig.get_figwidth()), fontsize=5, va="top",
                         ha="left", color="0.3", transform=fig.transFigure)
                for n in notes:
                    log(f"note: {stem}: {n}")
            paths = paper_figures.save(fig, outdir, stem, formats)
            files += paths
            figures.append({"name": stem, "mu_p": mu_p, "figure": fname, "made": True, "status": "made",
                            "files": [os.path.basename(p) for p in paths], "notes": notes,
                            "points": sorted(set(used)),
                            "points_not_steady": sorted({u for u in used if not _by_name(study, u).ok})})
    files += paper_table.write(study, outdir, target_J, J_factor)
    out = {
        "schema": "shearcell-paper", "version": 1, "inputs": [os.path.normpath(d) for d in dirs],
        "options": {"formats": formats, "ts_gamma0": list(ts_gamma0), "target_J": target_J, "J_factor": J_factor},
        "points": [{"name": r.name, "mu_p": r.mu_p, "gamma0": r.g0, "J_prime": r.x, "steady_state": r.ok,
                    "steady_state_reason": r.rec.get("steady_state_reason"),
                    "in_fits": r in study.fit_points(r.mu_p, r.g0)} for r in study.records],
        "figures": figures,
        "figures_not_made": [f["name"] for f in figures if not f["made"]],
        "fits": {"jamming_and_tanh": study.fits, "mu_prime_mu_dprime_limits": study.components},
    }
    path = os.path.join(outdir, "paper.json")
    files.append(path)
    out["files"] = [os.path.basename(f) for f in files]
    with open(path, "w") as fh:
        json.dump(sanitize(out), fh, indent=1, allow_nan=False)
        fh.write("\n")
    out["files"] = files
    return out


def _by_name(study, name):
    return next(r for r in study.records if r.name == name)
