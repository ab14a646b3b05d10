#!/usr/bin/env bash
# Instructions of two builds on the same work (valgrind --tool=callgrind counts
# them repeatably; wall time on a shared machine does not): the dense N = 1024
# frictional packing of make bench (phi_start 0.8, steady J = 0.05, L_x = 32),
# prepared once by OLD_BIN, then continued STEPS steps (default 2000) on one
# rank by each build; only instructions inside sim_step count (not MPI start-up,
# HDF5 or the restart).  Prints both totals and their ratio.
#   bash tests/bench/callgrind_compare.sh OLD_BIN NEW_BIN [STEPS]
set -euo pipefail
total=()
[[ $# -ge 2 ]] || { echo "usage: $0 OLD_BIN NEW_BIN [STEPS]" >&2; exit 2; }
old=$1 new=$2 steps=${3:-2000}
command -v valgrind > /dev/null || { echo "valgrind is not installed (apt-get install valgrind)" >&2; exit 2; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
unit=$(awk -v s="$steps" 'BEGIN{printf "%.8g", s * 0.05 * 1.30900e-4}')   # STEPS steps at J = 0.05
"$old" --set system.n_discs=1024 --set system.length_x=32 --set contact.mu_p=0.4 --set system.phi_start=0.8 \
    --set shear.mode=steady --set shear.J=0.05 --set run.pre_strain=0 --set run.strain="$unit" \
    --set run.sample_strain="$unit" --set output.snapshot_strain=0 --set run.progress_seconds=0 \
    --set output.checkpoint_minutes=0 --set output.dir="$tmp/prep" > "$tmp/prep.log" 2>&1 \
    || { cat "$tmp/prep.log"; exit 1; }
more=$(awk -v u="$unit" 'BEGIN{printf "%.8g", 2.001 * u}')
for b in old new; do
    bin=$old; [[ $b == new ]] && bin=$new
    cp -r "$tmp/prep" "$tmp/$b"
    valgrind --tool=callgrind --toggle-collect=sim_step --callgrind-out-file="$tmp/$b.cg" "$bin" --restart "$tmp/$b/checkpoint.h5" \
        --set run.strain="$more" --set output.dir="$tmp/$b" > "$tmp/$b.log" 2>&1 || { tail -20 "$tmp/$b.log"; exit 1; }
    total+=($(sed -n 's/^summary: //p' "$tmp/$b.cg"))
done
awk -v a="${total[0]}" -v b="${total[1]}" -v s="$steps" 'BEGIN{printf "callgrind, %d steps of the dense N = 1024 continuation: old %.0f, new %.0f instructions, new/old %.5f\n", s, a, b, b / a}'
