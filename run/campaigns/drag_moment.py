#!/usr/bin/env python3
"""Where the walls' and the bulk's shear stress part: the drag moment, from snapshots.

Every flowing disc is in force balance, F_contact + zeta (u_f - u) = 0, so the moment
sum_i (y_i - y_mid) of it vanishes: the contact virial exceeds the walls' traction by the drag
moment -zeta sum_i (y_i - y_mid) du_i / (L_x H), du = u_x - gdot (y - y_mid) the disc's x-velocity
relative to the affine flow (docs/paper.md, "Fits with the steady exponents", session 16). This
reads a run's snapshots (output.snapshot_strain > 0, velocities of the last step) and prints, over
them, the drag moment, its part from the mean profile <du>(y) in sixteen slabs of H, the bulk
shear rate (a straight line through the bulk discs' u_x) over the imposed one, the mean
<du>(y)/(gdot H) profile, and beside them the bulk contact stress and the walls' traction of the
time series at the same instants.
    drag_moment.py RUN_DIR        (zeta from the run's fluid.phi0)
"""
import configparser
import glob
import os
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from definitions_check import WALL_SERIES, wall_traction  # noqa: E402  (one definition of the walls' stress)
from shearcell_post import io  # noqa: E402  (on the path definitions_check puts it)

SLABS = 16


def zeta_of(config_text):
    cp = configparser.ConfigParser(interpolation=None)
    cp.read_string(config_text)
    return 3 * np.pi / (1 - float(cp["fluid"]["phi0"]))  # MODEL.md's drag, eta_f = 1


def drag_moment(path):
    """(moment, its mean-profile part, bulk shear rate / imposed, <du>/(gdot H) per slab, time)
    of one snapshot; moment per area in P_ext units, the sign of the bulk-minus-walls stress."""
    with h5py.File(path, "r") as s:
        a = dict(s.attrs)
        flowing = s["discs/wall"][()] == 0
        y = s["discs/position"][()][flowing, 1]
        vx = s["discs/velocity"][()][flowing, 0]
    config = a["config"].decode() if isinstance(a["config"], bytes) else a["config"]
    zeta = zeta_of(config)
    ym, H, g = 0.5 * (a["y_bottom"] + a["y_top"]), a["H"], a["gdot"]
    du = vx - g * (y - ym)
    slab = np.clip(((y - a["y_bottom"]) / H * SLABS).astype(int), 0, SLABS - 1)
    mean = np.array([du[slab == b].mean() if np.any(slab == b) else 0.0 for b in range(SLABS)])
    area = a["length_x"] * H
    bulk = (y > a["y_bottom"] + 5) & (y < a["y_top"] - 5)
    rate = np.polyfit(y[bulk] - ym, vx[bulk], 1)[0] / g
    return (-zeta * np.sum((y - ym) * du) / area, -zeta * np.sum((y - ym) * mean[slab]) / area,
            rate, mean / (g * H), a["time"])


def main(run_dir):
    snaps = sorted(glob.glob(os.path.join(run_dir, "snapshot_*.h5")))[1:]  # the first: before any step
    run = io.read_run(run_dir)
    t, bulk_s = run.data["time"], run.data["sigma_xy"]
    wall_s, _ = wall_traction({k: run.data[k] for k in WALL_SERIES}, run.attrs["length_x"])
    rows = [drag_moment(p) for p in snaps]
    k = [int(np.argmin(abs(t - r[4]))) for r in rows]
    col = lambda i: np.array([r[i] for r in rows])
    se = lambda x: x.std(ddof=1) / np.sqrt(len(x))
    diff = bulk_s[k] - wall_s[k]
    print(f"{len(rows)} snapshots; drag moment {col(0).mean():.4f} ± {se(col(0)):.4f} "
          f"(mean profile {col(1).mean():.4f} ± {se(col(1)):.4f}); bulk - walls {diff.mean():.4f} ± {se(diff):.4f} "
          f"(bulk {bulk_s[k].mean():.4f}, walls {wall_s[k].mean():.4f}); bulk shear rate / imposed "
          f"{col(2).mean():.4f} ± {se(col(2)):.4f}")
    print("<du>/(gdot H), bottom to top: " + " ".join(f"{v:+.4f}" for v in np.mean([r[3] for r in rows], axis=0)))


if __name__ == "__main__":
    main(sys.argv[1])
