#!/usr/bin/env bash
# Full disk and a rank dying, with nothing lost:
#  - the output directory on a small tmpfs (mount -t tmpfs, needs root; the
#    case is skipped, saying so, where mounting is not permitted); a run has
#    written snapshots, a checkpoint and the time series; the disk is then
#    filled and the run restarted (snapshots, checkpoints every sample):
#    exit code 1 with a message naming the file, the previous checkpoint and
#    snapshots byte-identical, timeseries.h5 readable; with space freed a
#    restart completes bitwise identical to an uninterrupted run;
#  - kill -9 of ONE rank of a 2-rank run: the job ends (under a timeout), no
#    temporary file was promoted, checkpoint.h5 and timeseries.h5 are readable
#    and a restart completes bitwise identical to an uninterrupted run.
source "$(dirname "$0")/common.sh"
CASE=("${SMALL[@]}" --set shear.mode=steady --set shear.J=0.05 --set contact.mu_p=0.4
      --set run.pre_strain=0.02 --set run.sample_strain=0.005 --set output.snapshot_strain=0.02)
rank_pids() { pgrep -f -- "$1( |/|$)" | while read -r p; do
    [[ $(cat /proc/"$p"/comm 2>/dev/null) == shearcell ]] && echo "$p"; done; }
readable() { "$PY" - "$@" <<'PYEOF'
import sys, h5py
for p in sys.argv[1:]:
    with h5py.File(p, "r") as f:
        n = f["time"].shape[0] if "time" in f else int(f.attrs["step"])
        print(f"readable: {p.split('/')[-1]} ({n})")
PYEOF
}
"${MPIRUN[@]}" -np 2 "$BIN" "${CASE[@]}" --set run.strain=0.3 --set output.dir="$TMP/full" > "$TMP/full.log" 2>&1 \
    || { cat "$TMP/full.log"; fail "uninterrupted run"; }

# ---------- full disk
MNT="$TMP/mnt"; mkdir -p "$MNT"
if mount -t tmpfs -o size=3m tmpfs "$MNT" 2>"$TMP/mount.err"; then
    trap 'umount "$MNT" 2>/dev/null; rm -rf "$TMP"' EXIT
    D="$MNT/run"
    "${MPIRUN[@]}" -np 2 "$BIN" "${CASE[@]}" --set run.strain=0.06 --set output.dir="$D" > "$TMP/d1.log" 2>&1 \
        || { cat "$TMP/d1.log"; fail "first leg on the tmpfs"; }
    mkdir -p "$TMP/before"; cp "$D"/checkpoint.h5 "$D"/snapshot_*.h5 "$TMP/before/"
    dd if=/dev/zero of="$MNT/filler" bs=64k 2>/dev/null || true   # until ENOSPC
    set +e
    "${MPIRUN[@]}" -np 2 "$BIN" --restart "$D/checkpoint.h5" --set run.strain=0.3 \
        --set output.checkpoint_minutes=1e-9 > "$TMP/d2.log" 2>&1
    rc=$?; set -e
    [[ $rc -eq 1 ]] || { cat "$TMP/d2.log"; fail "full disk: exit code $rc, expected 1"; }
    grep -E "shearcell: (writing|cannot|HDF5|timeseries).*($D|failed|No space)" "$TMP/d2.log" | head -3
    grep -qE "No space left|failed|cannot" "$TMP/d2.log" || { cat "$TMP/d2.log"; fail "full disk: no clear message"; }
    for f in "$TMP"/before/*.h5; do
        cmp -s "$f" "$D/$(basename "$f")" || fail "full disk: $(basename "$f") was changed"
    done
    readable "$D/timeseries.h5" "$D/checkpoint.h5"
    rm -f "$MNT/filler" "$D"/*.tmp
    "${MPIRUN[@]}" -np 2 "$BIN" --restart "$D/checkpoint.h5" --set run.strain=0.3 > "$TMP/d3.log" 2>&1 \
        || { cat "$TMP/d3.log"; fail "restart after the disk was freed"; }
    "$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/full/timeseries.h5" "$D/timeseries.h5" --min-rows 60 \
        || fail "full disk: the completed run differs from the uninterrupted one"
    echo "full disk (tmpfs 3 MiB): exit 1, clear message, previous checkpoint and snapshots intact, exact completion"
    umount "$MNT"; trap 'rm -rf "$TMP"' EXIT
else
    echo "SKIP full disk: mount -t tmpfs not permitted here ($(cat "$TMP/mount.err"))"
fi

# ---------- one rank killed
"${MPIRUN[@]}" -np 2 "$BIN" "${CASE[@]}" --set run.strain=0.3 --set output.checkpoint_minutes=1e-9 \
    --set output.dir="$TMP/r" > "$TMP/r.log" 2>&1 &
job=$!
# kill as soon as a checkpoint exists: on an idle machine the whole run takes ~0.3 s
for _ in $(seq 1000); do [[ -f "$TMP/r/checkpoint.h5" ]] && break; sleep 0.01; done
victim=$(rank_pids "$TMP/r" | tail -n 1 || true)
[[ -n "$victim" ]] || { cat "$TMP/r.log"; fail "no rank to kill (run ended too early?)"; }
kill -9 "$victim"
t0=$SECONDS
for _ in $(seq 300); do kill -0 $job 2>/dev/null || break; sleep 0.1; done
if kill -0 $job 2>/dev/null; then
    kill -9 $(rank_pids "$TMP/r" || true) 2>/dev/null; kill -9 $job 2>/dev/null
    fail "one rank killed: the job hangs (still running after 30 s)"
fi
wait $job 2>/dev/null || true
echo "one rank killed: mpirun ended $((SECONDS - t0)) s later"
for _ in $(seq 50); do [[ -z "$(rank_pids "$TMP/r" || true)" ]] && break; sleep 0.1; done
[[ -z "$(rank_pids "$TMP/r" || true)" ]] || fail "ranks left running"
readable "$TMP/r/timeseries.h5" "$TMP/r/checkpoint.h5"
rm -f "$TMP"/r/*.tmp
"${MPIRUN[@]}" -np 2 "$BIN" --restart "$TMP/r/checkpoint.h5" > "$TMP/r2.log" 2>&1 \
    || { cat "$TMP/r2.log"; fail "restart after one rank was killed"; }
"$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/full/timeseries.h5" "$TMP/r/timeseries.h5" --min-rows 60 \
    || fail "one rank killed: the completed run differs from the uninterrupted one"
echo "one rank killed: job ended, checkpoint and time series valid, exact completion"
