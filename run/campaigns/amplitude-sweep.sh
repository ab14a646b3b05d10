#!/usr/bin/env bash
# The strain-amplitude campaign of issue 17 (MODEL.md, "Reference results: the
# strain-amplitude sweep") in one command, from the repository root:
#
#   run/campaigns/amplitude-sweep.sh run [shearcell-sweep run options]   # run or resume all
#   run/campaigns/amplitude-sweep.sh status | cost | gather
#   run/campaigns/amplitude-sweep.sh paper    # small results -> run/campaigns/results/,
#                                             # figures + table -> docs/paper/
#                                             # (run/campaigns/from-strain.txt: points
#                                             # measured on the end of a continued run)
#   run/campaigns/amplitude-sweep.sh links    # save each chain's last done state -> run/campaigns/links/
#
# A chain continues from its last done point's checkpoint.h5, which lives
# in sweeps/ (not in git). `links` saves what a new checkout needs to resume
# every chain where it stopped into run/campaigns/links/, which is committed
# (`shearcell-sweep links save`, post/shearcell_sweep/links.py; LINK_TS_MAX_MB,
# 16 by default, is its --ts-max-mb); `run` puts it back into a fresh sweeps/
# first (`shearcell-sweep links restore`).
#
# `run` goes through the sweep files in PARTS order (steady first: the
# baseline; then the large and the small amplitudes; then the size check; then the two
# points at J' ~ 1e-4 that continue the frictional steady and gamma_0 = 0.033 chains), each with
# bin/shearcell-sweep (chains along J, -j 2 by default: two chains at a time);
# Ctrl-C checkpoints the running points, the same command resumes.
# PARTS="osc-small" narrows it; extra options go to shearcell-sweep run
# (e.g. --only 0-5 for the frictional chain of one gamma_0).
set -euo pipefail
cd "$(dirname "$0")/../.."
PARTS=${PARTS:-"steady osc-large osc-small size lowJ-steady lowJ-osc"}
RESULTS=${RESULTS:-run/campaigns/results}
FIGURES=${FIGURES:-docs/paper}
cmd=${1:-status}
shift || true
sweeps=()
for p in $PARTS; do sweeps+=("run/campaigns/amplitude-$p.ini"); done
LINKS=${LINKS:-run/campaigns/links}
FROM_STRAIN=run/campaigns/from-strain.txt  # points measured on the end of a continued run
LINK_TS_MAX_MB=${LINK_TS_MAX_MB:-16}
points_in() {  # sweep name, state -> "point" lines of its points in that state
    [ -f "sweeps/$1/sweep.json" ] || return 0
    bin/shearcell-sweep status "sweeps/$1" --json | .venv/bin/python -c '
import json, sys
for p in json.load(sys.stdin):
    if p["state"] == sys.argv[1]: print(p["name"])' "$2"
}
done_points() { points_in "$1" done; }
case "$cmd" in
run)
    # nice alone does not yield the cores under the kernel's autogroup scheduling
    # (every session gets an equal share, whatever its processes' nice): lower
    # this session's group as well, so that foreground work keeps the machine
    if [ -w /proc/self/autogroup ]; then echo "${NICE:-10}" > /proc/self/autogroup 2>/dev/null || true; fi
    for s in "${sweeps[@]}"; do
        bin/shearcell-sweep links restore "$s" "$LINKS"  # saved chain states that sweeps/ lacks
        echo "== $s"
        nice -n "${NICE:-10}" bin/shearcell-sweep run "$s" -j "${JOBS:-2}" "$@"
    done ;;
status)
    for s in "${sweeps[@]}"; do
        name=$(basename "$s" .ini)
        # not expanded on this machine yet (a new checkout): `run` restores it from links and
        # expands it with SHEARCELL_BIN; expanding it here would take bin/shearcell's configuration
        if [ -f "sweeps/$name/sweep.json" ]; then bin/shearcell-sweep status "$s" "$@"
        else echo "$name: not started on this machine ($(ls -d "$LINKS/$name"/*/ 2>/dev/null | wc -l) points in $LINKS; \`run\` restores them)"; fi
    done ;;
cost)
    for s in "${sweeps[@]}"; do bin/shearcell-sweep cost "$s" "$@"; done ;;
gather)
    for s in "${sweeps[@]}"; do bin/shearcell-sweep gather "$s" "$@" || true; done ;;
paper)
    mkdir -p "$RESULTS"
    for s in "${sweeps[@]}"; do
        name=$(basename "$s" .ini)
        # the size check (N = 1000) is compared point by point in docs/paper.md ("Geometry"),
        # not pooled with the N = 500 points of the same gamma_0 in the fits and figures
        [ "$name" = amplitude-size ] && continue
        dirs=()
        while read -r point; do  # restored links have no time series: their records are kept
            [ -f "sweeps/$name/$point/timeseries.h5" ] || continue
            skip=$(awk -v p="$name/$point" '$1 == p {print $2}' "$FROM_STRAIN")
            if [ -n "$skip" ]; then bin/shearcell-post extract "sweeps/$name/$point" --from-strain "$skip" -o "$RESULTS/$name"
            else dirs+=("sweeps/$name/$point"); fi
        done < <(done_points "$name")
        [ ${#dirs[@]} -gt 0 ] && bin/shearcell-post extract "${dirs[@]}" -o "$RESULTS/$name"
    done
    # this study's records only: $RESULTS holds other campaigns' too (lub-*, another scheme)
    results=()
    for d in "$RESULTS"/*/; do  # in name order, as the committed paper.json lists them
        name=$(basename "$d")
        [[ " ${sweeps[*]} " == *" run/campaigns/$name.ini "* ]] && results+=("$RESULTS/$name")
    done
    bin/shearcell-post paper "${results[@]}" -o "$FIGURES" --format png,pdf ;;
links)
    for s in "${sweeps[@]}"; do bin/shearcell-sweep links save "$s" "$LINKS" --ts-max-mb "$LINK_TS_MAX_MB"; done ;;
*)
    echo "usage: $0 run|status|cost|gather|paper|links" >&2; exit 2 ;;
esac
