#!/usr/bin/env bash
# What each change to scheme 2's solver bought (docs/lubrication.md, "Cost"):
# builds each commit of COMMITS in a temporary worktree (or takes BIN_DIR/lever-COMMIT
# if present), then runs tests/bench/bench_lub.sh with each build on the same prepared
# packings (PREP_DIR), at each build's default tolerance, one after the other.
#   COMMITS (default: the session-10 sequence below), JS, N, STEPS, REPS, PREP_DIR as in
#   bench_lub.sh; BIN_DIR (default /tmp/lub-levers) keeps the builds.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
COMMITS=${COMMITS:-"0050147 92bee82 ab4aed0 9a4cf9d 320e7dd f37a4ef e3e2077 6784965 34c6086"}
BIN_DIR=${BIN_DIR:-/tmp/lub-levers}
export PREP_DIR=${PREP_DIR:-$BIN_DIR/prep}
mkdir -p "$BIN_DIR" "$PREP_DIR"
for c in $COMMITS; do
    bin="$BIN_DIR/lever-$c"
    [[ -x $bin ]] && continue
    wt=$(mktemp -d)
    git -C "$ROOT" worktree add -q --detach "$wt" "$c"
    make -s -C "$wt" bin/shearcell > "$bin.build.log" 2>&1 || { cat "$bin.build.log" >&2; exit 1; }
    cp "$wt/bin/shearcell" "$bin"
    git -C "$ROOT" worktree remove --force "$wt"
done
echo "| commit | J | scheme 1 p-s/s | scheme 2 p-s/s | ratio (1/2) | CG its/step (mean) | CG its (max) |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
for c in $COMMITS; do
    BIN="$BIN_DIR/lever-$c" bash "$ROOT/tests/bench/bench_lub.sh" | sed -n "s/^| \([0-9][0-9e.-]*\) |/| $c | \1 |/p"
done
