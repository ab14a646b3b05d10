#!/usr/bin/env bash
# Instructions per particle-step of scheme 1 and scheme 2 (St 0.01) on bench_lub.sh's packings,
# for each build named (valgrind --tool=callgrind counts them repeatably where wall time on a
# shared machine does not; only instructions inside sim_step count), and their ratio, which is
# issue 21's measure in instructions instead of seconds.  Prints a markdown table.
#   bash tests/bench/callgrind_lub.sh BIN [BIN ...]
#   JS ("1e-3 1e-2"), PREP_DIR (the packings; made with the first BIN if missing),
#   STEPS2 (300 steps of scheme 2), STEPS1 (1000 of scheme 1), N, LX, KN as in lub_runs.sh
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
[[ $# -ge 1 ]] || { echo "usage: $0 BIN [BIN ...]" >&2; exit 2; }
command -v valgrind > /dev/null || { echo "valgrind is not installed (apt-get install valgrind)" >&2; exit 2; }
JS=${JS:-"1e-3 1e-2"}; STEPS2=${STEPS2:-300}; STEPS1=${STEPS1:-1000}
PREP_DIR=${PREP_DIR:-/tmp/lub-levers/prep}
source "$ROOT/tests/bench/lub_runs.sh"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
LUB_WRAP=(valgrind --tool=callgrind --toggle-collect=sim_step --callgrind-out-file="$tmp/cg")
count() {  # BIN J SCHEME STEPS -> "instructions cg_iterations"
    lub_continue "$1" "$2" "$3" "$4" "$tmp/run"
    echo "$(sed -n 's/^summary: //p' "$tmp/cg") $(lub_cg_iterations "$tmp/run.log")"
}
for J in $JS; do lub_packing "$1" "$J" > /dev/null; done  # made by the first build
echo "# callgrind, $(date -u +%Y-%m-%d), N $N, L_x $LX, k_n/P $KN, St $ST, 1 rank: $STEPS1 steps of scheme 1, $STEPS2 of scheme 2"
echo
echo "| build | J | scheme 1 instructions/particle-step | scheme 2 instructions/particle-step | ratio | CG its/step |"
echo "| --- | --- | --- | --- | --- | --- |"
for bin in "$@"; do
    rev=$("$bin" --version | awk '{print $4}' | tr -d ')')
    for J in $JS; do
        read -r i1 _ <<< "$(count "$bin" "$J" overdamped "$STEPS1")"
        read -r i2 its <<< "$(count "$bin" "$J" lubrication "$STEPS2")"
        awk -v r="$rev" -v j="$J" -v a="$i1" -v b="$i2" -v s1="$STEPS1" -v s2="$STEPS2" -v n="$N" -v it="$its" \
            'BEGIN{x = a / (s1 * n); y = b / (s2 * n); printf "| %s | %s | %.0f | %.0f | %.2f | %s |\n", r, j, x, y, y / x, it}'
    done
done
