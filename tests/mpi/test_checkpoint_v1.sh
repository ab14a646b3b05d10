#!/usr/bin/env bash
# A checkpoint of schema_version 1 (per-disc datasets x, y, vx, vy, w, radius;
# written by ca2654a, tests/fixtures/make_checkpoint_v1.sh) is still read:
# continuing it on 1 and on 2 ranks gives the time series that the old build
# wrote for the same continuation, bit for bit, and the new checkpoint is
# version 2 (position, velocity, angular_velocity, diameter, as in snapshots).
source "$(dirname "$0")/common.sh"
FIX="$ROOT/tests/fixtures/checkpoint-v1"
for np in 1 2; do
    cp -r "$FIX/run" "$TMP/r$np"
    "${MPIRUN[@]}" -np "$np" "$BIN" --restart "$TMP/r$np/checkpoint.h5" --set output.dir="$TMP/r$np" \
        --set run.strain=0.03 > "$TMP/r$np.log" 2>&1 || { cat "$TMP/r$np.log"; fail "restart from v1 on $np rank(s)"; }
    "$PY" "$ROOT/tests/bitwise/h5_same.py" "$FIX/continued.h5" "$TMP/r$np/timeseries.h5" \
        || fail "$np rank(s): the continuation of a v1 checkpoint differs from the old build's"
done
"$PY" - "$TMP/r2/checkpoint.h5" <<'PYEOF'
import sys, h5py
with h5py.File(sys.argv[1]) as f:
    assert f.attrs["schema_version"] == 2, f.attrs["schema_version"]
    assert sorted(f["discs"]) == ["angular_velocity", "diameter", "gid", "position", "velocity"], sorted(f["discs"])
    assert f["discs/position"].shape == (300, 2)
PYEOF
echo "checkpoint v1: read on 1 and 2 ranks, continuation bitwise equal to the old build's; rewritten as v2"
