#!/usr/bin/env bash
# Runs every test suite (or the ones named: unit mpi python) and ends with
# one summary line "N passed, N failed, N skipped".  Exit code non-zero on any failure.
# A test that cannot run here exits 77 (skipped, not passed); a case inside a test that
# cannot run prints a line "SKIP <case>: <why>", counted and listed as skipped.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
suites=("$@")
((${#suites[@]})) || suites=(unit mpi python)
passed=0 failed=0 skipped=0 failures=() skips=()
record() { # name rc seconds
    if [[ $2 -eq 0 ]]; then passed=$((passed + 1)); printf '  ok    %-44s %6.1f s\n' "$1" "$3"
    elif [[ $2 -eq 77 ]]; then skipped=$((skipped + 1)); skips+=("$1"); printf '  SKIP  %-44s %6.1f s\n' "$1" "$3"
    else failed=$((failed + 1)); failures+=("$1"); printf '  FAIL  %-44s %6.1f s\n' "$1" "$3"; fi
}
run_one() { # name command...
    local name=$1; shift
    local log; log=$(mktemp)
    local t0; t0=$(date +%s.%N)
    "$@" > "$log" 2>&1; local rc=$?
    local t1; t1=$(date +%s.%N)
    record "$name" $rc "$(awk -v a="$t0" -v b="$t1" "BEGIN{print b-a}")"
    if [[ $rc -ne 0 ]]; then sed 's/^/        | /' "$log" | tail -n 40; fi
    local line
    while IFS= read -r line; do  # cases that could not run here
        skipped=$((skipped + 1)); line=${line#SKIP }; line=${line#SKIPPED }; skips+=("$name: $line"); echo "        skipped: $line"
    done < <(grep -E '^SKIP(PED)? ' "$log")
    rm -f "$log"
}
for suite in "${suites[@]}"; do
    case $suite in
    unit)
        echo "C unit tests (cmocka)"
        for t in build/tests/test_*; do [[ -x $t ]] && run_one "unit/$(basename "$t")" "$t"; done ;;
    mpi)
        echo "MPI runs (1 to 4 ranks)"
        for t in tests/mpi/test_*.sh; do run_one "mpi/$(basename "$t" .sh)" bash "$t"; done ;;
    python)
        echo "Python tests (pytest)"
        run_one "python/pytest" env PYTHONPATH="$ROOT/post" "$ROOT/.venv/bin/python" -m pytest -q -rs tests/python ;;
    *) echo "unknown suite $suite"; exit 2 ;;
    esac
done
echo
for f in "${failures[@]-}"; do [[ -n "$f" ]] && echo "failed: $f"; done
for f in "${skips[@]-}"; do [[ -n "$f" ]] && echo "skipped: $f"; done
echo "$passed passed, $failed failed, $skipped skipped"
[[ $failed -eq 0 ]]
