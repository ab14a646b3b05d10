#!/usr/bin/env bash
# Checkpoints survive what SLURM and crashes do to a run:
#  - SIGTERM to the ranks (what SLURM sends before a time limit) -> a
#    checkpoint and exit code 75; the restart completes the run bitwise
#    identical to an uninterrupted one;
#  - kill -9 while a checkpoint is being written (test hook
#    SHEARCELL_TEST_CHECKPOINT_DELAY holds the complete temporary file
#    before the rename) leaves the previous checkpoint valid.
# (Refused checkpoints: test_restart_refusals.sh.)
source "$(dirname "$0")/common.sh"
CASE=("${SMALL[@]}" --set shear.mode=steady --set shear.J=0.05 --set contact.mu_p=0.4
      --set run.pre_strain=0.02 --set run.sample_strain=0.005 --set output.snapshot_strain=0)
wait_for() { # pattern file seconds
    for _ in $(seq 1 $((10 * $3))); do grep -q "$1" "$2" 2>/dev/null && return 0; sleep 0.1; done
    cat "$2"; fail "timed out waiting for '$1' in $2"
}
rank_pids() { pgrep -f -- "$1( |/|$)" | while read -r p; do
    [[ $(cat /proc/"$p"/comm 2>/dev/null) == shearcell ]] && echo "$p"; done; }

# the runs last ~3 s so that the signal surely arrives before the end
"${MPIRUN[@]}" -np 2 "$BIN" "${CASE[@]}" --set run.strain=1 --set output.dir="$TMP/full" > "$TMP/full.log" 2>&1 \
    || { cat "$TMP/full.log"; fail "uninterrupted run"; }

# --- SIGTERM -> checkpoint, exit 75, exact restart
"${MPIRUN[@]}" -np 2 "$BIN" "${CASE[@]}" --set run.strain=1 --set output.dir="$TMP/term" > "$TMP/term.log" 2>&1 &
job=$!
wait_for "packing ready" "$TMP/term.log" 20
sleep 0.2
pids=$(rank_pids "$TMP/term")
[[ -n "$pids" ]] || fail "no rank processes found"
kill -TERM $pids
set +e; wait $job; rc=$?; set -e
[[ $rc -eq 75 ]] || { cat "$TMP/term.log"; fail "SIGTERM gave exit code $rc, expected 75"; }
grep -q "signal received: checkpoint written" "$TMP/term.log" || fail "no checkpoint message"
expect_rc 0 "$TMP/term2.log" "${MPIRUN[@]}" -np 3 "$BIN" --restart "$TMP/term/checkpoint.h5"
"$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/full/timeseries.h5" "$TMP/term/timeseries.h5" --min-rows 40 \
    || fail "SIGTERM + restart differs from the uninterrupted run"

# --- kill -9 during a checkpoint write: the previous checkpoint stays usable
"${MPIRUN[@]}" -np 2 "$BIN" "${CASE[@]}" --set run.strain=0.06 --set output.dir="$TMP/k9" > "$TMP/k9a.log" 2>&1 \
    || fail "first half of the kill -9 case"
cp "$TMP/k9/checkpoint.h5" "$TMP/k9-before.h5"
SHEARCELL_TEST_CHECKPOINT_DELAY=60 "${MPIRUN[@]}" -np 2 "$BIN" --restart "$TMP/k9/checkpoint.h5" \
    --set run.strain=1 --set output.checkpoint_minutes=0.0001 > "$TMP/k9b.log" 2>&1 &
job=$!
wait_for "test hook" "$TMP/k9b.log" 20
[[ -s "$TMP/k9/checkpoint.h5.tmp" ]] || fail "no temporary checkpoint while the writer sleeps"
pids=$(rank_pids "$TMP/k9")
[[ -n "$pids" ]] || fail "no rank processes found for kill -9"
kill -9 $pids 2>/dev/null || true
wait $job 2>/dev/null || true
for _ in $(seq 50); do [[ -z "$(rank_pids "$TMP/k9")" ]] && break; sleep 0.1; done
cmp -s "$TMP/k9/checkpoint.h5" "$TMP/k9-before.h5" || fail "the previous checkpoint was changed by the killed write"
rm -f "$TMP/k9/checkpoint.h5.tmp"
expect_rc 0 "$TMP/k9c.log" "${MPIRUN[@]}" -np 2 "$BIN" --restart "$TMP/k9/checkpoint.h5" --set run.strain=1
"$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/full/timeseries.h5" "$TMP/k9/timeseries.h5" --min-rows 40 \
    || fail "restart after kill -9 differs from the uninterrupted run"

echo "signals and crashes: SIGTERM -> exit 75 + exact restart on another rank count, kill -9 mid-write leaves the old checkpoint usable"
