#!/usr/bin/env python3
"""MODEL.md's oscillation averages over successive windows of an oscillatory run's measured stretch
(whole periods covering about WIDTH absolute strain each): how J', |mu*|, mu', mu'', phi, Z and H
move as a packing compacts (docs/paper.md, "Fits with the steady exponents", its session-14 part).  No
errors: for a point's value and error use `shearcell-post summary`.
    strain_windows.py RUN_DIR WIDTH
"""
import sys

import h5py
import numpy as np


def windows(path, width):
    with h5py.File(path + "/timeseries.h5", "r") as f:
        spp, g0, om = int(f.attrs["samples_per_period"]), float(f.attrs["gamma0"]), float(f.attrs["omega"])
        m = f["measuring"][:].astype(bool)
        d = {k: f[k][:][m] for k in ("sigma_xy", "P", "gdot", "gamma", "phi", "Z", "strain_abs", "H")}
    per = max(1, int(round(width / (4 * g0))))
    for k0 in range(0, len(d["P"]) // spp - per + 1, per):
        s = slice(k0 * spp, (k0 + per) * spp)
        sig, P, gd, ga = (d[q][s] for q in ("sigma_xy", "P", "gdot", "gamma"))
        mp = np.sum(sig / P * gd) / np.sum(np.abs(gd))
        mpp = np.sum(sig / P * ga) / np.sum(np.abs(ga))
        w = np.abs(gd) + np.abs(om * ga)
        yield {"from": d["strain_abs"][s][0], "to": d["strain_abs"][s][-1],
               "J_prime": np.sum(gd / P * gd) / np.sum(np.abs(gd)), "mu_abs": np.hypot(mp, mpp),
               "mu_prime": mp, "mu_dprime": mpp, "phi": np.sum(w * d["phi"][s]) / np.sum(w),
               "Z": np.sum(w * d["Z"][s]) / np.sum(w), "H": d["H"][s].mean()}


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    print("| strain | J' | \\|mu*\\| | mu' | mu'' | phi | Z | H |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in windows(sys.argv[1].rstrip("/"), float(sys.argv[2])):
        print(f"| {r['from']:.1f}-{r['to']:.1f} | {r['J_prime']:.2e} | {r['mu_abs']:.3f} | {r['mu_prime']:.3f} "
              f"| {r['mu_dprime']:.3f} | {r['phi']:.4f} | {r['Z']:.3f} | {r['H']:.2f} |")
