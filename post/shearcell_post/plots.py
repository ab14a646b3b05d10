"""Figures (Agg backend): per-run time series, Lissajous curves, fabric polar
plots; flow curves and |eta*|(phi), viscous fractions across runs.

Sized for a paper column: 3.4 in wide, 8 pt text, mathtext labels.
"""

from __future__ import annotations

import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.ticker  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

WIDTH = 3.4
RC = {
    "font.size": 8, "axes.labelsize": 8, "axes.titlesize": 8, "legend.fontsize": 7,
    "xtick.labelsize": 7, "ytick.labelsize": 7, "lines.linewidth": 1.0, "lines.markersize": 3.5,
    "axes.linewidth": 0.6, "legend.frameon": False, "savefig.dpi": 300,
    "mathtext.fontset": "dejavusans",
}
MARKERS = "osD^v<>ph*"


# MODEL.md reference laws (frictional, mu_p = 0.4, steady shear, J < 1e-2)
from .published import Z_ref, mu_ref, phi_ref  # noqa: E402,F401 (also used by tests/validation)


def _save(fig, outdir, stem, formats):
    paths = []
    fig.tight_layout(pad=0.3)
    for fmt in formats:
        p = os.path.join(outdir, f"{stem}.{fmt}")
        fig.savefig(p, format=fmt)
        paths.append(p)
    plt.close(fig)
    return paths


# ---------------------------------------------------------------- one run

def oscillatory_figures(run, summ, win, outdir, stem, formats):
    a = run.attrs
    r = win.rows
    spp, K = a["samples_per_period"], win.n_periods
    T = 2 * math.pi / a["omega"]
    gd0, g0 = a["gdot0"], a["gamma0"]
    t = run.data["time"][r]
    sig = run.data["sigma_xy"][r]
    P = run.data["P"][r]
    gd = run.data["gdot"][r]
    ga = run.data["gamma"][r]
    files = []
    with plt.rc_context(RC):
        # time series, last few periods
        last = min(K, 4) * spp
        eta_abs = summ.get("eta_abs") or 0.0
        scale = eta_abs * gd0 if eta_abs > 0 else max(np.max(np.abs(sig)), 1e-300)
        ylab = r"$\sigma/(|\eta^*|\,\dot\gamma_0)$" if eta_abs > 0 else r"$\sigma/\max|\sigma|$"
        fig, ax = plt.subplots(figsize=(WIDTH, 2.0))
        tt = (t[-last:] - t[-last]) / T
        ax.plot(tt, sig[-last:] / scale, color="C0", label=ylab)
        ax.plot(tt, gd[-last:] / gd0, color="C1", ls="--", label=r"$\dot\gamma/\dot\gamma_0$")
        ax.plot(tt, ga[-last:] / g0, color="C2", ls=":", label=r"$\gamma/\gamma_0$")
        ax.set_xlabel(r"$t/T$ (last periods of the window)")
        ax.set_ylabel("normalised signal")
        ax.set_title(rf"$\gamma_0={g0:g}$, $J={a['J']:.3g}$, $\mu_p={a['mu_p']:g}$")
        ax.legend(loc="upper right", ncol=3, fontsize=6.5)
        ax.set_ylim(-1.6, 1.9)
        files += _save(fig, outdir, f"{stem}_timeseries", formats)

        # Lissajous curves, phase-averaged period, with the quasi-steady prediction
        def pav(x):
            return x.reshape(K, spp).mean(axis=0)

        with np.errstate(divide="ignore", invalid="ignore"):
            Jt = np.where(P > 0, np.abs(gd) / np.where(P > 0, P, 1.0), 0.0)
        pred = np.sign(gd) * mu_ref(Jt) * np.clip(P, 0.0, None)
        s_p, pr_p, gd_p, ga_p = pav(sig), pav(pred), pav(gd), pav(ga)
        close = lambda x: np.append(x, x[0])  # noqa: E731
        fig, axs = plt.subplots(1, 2, figsize=(WIDTH, 1.75), sharey=True)
        for ax, x, xl in ((axs[0], gd_p / gd0, r"$\dot\gamma/\dot\gamma_0$"),
                          (axs[1], ga_p / g0, r"$\gamma/\gamma_0$")):
            ax.plot(close(x), close(s_p), color="C0", label="simulation")
            ax.plot(close(x), close(pr_p), color="k", ls="--", lw=0.8,
                    label=r"$\mu(J(t))\,P(t)$")
            ax.set_xlabel(xl)
            ax.axhline(0, color="0.8", lw=0.5, zorder=0)
            ax.axvline(0, color="0.8", lw=0.5, zorder=0)
        axs[0].set_ylabel(r"$\sigma\ [P_{\rm ext}]$")
        axs[0].legend(loc="upper left", fontsize=6)
        files += _save(fig, outdir, f"{stem}_lissajous", formats)
    return files


def steady_figures(run, summ, win, outdir, stem, formats):
    r = win.rows
    d = run.data
    strain = d["strain_abs"][r] - d["strain_abs"][r][0]
    with np.errstate(divide="ignore", invalid="ignore"):
        mu = d["sigma_xy"][r] / d["P"][r]
    files = []
    with plt.rc_context(RC):
        fig, axs = plt.subplots(4, 1, figsize=(WIDTH, 4.2), sharex=True)
        series = ((mu, r"$\mu=\sigma/P$", summ.get("mu")), (d["P"][r], r"$P\ [P_{\rm ext}]$", 1.0),
                  (d["phi"][r], r"$\phi$", summ.get("phi")), (d["H"][r], r"$H\ [d]$", summ.get("H")))
        for ax, (y, lab, ref) in zip(axs, series):
            ax.plot(strain, y, lw=0.6, color="C0")
            if ref is not None:
                ax.axhline(ref, color="k", ls="--", lw=0.7)
            ax.set_ylabel(lab)
        axs[-1].set_xlabel(r"strain $\gamma$ since the start of measurement")
        axs[0].set_title(rf"steady, $J={run.attrs['J']:.3g}$, $\mu_p={run.attrs['mu_p']:g}$")
        files += _save(fig, outdir, f"{stem}_timeseries", formats)
    return files


def fabric_figure(summ, outdir, stem, formats):
    fab = summ.get("fabric")
    if not fab:
        return []
    th = np.asarray(fab["theta"])
    full = np.concatenate([th, th + np.pi, th[:1] + 2 * np.pi])

    def ext(v):
        v = np.asarray(v)
        return np.concatenate([v, v, v[:1]])

    with plt.rc_context(RC):
        fig, axs = plt.subplots(1, 2, figsize=(WIDTH, 2.4), subplot_kw={"projection": "polar"})
        ax = axs[0]
        ax.plot(full, ext(fab["xi"]), color="C0", label=r"$\xi(\theta)$")
        if fab.get("xi_prime") is not None:
            ax.plot(full, ext(fab["xi_prime"]), color="C3", ls="--", label=r"$\xi'(\theta)$")
        ax.set_title("contact fabric", pad=8)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize=6)
        ax = axs[1]
        sfx = "_prime" if fab.get("fn_prime") is not None else ""
        f0 = fab.get("mean_fn" + sfx) or 0.0
        if f0 > 0:
            ax.plot(full, ext(np.asarray(fab["fn" + sfx]) / f0), color="C0",
                    label=rf"$f_n{chr(39) if sfx else ''}(\theta)/\bar f_n$")
            ax.plot(full, ext(np.abs(fab["ft" + sfx]) / f0), color="C2", ls="--",
                    label=rf"$|f_t{chr(39) if sfx else ''}(\theta)|/\bar f_n$")
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize=6)
        ax.set_title("force fabric", pad=8)
        for ax in axs:
            ax.set_thetagrids(range(0, 360, 45), fontsize=6)
            ax.tick_params(axis="y", labelsize=5)
            ax.set_rlabel_position(67.5)
            ax.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(3))
        return _save(fig, outdir, f"{stem}_fabric", formats)


def run_figures(run, summ, outdir, stem, formats):
    from .averages import select_window
    win = select_window(run)
    if run.mode == "oscillatory":
        files = oscillatory_figures(run, summ, win, outdir, stem, formats)
    else:
        files = steady_figures(run, summ, win, outdir, stem, formats)
    return files + fabric_figure(summ, outdir, stem, formats)


# ---------------------------------------------------------------- many runs

def _groups(rows):
    groups = {}
    for row in rows:
        mode = row.get("mode")
        g0 = row.get("gamma0") if mode == "oscillatory" else None
        groups.setdefault((row.get("mu_p"), mode, g0), []).append(row)
    return sorted(groups.items(), key=lambda kv: (kv[0][0] or 0, kv[0][1] != "steady", kv[0][2] or 0))


def _label(key, several_mu):
    mu_p, mode, g0 = key
    s = "steady" if mode == "steady" else rf"$\gamma_0={g0:g}$"
    return s + (rf", $\mu_p={mu_p:g}$" if several_mu else "")


def _xy(rows, xk_osc, xk_st, yk_osc, yk_st):
    xs, ys, es = [], [], []
    for r in rows:
        osc = r.get("mode") == "oscillatory"
        x, y = r.get(xk_osc if osc else xk_st), r.get(yk_osc if osc else yk_st)
        e = r.get((yk_osc if osc else yk_st) + "_err")
        if isinstance(x, (int, float)) and isinstance(y, (int, float)) and x > 0:
            xs.append(x)
            ys.append(y)
            es.append(e if isinstance(e, (int, float)) else 0.0)
    return np.array(xs), np.array(ys), np.array(es)


def collection_figures(rows, outdir, formats, stem="runs"):
    files = []
    groups = _groups(rows)
    several_mu = len({k[0] for k, _ in groups}) > 1
    Jr = np.logspace(-5, -2, 100)
    specs = (
        ("mu_J", "mu_abs", "mu", r"$|\mu^*|$ (steady: $\mu$)", mu_ref(Jr)),
        ("phi_J", "phi", "phi", r"$\phi$", phi_ref(Jr)),
        ("Z_J", "Z", "Z", r"$Z$", Z_ref(Jr)),
    )
    with plt.rc_context(RC):
        for name, yo, ys_, ylab, ref in specs:
            fig, ax = plt.subplots(figsize=(WIDTH, 2.4))
            n = 0
            for i, (key, rs) in enumerate(groups):
                x, y, e = _xy(rs, "J_prime", "J", yo, ys_)
                if x.size:
                    n += x.size
                    o = np.argsort(x)
                    ax.errorbar(x[o], y[o], yerr=e[o], marker=MARKERS[i % len(MARKERS)], ls="-", lw=0.6,
                                capsize=1.5, label=_label(key, several_mu))
            if n == 0:
                plt.close(fig)
                continue
            ax.plot(Jr, ref, "k--", lw=0.8, label=r"reference (steady, $\mu_p=0.4$)")
            ax.set_xscale("log")
            ax.set_xlabel(r"$J'=\eta_f\langle\dot\gamma^2/P\rangle/\langle|\dot\gamma|\rangle$ (steady: $J$)")
            ax.set_ylabel(ylab)
            ax.legend(fontsize=6)
            files += _save(fig, outdir, f"{stem}_{name}", formats)

        # |eta*| vs phi
        fig, ax = plt.subplots(figsize=(WIDTH, 2.4))
        n = 0
        for i, (key, rs) in enumerate(groups):
            x, y, e = _xy(rs, "phi", "phi", "eta_abs", "eta")
            if x.size:
                n += x.size
                o = np.argsort(x)
                ax.errorbar(x[o], y[o], yerr=e[o], marker=MARKERS[i % len(MARKERS)], ls="-", lw=0.6,
                            capsize=1.5, label=_label(key, several_mu))
        if n:
            ax.plot(phi_ref(Jr), mu_ref(Jr) / Jr, "k--", lw=0.8, label=r"reference $\mu(J)/J$ vs $\phi(J)$")
            ax.set_yscale("log")
            ax.set_xlabel(r"$\phi$")
            ax.set_ylabel(r"$|\eta^*|/\eta_f$ (steady: $\eta/\eta_f$)")
            ax.legend(fontsize=6)
            files += _save(fig, outdir, f"{stem}_eta_phi", formats)
        else:
            plt.close(fig)

        # viscous fractions vs J'/gamma0 (oscillatory only)
        osc = [(k, rs) for k, rs in groups if k[1] == "oscillatory"]
        fig, axs = plt.subplots(2, 1, figsize=(WIDTH, 3.2), sharex=True)
        n = 0
        for i, (key, rs) in enumerate(osc):
            pts = []
            for r in rs:
                try:
                    x = r["J_prime"] / r["gamma0"]
                    fm = r["mu_prime"] ** 2 / r["mu_abs"] ** 2
                    fe = r["eta_prime"] ** 2 / r["eta_abs"] ** 2
                except (KeyError, TypeError, ZeroDivisionError):
                    continue
                if x > 0:
                    pts.append((x, fm, fe))
            if not pts:
                continue
            pts.sort()
            p = np.array(pts)
            n += len(p)
            m = MARKERS[i % len(MARKERS)]
            axs[0].plot(p[:, 0], p[:, 1], marker=m, lw=0.6, label=_label(key, several_mu))
            axs[1].plot(p[:, 0], p[:, 2], marker=m, lw=0.6)
        if n:
            axs[0].set_ylabel(r"$\mu'^2/|\mu^*|^2$")
            axs[1].set_ylabel(r"$\eta'^2/|\eta^*|^2$")
            axs[1].set_xlabel(r"$J'/\gamma_0$")
            for ax in axs:
                ax.set_xscale("log")
                ax.set_ylim(-0.05, 1.05)
            axs[0].legend(fontsize=6)
            files += _save(fig, outdir, f"{stem}_viscous_fraction", formats)
        else:
            plt.close(fig)
    return files
