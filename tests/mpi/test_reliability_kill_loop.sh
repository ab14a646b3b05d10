#!/usr/bin/env bash
# kill -9 at points read from the run's own progress, in a run that checkpoints at every sample
# boundary (output.checkpoint_minutes tiny), each followed by a restart from whatever
# checkpoint.h5 is on disk: KILLS times (default 20), then the run is completed.  Each leg is
# killed at a kill point drawn from: while it restores ("restarting from" in its log, before its
# first new checkpoint), or just after its 1st, 2nd or 3rd new checkpoint (a new inode of
# checkpoint.h5: the file is replaced atomically) plus 0-20 ms (stepping, or writing the next).
# Kill points are progress, not times, but they are seen by polling (every 10 ms): on a fast
# machine a leg may write a few checkpoints more than its kill point before the poll sees them
# (up to ~10 samples measured on an idle machine), so the run has 300 samples for 20 legs.  Every restart must
# resume from the last good checkpoint (step never goes back), and the final state must equal
# an uninterrupted run's, bit for bit: timeseries.h5 (h5_equal.py) and the final checkpoint's
# disc, history and wall datasets.  RELIABILITY_KILLS / RELIABILITY_SEED override.
source "$(dirname "$0")/common.sh"
KILLS=${RELIABILITY_KILLS:-20}
RANDOM=${RELIABILITY_SEED:-12345}
CASE=("${SMALL[@]}" --set shear.mode=steady --set shear.J=0.05 --set contact.mu_p=0.4
      --set run.pre_strain=0.02 --set run.sample_strain=0.005 --set output.snapshot_strain=0.05
      --set run.strain=1.5)
LEG_TIMEOUT_S=${LEG_TIMEOUT_S:-300}  # a leg that reaches no kill point in this long has hung
rank_pids() { pgrep -f -- "$1( |/|$)" | while read -r p; do
    [[ $(cat /proc/"$p"/comm 2>/dev/null) == shearcell ]] && echo "$p"; done; }
ck_step() { "$PY" -c 'import h5py,sys; print(int(h5py.File(sys.argv[1],"r").attrs["step"]))' "$1"; }

"${MPIRUN[@]}" -np 2 "$BIN" "${CASE[@]}" --set output.dir="$TMP/full" > "$TMP/full.log" 2>&1 \
    || { cat "$TMP/full.log"; fail "uninterrupted run"; }
# the first leg must leave a checkpoint before the loop: run a short piece
"${MPIRUN[@]}" -np 2 "$BIN" "${CASE[@]}" --set run.strain=0.01 --set output.dir="$TMP/k" > "$TMP/k0.log" 2>&1 \
    || { cat "$TMP/k0.log"; fail "first leg"; }
last=$(ck_step "$TMP/k/checkpoint.h5")
resumed=0 killed=0
inode() { stat -c %i "$TMP/k/checkpoint.h5" 2>/dev/null; }
for i in $(seq 1 "$KILLS"); do
    np=$((1 + RANDOM % 2))
    point=$((RANDOM % 4))  # 0: while restoring; m > 0: after the m-th new checkpoint
    "${MPIRUN[@]}" -np $np "$BIN" --restart "$TMP/k/checkpoint.h5" --set run.strain=1.5 \
        --set output.checkpoint_minutes=1e-9 > "$TMP/k$i.log" 2>&1 &
    job=$!
    seen=$(inode) new=0 t_end=$((SECONDS + LEG_TIMEOUT_S)) where= pids=
    while [[ -z $where ]]; do
        # the ranks' pids are looked up while the leg runs, so that the kill at the kill point
        # is immediate: a pgrep there (tens of ms) lets a fast machine write several more
        # checkpoints, and the legs then outrun the loop
        (($(wc -w <<< "$pids") < np)) && pids=$(rank_pids "$TMP/k/checkpoint.h5" || true)
        kill -0 $job 2>/dev/null || { cat "$TMP/k$i.log"; fail "kill $i: the run ended before its kill point $point"; }
        ((SECONDS < t_end)) || fail "kill $i: no kill point reached in $LEG_TIMEOUT_S s"
        if ((point == 0)); then
            grep -q "restarting from" "$TMP/k$i.log" && where="restoring"
        else
            now_inode=$(inode)
            [[ -n $now_inode && $now_inode != "$seen" ]] && { seen=$now_inode; new=$((new + 1)); }
            ((new >= point)) && where="after new checkpoint $point"
        fi
        [[ -n $where ]] || sleep 0.01
    done
    ((point > 0)) && sleep "$(awk -v r=$RANDOM 'BEGIN{printf "%.3f", 0.02 * r / 32768}')"
    (($(wc -w <<< "$pids") == np)) || pids=$(rank_pids "$TMP/k/checkpoint.h5" || true)
    [[ -n "$pids" ]] || { cat "$TMP/k$i.log"; fail "kill $i: no rank to kill at its kill point ($where)"; }
    kill -9 $pids 2>/dev/null || true
    killed=$((killed + 1))
    wait $job 2>/dev/null || true
    for _ in $(seq 50); do [[ -z "$(rank_pids "$TMP/k/checkpoint.h5")" ]] && break; sleep 0.1; done
    grep -q "restarting from" "$TMP/k$i.log" && resumed=$((resumed + 1))
    if grep -q "refused" "$TMP/k$i.log"; then cat "$TMP/k$i.log"; fail "kill $i: the checkpoint on disk was refused"; fi
    grep -q "^wrote " "$TMP/k$i.log" && fail "kill $i: the run completed: the loop cannot outrun it"
    now=$(ck_step "$TMP/k/checkpoint.h5") || fail "kill $i: checkpoint.h5 unreadable after kill -9"
    [[ $now -ge $last ]] || fail "kill $i: checkpoint went back from step $last to $now"
    echo "kill $i ($np rank(s), $where): checkpoint at step $now"
    last=$now
done
"${MPIRUN[@]}" -np 2 "$BIN" --restart "$TMP/k/checkpoint.h5" --set run.strain=1.5 > "$TMP/kend.log" 2>&1 \
    || { cat "$TMP/kend.log"; fail "final restart"; }
"$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/full/timeseries.h5" "$TMP/k/timeseries.h5" --min-rows 100 \
    || fail "time series after $killed kills differs from the uninterrupted run"
"$PY" - "$TMP/full/checkpoint.h5" "$TMP/k/checkpoint.h5" <<'PYEOF' || fail "final checkpoint differs"
import sys
import h5py, numpy as np
with h5py.File(sys.argv[1], "r") as a, h5py.File(sys.argv[2], "r") as b:
    assert a.attrs["step"] == b.attrs["step"], (a.attrs["step"], b.attrs["step"])
    for g in ("discs", "history", "walls"):
        for k in a[g]:
            assert np.array_equal(a[g][k][()], b[g][k][()]), (g, k)
    print("final checkpoints identical at step", int(a.attrs["step"]))
PYEOF
[[ $killed -eq $KILLS ]] || fail "only $killed of $KILLS kills"
ls "$TMP/k" | grep -q '\.tmp$' && echo "(stale temporaries after the kills, as expected: $(ls "$TMP/k" | grep -c '\.tmp$'))"
echo "kill loop: $killed kill -9 at progress points, $resumed restarts resumed, final state bitwise identical"
