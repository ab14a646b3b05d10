#!/usr/bin/env python3
"""Does the definition of the oscillatory friction explain the missing fall of |mu*|_c?
(docs/paper.md, "Fits with the steady exponents", the definitions check.)

MODEL.md averages sigma/P(t) with the bulk P(t) of each sample; the candidates a published
code might have used instead divide by P_ext (= 1: the imposed wall pressure) or by the
window's mean <P>. J' is redefined the same way (gdot/P(t) -> gdot/P_ext, gdot/<P>). For each
steady point of the committed records (RESULTS_DIR/amplitude-osc-*/<name>.json with its .ts.csv, the last two
periods of the window) the ratio alternative/MODEL.md on those periods scales the point's own
(whole-window) value; then the jamming fit |mu*| = mu_c + a J'^0.5 (the steady exponent, as
shearcell-post paper's "steady exponent" fits) over the points with J' < 1e-2 of each gamma_0.
    definitions_check.py [RESULTS_DIR] [MU_P]
"""
import glob
import json
import os
import sys
from collections import defaultdict

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "post"))
from shearcell_post import fits, published  # noqa: E402
from shearcell_post.extract import read_ts  # noqa: E402

DEFINITIONS = ("P(t)", "P_ext", "<P>")


def friction_and_rate(ts, definition):
    """MODEL.md's |mu*| and J' (eta_f = 1) of a whole-period time series, dividing by P(t)
    or by one of the alternatives."""
    P = {"P(t)": ts["P"], "P_ext": np.ones_like(ts["P"]), "<P>": np.full_like(ts["P"], ts["P"].mean())}[definition]
    gdot, gamma, mu_t = ts["gdot"], ts["gamma"], ts["sigma_xy"] / P
    mu1 = np.sum(mu_t * gdot) / np.sum(np.abs(gdot))
    mu2 = np.sum(mu_t * gamma) / np.sum(np.abs(gamma))
    return float(np.hypot(mu1, mu2)), float(np.sum(gdot * gdot / P) / np.sum(np.abs(gdot)))


def points(results_dir, mu_p):
    """gamma_0 -> definition -> [(J', |mu*|, err)] over the steady oscillatory records."""
    out = defaultdict(lambda: defaultdict(list))
    for path in sorted(glob.glob(os.path.join(results_dir, "amplitude-osc-*", "*.json"))):
        rec = json.load(open(path))
        if rec.get("mode") != "oscillatory" or rec.get("mu_p") != mu_p or not rec.get("steady_state"):
            continue
        ts = read_ts(path[:-len(".json")] + ".ts.csv")
        mu_ref, j_ref = friction_and_rate(ts, "P(t)")
        for d in DEFINITIONS:
            mu_d, j_d = friction_and_rate(ts, d)
            out[rec["gamma0"]][d].append((rec["J_prime"] * j_d / j_ref, rec["mu_abs"] * mu_d / mu_ref,
                                          rec["mu_abs_err"] * mu_d / mu_ref))
    return out


def jamming_friction(pts):
    low = [p for p in pts if p[0] < 1e-2]
    fit = fits.power_fit([p[0] for p in low], [p[1] for p in low], [p[2] for p in low], kind="mu",
                         n=fits.STEADY_EXPONENTS["mu"])
    return fit


def main(argv):
    results_dir = argv[1] if len(argv) > 1 else "run/campaigns/results"
    mu_p = float(argv[2]) if len(argv) > 2 else 0.4
    pts = points(results_dir, mu_p)
    print("| gamma_0 | points | " + " | ".join(f"\\|mu*\\|_c, sigma/{d}" for d in DEFINITIONS) + " | published |")
    print("| --- | --- |" + " --- |" * (len(DEFINITIONS) + 1))
    for g0 in sorted(pts, reverse=True):
        cells = []
        for d in DEFINITIONS:
            f = jamming_friction(pts[g0][d])
            cells.append(f"{f['params']['mu_c']:.3f} ± {f['errors']['mu_c']:.3f}" if f["ok"] else "—")
        pub = published.mu_c(g0) if mu_p == published.MU_P else None
        n = sum(p[0] < 1e-2 for p in pts[g0]["P(t)"])
        print(f"| {g0:g} | {n} | " + " | ".join(cells) + f" | {'—' if pub is None else f'{pub[0]:.3f} ± {pub[1]:.3f}'} |")


if __name__ == "__main__":
    main(sys.argv)
