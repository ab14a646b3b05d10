#!/usr/bin/env bash
# Default scene on 1 rank against the LAMMPS peer (../shared/bench) at the
# same N ~ 1000, alternating REPS times in one invocation; prints each
# measurement, the medians and the ratio.  Needs `lmp` (Debian: lammps).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN:-$ROOT/bin/shearcell}
REPS=${REPS:-5}
LMP_IN=${LMP_IN:-$ROOT/../shared/bench/lammps-shear2d.in}
command -v lmp >/dev/null || { echo "lmp not found: apt-get install lammps" >&2; exit 2; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
ours=() peer=()
for r in $(seq "$REPS"); do
    # the default scene (1000 frictional discs); gamma0 shortened so that one
    # period is ~12k steps: the per-step work is the default scene's
    v=$("$BIN" --set output.dir="$tmp/o$r" --set run.pre_strain=0 --set shear.gamma0=0.005 --set run.strain=0.02 \
        --set run.progress_seconds=0 2>/dev/null | sed -n 's/^particle-steps\/s: //p')
    ours+=("$v")
    s=$(cd "$tmp" && lmp -in "$LMP_IN" -var nx 32 -var nsteps 20000 -log none 2>/dev/null \
        | sed -n 's/^Performance: .* \([0-9.]*\) timesteps\/s.*/\1/p' | tail -1)
    p=$(awk -v s="$s" 'BEGIN{print s*1024}')
    peer+=("$p")
    echo "rep $r: shearcell $v  lammps $p particle-steps/s"
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END{print (NR%2)?a[(NR+1)/2]:(a[NR/2]+a[NR/2+1])/2}'; }
mo=$(median "${ours[@]}"); mp=$(median "${peer[@]}")
echo "median shearcell $mo  median lammps $mp  ratio $(awk -v a="$mo" -v b="$mp" 'BEGIN{printf "%.2f", a/b}')"
