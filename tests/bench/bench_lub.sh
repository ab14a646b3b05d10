#!/usr/bin/env bash
# make bench-lub: scheme 2 (lubrication) against scheme 1 (overdamped) per
# particle-step, side by side on the same dense sheared packings, 1 rank
# (issue 21: "at most 5 times scheme 1 at St = 0.01, J = 1e-3 and 1e-2,
# N = 1000, k_n/P = 3e4").  For each J a packing is prepared once with
# scheme 1 (the default scene's preparation, then PREP_STRAIN of steady shear
# at J), then both schemes continue from it (system.start_from) for STEPS
# steps, alternating, REPS times.  Prints a markdown table: medians of
# particle-steps/s, their ratio, and scheme 2's mean CG iterations per step.
#   JS (default "1e-3 1e-2"), N (1000), LX (32), KN (3e4), ST (0.01),
#   STEPS (2000), REPS (3), PREP_STRAIN (0.5), PREP_DIR (keep packings),
#   BIN (bin/shearcell), SET (extra --set KEY=VALUE words for scheme 2 runs)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN:-$ROOT/bin/shearcell}
JS=${JS:-"1e-3 1e-2"}; STEPS=${STEPS:-2000}; REPS=${REPS:-3}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
PREP_DIR=${PREP_DIR:-$tmp}
source "$ROOT/tests/bench/lub_runs.sh"
LUB_WRAP=("${LUB_MPIRUN[@]}" -np 1)
spread=()
lub_header "$BIN" "scheme 2 against scheme 1" "1 rank, $STEPS steps, medians of $REPS alternating repetitions${SET:+, scheme 2 with $SET}"
echo "| J | scheme 1 p-s/s | scheme 2 p-s/s | ratio (1/2) | CG its/step (mean) | CG its (max) | ratio per repetition (median; each) |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
for J in $JS; do
    lub_packing "$BIN" "$J" > /dev/null
    one=() two=() its=() mx=()
    for r in $(seq "$REPS"); do
        for scheme in overdamped lubrication; do
            out="$tmp/$J-$scheme-$r"
            extra=(); [[ $scheme == lubrication ]] && read -ra extra <<< "${SET:-}"
            lub_continue "$BIN" "$J" "$scheme" "$STEPS" "$out" "${extra[@]}"
            pss=$(sed -n 's/^particle-steps\/s: //p' "$out.log")
            if [[ $scheme == overdamped ]]; then one+=("$pss"); else
                two+=("$pss"); its+=("$(lub_cg_iterations "$out.log")"); mx+=("$(lub_cg_max "$out.log")")
            fi
            rm -rf "$out"
        done
    done
    m1=$(lub_median "${one[@]}"); m2=$(lub_median "${two[@]}")
    per=$(paste -d' ' <(printf '%s\n' "${one[@]}") <(printf '%s\n' "${two[@]}") | awk '{printf "%.2f ", $1 / $2}')
    read -ra per_a <<< "$per"
    echo "| $J | $m1 | $m2 | $(awk -v a="$m1" -v b="$m2" 'BEGIN{printf "%.1f", a / b}') | $(lub_median "${its[@]}") | $(lub_median "${mx[@]}") | $(lub_median "${per_a[@]}"); ${per% } |"
    spread+=("$J $(printf '%s\n' "${per_a[@]}" | sort -g | awk 'NR == 1 {lo = $1} {hi = $1} END {printf "%.2f", hi / lo}')")
done
echo
echo "spread of the per-repetition ratios (largest / smallest): $(printf 'J %s, ' "${spread[@]}" | sed 's/, $//')"
if printf '%s\n' "${spread[@]}" | awk '$2 > 1.15 {bad = 1} END {exit !bad}'; then
    echo "WARNING: a spread above 1.15: the machine's speed moved between the runs of a repetition; measure again"
fi
echo "p-s/s: flowing discs x steps / seconds of the stepping loop; ratio: how many times scheme 1's speed scheme 2's is (the issue asks <= 5);"
echo "ratio per repetition: the same of each repetition's two runs, a few seconds apart (robust where the machine's speed drifts between repetitions)."
