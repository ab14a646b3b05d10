#!/usr/bin/env bash
# Contact history crosses strip edges and the periodic seam intact, and the
# disc count is conserved (tests/mpi/mpi_history.c).
source "$(dirname "$0")/common.sh"
EXE="${SHEARCELL_BUILD:-$ROOT/build}/tests/mpi_history"
[[ -x "$EXE" ]] || fail "$EXE not built (make test builds it)"
for np in 1 2 3; do
    "${MPIRUN[@]}" -np $np "$EXE" "$TMP/springs$np" > "$TMP/h$np.log" 2>&1 || { cat "$TMP/h$np.log"; fail "$np ranks"; }
done
read -r _ springs _ migrated _ seam < <(grep '^springs' "$TMP/h3.log")
[[ $springs -gt 100 ]] || fail "only $springs live springs: not a frictional packing"
[[ $migrated -gt 0 ]] || fail "no spring migrated on 3 ranks: the test did not exercise migration"
[[ $seam -gt 0 ]] || fail "no disc crossed the periodic seam"
cmp -s "$TMP/springs1" "$TMP/springs2" || fail "springs differ between 1 and 2 ranks"
cmp -s "$TMP/springs1" "$TMP/springs3" || fail "springs differ between 1 and 3 ranks"
echo "history: $springs springs identical on 1/2/3 ranks, $migrated migrated with their disc, $seam discs across the seam"
