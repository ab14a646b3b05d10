#!/usr/bin/env bash
# make bench-lub: scheme 2 (lubrication) against scheme 1 (overdamped) per
# particle-step, side by side on the same dense sheared packings, 1 rank
# (issue 21: "at most 5 times scheme 1 at St = 0.01, J = 1e-3 and 1e-2,
# N = 1000, k_n/P = 3e4").  For each J a packing is prepared once with
# scheme 1 (the default scene's preparation, then PREP_STRAIN of steady shear
# at J), then both schemes continue from it (system.start_from) for STEPS
# steps, alternating, REPS times.  Prints a markdown table: medians of
# particle-steps/s, their ratio, and scheme 2's mean CG iterations per step.
#   JS (default "1e-3 1e-2"), N (1000), LX (32), KN (3e4), ST (0.01),
#   STEPS (2000), REPS (3), PREP_STRAIN (0.5), PREP_DIR (keep packings),
#   BIN (bin/shearcell), SET (extra --set KEY=VALUE words for scheme 2 runs)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN:-$ROOT/bin/shearcell}
JS=${JS:-"1e-3 1e-2"}; N=${N:-1000}; LX=${LX:-32}; KN=${KN:-3e4}; ST=${ST:-0.01}
STEPS=${STEPS:-2000}; REPS=${REPS:-3}; PREP_STRAIN=${PREP_STRAIN:-0.5}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
MPIRUN=(mpirun --oversubscribe); [[ $(id -u) -eq 0 ]] && MPIRUN+=(--allow-run-as-root)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END{print (NR%2)?a[(NR+1)/2]:(a[NR/2]+a[NR/2+1])/2}'; }
common=(--set system.n_discs="$N" --set system.length_x="$LX" --set contact.kn_over_P="$KN"
        --set shear.mode=steady --set output.snapshot_strain=0 --set run.progress_seconds=0
        --set output.checkpoint_minutes=0)
# dt = dt_over_t0 t_0, t_0 = zeta/k_n, zeta = 3 pi eta_f d/(1 - phi0) (config_zeta), the defaults
phi0=$("$BIN" --print-config | sed -n 's/^phi0 = //p')
dt=$(awk -v k="$KN" -v p="$phi0" 'BEGIN{printf "%.10g", 0.1 * 3 * 3.14159265358979 / (1 - p) / k}')

echo "# scheme 2 against scheme 1, $(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo "revision $("$BIN" --version | awk '{print $4}' | tr -d ')'), N $N, L_x $LX, k_n/P $KN, St $ST, 1 rank, $STEPS steps, medians of $REPS alternating repetitions${SET:+, scheme 2 with $SET}"
echo
echo "| J | scheme 1 p-s/s | scheme 2 p-s/s | ratio (1/2) | CG its/step (mean) | CG its (max) |"
echo "| --- | --- | --- | --- | --- | --- |"
for J in $JS; do
    prep="${PREP_DIR:-$tmp}/prep-$N-$LX-$KN-$J-$PREP_STRAIN"; mkdir -p "${PREP_DIR:-$tmp}"
    if [[ ! -f $prep/checkpoint.h5 ]]; then
        "${MPIRUN[@]}" -np 2 "$BIN" "${common[@]}" --set shear.J="$J" --set run.pre_strain=0 \
            --set run.strain="$PREP_STRAIN" --set run.sample_strain="$PREP_STRAIN" \
            --set output.dir="$prep" > "$prep.log" 2>&1 || { cat "$prep.log" >&2; exit 1; }
    fi
    strain=$(awk -v s="$STEPS" -v d="$dt" -v j="$J" 'BEGIN{printf "%.8g", (s - 0.5) * d * j}')
    one=() two=() its=() mx=()
    for r in $(seq "$REPS"); do
        for scheme in overdamped lubrication; do
            out="$tmp/$J-$scheme-$r"
            extra=(); [[ $scheme == lubrication ]] && read -ra extra <<< "${SET:-}"
            sets=(); for kv in "${extra[@]}"; do sets+=(--set "$kv"); done
            "${MPIRUN[@]}" -np 1 "$BIN" "${common[@]}" --set shear.J="$J" --set run.pre_strain=0 \
                --set system.start_from="$prep/checkpoint.h5" --set integrator.scheme="$scheme" \
                --set integrator.stokes="$ST" --set run.strain="$strain" --set run.sample_strain="$strain" \
                "${sets[@]}" --set output.dir="$out" > "$out.log" 2>&1 || { cat "$out.log" >&2; exit 1; }
            pss=$(sed -n 's/^particle-steps\/s: //p' "$out.log")
            if [[ $scheme == overdamped ]]; then one+=("$pss"); else
                two+=("$pss")
                its+=("$(sed -n 's/.*lubrication solver: \([0-9.]*\) CG iterations.*/\1/p' "$out.log")")
                mx+=("$(sed -n 's/.*CG iterations per step (mean), \([0-9]*\) at most.*/\1/p' "$out.log")")
            fi
            rm -rf "$out"
        done
    done
    m1=$(median "${one[@]}"); m2=$(median "${two[@]}")
    echo "| $J | $m1 | $m2 | $(awk -v a="$m1" -v b="$m2" 'BEGIN{printf "%.1f", a / b}') | $(median "${its[@]}") | $(median "${mx[@]}") |"
done
echo
echo "p-s/s: flowing discs x steps / seconds of the stepping loop; ratio: how many times scheme 1's speed scheme 2's is (the issue asks <= 5)."
