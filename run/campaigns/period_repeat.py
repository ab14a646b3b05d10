#!/usr/bin/env python3
"""How closely each period of an oscillatory run's measured window repeats the one before.

A packing that stops rearranging (a reversible, or absorbing, state) repeats itself every period:
its time series does, to rounding.  The steady-state test (shearcell-post summary) then compares
a drift with block errors that are themselves almost zero and can flag a state that no longer
changes.  This prints, per run, the median over consecutive periods of

    max_t |H(t + T) - H(t)| / <H>        and        max_t |sigma(t + T) - sigma(t)| / rms(sigma)

(docs/paper.md, "Equilibration").  Usage: period_repeat.py RUN_DIR [RUN_DIR ...]
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "post"))
from shearcell_post import averages  # noqa: E402
from shearcell_post.io import BadInput, read_run  # noqa: E402


def period_repeat(path):
    """-> (whole periods measured, H repeat, sigma repeat); None for both below two periods."""
    run = read_run(path)
    try:
        win = averages.select_window(run)  # shearcell-post's whole periods of the measured stretch
    except BadInput:  # no whole period yet
        return 0, None, None
    n, spp = win.n_periods, run.attrs["samples_per_period"]
    if n < 2:
        return n, None, None
    Hp, Sp = (run.data[q][win.rows].reshape(n, spp) for q in ("H", "sigma_xy"))
    dH = np.abs(np.diff(Hp, axis=0)).max(axis=1) / Hp.mean()
    dS = np.abs(np.diff(Sp, axis=0)).max(axis=1) / np.sqrt(np.mean(Sp ** 2))
    return n, float(np.median(dH)), float(np.median(dS))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    print("| run | periods | H repeat | sigma repeat |")
    print("| --- | --- | --- | --- |")
    for d in sys.argv[1:]:
        try:
            n, h, s = period_repeat(d.rstrip("/"))
        except (OSError, BadInput) as e:  # e.g. a running point's file, locked by its writer
            print(f"| {d.rstrip('/').split('/')[-1]} | | not readable: {e.__class__.__name__} | |")
            continue
        cells = (f"{h:.1e}", f"{s:.1e}") if h is not None else ("fewer than 2 periods measured", "")
        print(f"| {d.rstrip('/').split('/')[-1]} | {n} | {cells[0]} | {cells[1]} |")
