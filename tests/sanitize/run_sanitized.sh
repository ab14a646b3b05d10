#!/usr/bin/env bash
# make check-sanitize: the C unit tests and every MPI script (or SAN_MPI_TESTS) against the
# ASan + UBSan build (SHEARCELL_BIN, SHEARCELL_BUILD set by the Makefile).
# Any sanitizer report fails the test that printed it.  Ends "N passed, N failed".
set -uo pipefail
cd "$(dirname "$0")/../.."
SAN_BUILD=${1:-build-san}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
passed=0 failed=0
one() { # name command...
    local name=$1; shift
    local log; log=$(mktemp)
    local t0=$SECONDS
    "$@" > "$log" 2>&1; local rc=$?
    if grep -qE "ERROR: (Address|Leak)Sanitizer|runtime error:|SUMMARY: (Address|Undefined)" "$log"; then rc=99; fi
    if [[ $rc -eq 0 ]]; then passed=$((passed + 1)); printf '  ok    %-40s %4d s\n' "$name" $((SECONDS - t0))
    else failed=$((failed + 1)); printf '  FAIL  %-40s %4d s (rc %d)\n' "$name" $((SECONDS - t0)) "$rc"
         grep -E -A12 "ERROR: |runtime error:" "$log" | head -60 | sed 's/^/        | /'
         [[ $rc -ne 99 ]] && tail -n 20 "$log" | sed 's/^/        | /'; fi
    rm -f "$log"
}
echo "sanitized C unit tests ($SAN_BUILD/tests)"
for t in "$SAN_BUILD"/tests/test_*; do [[ -x $t ]] && one "unit/$(basename "$t")" "$t"; done
echo "sanitized MPI scripts ($SHEARCELL_BIN)"
# SAN_MPI_TESTS="test_a test_b" narrows the MPI scripts (make check-sanitize-quick, CI)
for t in tests/mpi/test_*.sh; do
    name=$(basename "$t" .sh)
    [[ -n ${SAN_MPI_TESTS-} && " $SAN_MPI_TESTS " != *" $name "* ]] && continue
    one "mpi/$name" bash "$t"
done
echo "$passed passed, $failed failed"
[[ $failed -eq 0 ]]
