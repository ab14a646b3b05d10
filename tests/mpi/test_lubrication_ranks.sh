#!/usr/bin/env bash
# Scheme 2 (lubrication, inertia): the same configuration and seed give
# bitwise-identical time series on 1, 2 and 3 ranks (the PCG velocity solve
# sums in partner-id order and reduces exactly), through migrations, and
# across a checkpoint restart (half the strain on 2 ranks, the rest on 3).
source "$(dirname "$0")/common.sh"
LUB=(--set system.n_discs=150 --set system.length_x=12 --set run.progress_seconds=0
     --set shear.mode=steady --set shear.J=0.05 --set contact.mu_p=0.4
     --set integrator.scheme=lubrication --set integrator.stokes=0.01
     --set run.pre_strain=0.005 --set run.strain=0.01 --set run.sample_strain=0.001
     --set output.snapshot_strain=0)
for np in 1 2 3; do
    "${MPIRUN[@]}" -np $np "$BIN" "${LUB[@]}" --set output.dir="$TMP/lub$np" > "$TMP/log$np" 2>&1 \
        || { cat "$TMP/log$np"; fail "lubrication run on $np ranks"; }
done
steps=$(sed -n 's/^shearcell: \([0-9]*\) steps in.*/\1/p' "$TMP/log1")
builds=$(sed -n 's/.*steps in .* s, \([0-9]*\) neighbour-list builds/\1/p' "$TMP/log3")
[[ "$builds" -ge 5 ]] || fail "only $builds rebuilds: migration was not exercised"
for np in 2 3; do
    "$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/lub1/timeseries.h5" "$TMP/lub$np/timeseries.h5" --min-rows 10 \
        || fail "lubrication: 1 rank and $np ranks differ"
done
"${MPIRUN[@]}" -np 2 "$BIN" "${LUB[@]}" --set run.strain=0.005 --set output.dir="$TMP/half" > "$TMP/loghalf" 2>&1 \
    || { cat "$TMP/loghalf"; fail "lubrication run to half the strain"; }
"${MPIRUN[@]}" -np 3 "$BIN" --restart "$TMP/half/checkpoint.h5" --set run.strain=0.01 > "$TMP/logrestart" 2>&1 \
    || { cat "$TMP/logrestart"; fail "lubrication restart on 3 ranks"; }
"$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/lub1/timeseries.h5" "$TMP/half/timeseries.h5" --min-rows 10 \
    || fail "lubrication: the restarted run (2 -> 3 ranks) differs from the uninterrupted one"
echo "lubrication scheme: $steps steps, $builds rebuilds on 3 ranks, 1/2/3 ranks and a 2 -> 3 rank restart bitwise identical"
