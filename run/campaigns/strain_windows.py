#!/usr/bin/env python3
"""MODEL.md's oscillation averages over successive windows of an oscillatory run's measured stretch
(shearcell-post's error blocks of about WIDTH absolute strain, each averaged alone): how J', |mu*|,
mu', mu'', phi, Z and H move as a packing compacts (docs/paper.md, "Fits with the steady
exponents", its session-14 part).  For a point's value and error use `shearcell-post summary`.
    strain_windows.py RUN_DIR WIDTH
"""
import dataclasses
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "post"))
from shearcell_post import averages  # noqa: E402
from shearcell_post.io import read_run  # noqa: E402


def windows(path, width):
    run = read_run(path)
    win = averages.select_window(run, block_strain=width)
    spp = run.attrs["samples_per_period"]
    for b0, b1 in win.blocks:
        rows = win.rows[b0:b1]
        periods = [(i, i + spp) for i in range(0, b1 - b0, spp)]
        sub = dataclasses.replace(win, rows=rows, blocks=periods, drift_blocks=periods)
        vals, _ = averages.oscillatory_averages(run, sub)
        strain = run.data["strain_abs"][rows]
        yield dict(vals, **{"from": strain[0], "to": strain[-1]})


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    print("| strain | J' | \\|mu*\\| | mu' | mu'' | phi | Z | H |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in windows(sys.argv[1].rstrip("/"), float(sys.argv[2])):
        print(f"| {r['from']:.1f}-{r['to']:.1f} | {r['J_prime']:.2e} | {r['mu_abs']:.3f} | {r['mu_prime']:.3f} "
              f"| {r['mu_dprime']:.3f} | {r['phi']:.4f} | {r['Z']:.3f} | {r['H']:.2f} |")
