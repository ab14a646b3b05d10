#!/usr/bin/env bash
# The measured stress, P, phi (cut discs), Z, Z_s, chi_s, fabric and wall
# forces of a hand-built configuration against their closed form, with
# contacts across the periodic seam and across the rank boundary
# (tests/mpi/mpi_observables.c), on 1, 2 and 3 ranks: every value within its
# rounding of the expected one, and the same bits on every rank count.
source "$(dirname "$0")/common.sh"
EXE="${SHEARCELL_BUILD:-$ROOT/build}/tests/mpi_observables"
[[ -x "$EXE" ]] || fail "$EXE not built (make test builds it)"
for np in 1 2 3; do
    "${MPIRUN[@]}" -np $np "$EXE" > "$TMP/o$np.log" 2>&1 || { cat "$TMP/o$np.log"; fail "$np ranks: a measured value is not the closed form"; }
    grep -q "^observables: 0 failures on $np ranks" "$TMP/o$np.log" || { cat "$TMP/o$np.log"; fail "$np ranks: no summary line"; }
    grep '^ok ' "$TMP/o$np.log" > "$TMP/v$np"
done
[[ $(wc -l < "$TMP/v1") -gt 20 ]] || fail "too few values checked"
cmp -s "$TMP/v1" "$TMP/v2" || { diff "$TMP/v1" "$TMP/v2"; fail "values differ between 1 and 2 ranks"; }
cmp -s "$TMP/v1" "$TMP/v3" || { diff "$TMP/v1" "$TMP/v3"; fail "values differ between 1 and 3 ranks"; }
echo "observables: $(wc -l < "$TMP/v1") values equal to their closed form, the same bits on 1, 2 and 3 ranks"
