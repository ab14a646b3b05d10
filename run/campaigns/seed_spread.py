#!/usr/bin/env python3
"""The spread over independent packings (seeds) of one point against its block errors.

A reversible state repeats itself period after period, so the jackknife errors over its periods
say how exactly it repeats, not how another packing prepared the same way would differ (docs/
paper.md, "Equilibration"). This groups the extract records of the given directories by
(mu_p, gamma_0, peak J), prints each record and, for a group of two or more, the mean, the
standard deviation over the records and that deviation over the median block error; steady is
the stored statistics judged by the current rule (shearcell_post.steady.recheck).
    seed_spread.py RECORD_DIR_OR_JSON [...]
"""
import glob
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "post"))
from shearcell_post import steady  # noqa: E402

QUANTITIES = ("J_prime", "mu_abs", "mu_dprime", "phi", "Z")


def load(paths):
    """{(mu_p, gamma0, J_input): [(name, record)]} of the oscillatory records in paths (record
    directories, or record .json files)."""
    groups = {}
    for d in paths:
        for f in [d] if d.endswith(".json") else sorted(glob.glob(os.path.join(d, "*.json"))):
            with open(f) as fh:
                r = json.load(fh)
            if r.get("mode") != "oscillatory":
                continue
            groups.setdefault((r["mu_p"], r["gamma0"], r["J_input"]), []).append((r["extract"]["name"], r))
    return groups


def spread(recs):
    """{quantity: (mean, sd over the records, sd / median block error)} for two or more records."""
    out = {}
    for q in QUANTITIES:
        v = np.array([r[q] for _, r in recs], dtype=float)
        e = np.median([r[q + "_err"] for _, r in recs])
        sd = float(v.std(ddof=1))
        out[q] = (float(v.mean()), sd, sd / e if e > 0 else float("inf"))
    return out


def main(paths):
    head = "| mu_p | gamma_0 | peak J | record | J' | \\|mu*\\| | mu'' | phi | Z | steady |"
    print(head)
    print("| --- " * 10 + "|")
    for (mu_p, g0, J), recs in sorted(load(paths).items(), key=lambda kv: (-kv[0][0], -kv[0][1], -kv[0][2])):
        for name, r in recs:
            cells = [f"{r[q]:.5g} ± {r[q + '_err']:.1g}" for q in QUANTITIES]
            print(f"| {mu_p:g} | {g0:g} | {J:g} | {name} | " + " | ".join(cells)
                  + f" | {'yes' if steady.recheck(r['steady_checks'])[0] else 'no'} |")  # the current rule
        if len(recs) > 1:
            s = spread(recs)
            print(f"| {mu_p:g} | {g0:g} | {J:g} | mean ± sd ({len(recs)}) | "
                  + " | ".join(f"{s[q][0]:.5g} ± {s[q][1]:.1g}" for q in QUANTITIES) + " | |")
            print(f"| {mu_p:g} | {g0:g} | {J:g} | sd / median block error | "
                  + " | ".join(f"{s[q][2]:.3g}" for q in QUANTITIES) + " | |")


if __name__ == "__main__":
    main(sys.argv[1:])
