#!/usr/bin/env python3
"""Does the definition of the oscillatory friction explain the missing fall of |mu*|_c?
(docs/paper.md, "Fits with the steady exponents", the definitions check.)

MODEL.md averages sigma/P(t) with the bulk P(t) of each sample; the candidates a published
code might have used instead divide by P_ext (= 1: the imposed wall pressure) or by the
window's mean <P>. J' is redefined the same way (gdot/P(t) -> gdot/P_ext, gdot/<P>). For each
steady point of the committed records (RESULTS_DIR/amplitude-osc-*/<name>.json with its .ts.csv, the
last two periods of the window) the ratio alternative/MODEL.md on those periods scales the point's own
(whole-window) value; then the jamming fit |mu*| = mu_c + a J'^0.5 (the steady exponent, as
shearcell-post paper's "steady exponent" fits) over the points with J' < 1e-2 of each gamma_0.
    definitions_check.py [RESULTS_DIR] [MU_P]

A code might also take the stress from the walls instead of the bulk contacts (the force the
flowing discs exert on each wall, per length): `--walls RUN_DIR...` compares the two on the
summary's own window of each run (needs the run's timeseries.h5, which is not in git).
    definitions_check.py --walls RUN_DIR...
"""
import dataclasses
import glob
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "post"))
from shearcell_post import averages, fits, io, paper, published  # noqa: E402

DEFINITIONS = ("P(t)", "P_ext", "<P>")
WALL_SERIES = ("wall_bot_fx", "wall_bot_fy", "wall_top_fx", "wall_top_fy")


def friction_parts(ts, definition):
    """MODEL.md's mu', mu'' and J' (eta_f = 1) of a whole-period time series, dividing by P(t)
    or by one of the alternatives."""
    P = {"P(t)": ts["P"], "P_ext": np.ones_like(ts["P"]), "<P>": np.full_like(ts["P"], ts["P"].mean())}[definition]
    gdot, gamma, mu_t = ts["gdot"], ts["gamma"], ts["sigma_xy"] / P
    mu1 = np.sum(mu_t * gdot) / np.sum(np.abs(gdot))
    mu2 = np.sum(mu_t * gamma) / np.sum(np.abs(gamma))
    return float(mu1), float(mu2), float(np.sum(gdot * gdot / P) / np.sum(np.abs(gdot)))


def friction_and_rate(ts, definition):
    """|mu*| and J' of friction_parts."""
    mu1, mu2, j = friction_parts(ts, definition)
    return float(np.hypot(mu1, mu2)), j


def wall_traction(walls, length_x):
    """The walls' shear stress and pressure (per length, both walls averaged) from the force the
    flowing discs exert on each wall: they hold each wall back against its motion (the top wall
    moves at +gdot H/2, so F_x(top) has the sign of -gdot) and push it away from the packing."""
    return ((walls["wall_bot_fx"] - walls["wall_top_fx"]) / (2.0 * length_x),
            (walls["wall_top_fy"] - walls["wall_bot_fy"]) / (2.0 * length_x))


def bulk_and_wall(run_dir):
    """(mu', mu'', J') of the bulk contacts (MODEL.md) and of the walls' traction, by shearcell-post's
    own averages over its summary's window (whole periods of the measured samples); steady runs give
    (mu, 0, J) with mu = <sigma>/<P>. J' of the walls divides by the walls' pressure."""
    run = io.read_run(run_dir)
    win = averages.select_window(run)
    sig_w, p_w = wall_traction({k: run.data[k] for k in WALL_SERIES}, run.attrs["length_x"])
    walls = dataclasses.replace(run, data=dict(run.data, sigma_xy=sig_w, P=p_w))
    out = []
    for r in (run, walls):
        if run.mode == "oscillatory":
            v, _ = averages.oscillatory_averages(r, win)
            out.append((float(v["mu_prime"]), float(v["mu_dprime"]), float(v["J_prime"])))
        else:
            v, _ = averages.steady_averages(r, win)
            out.append((float(v["mu"]), 0.0, float(v["J"])))
    return run, out[0], out[1]


def walls_table(run_dirs):
    print("| run | gamma_0 | J' | \\|mu*\\| bulk | \\|mu*\\| walls | walls/bulk | mu'' bulk | mu'' walls |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for d in run_dirs:
        run, (b1, b2, j), (w1, w2, _) = bulk_and_wall(d)
        g0 = f"{run.attrs['gamma0']:g}" if run.mode == "oscillatory" else "steady"
        b, w = np.hypot(b1, b2), np.hypot(w1, w2)
        print(f"| {os.path.basename(os.path.normpath(d))} | {g0} | {j:.3g} | {b:.4f} | {w:.4f} | {w / b:.3f} | {b2:.4f} | {w2:.4f} |")


def rows(results_dir, mu_p, definition):
    """The oscillatory records of friction mu_p (paper.load's, from RESULTS_DIR/amplitude-osc-*)
    as fits.fit_table rows, with J' and |mu*| rescaled to the definition."""
    out = []
    for r in paper.load(sorted(glob.glob(os.path.join(results_dir, "amplitude-osc-*")))):
        if r.steady_shear or not paper.same(r.mu_p, mu_p) or r.ts() is None:
            continue
        mu_ref, j_ref = friction_and_rate(r.ts(), "P(t)")
        mu_d, j_d = friction_and_rate(r.ts(), definition)
        rec = dict(r.rec)
        rec["J_prime"] *= j_d / j_ref
        rec["mu_abs"] *= mu_d / mu_ref
        rec["mu_abs_err"] *= mu_d / mu_ref
        out.append(rec)
    return out


def jamming_friction(results_dir, mu_p, definition):
    """gamma_0 -> the steady-exponent fit of |mu*| (fits.fit_table: steady points, J' < 1e-2)."""
    table = fits.fit_table(rows(results_dir, mu_p, definition))
    return {g["gamma0"]: g["fits_steady_n"]["mu"] for g in table["groups"] if g["mode"] == "oscillatory"}


def main(argv):
    if len(argv) > 1 and argv[1] == "--walls":
        return walls_table(argv[2:])
    results_dir = argv[1] if len(argv) > 1 else "run/campaigns/results"
    mu_p = float(argv[2]) if len(argv) > 2 else 0.4
    by_def = {d: jamming_friction(results_dir, mu_p, d) for d in DEFINITIONS}
    print("| gamma_0 | points | " + " | ".join(f"\\|mu*\\|_c, sigma/{d}" for d in DEFINITIONS) + " | published |")
    print("| --- | --- |" + " --- |" * (len(DEFINITIONS) + 1))
    for g0 in sorted(by_def["P(t)"], reverse=True):
        cells = []
        for d in DEFINITIONS:
            f = by_def[d].get(g0, {"ok": False})
            cells.append(f"{f['params']['mu_c']:.3f} ± {f['errors']['mu_c']:.3f}" if f["ok"] else "—")
        pub = published.mu_c(g0) if mu_p == published.MU_P else None
        n = by_def["P(t)"][g0].get("n_points", 0)
        print(f"| {g0:g} | {n} | " + " | ".join(cells) + f" | {'—' if pub is None else f'{pub[0]:.3f} ± {pub[1]:.3f}'} |")


if __name__ == "__main__":
    main(sys.argv)
