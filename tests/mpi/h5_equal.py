#!/usr/bin/env python3
"""Exit 0 when two timeseries.h5 files hold bitwise-identical datasets.

usage: h5_equal.py A.h5 B.h5 [--min-rows N]
"""
import sys

import h5py
import numpy as np


def main(argv):
    a_path, b_path = argv[1], argv[2]
    min_rows = int(argv[argv.index("--min-rows") + 1]) if "--min-rows" in argv else 1
    with h5py.File(a_path, "r") as a, h5py.File(b_path, "r") as b:
        names = sorted(k for k in a if isinstance(a[k], h5py.Dataset))
        if names != sorted(k for k in b if isinstance(b[k], h5py.Dataset)):
            print(f"different dataset names: {names} vs {sorted(b)}")
            return 1
        rows = a["time"].shape[0]
        if rows < min_rows:
            print(f"{a_path}: only {rows} rows, expected at least {min_rows}")
            return 1
        bad = [k for k in names if a[k].shape != b[k].shape
               or not np.array_equal(a[k][()], b[k][()])]
        if bad:
            for k in bad:
                x, y = a[k][()], b[k][()]
                if x.shape == y.shape:
                    i = np.argwhere(x != y)[0]
                    print(f"{k}: first difference at {tuple(i)}: {x[tuple(i)]!r} vs {y[tuple(i)]!r}")
                else:
                    print(f"{k}: shapes {x.shape} vs {y.shape}")
            return 1
    print(f"identical: {len(names)} datasets, {rows} rows")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
