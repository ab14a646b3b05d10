#!/usr/bin/env bash
# Instructions per particle-step of scheme 1 and scheme 2 (St 0.01) on bench_lub.sh's packings,
# for each build named (valgrind --tool=callgrind counts them repeatably where wall time on a
# shared machine does not; only instructions inside sim_step count), and their ratio, which is
# issue 21's measure in instructions instead of seconds.  Prints a markdown table.
#   bash tests/bench/callgrind_lub.sh BIN [BIN ...]
#   JS ("1e-3 1e-2"), PREP_DIR (the packings; made by bench_lub.sh with the first BIN if missing),
#   STEPS2 (300 steps of scheme 2), STEPS1 (1000 of scheme 1), N, LX, KN as in bench_lub.sh
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
[[ $# -ge 1 ]] || { echo "usage: $0 BIN [BIN ...]" >&2; exit 2; }
command -v valgrind > /dev/null || { echo "valgrind is not installed (apt-get install valgrind)" >&2; exit 2; }
JS=${JS:-"1e-3 1e-2"}; N=${N:-1000}; LX=${LX:-32}; KN=${KN:-3e4}
STEPS2=${STEPS2:-300}; STEPS1=${STEPS1:-1000}
export PREP_DIR=${PREP_DIR:-/tmp/lub-levers/prep} OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
phi0=$("$1" --print-config | sed -n 's/^phi0 = //p')
dt=$(awk -v k="$KN" -v p="$phi0" 'BEGIN{printf "%.10g", 0.1 * 3 * 3.14159265358979 / (1 - p) / k}')
count() {  # BIN J SCHEME STEPS -> "instructions cg_iterations"
    local strain out="$tmp/run"
    strain=$(awk -v s="$4" -v d="$dt" -v j="$2" 'BEGIN{printf "%.8g", (s - 0.5) * d * j}')
    rm -rf "$out"
    valgrind --tool=callgrind --toggle-collect=sim_step --callgrind-out-file="$tmp/cg" "$1" \
        --set system.n_discs="$N" --set system.length_x="$LX" --set contact.kn_over_P="$KN" \
        --set shear.mode=steady --set output.snapshot_strain=0 --set run.progress_seconds=0 \
        --set output.checkpoint_minutes=0 --set shear.J="$2" --set run.pre_strain=0 \
        --set system.start_from="$PREP_DIR/prep-$N-$LX-$KN-$2-0.5/checkpoint.h5" \
        --set integrator.scheme="$3" --set integrator.stokes=0.01 --set run.strain="$strain" \
        --set run.sample_strain="$strain" --set output.dir="$out" > "$tmp/log" 2>&1 || { tail "$tmp/log" >&2; exit 1; }
    echo "$(sed -n 's/^summary: //p' "$tmp/cg") $(sed -n 's/.*lubrication solver: \([0-9.]*\) CG iterations.*/\1/p' "$tmp/log")"
}
for J in $JS; do  # the packings, as bench_lub.sh makes them
    [[ -f $PREP_DIR/prep-$N-$LX-$KN-$J-0.5/checkpoint.h5 ]] ||
        BIN=$1 JS=$J REPS=1 STEPS=10 N=$N LX=$LX KN=$KN bash "$ROOT/tests/bench/bench_lub.sh" > /dev/null
done
echo "# callgrind, $(date -u +%Y-%m-%d), N $N, L_x $LX, k_n/P $KN, St 0.01, 1 rank: $STEPS1 steps of scheme 1, $STEPS2 of scheme 2"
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
