#!/usr/bin/env bash
# Two builds of scheme 2 side by side, interleaved run by run (on a shared machine whose
# speed drifts by tens of per cent over minutes, bench_lub_levers.sh's one-build-after-the-
# other can read that drift as a difference): REPS repetitions of (scheme 1 with OLD,
# scheme 2 with OLD, scheme 2 with NEW, scheme 1 with NEW) on make bench-lub's packings, and
# the medians, the ratios, and NEW's scheme-2 speed over OLD's per repetition.
#   bash tests/bench/bench_lub_pair.sh OLD_BIN NEW_BIN   (PREP_DIR: bench_lub.sh's packings,
#   made there if missing; JS, N, LX, KN, ST, STEPS (6000), REPS (7) as in bench_lub.sh)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
[[ $# -eq 2 ]] || { echo "usage: $0 OLD_BIN NEW_BIN" >&2; exit 2; }
OLD=$1 NEW=$2
JS=${JS:-"1e-3 1e-2"}; N=${N:-1000}; LX=${LX:-32}; KN=${KN:-3e4}; ST=${ST:-0.01}
STEPS=${STEPS:-6000}; REPS=${REPS:-7}; PREP_STRAIN=${PREP_STRAIN:-0.5}
export PREP_DIR=${PREP_DIR:-/tmp/lub-levers/prep}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
MPIRUN=(mpirun --oversubscribe); [[ $(id -u) -eq 0 ]] && MPIRUN+=(--allow-run-as-root)
# the packings (and nothing else) from bench_lub.sh, with OLD
BIN=$OLD JS="$JS" N=$N LX=$LX KN=$KN ST=$ST STEPS=10 REPS=1 bash "$ROOT/tests/bench/bench_lub.sh" > /dev/null
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END{print (NR%2)?a[(NR+1)/2]:(a[NR/2]+a[NR/2+1])/2}'; }
phi0=$("$OLD" --print-config | sed -n 's/^phi0 = //p')
dt=$(awk -v k="$KN" -v p="$phi0" 'BEGIN{printf "%.10g", 0.1 * 3 * 3.14159265358979 / (1 - p) / k}')
one_run() {  # BIN J SCHEME -> particle-steps/s
    local strain out=$tmp/run
    strain=$(awk -v s="$STEPS" -v d="$dt" -v j="$2" 'BEGIN{printf "%.8g", (s - 0.5) * d * j}')
    "${MPIRUN[@]}" -np 1 "$1" --set system.n_discs="$N" --set system.length_x="$LX" --set contact.kn_over_P="$KN" \
        --set shear.mode=steady --set output.snapshot_strain=0 --set run.progress_seconds=0 \
        --set output.checkpoint_minutes=0 --set shear.J="$2" --set run.pre_strain=0 \
        --set system.start_from="$PREP_DIR/prep-$N-$LX-$KN-$2-$PREP_STRAIN/checkpoint.h5" \
        --set integrator.scheme="$3" --set integrator.stokes="$ST" --set run.strain="$strain" \
        --set run.sample_strain="$strain" --set output.dir="$out" > "$out.log" 2>&1 || { cat "$out.log" >&2; exit 1; }
    sed -n 's/^particle-steps\/s: //p' "$out.log"
    rm -rf "$out"
}
echo "# $OLD against $NEW, $(date -u +%Y-%m-%dT%H:%MZ), load average $(cut -d' ' -f1-3 /proc/loadavg), N $N, $STEPS steps, medians of $REPS"
echo
echo "| J | scheme 1 (old, new) p-s/s | scheme 2 old p-s/s | scheme 2 new p-s/s | ratio old | ratio new | new/old per repetition |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
for J in $JS; do
    s1o=() s2o=() s2n=() s1n=() per=()
    for r in $(seq "$REPS"); do
        s1o+=("$(one_run "$OLD" "$J" overdamped)")
        s2o+=("$(one_run "$OLD" "$J" lubrication)")
        s2n+=("$(one_run "$NEW" "$J" lubrication)")
        s1n+=("$(one_run "$NEW" "$J" overdamped)")
        per+=("$(awk -v a="${s2n[-1]}" -v b="${s2o[-1]}" 'BEGIN{printf "%.2f", a / b}')")
    done
    m1o=$(median "${s1o[@]}") m2o=$(median "${s2o[@]}") m2n=$(median "${s2n[@]}") m1n=$(median "${s1n[@]}")
    echo "| $J | $m1o, $m1n | $m2o | $m2n | $(awk -v a="$m1o" -v b="$m2o" 'BEGIN{printf "%.1f", a / b}') | $(awk -v a="$m1n" -v b="$m2n" 'BEGIN{printf "%.1f", a / b}') | ${per[*]} |"
done
