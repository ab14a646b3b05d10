#!/usr/bin/env python3
"""How closely each period of an oscillatory run's measured window repeats the one before.

A packing that stops rearranging (a reversible, or absorbing, state) repeats itself every period:
its time series does, to rounding.  The steady-state test (shearcell-post summary) then compares
a drift with block errors that are themselves almost zero and can flag a state that no longer
changes.  This prints, per run, the median over consecutive periods of

    max_t |H(t + T) - H(t)| / <H>        and        max_t |sigma(t + T) - sigma(t)| / rms(sigma)

(docs/paper.md, "Equilibration").  Usage: period_repeat.py RUN_DIR [RUN_DIR ...]
"""
import sys

import h5py
import numpy as np


def period_repeat(path):
    with h5py.File(path + "/timeseries.h5", "r") as f:
        spp = int(f.attrs["samples_per_period"])
        m = f["measuring"][:].astype(bool)
        H, sig = f["H"][:][m], f["sigma_xy"][:][m]
    n = len(H) // spp
    if n < 2:
        return n, None, None
    Hp, Sp = H[: n * spp].reshape(n, spp), sig[: n * spp].reshape(n, spp)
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
        except OSError as e:  # a running point's file is locked by its writer
            print(f"| {d.rstrip('/').split('/')[-1]} | | not readable: {e.__class__.__name__} | |")
            continue
        cells = (f"{h:.1e}", f"{s:.1e}") if h is not None else ("fewer than 2 periods measured", "")
        print(f"| {d.rstrip('/').split('/')[-1]} | {n} | {cells[0]} | {cells[1]} |")
