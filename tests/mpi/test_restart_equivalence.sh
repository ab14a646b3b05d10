#!/usr/bin/env bash
# Checkpoint/restart is exact: one run to strain 2S against a run to S plus
# a restart to 2S gives bitwise-identical time series (every dataset) and
# snapshots, restarting on the same (2 -> 2) and on other rank counts
# (2 -> 1, 1 -> 3).
source "$(dirname "$0")/common.sh"
CASE=("${SMALL[@]}" --set shear.mode=steady --set shear.J=0.05 --set contact.mu_p=0.4
      --set run.pre_strain=0.02 --set run.sample_strain=0.005
      --set output.snapshot_strain=0.02 --set output.contacts=true)
run() { # np dir strain [extra...]
    local np=$1 dir=$2 strain=$3; shift 3
    "${MPIRUN[@]}" -np "$np" "$BIN" "${CASE[@]}" --set run.strain="$strain" --set output.dir="$dir" "$@" \
        > "$dir.log" 2>&1 || { cat "$dir.log"; fail "run to strain $strain on $np ranks"; }
}
restart() { # np checkpoint strain
    "${MPIRUN[@]}" -np "$1" "$BIN" --restart "$2" --set run.strain="$3" > "$2.log" 2>&1 \
        || { cat "$2.log"; fail "restart of $2 on $1 ranks"; }
}
run 2 "$TMP/full" 0.08
for pair in 2:2 2:1 1:3; do
    a=${pair%:*} b=${pair#*:}
    run "$a" "$TMP/half$a$b" 0.04
    restart "$b" "$TMP/half$a$b/checkpoint.h5" 0.08
    grep -q "restarting from" "$TMP/half$a$b/checkpoint.h5.log" || fail "no restart message"
    grep -q "written by code revision" "$TMP/half$a$b/checkpoint.h5.log" && fail "a restart by the same revision notes another revision"
    "$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/full/timeseries.h5" "$TMP/half$a$b/timeseries.h5" --min-rows 20 \
        || fail "time series of the restarted run ($a -> $b ranks) differs"
    "$PY" - "$TMP/full" "$TMP/half$a$b" <<'PYEOF' || fail "snapshots of the restarted run ($a -> $b ranks) differ"
import glob, os, sys
import h5py, numpy as np
a_dir, b_dir = sys.argv[1:3]
names = sorted(os.path.basename(p) for p in glob.glob(os.path.join(a_dir, "snapshot_*.h5")))
assert len(names) >= 4, names
assert names == sorted(os.path.basename(p) for p in glob.glob(os.path.join(b_dir, "snapshot_*.h5")))
for n in names:
    with h5py.File(os.path.join(a_dir, n)) as a, h5py.File(os.path.join(b_dir, n)) as b:
        for g in ("discs", "contacts"):
            for k in a[g]:
                assert np.array_equal(a[g][k][()], b[g][k][()]), (n, g, k)
        for k in ("time", "step", "strain", "y_bottom", "y_top"):
            assert a.attrs[k] == b.attrs[k], (n, k)
# the XDMF of the restarted run lists every snapshot, like the uninterrupted one
xa = open(os.path.join(a_dir, "snapshots.xdmf")).read()
xb = open(os.path.join(b_dir, "snapshots.xdmf")).read()
assert xa == xb
PYEOF
done
# a restart to the strain already reached has nothing to do
"${MPIRUN[@]}" -np 1 "$BIN" --restart "$TMP/full/checkpoint.h5" > "$TMP/noop.log" 2>&1 || fail "no-op restart failed"
grep -q "nothing to do" "$TMP/noop.log" || fail "no-op restart did not say so"
echo "restart equivalence: 2->2, 2->1, 1->3 ranks bitwise identical to the uninterrupted run"
