"""Fourier-transform rheology and the Ewoldt-McKinley Chebyshev decomposition.

Over K whole periods of spp evenly spaced samples, the complex amplitude of
harmonic n is c_n = (2/(K spp)) * FFT(sigma)[n K]; the same number is the mean
over periods of the per-period amplitude (2/spp) FFT_period[n], which gives
the jackknife error blocks (the window's error blocks: whole periods grouped
to cover the block strain, averages.select_window). I_n = |c_n|; reported:
I_n/I_1 for odd n <= 9.

Chebyshev (Ewoldt, Hosoi & McKinley 2008): with theta = w t taken from the
imposed signals (theta = atan2(gamma/gamma0, gdot/gdot0)) and
sigma(t) = gamma0 sum_n [G'_n sin(n theta) + G''_n cos(n theta)] (odd n),
    G'_n  = 2/(gamma0 N) sum sigma sin(n theta),
    G''_n = 2/(gamma0 N) sum sigma cos(n theta),
    e_n = G'_n (-1)^((n-1)/2)   (elastic, units of stress: P_ext),
    v_n = G''_n / w            (viscous, units of viscosity: eta_f),
so that the elastic stress is gamma0 sum e_n T_n(gamma/gamma0) and the
viscous stress gdot0 sum v_n T_n(gdot/gdot0). The same on sigma/P gives
e_n_mu (units 1) and v_n_mu (units eta_f/P_ext).
"""

from __future__ import annotations

import numpy as np

from .averages import _safe_ratio, block_sums, jackknife

ODD = (3, 5, 7, 9)


def ft_rheology(sig, spp, k, blocks):
    """-> dict I1, I3_I1 .. I9_I1 with errors (NaN above the Nyquist limit).
    blocks: the error blocks (sample ranges on period boundaries)."""
    per = sig.reshape(k, spp)
    amps = np.fft.rfft(per, axis=1) * (2.0 / spp)      # (k, spp//2+1)
    per_period = {"np": np.ones(k)}
    for n in (1,) + ODD:
        # harmonic at the Nyquist index of a real signal is not resolved
        if n < spp / 2.0:
            per_period[f"c{n}"] = amps[:, n]
    starts = np.array([b[0] // spp for b in blocks])
    sums = {key: np.add.reduceat(v, starts) for key, v in per_period.items()}

    def est(t):
        out = {"I1": np.abs(t["c1"]) / t["np"]}
        for n in ODD:
            if f"c{n}" in t:
                out[f"I{n}_I1"] = np.abs(t[f"c{n}"]) / np.abs(t["c1"])
        return out

    vals, errs = jackknife(sums, est)
    res = {}
    for key in ["I1"] + [f"I{n}_I1" for n in ODD]:
        res[key] = float(vals[key]) if key in vals else float("nan")
        res[key + "_err"] = float(errs[key]) if key in errs else float("nan")
    return res


def chebyshev(y, gamma, gdot, gamma0, omega, blocks, suffix=""):
    gdot0 = gamma0 * omega
    theta = np.arctan2(gamma / gamma0, gdot / gdot0)
    integ = {"one": np.ones_like(y)}
    for n in (1, 3):
        integ[f"s{n}"] = y * np.sin(n * theta)
        integ[f"c{n}"] = y * np.cos(n * theta)
    sums = block_sums(integ, blocks)

    def est(t):
        out = {}
        for n in (1, 3):
            gp = 2.0 * t[f"s{n}"] / (gamma0 * t["one"])
            gpp = 2.0 * t[f"c{n}"] / (gamma0 * t["one"])
            out[f"e{n}{suffix}"] = gp * (-1) ** ((n - 1) // 2)
            out[f"v{n}{suffix}"] = gpp / omega
        return out

    vals, errs = jackknife(sums, est)
    res = {}
    for key in vals:
        res[key] = float(vals[key])
        res[key + "_err"] = float(errs[key])
    return res


def harmonics(run, win, notes):
    """FT rheology and Chebyshev coefficients of sigma and sigma/P."""
    a = run.attrs
    r = win.rows
    spp, k = a["samples_per_period"], win.n_periods
    sig = run.data["sigma_xy"][r]
    P = run.data["P"][r]
    out = ft_rheology(sig, spp, k, win.blocks)
    if spp < 20:
        notes.append(f"samples_per_period = {spp} < 20: harmonics n >= {spp // 2} are not resolved (null)")
    gam, gd = run.data["gamma"][r], run.data["gdot"][r]
    if spp >= 8:
        out.update(chebyshev(sig, gam, gd, a["gamma0"], a["omega"], win.blocks))
        out.update(chebyshev(_safe_ratio(sig, P), gam, gd, a["gamma0"], a["omega"],
                             win.blocks, suffix="_mu"))
    return out
