#!/usr/bin/env bash
# Scaling with N and ranks, side by side: each size is prepared once (the
# dense phi 0.8 packing of tests/bench/bench.sh, sheared at J = 0.05, on 2
# ranks), then continued from its checkpoint on 1 and on 2 ranks in
# alternation, REPS times, so that both rank counts step the same packing and
# the preparation (thousands of steps at large N) is paid once.  The LAMMPS
# peer runs at the same N in the same loop when lmp is installed.
#   SIZES="1024 16384 262144" (default), REPS (default 3), MU (default 0.4)
# Prints one markdown row per (N, ranks); efficiency = p-s/s(2) / (2 p-s/s(1)).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN:-$ROOT/bin/shearcell}
SIZES=${SIZES:-"1024 16384 262144"}
REPS=${REPS:-3}
MU=${MU:-0.4}
LMP_IN=${LMP_IN:-$ROOT/../shared/bench/lammps-shear2d.in}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
MPIRUN=(mpirun --oversubscribe); [[ $(id -u) -eq 0 ]] && MPIRUN+=(--allow-run-as-root)
have_lmp=1; command -v lmp >/dev/null || have_lmp=0
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END{print (NR%2)?a[(NR+1)/2]:(a[NR/2]+a[NR/2+1])/2}'; }
steps_for() { case $1 in 1024) echo 20000;; 16384) echo 2000;; *) echo 300;; esac; }

echo "# shearcell scaling, $(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo "revision $("$BIN" --version | awk '{print $4}' | tr -d ')'), mu_p $MU, medians of $REPS alternating repetitions"
echo
echo "| N | ranks | steps | shearcell p-s/s | ns per particle-step x ranks | efficiency | LAMMPS p-s/s | ratio | engine B/disc (peak) | peak RSS B/disc |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for n in $SIZES; do
    lx=$(awk -v n="$n" 'BEGIN{printf "%d", sqrt(n)}')
    steps=$(steps_for "$n")
    # one sample every `steps` steps at J = 0.05 and the default dt (1.309e-4)
    unit=$(awk -v s="$steps" 'BEGIN{printf "%.8g", s * 0.05 * 1.30900e-4}')
    prep="$tmp/prep-$n"
    "${MPIRUN[@]}" -np 2 "$BIN" --set system.n_discs="$n" --set system.length_x="$lx" \
        --set contact.mu_p="$MU" --set system.phi_start=0.8 --set shear.mode=steady \
        --set shear.J=0.05 --set run.pre_strain=0 --set run.strain="$unit" \
        --set run.sample_strain="$unit" --set output.snapshot_strain=0 \
        --set run.progress_seconds=0 --set output.checkpoint_minutes=0 --set output.dir="$prep" \
        > "$prep.log" 2>&1 || { cat "$prep.log" >&2; exit 1; }
    # the continuation: one more sample interval (2.001: no rounding below 2)
    more=$(awk -v u="$unit" 'BEGIN{printf "%.8g", 2.001 * u}')
    declare -A ours=() peer=() mem=() rss=()
    for r in $(seq "$REPS"); do
        for np in 1 2; do
            out="$tmp/n$n-np$np-r$r"
            cp -r "$prep" "$out"
            "${MPIRUN[@]}" -np "$np" "$BIN" --restart "$out/checkpoint.h5" --set run.strain="$more" \
                --set output.dir="$out" > "$out.log" 2>&1 || { cat "$out.log" >&2; exit 1; }
            ours[$np]+="$(sed -n 's/^particle-steps\/s: //p' "$out.log") "
            mem[$np]=$(sed -n 's/.*engine arrays \([0-9]*\) bytes\/disc.*/\1/p' "$out.log")
            rss[$np]=$(sed -n 's/.*peak resident set .*(\([0-9]*\) bytes\/disc).*/\1/p' "$out.log")
            rm -rf "$out"
            if ((have_lmp)); then
                s=$(cd "$tmp" && "${MPIRUN[@]}" -np "$np" lmp -in "$LMP_IN" -var nx "$lx" -var nsteps "$steps" \
                    -log none 2>/dev/null | sed -n 's/^Performance: .* \([0-9.]*\) timesteps\/s.*/\1/p' | tail -1)
                peer[$np]+="$(awk -v s="$s" -v n="$((lx * lx))" 'BEGIN{print s*n}') "
            fi
        done
    done
    # shellcheck disable=SC2086
    one=$(median ${ours[1]})
    for np in 1 2; do
        # shellcheck disable=SC2086
        mo=$(median ${ours[$np]})
        ns=$(awk -v a="$mo" -v p="$np" 'BEGIN{printf "%.1f", 1e9 * p / a}')
        eff=$(awk -v a="$mo" -v b="$one" -v p="$np" 'BEGIN{printf "%.0f%%", 100 * a / (p * b)}')
        if ((have_lmp)); then
            # shellcheck disable=SC2086
            mp=$(median ${peer[$np]}); ratio=$(awk -v a="$mo" -v b="$mp" 'BEGIN{printf "%.2f", a/b}')
        else mp="-"; ratio="-"; fi
        echo "| $n | $np | $steps | $mo | $ns | $eff | $mp | $ratio | ${mem[$np]} | ${rss[$np]} |"
    done
    unset ours peer mem rss
done
echo
echo "p-s/s: flowing discs x steps / seconds of the stepping loop of the continuation (shearcell), atoms x timesteps/s (LAMMPS)."
