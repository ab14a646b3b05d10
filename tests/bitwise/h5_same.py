#!/usr/bin/env python3
"""Exit 0 when two HDF5 files hold the same datasets, recursively, bit for bit
(attributes, which carry the code revision and the configuration, are not compared).
A checkpoint of schema_version 1 is compared in the layout of version 2 (its
per-disc datasets x, y, vx, vy, w, radius as position, velocity,
angular_velocity, diameter = 2 radius: exact), so the renaming step itself
can be checked for the same bits.

usage: h5_same.py A.h5 B.h5
"""
import sys

import h5py
import numpy as np


def datasets(f):
    out = {}
    f.visititems(lambda name, obj: out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None)
    if f.attrs.get("schema") in (b"shearcell-checkpoint", "shearcell-checkpoint") and f.attrs["schema_version"] == 1:
        d = {k: out.pop(f"discs/{k}") for k in ("x", "y", "vx", "vy", "w", "radius")}
        out["discs/position"] = np.column_stack([d["x"], d["y"]])
        out["discs/velocity"] = np.column_stack([d["vx"], d["vy"]])
        out["discs/angular_velocity"] = d["w"]
        out["discs/diameter"] = 2.0 * d["radius"]
    return out


def main(a_path, b_path):
    with h5py.File(a_path, "r") as a, h5py.File(b_path, "r") as b:
        da, db = datasets(a), datasets(b)
        if sorted(da) != sorted(db):
            print(f"{a_path} and {b_path}: different datasets: {sorted(set(da) ^ set(db))}")
            return 1
        bad = []
        for k in sorted(da):
            x, y = da[k], db[k]
            if x.shape != y.shape or x.dtype != y.dtype or x.tobytes() != y.tobytes():
                bad.append(k)
        for k in bad:
            print(f"differs: {k}")
        print(f"{a_path}: {len(da)} datasets, {len(bad)} differ")
        return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
