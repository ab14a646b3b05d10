"""What ParaView must show for a run directory, from the run's own files:
writes JSON for check_xdmf.py (run with the project's .venv, which has h5py).

Usage: expected.py RUN_DIR SCHEMA_DOC > expected.json

Per snapshot (sorted by index): its time, the rows of /discs (the points
ParaView must make), and sums of x, y, vx, vy and diameter, so the check
sees that each time step holds that snapshot's data.  Field names: the
/discs datasets other than `position` (the geometry), which must also be
the point arrays listed in SCHEMA_DOC's `snapshots.xdmf` section."""
import json
import os
import re
import sys

import h5py
import numpy as np


def doc_point_arrays(doc_path):
    """{name: components} from the point-array table of the snapshots.xdmf section."""
    text = open(doc_path).read()
    start = text.index("## `snapshots.xdmf`")
    end = text.find("\n# ", start)
    section = text[start:end if end >= 0 else None]
    rows = re.findall(r"^\| `(\w+)` \| (\d) \|", section, flags=re.M)
    if not rows:
        sys.exit(f"expected.py: no point-array table in the snapshots.xdmf section of {doc_path}")
    return {name: int(comps) for name, comps in rows}


def main():
    run_dir, doc_path = sys.argv[1:3]
    names = sorted(n for n in os.listdir(run_dir) if re.fullmatch(r"snapshot_\d{6}\.h5", n))
    if len(names) < 3:
        sys.exit(f"expected.py: {len(names)} snapshots in {run_dir}, the check wants at least 3")
    snaps, fields = [], None
    for name in names:
        with h5py.File(os.path.join(run_dir, name), "r") as f:
            schema = f.attrs["schema"]
            schema = schema.decode() if isinstance(schema, bytes) else str(schema)
            if schema != "shearcell-snapshot":
                sys.exit(f"expected.py: {name}: schema {schema!r}")
            g = f["discs"]
            here = {k: (1 if g[k].ndim == 1 else g[k].shape[1]) for k in g if k != "position"}
            if fields is None:
                fields = here
            elif here != fields:
                sys.exit(f"expected.py: {name}: /discs holds {sorted(here)}, earlier snapshots {sorted(fields)}")
            pos, vel, diam = g["position"][()], g["velocity"][()], g["diameter"][()]
            n = int(f.attrs["n_total"])
            if pos.shape[0] != n:
                sys.exit(f"expected.py: {name}: n_total {n} but {pos.shape[0]} rows")
            snaps.append({"file": name, "time": float(f.attrs["time"]), "n_points": n,
                          "sum_x": float(pos[:, 0].sum()), "sum_y": float(pos[:, 1].sum()),
                          "sum_vx": float(vel[:, 0].sum()), "sum_vy": float(vel[:, 1].sum()),
                          "sum_diameter": float(diam.sum()),
                          "disc_area": float(np.sum(np.pi * diam ** 2 / 4)),
                          "box": [float(np.min(pos[:, 0] - diam / 2)), float(np.max(pos[:, 0] + diam / 2)),
                                  float(np.min(pos[:, 1] - diam / 2)), float(np.max(pos[:, 1] + diam / 2))],
                          "vx_range": [float(vel[:, 0].min()), float(vel[:, 0].max())]})
    documented = doc_point_arrays(doc_path)
    if documented != fields:
        sys.exit(f"expected.py: {doc_path} documents the point arrays {documented}, "
                 f"the snapshots' /discs holds {fields} (besides position)")
    json.dump({"snapshots": snaps, "fields": fields}, sys.stdout, indent=1)


if __name__ == "__main__":
    main()
