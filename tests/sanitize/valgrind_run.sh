#!/usr/bin/env bash
# make check-valgrind: valgrind memcheck on a short 2-rank run (snapshots,
# checkpoint, restart), Open MPI's known noise suppressed with the file
# Debian ships plus tests/sanitize/valgrind.supp.  Fails on any error or
# definite/indirect leak attributed to shearcell.
source "$(dirname "$0")/../mpi/common.sh"
SUPP=(--suppressions="$ROOT/tests/sanitize/valgrind.supp")
[[ -f /usr/share/openmpi/openmpi-valgrind.supp ]] && SUPP+=(--suppressions=/usr/share/openmpi/openmpi-valgrind.supp)
VG=(valgrind --tool=memcheck --error-exitcode=42 --leak-check=full --show-leak-kinds=definite,indirect
    --errors-for-leak-kinds=definite,indirect --track-origins=yes "${SUPP[@]}" --log-file="$TMP/vg.%p.log")
CASE=(--set system.n_discs=200 --set system.length_x=16 --set run.progress_seconds=0 --set shear.mode=steady
      --set shear.J=0.05 --set run.pre_strain=0.005 --set run.sample_strain=0.005 --set output.snapshot_strain=0.005
      --set output.contacts=true)
"${MPIRUN[@]}" -np 2 "${VG[@]}" "$BIN" "${CASE[@]}" --set run.strain=0.005 --set output.dir="$TMP/vg" \
    > "$TMP/run1.log" 2>&1 || { cat "$TMP/run1.log"; tail -n 60 "$TMP"/vg.*.log; fail "valgrind run"; }
"${MPIRUN[@]}" -np 2 "${VG[@]}" "$BIN" --restart "$TMP/vg/checkpoint.h5" --set run.strain=0.01 \
    > "$TMP/run2.log" 2>&1 || { cat "$TMP/run2.log"; tail -n 60 "$TMP"/vg.*.log; fail "valgrind restart"; }
n=0
for f in "$TMP"/vg.*.log; do
    n=$((n + 1))
    grep -H "ERROR SUMMARY\|definitely lost\|indirectly lost" "$f" | sed "s|$TMP/||"
    grep -q "ERROR SUMMARY: 0 errors" "$f" || { sed -n '1,200p' "$f"; fail "valgrind reported errors in $f"; }
done
[[ $n -eq 4 ]] || fail "expected 4 valgrind logs (2 ranks x 2 runs), got $n"
echo "valgrind: 2-rank run + restart, 0 errors, no definite/indirect leaks"
