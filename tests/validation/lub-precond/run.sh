#!/usr/bin/env bash
# The preconditioner study of docs/lubrication.md ("Solver: what a better
# preconditioner buys"): builds the current tree with dump.patch in a temporary
# worktree, continues bench_lub.sh's prepared packings (PREP_DIR, as
# tests/bench/bench_lub.sh makes them) 500 steps with scheme 2, dumping every
# 50th step's system, and prints precond_study.py's tables for J = 1e-2, 1e-3.  FROM (0)
# skips that many steps first (19500: the last 500 of bench_lub.sh's 20000).
#   PREP_DIR=/work/lubbin/prep-old [FROM=19500] bash tests/validation/lub-precond/run.sh
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../../.." && pwd)
HERE=$ROOT/tests/validation/lub-precond
PREP_DIR=${PREP_DIR:?set PREP_DIR to bench_lub.sh packings (prep-1000-32-3e4-J-0.5)}
tmp=$(mktemp -d); trap 'git -C "$ROOT" worktree remove --force "$tmp/wt" 2>/dev/null; rm -rf "$tmp"' EXIT
git -C "$ROOT" worktree add -q --detach "$tmp/wt" HEAD
git -C "$tmp/wt" apply "$HERE/dump.patch"
make -s -C "$tmp/wt" bin/shearcell > "$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; exit 1; }
BIN=$tmp/wt/bin/shearcell
phi0=$("$BIN" --print-config | sed -n 's/^phi0 = //p')
dt=$(awk -v p="$phi0" 'BEGIN{printf "%.10g", 0.1 * 3 * 3.14159265358979 / (1 - p) / 3e4}')
for J in 1e-2 1e-3; do
    strain=$(awk -v d="$dt" -v j=$J -v f="${FROM:-0}" 'BEGIN{printf "%.8g", (f + 499.5) * d * j}')
    SC_LUB_DUMP=$tmp/J$J SC_LUB_DUMP_FROM=${FROM:-0} "$BIN" --set system.n_discs=1000 --set system.length_x=32 --set contact.kn_over_P=3e4 \
        --set shear.mode=steady --set output.snapshot_strain=0 --set run.progress_seconds=0 \
        --set output.checkpoint_minutes=0 --set shear.J=$J --set run.pre_strain=0 \
        --set system.start_from="$PREP_DIR/prep-1000-32-3e4-$J-0.5/checkpoint.h5" \
        --set integrator.scheme=lubrication --set integrator.stokes=0.01 --set run.strain="$strain" \
        --set run.sample_strain="$strain" --set output.dir="$tmp/out$J" 2>&1 | grep "CG iterations"
    "$ROOT/.venv/bin/python" "$HERE/precond_study.py" "$tmp/J$J-*.bin"
done
