"""The figures of the strain-amplitude study (`paper`), one friction at a time.

Each function takes (Study, mu_p, Options) and returns None when it has no
data at all, else (figure, notes, names of the points drawn). Filled markers:
points in steady state (the ones the fits use); open markers: points flagged
not steady (never in a fit). Colours follow gamma_0 (steady shear: black).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from . import published  # noqa: E402
from .fits import J_MAX, NAMES, SIGNS, TANH_NAMES  # noqa: E402
from .paper import FABRIC_GAMMA0, LISSAJOUS_GAMMA0, STUDY_GAMMA0, g0_label, same  # noqa: E402
from .plots import MARKERS, RC, WIDTH  # noqa: E402

JP_LABEL = r"$J'$ (steady: $J$)"
FORMATS = ("png", "pdf", "svg")


@dataclass
class Options:
    ts_gamma0: tuple = (10.0, 0.33, 0.0033)
    target_J: float = 3e-3
    J_factor: float = 3.0


def save(fig, outdir, stem, formats):
    paths = []
    for fmt in formats:
        p = os.path.join(outdir, f"{stem}.{fmt}")
        # no creation date in a PDF: the same records give the same bytes
        fig.savefig(p, format=fmt, bbox_inches="tight", pad_inches=0.03,
                    metadata={"CreationDate": None} if fmt == "pdf" else None)
        paths.append(p)
    plt.close(fig)
    return paths


def style(g0):
    """(colour, marker) of a gamma_0 (None = steady shear)."""
    if g0 is None:
        return "k", "s"
    for i, g in enumerate(STUDY_GAMMA0):
        if same(g, g0):
            return plt.cm.viridis(i / (len(STUDY_GAMMA0) - 1) * 0.9), MARKERS[i % len(MARKERS)]
    h = int(abs(math.log10(g0)) * 1000) % 10
    return f"C{h}", MARKERS[(h + 3) % len(MARKERS)]


class Legend:
    """Handles per group plus one 'not steady' entry when open markers were drawn."""

    def __init__(self):
        self.handles, self.labels, self.unsteady = [], [], False

    def add(self, h, label):
        if label not in self.labels:
            self.handles.append(h)
            self.labels.append(label)

    def draw(self, ax, **kw):
        hs, ls = list(self.handles), list(self.labels)
        if self.unsteady:
            hs.append(Line2D([], [], ls="", marker="o", mfc="none", mec="0.3"))
            ls.append("open: not steady")
        if hs:
            ax.legend(hs, ls, fontsize=5.5, handlelength=1.2, **kw)


def points(ax, recs, g0, xq, yq, leg, xfun=None, yfun=None, label=None):
    """Draw the points of one group; -> number drawn."""
    col, mk = style(g0)
    n = 0
    for ok in (True, False):
        xs, ys, es = [], [], []
        for r in recs:
            if r.ok != ok:
                continue
            x = xfun(r) if xfun else r.val(xq)[0]
            y, e = (yfun(r), None) if yfun else r.val(yq)
            if x is None or y is None or not (x > 0 if xq != "phi" else True):
                continue
            xs.append(x)
            ys.append(y)
            es.append(e if isinstance(e, (int, float)) else 0.0)
        if not xs:
            continue
        o = np.argsort(xs)
        h = ax.errorbar(np.array(xs)[o], np.array(ys)[o], yerr=np.array(es)[o], ls="", marker=mk,
                        color=col, mfc=col if ok else "none", mec=col, capsize=1.2, elinewidth=0.5,
                        markersize=3.2)
        leg.add(h, label or g0_label(g0))
        leg.unsteady |= not ok
        n += len(xs)
    return n


def fit_curve(ax, f, kind, g0, lw=0.7):
    """Power-law fit c +- a J'^n over its J' range (to J_MAX)."""
    if not f or not f.get("ok"):
        return
    c, a, n = (f["params"][k] for k in NAMES[kind])
    lo = f.get("J_range", [1e-4])[0] / 1.5
    J = np.logspace(math.log10(lo), math.log10(J_MAX), 60)
    ax.plot(J, c + SIGNS[kind] * a * J ** n, color=style(g0)[0], lw=lw, ls="-")


def limit_curve(ax, f, g0):
    if not f or not f.get("ok"):
        return
    J = np.logspace(math.log10(f["J_range"][0] / 1.5), math.log10(J_MAX), 60)
    ax.plot(J, f["c"] + f["sign"] * f["a"] * J ** f["n"], color=style(g0)[0], lw=0.7)


def group_notes(study, mu_p, fit_kinds=(), tanh_kind=None):
    notes = []
    miss = study.missing_groups(mu_p)
    if miss:
        notes.append("no data for " + ", ".join(miss))
    bad = [r for r in study.of(mu_p) if not r.ok]
    if bad:
        notes.append(f"{len(bad)} point(s) not steady (open markers), left out of the fits: "
                     + ", ".join(r.name for r in bad))
    for g0 in study.groups(mu_p):
        for kind in fit_kinds:
            f = study.fit(mu_p, g0, kind)
            if f is None:
                n = len(study.fit_points(mu_p, g0))
                notes.append(f"{g0_label(g0, False)}: {kind} fit not made: {n} steady point(s) with "
                             f"J' < {J_MAX:g} (a fit needs 4)")
            elif not f["ok"]:
                notes.append(f"{g0_label(g0, False)}: {kind} fit {f['reason']}")
    if tanh_kind:
        t = study.tanh(mu_p, tanh_kind)
        if t is None or not t["ok"]:
            notes.append(f"tanh fit of {tanh_kind}_c across gamma_0 not made: "
                         + (t["reason"] if t else "no group with a jamming fit"))
    return notes


def _log(ax):
    """Log x axis; a single x value gets a factor-2 margin (a degenerate range breaks the layout)."""
    ax.set_xscale("log")
    lo, hi = ax.get_xlim()
    if not hi > lo * 1.05:
        ax.set_xlim(lo / 2, hi * 2)


def _log_x(ax, xlabel=JP_LABEL):
    _log(ax)
    ax.set_xlabel(xlabel)


def _title(ax, mu_p):
    ax.set_title(rf"$\mu_p={mu_p:g}$", fontsize=7)


def _pick_notes(study, mu_p, opts, targets, what):
    picks, notes = [], []
    for g0 in targets:
        r = study.pick(mu_p, g0, opts.target_J, opts.J_factor)
        if r is not None and what == "ts" and r.ts() is None:
            notes.append(f"{g0_label(g0, False)}: {r.name} has no time-series CSV")
            r = None
        if r is None and not any(n.startswith(g0_label(g0, False) + ":") for n in notes):
            notes.append(f"{g0_label(g0, False)}: no point with J' within a factor {opts.J_factor:g} "
                         f"of {opts.target_J:g}")
        picks.append((g0, r))
    return picks, notes


def _pick_label(r):
    s = rf"{g0_label(r.g0)}, $J'={r.x:.2g}$"
    return s + (" (not steady)" if not r.ok else "")


# ---------------------------------------------------------------- per-point figures

def fig_timeseries(study, mu_p, opts):
    picks, notes = _pick_notes(study, mu_p, opts, opts.ts_gamma0, "ts")
    if all(r is None for _, r in picks):
        return None
    with plt.rc_context(RC):
        fig, axs = plt.subplots(len(picks), 1, figsize=(WIDTH, 1.35 * len(picks) + 0.3), squeeze=False)
        for ax, (g0, r) in zip(axs[:, 0], picks):
            if r is None:
                ax.text(0.5, 0.5, f"{g0_label(g0)}: no data", ha="center", va="center", transform=ax.transAxes)
                ax.set_axis_off()
                continue
            ts, s = r.ts(), r.rec
            T = 2 * math.pi / s["omega"]
            t = (ts["time"] - ts["time"][0]) / T
            scale = (s.get("eta_abs") or 0) * s["gdot0"] or max(np.max(np.abs(ts["sigma_xy"])), 1e-300)
            ax.plot(t, ts["sigma_xy"] / scale, color="C0", label=r"$\sigma/(|\eta^*|\dot\gamma_0)$")
            ax.plot(t, ts["gdot"] / s["gdot0"], color="C1", ls="--", label=r"$\dot\gamma/\dot\gamma_0$")
            ax.plot(t, ts["gamma"] / s["gamma0"], color="C2", ls=":", label=r"$\gamma/\gamma_0$")
            ax.set_ylim(-1.9, 2.3)
            ax.set_ylabel("signal")
            ax.text(0.01, 0.97, _pick_label(r), transform=ax.transAxes, va="top", fontsize=6,
                    color="k" if r.ok else "C3")
        axs[-1, 0].set_xlabel(r"$t/T$ (last periods of the window)")
        first = next(ax for ax, (_, r) in zip(axs[:, 0], picks) if r is not None)
        first.legend(loc="upper right", ncol=3, fontsize=5.5)
        _title(axs[0, 0], mu_p)
        fig.tight_layout(pad=0.3)
    return fig, notes, [r.name for _, r in picks if r]


def _phase_average(r):
    ts, spp = r.ts(), int(r.rec["samples_per_period"])
    k = len(ts["time"]) // spp
    return {c: v[: k * spp].reshape(k, spp).mean(axis=0) for c, v in ts.items()}


def fig_lissajous(study, mu_p, opts):
    picks, notes = _pick_notes(study, mu_p, opts, LISSAJOUS_GAMMA0, "ts")
    if all(r is None for _, r in picks):
        return None
    law = study.mu_law(mu_p)
    if law is None:
        notes.append(f"no steady-shear mu(J) for mu_p = {mu_p:g} (no steady fit in these records): "
                     "no quasi-steady prediction")
    close = lambda x: np.append(x, x[0])  # noqa: E731
    with plt.rc_context(RC):
        fig, axs = plt.subplots(2, len(picks), figsize=(2 * WIDTH, 3.3), squeeze=False)
        for j, (g0, r) in enumerate(picks):
            if r is None:
                for i in range(2):
                    axs[i, j].text(0.5, 0.5, f"{g0_label(g0)}\nno data", ha="center", va="center",
                                   transform=axs[i, j].transAxes)
                    axs[i, j].set_axis_off()
                continue
            s, p = r.rec, _phase_average(r)
            scale = (s.get("eta_abs") or 0) * s["gdot0"] or max(np.max(np.abs(p["sigma_xy"])), 1e-300)
            pred = None
            if law is not None:
                P = np.clip(p["P"], 0.0, None)
                with np.errstate(divide="ignore", invalid="ignore"):
                    Jt = np.where(P > 0, np.abs(p["gdot"]) / np.where(P > 0, P, 1.0), 0.0)
                pred = np.sign(p["gdot"]) * law[0](Jt) * P
            for i, (xk, x0, xl) in enumerate((("gdot", s["gdot0"], r"$\dot\gamma/\dot\gamma_0$"),
                                              ("gamma", s["gamma0"], r"$\gamma/\gamma_0$"))):
                ax = axs[i, j]
                ax.plot(close(p[xk] / x0), close(p["sigma_xy"] / scale), color="C0",
                        ls="-" if r.ok else "--", label="simulation" + ("" if r.ok else " (not steady)"))
                if pred is not None:
                    ax.plot(close(p[xk] / x0), close(pred / scale), color="k", ls=":", lw=0.8, label=law[1])
                ax.axhline(0, color="0.85", lw=0.5, zorder=0)
                ax.axvline(0, color="0.85", lw=0.5, zorder=0)
                ax.set_xlabel(xl)
                if j == 0:
                    ax.set_ylabel(r"$\sigma/(|\eta^*|\dot\gamma_0)$")
            axs[0, j].set_title(_pick_label(r), fontsize=6, color="k" if r.ok else "C3")
        axs[0, next(j for j, (_, r) in enumerate(picks) if r)].legend(fontsize=5, loc="upper left", frameon=True,
                                                                       framealpha=0.85, edgecolor="none")
        fig.suptitle(rf"Lissajous curves, $\mu_p={mu_p:g}$", fontsize=7)
        fig.tight_layout(pad=0.3)
    return fig, notes, [r.name for _, r in picks if r]


def fig_fabric(study, mu_p, opts):
    picks, notes = _pick_notes(study, mu_p, opts, FABRIC_GAMMA0 + (None,), "fabric")
    for g0, r in picks:
        if r is not None and not r.rec.get("fabric"):
            notes.append(f"{r.name}: no fabric in the record")
    picks = [(g0, r if r is not None and r.rec.get("fabric") else None) for g0, r in picks]
    if all(r is None for _, r in picks):
        return None
    with plt.rc_context(RC):
        fig, axs = plt.subplots(1, 2, figsize=(1.5 * WIDTH, 3.0), subplot_kw={"projection": "polar"})
        for g0, r in picks:
            if r is None:
                continue
            fab = r.rec["fabric"]
            th = np.asarray(fab["theta"])
            full = np.concatenate([th, th + np.pi, th[:1] + 2 * np.pi])
            col = style(g0)[0]
            for ax, key in zip(axs, ("xi", "xi_prime")):
                v = fab.get(key)
                if v is None:
                    continue
                v = np.asarray(v)
                ax.plot(full, np.concatenate([v, v, v[:1]]), color=col, ls="-" if r.ok else "--",
                        label=_pick_label(r))
        for ax, t in zip(axs, (r"$\xi(\theta)$", r"$\xi'(\theta)$")):
            ax.set_title(t, pad=6, fontsize=7)
            ax.set_thetagrids(range(0, 360, 45), fontsize=5)
            ax.tick_params(axis="y", labelsize=5)
        axs[0].legend(loc="upper center", bbox_to_anchor=(1.15, -0.2), fontsize=5.5, ncol=2)
        fig.suptitle(rf"contact fabric at $J'\approx{opts.target_J:g}$, $\mu_p={mu_p:g}$", fontsize=7)
        fig.tight_layout(pad=0.3)
    return fig, notes, [r.name for _, r in picks if r]


# ---------------------------------------------------------------- across points

def _all_points(ax, study, mu_p, xq, yq, leg, groups=None, **kw):
    n = 0
    for g0 in (groups if groups is not None else study.groups(mu_p)):
        n += points(ax, study.of(mu_p, g0), g0, xq, yq, leg, **kw)
    return n


def _c_panel(ax, study, mu_p, get, ylabel, get_free=None):
    """A J' -> 0 limit against gamma_0 (steady shear: a band at the right). With get_free, get
    is the fit with the steady exponents (filled, the axis scaled to it) and get_free the
    free-exponent fit (open, shifted right by 15 %; its error bars may leave the axis)."""
    n, ys = 0, []
    for g0 in study.groups(mu_p):
        v = get(g0)
        if v is None:
            continue
        y, e = v
        col, mk = style(g0)
        if g0 is None:
            ax.axhspan(y - (e or 0), y + (e or 0), color="0.85", zorder=0)
            ax.axhline(y, color="k", lw=0.7, label="steady shear")
        else:
            ax.errorbar([g0], [y], yerr=[e or 0], marker=mk, color=col, ls="", capsize=1.2, markersize=3.2)
        ys += [y - (e or 0), y + (e or 0)]
        n += 1
    if get_free is not None:
        first = True
        for g0 in study.groups(mu_p):
            v = get_free(g0) if g0 is not None else None
            if v is None:
                continue
            col, mk = style(g0)
            ax.errorbar([g0 * 1.15], [v[0]], yerr=[v[1] or 0], marker=mk, color=col, mfc="none", ls="",
                        capsize=1.0, markersize=3.0, alpha=0.6, lw=0.6,
                        label="free exponent (open)" if first else None)
            first = False
        if ys:
            lo, hi = min(ys), max(ys)
            pad = 0.25 * (hi - lo) + 1e-3 * max(abs(lo), abs(hi))
            ax.set_ylim(lo - pad, hi + pad)
    _log(ax)
    ax.set_xlabel(r"$\gamma_0$")
    ax.set_ylabel(ylabel)
    if n == 0:
        ax.text(0.5, 0.5, "no fit (see notes)", ha="center", va="center", transform=ax.transAxes, fontsize=6)
    return n


def _fit_param(study, mu_p, kind, name, variant="fits"):
    def get(g0):
        f = study.fit(mu_p, g0, kind, variant)
        return (f["params"][name], f["errors"][name]) if f and f["ok"] else None
    return get


def _tanh_curve(ax, t, label, **kw):
    g = np.logspace(-3.5, 2, 120)
    A, k, q = t
    ax.plot(g, A * (1 - k * np.tanh(q / g)), label=label, **kw)


def _campaign_tanh(ax, study, mu_p, kind):
    """The tanh fits across gamma_0 of the steady-exponent y_c (solid) and the free ones (dotted)."""
    for variant, label, ls in (("tanh_steady_n", "tanh fit (steady exponents)", "-"),
                               ("tanh", "tanh fit (free exponents)", ":")):
        t = study.tanh(mu_p, kind, variant)
        if t and t["ok"]:
            _tanh_curve(ax, [t["params"][k] for k in TANH_NAMES[kind]], label, color="C3", lw=0.8, ls=ls)


def _steady_fit_curve(study, mu_p, kind):
    """This campaign's steady-shear law (J, y) where fitted, for mu_p without a published one."""
    f = study.fit(mu_p, None, kind)
    if not f or not f["ok"]:
        return None
    c, a, n = (f["params"][k] for k in NAMES[kind])
    J = np.logspace(-5, -2, 80)
    return J, c + SIGNS[kind] * a * J ** n


def _reference(ax, study, mu_p, kind):
    if same(mu_p, published.MU_P):
        J = np.logspace(-5, -2, 80)
        ax.plot(J, published.steady_law(kind, J), "k--", lw=0.7, label="steady law (MODEL.md)")
    else:
        c = _steady_fit_curve(study, mu_p, kind)
        if c is not None:
            ax.plot(*c, "k--", lw=0.7, label="steady fit (this campaign)")


def fig_eta_phi(study, mu_p, opts):
    with plt.rc_context(RC):
        fig, ax = plt.subplots(figsize=(WIDTH, 2.6))
        leg = Legend()
        if not _all_points(ax, study, mu_p, "phi", "eta_abs", leg, xfun=lambda r: r.val("phi")[0]):
            plt.close(fig)
            return None
        if same(mu_p, published.MU_P):
            phi = np.linspace(0.70, published.ETA_LAW["phi_c"] - 2e-3, 200)
            ax.plot(phi, published.eta_law(phi), "k--", lw=0.7, label="steady viscosity law (MODEL.md)")
        else:
            cm, cp = _steady_fit_curve(study, mu_p, "mu"), _steady_fit_curve(study, mu_p, "phi")
            if cm is not None and cp is not None:
                ax.plot(cp[1], cm[1] / cm[0], "k--", lw=0.7, label=r"steady fits $\mu(J)/J$ vs $\phi(J)$")
        h, lab = ax.get_legend_handles_labels()
        for hh, ll in zip(h, lab):
            leg.add(hh, ll)
        ax.set_yscale("log")
        ax.set_xlabel(r"$\phi$")
        ax.set_ylabel(r"$|\eta^*|/\eta_f$ (steady: $\eta/\eta_f$)")
        leg.draw(ax, loc="upper left")
        _title(ax, mu_p)
        fig.tight_layout(pad=0.3)
    return fig, group_notes(study, mu_p), [r.name for r in study.of(mu_p)]


def _jamming_figure(study, mu_p, kind, yq, ylab, clab, c_published, zoom=False, tanh_kind=None):
    """y(J') with the reference law and power fits, [a zoom near jamming,] and y_c(gamma_0)."""
    npan = 3 if zoom else 2
    with plt.rc_context(RC):
        fig, axs = plt.subplots(npan, 1, figsize=(WIDTH, 2.0 * npan + 0.2))
        leg = Legend()
        if not _all_points(axs[0], study, mu_p, "J_prime", yq, leg):
            plt.close(fig)
            return None
        _reference(axs[0], study, mu_p, kind)
        for g0 in study.groups(mu_p):
            fit_curve(axs[0], study.fit(mu_p, g0, kind), kind, g0)
        _log_x(axs[0])
        axs[0].set_ylabel(ylab)
        h, lab = axs[0].get_legend_handles_labels()
        for hh, ll in zip(h, lab):
            leg.add(hh, ll)
        leg.draw(axs[0])
        _title(axs[0], mu_p)
        if zoom:
            ax = axs[1]
            zl = Legend()
            for g0 in study.groups(mu_p):
                near = [r for r in study.of(mu_p, g0) if r.x is not None and r.x < 1.5 * J_MAX]
                points(ax, near, g0, "J_prime", yq, zl)
                fit_curve(ax, study.fit(mu_p, g0, kind), kind, g0)
            _log_x(ax)
            ax.set_xlim(right=1.5 * J_MAX)
            ax.set_ylabel(ylab + r" ($J'<10^{-2}$: fits)")
        ax = axs[-1]
        _c_panel(ax, study, mu_p, _fit_param(study, mu_p, kind, NAMES[kind][0], "fits_steady_n"),
                 clab + " (steady exponents)", get_free=_fit_param(study, mu_p, kind, NAMES[kind][0]))
        if tanh_kind:
            _campaign_tanh(ax, study, mu_p, tanh_kind)
        if same(mu_p, published.MU_P):
            c_published(ax)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=5.5)
        fig.tight_layout(pad=0.3)
    notes = group_notes(study, mu_p, fit_kinds=(kind,), tanh_kind=tanh_kind)
    return fig, notes, [r.name for r in study.of(mu_p)]


def _phi_c_published(ax):
    ax.plot([0.33, 10], [0.812, 0.812], color="0.4", ls="--", lw=0.8, label=r"MODEL.md $\phi_c$")
    ax.plot([0.0033, 0.05], [0.835, 0.835], color="0.4", ls="--", lw=0.8)


def _mu_c_published(ax):
    t = published.TANH
    _tanh_curve(ax, (t["mu_c_SS"][0], t["k_1"][0], t["k_2"][0]), "MODEL.md tanh law", color="0.4",
                ls="--", lw=0.8)


def _Z_c_published(ax):
    ax.axhline(published.TANH["Z_c_SS"][0], color="0.4", ls="--", lw=0.8, label=r"MODEL.md $Z_c^{SS}$")


def fig_phi_J(study, mu_p, opts):
    return _jamming_figure(study, mu_p, "phi", "phi", r"$\phi$", r"$\phi_c$", _phi_c_published, zoom=True)


def fig_mu_J(study, mu_p, opts):
    return _jamming_figure(study, mu_p, "mu", "mu_abs", r"$|\mu^*|$ (steady: $\mu$)", r"$|\mu^*|_c$",
                           _mu_c_published, tanh_kind="mu")


def fig_Z_J(study, mu_p, opts):
    return _jamming_figure(study, mu_p, "Z", "Z", r"$Z$", r"$Z_c$", _Z_c_published, tanh_kind="Z")


def fig_mu_components(study, mu_p, opts):
    osc = [g for g in study.groups(mu_p) if g is not None]
    with plt.rc_context(RC):
        fig, axs = plt.subplots(2, 2, figsize=(2 * WIDTH, 3.6))
        leg = Legend()
        n = 0
        for j, (q, lab) in enumerate((("mu_prime", r"$\mu'$"), ("mu_dprime", r"$\mu''$"))):
            n += _all_points(axs[0, j], study, mu_p, "J_prime", q, leg, groups=osc)
            for g0 in osc:
                limit_curve(axs[0, j], study.component(mu_p, g0, q), g0)
            _log_x(axs[0, j], r"$J'$")
            axs[0, j].set_ylabel(lab)

            def get(g0, q=q):
                f = study.component(mu_p, g0, q) if g0 is not None else None
                return (f["c"], f["c_err"]) if f and f["ok"] else None
            _c_panel(axs[1, j], study, mu_p, get, lab + r"$_c$ ($J'\to0$)")
        if n == 0:
            plt.close(fig)
            return None
        leg.draw(axs[0, 0])
        fig.suptitle(rf"$\mu'$, $\mu''$ and their $J'\to0$ limits, $\mu_p={mu_p:g}$", fontsize=7)
        fig.tight_layout(pad=0.3)
    notes = group_notes(study, mu_p)
    for g0 in osc:
        for q in ("mu_prime", "mu_dprime"):
            f = study.component(mu_p, g0, q)
            if f and not f["ok"]:
                notes.append(f"{g0_label(g0, False)}: {q} limit fit {f['reason']}")
    return fig, notes, [r.name for g in osc for r in study.of(mu_p, g)]


def _ratio(a, b):
    def f(r):
        x, y = r.val(a)[0], r.val(b)[0]
        return x * x / (y * y) if x is not None and y else None
    return f


def fig_viscous_fraction(study, mu_p, opts):
    osc = [g for g in study.groups(mu_p) if g is not None]
    with plt.rc_context(RC):
        fig, axs = plt.subplots(2, 1, figsize=(WIDTH, 3.4), sharex=True)
        leg = Legend()
        xf = lambda r: r.x / r.g0 if r.x else None  # noqa: E731
        n = 0
        for ax, (a, b, lab) in zip(axs, (("mu_prime", "mu_abs", r"$\mu'^2/|\mu^*|^2$"),
                                         ("eta_prime", "eta_abs", r"$\eta'^2/|\eta^*|^2$"))):
            for g0 in osc:
                n += points(ax, study.of(mu_p, g0), g0, "x", None, leg, xfun=xf, yfun=_ratio(a, b))
            _log(ax)
            ax.set_ylim(-0.05, 1.05)
            ax.set_ylabel(lab)
        if n == 0:
            plt.close(fig)
            return None
        axs[1].set_xlabel(r"$J'/\gamma_0$")
        leg.draw(axs[0], loc="lower right")
        _title(axs[0], mu_p)
        fig.tight_layout(pad=0.3)
    return fig, group_notes(study, mu_p), [r.name for g in osc for r in study.of(mu_p, g)]


def fig_Zs_chis(study, mu_p, opts):
    with plt.rc_context(RC):
        fig, axs = plt.subplots(2, 1, figsize=(WIDTH, 3.4), sharex=True)
        leg = Legend()
        n = 0
        for ax, (q, lab) in zip(axs, (("Z_s", r"$Z_s$"), ("chi_s", r"$\chi_s=Z_s/Z$"))):
            n += _all_points(ax, study, mu_p, "J_prime", q, leg)
            ax.set_ylabel(lab)
            _log(ax)
        if n == 0:
            plt.close(fig)
            return None
        axs[1].set_xlabel(JP_LABEL)
        leg.draw(axs[0])
        _title(axs[0], mu_p)
        fig.tight_layout(pad=0.3)
    return fig, group_notes(study, mu_p), [r.name for r in study.of(mu_p)]


FIGURES = (
    ("timeseries", fig_timeseries),
    ("lissajous", fig_lissajous),
    ("eta_phi", fig_eta_phi),
    ("phi_J", fig_phi_J),
    ("mu_J", fig_mu_J),
    ("mu_components", fig_mu_components),
    ("viscous_fraction", fig_viscous_fraction),
    ("Z_J", fig_Z_J),
    ("Zs_chis", fig_Zs_chis),
    ("fabric", fig_fabric),
)
