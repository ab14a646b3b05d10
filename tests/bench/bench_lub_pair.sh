#!/usr/bin/env bash
# Two builds of scheme 2 side by side, interleaved (on a shared machine whose speed drifts by
# tens of per cent over minutes, bench_lub_levers.sh's one-build-after-the-other can read that
# drift as a difference): REPS repetitions of bench_lub.sh with REPS=1 (scheme 1 then scheme 2,
# every J), alternately with OLD and NEW, on the same packings; prints the medians, the ratios,
# and NEW's scheme-2 speed over OLD's per repetition.
#   bash tests/bench/bench_lub_pair.sh OLD_BIN NEW_BIN   (REPS (7); PREP_DIR (packings, made
#   by OLD if missing), JS, N, LX, KN, ST, STEPS (6000) as in bench_lub.sh)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
[[ $# -eq 2 ]] || { echo "usage: $0 OLD_BIN NEW_BIN" >&2; exit 2; }
OLD=$1 NEW=$2
REPS=${REPS:-7}
export STEPS=${STEPS:-6000} PREP_DIR=${PREP_DIR:-/tmp/lub-levers/prep}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END{print (NR%2)?a[(NR+1)/2]:(a[NR/2]+a[NR/2+1])/2}'; }
for r in $(seq "$REPS"); do  # bench_lub.sh's rows: | J | scheme 1 | scheme 2 | ...
    for b in old new; do
        bin=$OLD; [[ $b == new ]] && bin=$NEW
        BIN=$bin REPS=1 bash "$ROOT/tests/bench/bench_lub.sh" | sed -n 's/^| \([0-9][0-9e.-]*\) | \([^|]*\) | \([^|]*\) |.*/\1 \2 \3/p' >> "$tmp/$b"
    done
done
echo "# $OLD against $NEW, $(date -u +%Y-%m-%dT%H:%MZ), load average $(cut -d' ' -f1-3 /proc/loadavg), $STEPS steps, medians of $REPS"
echo
echo "| J | scheme 1 (old, new) p-s/s | scheme 2 old p-s/s | scheme 2 new p-s/s | ratio old | ratio new | new/old per repetition |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
for J in $(awk '{print $1}' "$tmp/old" | awk '!seen[$0]++'); do
    read -ra s1o <<< "$(awk -v j="$J" '$1 == j {print $2}' "$tmp/old" | tr '\n' ' ')"
    read -ra s2o <<< "$(awk -v j="$J" '$1 == j {print $3}' "$tmp/old" | tr '\n' ' ')"
    read -ra s1n <<< "$(awk -v j="$J" '$1 == j {print $2}' "$tmp/new" | tr '\n' ' ')"
    read -ra s2n <<< "$(awk -v j="$J" '$1 == j {print $3}' "$tmp/new" | tr '\n' ' ')"
    per=$(paste -d' ' <(printf '%s\n' "${s2n[@]}") <(printf '%s\n' "${s2o[@]}") | awk '{printf "%.2f ", $1 / $2}')
    m1o=$(median "${s1o[@]}") m2o=$(median "${s2o[@]}") m1n=$(median "${s1n[@]}") m2n=$(median "${s2n[@]}")
    echo "| $J | $m1o, $m1n | $m2o | $m2n | $(awk -v a="$m1o" -v b="$m2o" 'BEGIN{printf "%.1f", a / b}') | $(awk -v a="$m1n" -v b="$m2n" 'BEGIN{printf "%.1f", a / b}') | ${per% } |"
done
