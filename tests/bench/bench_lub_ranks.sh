#!/usr/bin/env bash
# One scheme on 1 and 2 ranks, side by side on bench_lub.sh's packings: how much a second
# core buys a point (N = 1000 is small for two strips: the CG's reductions and halo
# exchanges per iteration are a larger share).  Each J's packing is continued for STEPS
# steps on 1 rank, then on 2, alternating, REPS times.  Prints a markdown table: medians of
# particle-steps/s and the speed-up 2 ranks / 1 rank (median of the repetitions' own).
#   JS ("1e-3 1e-2"), SCHEME (lubrication), STEPS (20000), REPS (3), BIN (bin/shearcell),
#   PREP_DIR, N, LX, KN, ST, PREP_STRAIN as in lub_runs.sh
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN:-$ROOT/bin/shearcell}
JS=${JS:-"1e-3 1e-2"}; SCHEME=${SCHEME:-lubrication}; STEPS=${STEPS:-20000}; REPS=${REPS:-3}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
PREP_DIR=${PREP_DIR:-$tmp}
source "$ROOT/tests/bench/lub_runs.sh"
lub_header "$BIN" "$SCHEME on 1 and 2 ranks" "$STEPS steps, medians of $REPS alternating repetitions"
echo "| J | 1 rank p-s/s | 2 ranks p-s/s | speed-up (median; each) | CG its/step |"
echo "| --- | --- | --- | --- | --- |"
for J in $JS; do
    lub_packing "$BIN" "$J" > /dev/null
    one=() two=() its=() up=()
    for r in $(seq "$REPS"); do
        for np in 1 2; do
            LUB_WRAP=("${LUB_MPIRUN[@]}" -np "$np")
            lub_continue "$BIN" "$J" "$SCHEME" "$STEPS" "$tmp/run"
            pss=$(sed -n 's/^particle-steps\/s: //p' "$tmp/run.log")
            if [[ $np == 1 ]]; then one+=("$pss"); else two+=("$pss"); fi
            its+=("$(lub_cg_iterations "$tmp/run.log")")
        done
        up+=("$(awk -v a="${one[-1]}" -v b="${two[-1]}" 'BEGIN{printf "%.2f", b / a}')")
    done
    echo "| $J | $(lub_median "${one[@]}") | $(lub_median "${two[@]}") | $(lub_median "${up[@]}"); ${up[*]} | $(lub_median "${its[@]:-}") |"
done
echo
echo "p-s/s: flowing discs x steps / seconds of the stepping loop; CG its: scheme 2's mean a step (0 for scheme 1)."
