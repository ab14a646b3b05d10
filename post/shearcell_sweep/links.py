"""`links save|restore`: a sweep's state small enough to commit, so that a new checkout resumes it.

A sweep directory (sweeps/NAME, not in git) holds every point's time series and checkpoint.
`save` copies into ROOT/NAME/POINT, for each chain (a point on its own is a chain of one):
  - every done point's records (LINK_FILES without the checkpoint), so that a new checkout's
    queue skips it; the chain's last done point keeps its checkpoint too, which the next point
    of the chain starts from;
  - every point stopped with a checkpoint (SIGINT/SIGTERM, a session's end), with its time
    series so far (a restart appends to it), unless that is over ts_max_mb: such a point then
    starts again in a new checkout, from its chain.
A running point is left out (its checkpoint may be half written): stop it first.
`restore` copies each ROOT/NAME/POINT into the sweep directory where that point has no
run.json yet (never over a point's own state), before `run` expands and resumes the sweep.
"""

from __future__ import annotations

import os
import shutil

from .local import CHECKPOINT, RUN_JSON, sweep_states

LINK_FILES = ("checkpoint.h5", RUN_JSON, "attempts.jsonl", "run-record.txt", "run.ini", "config.ini",
              "point.json")
TIMESERIES = "timeseries.h5"


def _copy(src_dir, dest_dir, files):
    if os.path.isdir(dest_dir):
        shutil.rmtree(dest_dir)
    os.makedirs(dest_dir)
    for f in files:
        src = os.path.join(src_dir, f)
        if os.path.isfile(src):
            shutil.copy2(src, dest_dir)


def save(sd, root, ts_max_mb=16.0, running=frozenset(), log=print):
    """Save SweepDir sd's done and checkpointed points into root/sd.name; -> points saved."""
    dest = os.path.join(root, sd.name)
    states = sweep_states(sd)
    saved = []
    for chain in sd.chains:
        done = [p for p in chain if states[p["index"]] == "done"]
        for p in done:
            keep_checkpoint = p is done[-1]
            _copy(p["path"], os.path.join(dest, p["dir"]),
                  [f for f in LINK_FILES if keep_checkpoint or f != CHECKPOINT])
            saved.append(p["name"])
        if done:
            log(f"saved {sd.name}: chain up to {done[-1]['name']}")
        for p in chain:
            if states[p["index"]] != "checkpointed":
                continue
            if p["index"] in running:
                log(f"not saved {sd.name}: {p['name']} is running (stop it first: it checkpoints)")
                continue
            ts = os.path.join(p["path"], TIMESERIES)
            mb = os.path.getsize(ts) / 2**20 if os.path.isfile(ts) else 0.0
            if mb > ts_max_mb:
                log(f"not saved {sd.name}: {p['name']}, checkpointed, but its time series is {mb:.0f} MB "
                    f"(over {ts_max_mb:g}): a new checkout starts it again from its chain")
                continue
            _copy(p["path"], os.path.join(dest, p["dir"]), LINK_FILES + (TIMESERIES,))
            saved.append(p["name"])
            log(f"saved {sd.name}: {p['name']}, checkpointed (resumes from it)")
    return saved


def restore(name, path, root, log=print):
    """Copy root/name/POINT into path/POINT for each point without a run.json there; -> restored."""
    src = os.path.join(root, name)
    restored = []
    if not os.path.isdir(src):
        return restored
    for point in sorted(os.listdir(src)):
        s = os.path.join(src, point)
        if not os.path.isdir(s) or os.path.exists(os.path.join(path, point, RUN_JSON)):
            continue
        os.makedirs(os.path.join(path, point), exist_ok=True)
        for f in os.listdir(s):
            shutil.copy2(os.path.join(s, f), os.path.join(path, point))
        restored.append(point)
        log(f"restored {name}/{point} from {root}")
    return restored
