"""The measured window and MODEL.md's averages, with block (jackknife) errors.

Oscillatory runs: whole periods only, integrals over whole periods are sums
over evenly spaced samples, error blocks are whole periods, grouped so that
each block covers at least block_strain absolute strain (default 1: one
period for gamma0 >= 0.25). Steady runs: all measured samples, error blocks
are consecutive windows of block_strain.

Error bars: delete-one-block jackknife. Every observable is a function of
per-block sums; the jackknife error of an estimator theta is
sqrt((nb-1)/nb * sum_i (theta_(i) - mean theta_(.))^2), theta_(i) computed
with block i left out. For a plain mean over equal blocks this is exactly
std(block means, ddof=1)/sqrt(nb); for ratios and moduli it propagates the
correlations between numerator and denominator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .io import FINITE_REQUIRED, BadInput, Run

ETA_F = 1.0  # fluid viscosity (unit of viscosity)
P_EXT = 1.0  # imposed pressure (unit of stress)

SPACING_WARN = 1e-3   # relative deviation of sample spacing that is noted
SPACING_FAIL = 0.1    # relative deviation that makes the window unusable


@dataclass
class Window:
    rows: np.ndarray            # row indices (into the file) of the analysed samples
    blocks: list                # error blocks: (start, stop) into the window
    drift_blocks: list          # blocks for the drift regression
    n_periods: int | None
    strain_used: float
    trimmed: bool
    trimmed_samples: int
    n_measured: int
    notes: list = field(default_factory=list)

    @property
    def n(self) -> int:
        return len(self.rows)


def _measured_rows(run: Run) -> np.ndarray:
    meas = np.flatnonzero(run.data["measuring"] != 0)
    if meas.size == 0:
        raise BadInput(f"{run.path}: no measured samples (measuring == 0 everywhere: "
                       "the run ended during pre-shear)")
    if meas[-1] - meas[0] + 1 != meas.size:
        raise BadInput(f"{run.path}: the 'measuring' flag is not one contiguous stretch")
    return meas


def _check_spacing(values, expected, what, run, notes):
    d = np.diff(values)
    if d.size == 0 or expected <= 0:
        return
    dev = float(np.max(np.abs(d - expected)) / expected)
    if dev > SPACING_FAIL:
        raise BadInput(f"{run.path}: samples are not evenly spaced in {what} "
                       f"(expected {expected:.6g}, deviation up to {100 * dev:.3g}%); "
                       "missing or duplicated samples?")
    if dev > SPACING_WARN:
        notes.append(f"sample spacing in {what} deviates up to {100 * dev:.3g}% from {expected:.6g}")


def _check_finite(run, rows):
    for name in FINITE_REQUIRED:
        v = run.data[name][rows]
        if not np.all(np.isfinite(v)):
            bad = int(np.count_nonzero(~np.isfinite(v)))
            raise BadInput(f"{run.path}: dataset '{name}' has {bad} non-finite values in the measured window")


def skip_strain(run: Run, meas: np.ndarray, from_strain: float, notes: list) -> np.ndarray:
    """Drop the measured samples in the first `from_strain` absolute strain of
    the measured stretch (the window then starts at the first sample with
    strain_abs - strain_abs[first measured] >= from_strain). Oscillatory runs
    skip whole periods: ceil(from_strain / (4 gamma0)) of them."""
    if not from_strain or from_strain <= 0:
        return meas
    a = run.attrs
    if run.mode == "oscillatory":
        spp = a["samples_per_period"]
        k = int(math.ceil(from_strain / (4.0 * a["gamma0"]) - 1e-9))
        out = meas[k * spp:]
        what = f"{k} period(s)"
    else:
        s = run.data["strain_abs"][meas]
        out = meas[s - s[0] >= from_strain - 1e-9 * max(1.0, from_strain)]
        what = f"{meas.size - out.size} samples"
    if out.size == 0:
        raise BadInput(f"{run.path}: --from-strain {from_strain:g} leaves no measured sample "
                       f"(measured stretch: {run.data['strain_abs'][meas[-1]] - run.data['strain_abs'][meas[0]]:.4g} strain)")
    notes.append(f"window starts {from_strain:g} strain into the measured stretch ({what} skipped)")
    return out


def select_window(run: Run, block_strain: float = 1.0, from_strain: float = 0.0) -> Window:
    """Drop the pre-shear (and the first `from_strain` measured strain), keep
    whole periods (oscillatory) and define blocks."""
    a = run.attrs
    notes = []
    meas = skip_strain(run, _measured_rows(run), from_strain, notes)
    if run.mode == "oscillatory":
        spp = a["samples_per_period"]
        omega, gamma0 = a["omega"], a["gamma0"]
        if spp < 2 or omega <= 0 or gamma0 <= 0:
            raise BadInput(f"{run.path}: oscillatory run with samples_per_period={spp}, "
                           f"omega={omega}, gamma0={gamma0}: cannot define periods")
        n_meas = meas.size
        k = n_meas // spp
        if k == 0:
            raise BadInput(f"{run.path}: no whole period of measured data "
                           f"({n_meas} samples = {n_meas / spp:.3g} period of {spp} samples)")
        rows = meas[: k * spp]          # half-open window of exactly k*spp samples
        trimmed = n_meas - k * spp
        if trimmed:
            notes.append(f"trimmed a partial period: {trimmed} trailing samples "
                         f"({trimmed / spp:.3g} period) not used; {k} whole period(s) used")
        period = 2.0 * math.pi / omega
        _check_spacing(run.data["time"][rows], period / spp, "time", run, notes)
        # Error blocks: whole periods, as many per block as it takes to cover
        # block_strain absolute strain (one period for gamma0 >= block_strain/4).
        # At small amplitude successive periods hardly differ (the structure
        # wanders over strains, not periods), so one-period blocks are strongly
        # correlated and their errors, and the drift test's, far too small.
        per_block = max(1, int(math.ceil(block_strain / (4.0 * gamma0) - 1e-9)))
        nb = max(1, k // per_block)
        edges = (np.linspace(0, k, nb + 1).round().astype(int) * spp).tolist()
        blocks = [(edges[i], edges[i + 1]) for i in range(nb)]
        if per_block == 1 and spp % 2 == 0:
            h = spp // 2  # half periods: H, phi, P are T/2-periodic (x -> -x symmetry)
            drift_blocks = [(i * h, (i + 1) * h) for i in range(2 * k)]
        else:
            drift_blocks = list(blocks)
        _check_finite(run, rows)
        return Window(rows, blocks, drift_blocks, k, 4.0 * gamma0 * k, bool(trimmed),
                      int(trimmed), int(n_meas), notes)

    # steady
    n = meas.size
    if n < 2:
        raise BadInput(f"{run.path}: only {n} measured sample(s); need at least 2")
    ds = a["sample_strain"]
    if ds <= 0:
        ds = float(np.median(np.diff(run.data["strain_abs"][meas])))
        notes.append(f"sample_strain attribute is {a['sample_strain']}; using the median spacing {ds:.6g}")
        if not ds > 0:
            raise BadInput(f"{run.path}: cannot determine the strain between samples")
    _check_spacing(run.data["strain_abs"][meas], ds, "absolute strain", run, notes)
    per_block = max(1, int(round(block_strain / ds)))
    nb = max(1, n // per_block)
    edges = np.linspace(0, n, nb + 1).round().astype(int)
    blocks = [(int(edges[i]), int(edges[i + 1])) for i in range(nb)]
    _check_finite(run, meas)
    return Window(meas, blocks, list(blocks), None, float(n * ds), False, 0, int(n), notes)


# ---------------------------------------------------------------- jackknife

def block_sums(integrands: dict, blocks) -> dict:
    """Per-block sums: name -> array (nb, ...) of sums over each block."""
    starts = np.array([b[0] for b in blocks])
    out = {}
    for k, v in integrands.items():
        v = np.asarray(v)
        out[k] = np.add.reduceat(v, starts, axis=0) if len(blocks) > 1 else v.sum(axis=0, keepdims=True)
    return out


def jackknife(sums: dict, estimator):
    """estimator(dict of totals) -> dict of values, vectorised over a leading axis.

    Returns (values, errors); errors are NaN with fewer than 2 blocks."""
    nb = next(iter(sums.values())).shape[0]
    tot = {k: v.sum(axis=0) for k, v in sums.items()}
    with np.errstate(divide="ignore", invalid="ignore"):
        values = estimator(tot)
        if nb < 2:
            return values, {k: np.full_like(np.asarray(v, dtype=float), np.nan) for k, v in values.items()}
        loo = estimator({k: tot[k][None, ...] - v for k, v in sums.items()})
    errors = {}
    for k, th in loo.items():
        th = np.asarray(th)
        errors[k] = np.sqrt((nb - 1) / nb * np.sum(np.abs(th - th.mean(axis=0)) ** 2, axis=0))
    return values, errors


def _column(run, name, rows):
    return run.data[name][rows]


def _safe_ratio(num, den):
    """num/den, and 0 where den <= 0 (the summary counts those samples:
    n_samples_P_nonpositive)."""
    bad = den <= 0
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(bad, 0.0, num / np.where(bad, 1.0, den))


def structure_weights(gdot, gamma, omega):
    """MODEL.md's weight of phi, Z and Z_s over a period: |gdot| + |omega gamma| (the
    reversals count as much as the fastest shearing)."""
    return np.abs(gdot) + np.abs(omega * gamma)


def oscillatory_averages(run: Run, win: Window):
    """MODEL.md "Oscillation averages" over whole periods."""
    r = win.rows
    omega = run.attrs["omega"]
    sig = _column(run, "sigma_xy", r)
    P = _column(run, "P", r)
    gd = _column(run, "gdot", r)
    ga = _column(run, "gamma", r)
    sP = _safe_ratio(sig, P)
    gP = _safe_ratio(gd, P)
    w = structure_weights(gd, ga, omega)
    integ = {
        "sg": sig * gd, "gg": gd * gd, "sy": sig * ga, "yy": ga * ga,
        "mg": sP * gd, "ag": np.abs(gd), "my": sP * ga, "ay": np.abs(ga),
        "jg": gP * gd, "w": w,
        "wphi": w * _column(run, "phi", r), "wZ": w * _column(run, "Z", r),
        "wZs": w * _column(run, "Z_s", r),
        "P": P, "H": _column(run, "H", r), "one": np.ones_like(P),
    }

    def est(t):
        ep = t["sg"] / t["gg"] / ETA_F
        epp = t["sy"] / t["yy"] / omega / ETA_F
        mp = t["mg"] / t["ag"]
        mpp = t["my"] / t["ay"]
        return {
            "J_prime": ETA_F * t["jg"] / t["ag"] / P_EXT,
            "eta_prime": ep, "eta_dprime": epp, "eta_abs": np.sqrt(ep ** 2 + epp ** 2),
            "mu_prime": mp, "mu_dprime": mpp, "mu_abs": np.sqrt(mp ** 2 + mpp ** 2),
            "phi": t["wphi"] / t["w"], "Z": t["wZ"] / t["w"], "Z_s": t["wZs"] / t["w"],
            "chi_s": t["wZs"] / t["wZ"],
            "P": t["P"] / t["one"] / P_EXT, "H": t["H"] / t["one"],
        }

    return jackknife(block_sums(integ, win.blocks), est)


def steady_averages(run: Run, win: Window):
    """MODEL.md steady shear: mu = <sigma>/<P>, J = eta_f gdot/<P>, eta = mu/J."""
    r = win.rows
    integ = {
        "s": _column(run, "sigma_xy", r), "P": _column(run, "P", r),
        "g": _column(run, "gdot", r), "phi": _column(run, "phi", r),
        "Z": _column(run, "Z", r), "Zs": _column(run, "Z_s", r),
        "H": _column(run, "H", r), "one": np.ones(len(r)),
    }

    def est(t):
        mu = t["s"] / t["P"]
        J = ETA_F * t["g"] / t["P"]
        return {
            "J": J, "mu": mu, "eta": mu / J,
            "phi": t["phi"] / t["one"], "Z": t["Z"] / t["one"], "Z_s": t["Zs"] / t["one"],
            "chi_s": t["Zs"] / t["Z"],
            "P": t["P"] / t["one"] / P_EXT, "H": t["H"] / t["one"],
        }

    return jackknife(block_sums(integ, win.blocks), est)
