"""Assertions for tests/mpi/test_stability.sh (docs/stability.md).

    stability_check.py RUN_DIR LOG [--window W] [--force-tol F] [--h-tol T]
                       [--last-overlap O] [--jammed-start] [--step]

Reads RUN_DIR/timeseries.h5 and the run's log and checks, over the last W
samples (the window):
  - every column is finite;
  - walls settled: the mean contact force per unit length on each wall,
    F_y(top)/L_x and -F_y(bottom)/L_x, is within F (relative) of the imposed
    P_ext of those rows (1, or pressure.step_factor after the step).  The wall
    equation zeta_w dy/dt = F_y -/+ P_ext L_x makes a wall whose force differs
    from P_ext L_x move, so this is the same statement as "the walls stopped";
  - H settled: |H(end) - H(start of window)| < T H;
  - overlaps bounded: the log's "largest overlap during shear" is below
    safety.max_overlap (a step beyond it would have stopped the run with
    exit code 3, so the bound holds at every step) and the last step's
    largest overlap is below O (relaxed, near k_n/P-sized overlaps).
--jammed-start: the first sample's wall force is above 10 P_ext (the start
really was jammed) and H grew from the first sample (the walls pushed out).
--step: the rows before the step are checked against P_ext = 1 over the W
samples before it, the window after it against the new P_ext.
Prints the measured figures (docs/stability.md quotes them).
"""
import argparse
import re

import h5py
import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument("run")
ap.add_argument("log")
ap.add_argument("--window", type=int, default=8)
ap.add_argument("--force-tol", type=float, default=0.05)
ap.add_argument("--h-tol", type=float, default=5e-4)
ap.add_argument("--last-overlap", type=float, default=2e-3)
ap.add_argument("--jammed-start", action="store_true")
ap.add_argument("--step", action="store_true")
a = ap.parse_args()

log = open(a.log).read()
m = re.search(r"largest overlap during shear: ([0-9.e+-]+) d \(last step ([0-9.e+-]+) d; safety.max_overlap ([0-9.e+-]+)\)", log)
assert m, "no 'largest overlap during shear' line in the log"
ov_run, ov_last, ov_safe = map(float, m.groups())
m = re.search(r"largest overlap while preparing ([0-9.e+-]+) d", log)
ov_prep = float(m.group(1)) if m else float("nan")

with h5py.File(f"{a.run}/timeseries.h5", "r") as f:
    L = float(f.attrs["length_x"])
    fac = float(f.attrs["pressure_step_factor"])
    s_step = float(f.attrs["pressure_step_strain"])
    cols = {k: f[k][()] for k in ("time", "strain_abs", "H", "P", "phi", "Z", "wall_top_fy", "wall_bot_fy")}
for k, v in cols.items():
    assert np.all(np.isfinite(v)), f"non-finite values in {k}"
s, H = cols["strain_abs"], cols["H"]
wt, wb = cols["wall_top_fy"] / L, -cols["wall_bot_fy"] / L
p_ext = np.where((s_step > 0) & (s >= s_step - 1e-12), fac, 1.0)
W = a.window
assert len(H) >= W + 1, f"only {len(H)} samples"


def check_window(sl, what):
    pe = p_ext[sl]
    assert np.all(pe == pe[0]), f"{what}: the window straddles the pressure step"
    pe = pe[0]
    t, b = wt[sl].mean(), wb[sl].mean()
    dh = abs(H[sl][-1] - H[sl][0])
    print(f"{what}: strain {s[sl][0]:.4g}..{s[sl][-1]:.4g}, P_ext {pe:g}: wall force/L top {t:.4f}, "
          f"bottom {b:.4f} (P_ext +- {a.force_tol:.0%}); |dH| {dh:.3g} d = {dh / H[sl][-1]:.2e} H "
          f"(limit {a.h_tol:g} H); bulk P {cols['P'][sl].mean():.4f}, phi {cols['phi'][sl].mean():.4f}, "
          f"Z {cols['Z'][sl].mean():.3f}")
    for name, v in (("top", t), ("bottom", b)):
        assert abs(v - pe) < a.force_tol * pe, f"{what}: {name} wall force/L {v:.4f} not within {a.force_tol:.0%} of P_ext {pe:g}"
    assert dh < a.h_tol * H[sl][-1], f"{what}: H still moves: {dh:.3g} d over the window"


check_window(slice(len(H) - W, len(H)), "window")
if a.step:
    k = int(np.argmax(p_ext != 1.0))
    assert p_ext[-1] != 1.0 and k >= W, "the step is not inside the run"
    check_window(slice(k - W, k), "before the step")
    print(f"step: P_ext 1 -> {fac:g} at strain {s[k]:.4g} (row {k}); first row after: wall force/L "
          f"top {wt[k + 1]:.4f}, bottom {wb[k + 1]:.4f}")
if a.jammed_start:
    print(f"jammed start: first sample wall force/L top {wt[0]:.1f}, bottom {wb[0]:.1f}, bulk P "
          f"{cols['P'][0]:.1f}; H {H[0]:.4f} -> {H.max():.4f} (max) -> {H[-1]:.4f}")
    assert min(wt[0], wb[0]) > 10, "the start was not jammed (wall force below 10 P_ext)"
    assert H.max() > H[0] + 0.05, "the walls did not push out"
print(f"overlap: preparing {ov_prep:.3g} d, during shear {ov_run:.3g} d (safety.max_overlap {ov_safe:g}), "
      f"last step {ov_last:.3g} d (limit {a.last_overlap:g})")
assert ov_run < ov_safe and ov_last < a.last_overlap, "overlap not bounded / not relaxed"
