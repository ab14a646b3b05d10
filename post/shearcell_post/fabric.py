"""Contact and force fabrics (MODEL.md "Measurement" and "Oscillation averages").

Per sample k: xi_k(theta_i) = count_ki / (sum_i count_ki * dtheta_i). Averages
are weighted by w_k = |gdot_k| (samples without contacts are skipped):
    xi(theta)  = sum_k w_k xi_k(theta) / sum_k w_k,
    xi'(theta) = the same with theta -> pi - theta (bin i -> bin nb-1-i) for
                 samples with gdot_k <= 0.
Force fabrics (mean force per contact in a bin, contact- and |gdot|-weighted):
    fn(theta) = sum_k w_k count_ki fn_ki / sum_k w_k count_ki, likewise ft;
    fn', ft' use the same flip; under the mirror x -> -x the signed tangential
    force changes sign, so ft' takes -ft(pi - theta) for gdot <= 0.
Second-harmonic anisotropy and principal direction theta_c (in [0, 180) deg):
    xi(theta) ~ (1/pi) [1 + a cos 2(theta - theta_c)],  a e^{2 i theta_c} = 2 int xi e^{2 i theta},
    fn(theta) ~ f0 [1 + a_n cos 2(theta - theta_n)],   f0 = (1/pi) int fn,
                a_n e^{2 i theta_n} = (2/(pi f0)) int fn e^{2 i theta},
    ft(theta) ~ -f0 a_t sin 2(theta - theta_t),        a_t e^{2 i theta_t} = (2 i/(pi f0)) int ft e^{2 i theta},
integrals taken as sums over bin centres times bin widths.
n-fold harmonics of xi (fold_amplitudes; m = 2 is the anisotropy above): with int xi = 1,
    xi(theta) ~ (1/pi) [1 + sum_m a_m cos m(theta - theta_m)],  a_m e^{i m theta_m} = 2 int xi e^{i m theta},
theta_m in [0, 360/m) deg: m = 4 measures a four-fold fabric, m = 6 a six-fold one (MODEL.md,
"Reference results": at small amplitude the fabric goes from four-fold towards six-fold).
"""

from __future__ import annotations

import numpy as np

from .io import FABRIC_EDGES


FOLDS = (2, 4, 6)


def _aniso(c, m=2):
    """complex a e^{i m theta_m} -> {a, theta_deg}, theta_deg in [0, 360/m)."""
    if not np.isfinite(c):
        return {"a": None, "theta_deg": None}
    return {"a": float(abs(c)), "theta_deg": float(np.degrees(np.angle(c) / m) % (360.0 / m))}


def fold_amplitudes(xi, edges, folds=FOLDS):
    """{m: {a, theta_deg}} of a contact-angle density xi on the bins `edges` over [0, pi)."""
    edges = np.asarray(edges, dtype=float)
    th = 0.5 * (edges[1:] + edges[:-1])
    dth = np.diff(edges)
    xi = np.asarray(xi, dtype=float)
    return {m: _aniso(2.0 * np.sum(xi * np.exp(1j * m * th) * dth), m) for m in folds}


def fabric(run, win, notes):
    d = run.data
    if FABRIC_EDGES not in d:
        return None
    r = win.rows
    edges = d[FABRIC_EDGES]
    count = d["fabric_count"][r]
    fn = d["fabric_fn"][r]
    ft = d["fabric_ft"][r]
    gd = d["gdot"][r]
    dth = np.diff(edges)
    th = 0.5 * (edges[1:] + edges[:-1])
    tot = count.sum(axis=1)
    w = np.abs(gd) * (tot > 0)
    if not np.any(w > 0):
        notes.append("no contacts in the fabric bins (or gdot = 0): no fabric")
        return None
    if np.any((tot == 0) & (np.abs(gd) > 0)):
        notes.append(f"{int(np.sum((tot == 0) & (np.abs(gd) > 0)))} sample(s) without contacts skipped in the fabric")
    with np.errstate(divide="ignore", invalid="ignore"):
        xi_k = np.where(tot[:, None] > 0, count / (np.where(tot > 0, tot, 1)[:, None] * dth[None, :]), 0.0)

    def wavg(x):
        return (w[:, None] * x).sum(axis=0) / w.sum()

    def force(cnt, f):
        den = (w[:, None] * cnt).sum(axis=0)
        num = (w[:, None] * cnt * f).sum(axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)

    out = {"weight": "|gdot|", "theta_edges": edges.tolist(), "theta": th.tolist()}
    out["xi"] = wavg(xi_k)
    out["fn"] = force(count, fn)
    out["ft"] = force(count, ft)
    symmetric = np.allclose(edges[::-1], np.pi - edges, atol=1e-9)
    if symmetric:
        flip = gd <= 0
        xi_f = np.where(flip[:, None], xi_k[:, ::-1], xi_k)
        c_f = np.where(flip[:, None], count[:, ::-1], count)
        fn_f = np.where(flip[:, None], fn[:, ::-1], fn)
        ft_f = np.where(flip[:, None], -ft[:, ::-1], ft)
        out["xi_prime"] = wavg(xi_f)
        out["fn_prime"] = force(c_f, fn_f)
        out["ft_prime"] = force(c_f, ft_f)
    else:
        notes.append("fabric bin edges are not symmetric under theta -> pi - theta: no xi'")
        out["xi_prime"] = out["fn_prime"] = out["ft_prime"] = None

    e2 = np.exp(2j * th) * dth
    aniso = {}
    for sfx in ("", "_prime"):
        xi, fnv, ftv = out["xi" + sfx], out["fn" + sfx], out["ft" + sfx]
        if xi is None:
            aniso["xi" + sfx] = aniso["fn" + sfx] = aniso["ft" + sfx] = {"a": None, "theta_deg": None}
            continue
        aniso["xi" + sfx] = fold_amplitudes(xi, edges, (2,))[2]
        f0 = float(np.sum(fnv * dth) / np.pi)
        if f0 > 0:
            aniso["fn" + sfx] = _aniso(2.0 * np.sum(fnv * e2) / (np.pi * f0))
            aniso["ft" + sfx] = _aniso(2j * np.sum(ftv * e2) / (np.pi * f0))
        else:
            aniso["fn" + sfx] = aniso["ft" + sfx] = {"a": None, "theta_deg": None}
        out["mean_fn" + sfx] = f0
    for k in ("xi", "fn", "ft", "xi_prime", "fn_prime", "ft_prime"):
        if out[k] is not None:
            out[k] = np.asarray(out[k]).tolist()
    out["anisotropy"] = aniso
    return out
