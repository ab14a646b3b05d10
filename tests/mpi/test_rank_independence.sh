#!/usr/bin/env bash
# Same configuration and seed: bitwise-identical time series on 1, 2, 3 and
# 4 ranks, over more than 10^4 steps of a sheared frictional packing (steady)
# and through an oscillatory run (shear reversal).
source "$(dirname "$0")/common.sh"
STEADY=(--set system.n_discs=400 --set system.length_x=16 --set run.progress_seconds=0
        --set shear.mode=steady --set shear.J=0.05 --set contact.mu_p=0.4
        --set run.pre_strain=0.02 --set run.strain=0.1 --set run.sample_strain=0.005)
OSC=("${SMALL[@]}" --set shear.mode=oscillatory --set shear.J=0.1 --set shear.gamma0=0.01
     --set run.pre_strain=0.02 --set run.strain=0.12 --set run.samples_per_period=20)
for np in 1 2 3 4; do
    "${MPIRUN[@]}" -np $np "$BIN" "${STEADY[@]}" --set output.dir="$TMP/steady$np" > "$TMP/log$np" 2>&1 \
        || { cat "$TMP/log$np"; fail "steady run on $np ranks"; }
    "${MPIRUN[@]}" -np $np "$BIN" "${OSC[@]}" --set output.dir="$TMP/osc$np" > "$TMP/olog$np" 2>&1 \
        || { cat "$TMP/olog$np"; fail "oscillatory run on $np ranks"; }
done
steps=$(sed -n 's/^shearcell: \([0-9]*\) steps in.*/\1/p' "$TMP/log1")
[[ -n "$steps" && "$steps" -ge 10000 ]] || fail "steady run took $steps steps, fewer than 10^4"
builds=$(sed -n 's/.*steps in .* s, \([0-9]*\) neighbour-list builds/\1/p' "$TMP/log4")
[[ "$builds" -ge 10 ]] || fail "only $builds rebuilds: migration was not exercised"
for np in 2 3 4; do
    "$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/steady1/timeseries.h5" "$TMP/steady$np/timeseries.h5" --min-rows 20 \
        || fail "steady: 1 rank and $np ranks differ"
    "$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/osc1/timeseries.h5" "$TMP/osc$np/timeseries.h5" --min-rows 60 \
        || fail "oscillatory: 1 rank and $np ranks differ"
done
echo "rank independence: $steps steps, 1/2/3/4 ranks bitwise identical (steady and oscillatory)"

# The neighbour-list skin only changes when lists are rebuilt, never the
# result: positions are never wrapped in place and sums run in partner-id order.
"${MPIRUN[@]}" -np 2 "$BIN" "${STEADY[@]}" --set integrator.skin=0.1 --set output.dir="$TMP/skin" > "$TMP/skin.log" 2>&1 \
    || { cat "$TMP/skin.log"; fail "steady run with skin 0.1"; }
"$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/steady1/timeseries.h5" "$TMP/skin/timeseries.h5" --min-rows 20 \
    || fail "the skin changed the result"
echo "skin 0.1 and 0.3 bitwise identical"
