#!/usr/bin/env bash
# make bench: particle-steps/s of the overdamped scheme on a dense sheared
# scene (phi_start 0.8, steady J = 0.05) for mu_p = 0.4 and 0, on 1 and 2
# ranks, with memory per disc and the time split; the LAMMPS peer of
# ../shared/bench at the same N in the same invocation; ratios.
#   SIZES="1024 16384 262144" (default "1024 16384"), REPS (default 3)
# Prints a markdown report on stdout (docs/performance.md keeps one).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN:-$ROOT/bin/shearcell}
SIZES=${SIZES:-"1024 16384"}
REPS=${REPS:-3}
LMP_IN=${LMP_IN:-$ROOT/../shared/bench/lammps-shear2d.in}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
MPIRUN=(mpirun --oversubscribe); [[ $(id -u) -eq 0 ]] && MPIRUN+=(--allow-run-as-root)
have_lmp=1; command -v lmp >/dev/null || have_lmp=0
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END{print (NR%2)?a[(NR+1)/2]:(a[NR/2]+a[NR/2+1])/2}'; }
steps_for() { case $1 in 1024) echo 20000;; 16384) echo 2000;; *) echo 200;; esac; }

echo "# shearcell benchmark, $(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "revision $("$BIN" --version | awk '{print $4}' | tr -d ')'), medians of $REPS alternating repetitions"
echo
echo "| N | mu_p | ranks | shearcell p-s/s | LAMMPS p-s/s | ratio | engine B/disc | forces | lists | integr. | comm | sampling | output | diagn. |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for n in $SIZES; do
    lx=$(awk -v n="$n" 'BEGIN{printf "%d", sqrt(n)}')
    steps=$(steps_for "$n")
    # strain for `steps` steps at J = 0.05 and the default dt (1.309e-4)
    strain=$(awk -v s="$steps" 'BEGIN{printf "%.6g", s * 0.05 * 1.30900e-4}')
    for mu in 0.4 0; do
        for np in 1 2; do
            ours=() peer=() split="" mem=""
            for r in $(seq "$REPS"); do
                out="$tmp/n$n-mu$mu-np$np-r$r"
                "${MPIRUN[@]}" -np "$np" "$BIN" --set system.n_discs="$n" --set system.length_x="$lx" \
                    --set contact.mu_p="$mu" --set system.phi_start=0.8 --set shear.mode=steady \
                    --set shear.J=0.05 --set run.pre_strain=0 --set run.strain="$strain" \
                    --set run.sample_strain="$strain" --set output.snapshot_strain=0 \
                    --set run.progress_seconds=0 --set output.dir="$out" > "$out.log" 2>&1 \
                    || { cat "$out.log" >&2; exit 1; }
                ours+=("$(sed -n 's/^particle-steps\/s: //p' "$out.log")")
                mem=$(sed -n 's/.*engine arrays \([0-9]*\) bytes\/disc.*/\1/p' "$out.log")
                split=$(awk '/^  time /{sub(/.*\(/,""); sub(/%\)/,""); printf "%s%% | ", $1}' "$out.log")
                if ((have_lmp)) && [[ $mu == 0.4 ]]; then
                    s=$(cd "$tmp" && "${MPIRUN[@]}" -np "$np" lmp -in "$LMP_IN" -var nx "$lx" -var nsteps "$steps" \
                        -log none 2>/dev/null | sed -n 's/^Performance: .* \([0-9.]*\) timesteps\/s.*/\1/p' | tail -1)
                    peer+=("$(awk -v s="$s" -v n="$((lx * lx))" 'BEGIN{print s*n}')")
                fi
            done
            mo=$(median "${ours[@]}")
            if ((${#peer[@]})); then
                mp=$(median "${peer[@]}"); ratio=$(awk -v a="$mo" -v b="$mp" 'BEGIN{printf "%.2f", a/b}')
            else mp="-"; ratio="-"; fi
            echo "| $n | $mu | $np | $mo | $mp | $ratio | $mem | $split"
        done
    done
done
echo
echo "p-s/s: flowing discs x steps / seconds of the stepping loop (shearcell), atoms x timesteps/s (LAMMPS; "-" where lmp is absent or mu_p = 0, which the peer script does not run)."
