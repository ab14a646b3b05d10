#!/usr/bin/env bash
# Same bits before and after a change (docs/architecture.md, "Refactoring"):
# the default scene (N = 1000, oscillatory, peak J = 0.02) at gamma_0 = 0.05 so
# that a whole period is short: 0.1 strain of pre-shear and one measured
# period (0.2 strain), on 2 ranks with a snapshot (and its contacts) every
# 0.05 strain and the final checkpoint, run by two builds; every dataset of the time series, of every
# snapshot and of the checkpoint must be bitwise equal (attributes, which hold
# the revision, are not compared).
#   bash tests/bitwise/compare_builds.sh OLD_BIN NEW_BIN [extra --set options]
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
[[ $# -ge 2 ]] || { echo "usage: $0 OLD_BIN NEW_BIN [--set key=value ...]" >&2; exit 2; }
old=$1 new=$2; shift 2
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
MPIRUN=(mpirun --oversubscribe)
[[ $(id -u) -eq 0 ]] && MPIRUN+=(--allow-run-as-root)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
short=(--set shear.gamma0=0.05 --set run.pre_strain=0.1 --set run.strain=0.2 --set output.snapshot_strain=0.05
       --set output.contacts=true --set run.progress_seconds=0)
for b in old new; do
    bin=$old; [[ $b == new ]] && bin=$new
    "${MPIRUN[@]}" -np 2 "$bin" "${short[@]}" "$@" --set output.dir="$tmp/$b" > "$tmp/$b.log" 2>&1 \
        || { cat "$tmp/$b.log"; echo "FAIL: $b build's run"; exit 1; }
done
n=0
for f in "$tmp"/old/*.h5; do
    name=$(basename "$f")
    "$ROOT/.venv/bin/python" "$ROOT/tests/bitwise/h5_same.py" "$f" "$tmp/new/$name" || { echo "FAIL: $name differs"; exit 1; }
    n=$((n + 1))
done
[[ $n -ge 3 ]] || { echo "FAIL: only $n HDF5 files written"; exit 1; }
echo "compare_builds: $n HDF5 files bitwise equal between $old and $new"
