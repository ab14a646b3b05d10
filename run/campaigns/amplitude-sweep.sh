#!/usr/bin/env bash
# The strain-amplitude campaign of issue 17 (MODEL.md, "Reference results: the
# strain-amplitude sweep") in one command, from the repository root:
#
#   run/campaigns/amplitude-sweep.sh run [shearcell-sweep run options]   # run or resume all
#   run/campaigns/amplitude-sweep.sh status | cost | gather
#   run/campaigns/amplitude-sweep.sh paper    # small results -> run/campaigns/results/,
#                                             # figures + table -> docs/paper/
#
# `run` goes through the sweep files in PARTS order (steady first: the
# baseline; then the large and the small amplitudes), each with
# bin/shearcell-sweep (chains along J, -j 2 by default: two chains at a time);
# Ctrl-C checkpoints the running points, the same command resumes.
# PARTS="osc-small" narrows it; extra options go to shearcell-sweep run
# (e.g. --only 0-5 for the frictional chain of one gamma_0).
set -euo pipefail
cd "$(dirname "$0")/../.."
PARTS=${PARTS:-"steady osc-large osc-small"}
RESULTS=${RESULTS:-run/campaigns/results}
FIGURES=${FIGURES:-docs/paper}
cmd=${1:-status}
shift || true
sweeps=()
for p in $PARTS; do sweeps+=("run/campaigns/amplitude-$p.ini"); done
case "$cmd" in
run)
    for s in "${sweeps[@]}"; do
        echo "== $s"
        nice -n "${NICE:-10}" bin/shearcell-sweep run "$s" -j "${JOBS:-2}" "$@"
    done ;;
status | cost)
    for s in "${sweeps[@]}"; do bin/shearcell-sweep "$cmd" "$s" "$@"; done ;;
gather)
    for s in "${sweeps[@]}"; do bin/shearcell-sweep gather "$s" "$@" || true; done ;;
paper)
    mkdir -p "$RESULTS"
    for s in "${sweeps[@]}"; do
        name=$(basename "$s" .ini)
        dirs=()
        while read -r state point; do [ "$state" = done ] && dirs+=("sweeps/$name/$point"); done < <(
            bin/shearcell-sweep status "sweeps/$name" --json | .venv/bin/python -c '
import json, sys
for p in json.load(sys.stdin): print(p["state"], p["name"])')
        [ ${#dirs[@]} -gt 0 ] && bin/shearcell-post extract "${dirs[@]}" -o "$RESULTS/$name"
    done
    bin/shearcell-post paper "$RESULTS"/* -o "$FIGURES" --format png,pdf ;;
*)
    echo "usage: $0 run|status|cost|gather|paper" >&2; exit 2 ;;
esac
