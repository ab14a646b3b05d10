#!/usr/bin/env bash
# make bench: particle-steps per second of the overdamped scheme on a dense
# sheared scene (phi_start 0.8, steady J = 0.05, L_x = sqrt(N)) for each N and
# mu_p, on 1 and 2 ranks, side by side with the LAMMPS peer of ../shared/bench
# at the same N.  Each (N, mu_p) is prepared once (on 2 ranks), then continued
# from its checkpoint on 1 and on 2 ranks in alternation, REPS times, so that
# both rank counts step the same packing and the preparation (thousands of
# steps at large N) is paid once.  Also: memory per disc (engine arrays at
# their peak, peak resident set) and the time split of the continuation.
#   SIZES (default "1024 16384 262144"), MUS (default "0.4 0"), REPS (default 3)
#   PREP_DIR: keep the prepared packings there and reuse them in later calls
#   (N = 10^6 takes ~10^4 steps to prepare); default: a temporary directory
# Prints a markdown report on stdout (docs/performance.md keeps one);
# efficiency = p-s/s(2 ranks) / (2 p-s/s(1 rank)).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN:-$ROOT/bin/shearcell}
SIZES=${SIZES:-"1024 16384 262144"}
REPS=${REPS:-3}
MUS=${MUS:-"0.4 0"}
LMP_IN=${LMP_IN:-$ROOT/../shared/bench/lammps-shear2d.in}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
MPIRUN=(mpirun --oversubscribe); [[ $(id -u) -eq 0 ]] && MPIRUN+=(--allow-run-as-root)
have_lmp=1; command -v lmp >/dev/null || have_lmp=0
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END{print (NR%2)?a[(NR+1)/2]:(a[NR/2]+a[NR/2+1])/2}'; }
steps_for() { case $1 in 1024) echo 20000;; 16384) echo 2000;; *) echo 300;; esac; }
# sample intervals continued per run: at N >= 262144 four (1200 steps), so
# that the build forced by the restart and the final checkpoint (7 % of a
# 300-step run at 262144) weigh what they weigh in a production run, not 4x more
units_for() { if (($1 >= 262144)); then echo 4; else echo 1; fi; }

echo "# shearcell benchmark, $(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo "revision $("$BIN" --version | awk '{print $4}' | tr -d ')'), medians of $REPS alternating repetitions"
echo
echo "| N | mu_p | ranks | steps | shearcell p-s/s | ns x ranks per particle-step | efficiency | LAMMPS p-s/s | ratio | engine B/disc | peak RSS B/disc | forces | lists | integr. | comm | sampling | output |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for n in $SIZES; do
  for MU in $MUS; do
    lx=$(awk -v n="$n" 'BEGIN{printf "%d", sqrt(n)}')
    steps=$(steps_for "$n")
    # one sample every `steps` steps at J = 0.05 and the default dt (1.309e-4)
    unit=$(awk -v s="$steps" 'BEGIN{printf "%.8g", s * 0.05 * 1.30900e-4}')
    prep="${PREP_DIR:-$tmp}/prep-$n-$MU"; mkdir -p "${PREP_DIR:-$tmp}"
    [[ -f $prep/checkpoint.h5 ]] ||
    "${MPIRUN[@]}" -np 2 "$BIN" --set system.n_discs="$n" --set system.length_x="$lx" \
        --set contact.mu_p="$MU" --set system.phi_start=0.8 --set shear.mode=steady \
        --set shear.J=0.05 --set run.pre_strain=0 --set run.strain="$unit" \
        --set run.sample_strain="$unit" --set output.snapshot_strain=0 \
        --set run.progress_seconds=0 --set output.checkpoint_minutes=0 --set output.dir="$prep" \
        > "$prep.log" 2>&1 || { cat "$prep.log" >&2; exit 1; }
    # the continuation: k more sample intervals (+0.001: no rounding below)
    k=$(units_for "$n"); run_steps=$((k * steps))
    more=$(awk -v u="$unit" -v k="$k" 'BEGIN{printf "%.8g", (1 + k + 0.001) * u}')
    declare -A ours=() peer=() mem=() rss=() split=()
    for r in $(seq "$REPS"); do
        for np in 1 2; do
            out="$tmp/n$n-np$np-r$r"
            cp -r "$prep" "$out"
            "${MPIRUN[@]}" -np "$np" "$BIN" --restart "$out/checkpoint.h5" --set run.strain="$more" \
                --set output.dir="$out" > "$out.log" 2>&1 || { cat "$out.log" >&2; exit 1; }
            ours[$np]+="$(sed -n 's/^particle-steps\/s: //p' "$out.log") "
            mem[$np]=$(sed -n 's/.*engine arrays \([0-9]*\) bytes\/disc.*/\1/p' "$out.log")
            rss[$np]=$(sed -n 's/.*peak resident set .*(\([0-9]*\) bytes\/disc).*/\1/p' "$out.log")
            split[$np]=$(awk '/^  time /{sub(/.*\(/,""); sub(/%\)/,""); printf "%s%% | ", $1}' "$out.log" | cut -d'|' -f1-6)
            rm -rf "$out"
            if ((have_lmp)) && [[ $MU == 0.4 ]]; then
                s=$(cd "$tmp" && "${MPIRUN[@]}" -np "$np" lmp -in "$LMP_IN" -var nx "$lx" -var nsteps "$run_steps" \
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
        if ((have_lmp)) && [[ $MU == 0.4 ]]; then
            # shellcheck disable=SC2086
            mp=$(median ${peer[$np]}); ratio=$(awk -v a="$mo" -v b="$mp" 'BEGIN{printf "%.2f", a/b}')
        else mp="-"; ratio="-"; fi
        echo "| $n | $MU | $np | $run_steps | $mo | $ns | $eff | $mp | $ratio | ${mem[$np]} | ${rss[$np]} | ${split[$np]}|"
    done
    unset ours peer mem rss split
  done
done
echo
echo "p-s/s: flowing discs x steps / seconds of the stepping loop of the continuation (shearcell), atoms x timesteps/s (LAMMPS; - where lmp is absent or mu_p = 0, which the peer script does not run)."
