# The runs every scheme-2 benchmark makes (sourced by bench_lub.sh and callgrind_lub.sh): one
# dense sheared packing a J, prepared once with scheme 1, and a continuation of it for a given
# number of steps with either scheme, so that every benchmark measures the same work.
#   N (1000), LX (32), KN (3e4), ST (0.01), PREP_STRAIN (0.5), PREP_DIR (where the packings stay)
N=${N:-1000}; LX=${LX:-32}; KN=${KN:-3e4}; ST=${ST:-0.01}; PREP_STRAIN=${PREP_STRAIN:-0.5}
shopt -s inherit_errexit  # a failed run inside $(...) stops the benchmark
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
LUB_MPIRUN=(mpirun --oversubscribe); [[ $(id -u) -eq 0 ]] && LUB_MPIRUN+=(--allow-run-as-root)
LUB_COMMON=(--set system.n_discs="$N" --set system.length_x="$LX" --set contact.kn_over_P="$KN"
            --set shear.mode=steady --set output.snapshot_strain=0 --set run.progress_seconds=0
            --set output.checkpoint_minutes=0)

# lub_dt BIN: dt = dt_over_t0 t_0, t_0 = zeta/k_n, zeta = 3 pi eta_f d/(1 - phi0) (config_zeta),
# the defaults
lub_dt() {
    local phi0
    phi0=$("$1" --print-config | sed -n 's/^phi0 = //p')
    awk -v k="$KN" -v p="$phi0" 'BEGIN{printf "%.10g", 0.1 * 3 * 3.14159265358979 / (1 - p) / k}'
}

# lub_packing BIN J: prints the prepared packing's checkpoint, preparing it (2 ranks) if missing
lub_packing() {
    local dir=$PREP_DIR/prep-$N-$LX-$KN-$2-$PREP_STRAIN
    mkdir -p "$PREP_DIR"
    if [[ ! -f $dir/checkpoint.h5 ]]; then
        "${LUB_MPIRUN[@]}" -np 2 "$1" "${LUB_COMMON[@]}" --set shear.J="$2" --set run.pre_strain=0 \
            --set run.strain="$PREP_STRAIN" --set run.sample_strain="$PREP_STRAIN" \
            --set output.dir="$dir" > "$dir.log" 2>&1 || { cat "$dir.log" >&2; return 1; }
    fi
    echo "$dir/checkpoint.h5"
}

# lub_continue BIN J SCHEME STEPS OUT [KEY=VALUE ...]: STEPS steps of SCHEME from J's packing,
# run under the words of LUB_WRAP (e.g. mpirun -np 1, or valgrind), output in OUT, log in OUT.log
lub_continue() {
    local bin=$1 J=$2 scheme=$3 steps=$4 out=$5 packing strain kv sets=()
    shift 5
    for kv in "$@"; do sets+=(--set "$kv"); done
    packing=$(lub_packing "$bin" "$J")
    strain=$(awk -v s="$steps" -v d="$(lub_dt "$bin")" -v j="$J" 'BEGIN{printf "%.8g", (s - 0.5) * d * j}')
    rm -rf "$out"
    "${LUB_WRAP[@]}" "$bin" "${LUB_COMMON[@]}" --set shear.J="$J" --set run.pre_strain=0 \
        --set system.start_from="$packing" --set integrator.scheme="$scheme" \
        --set integrator.stokes="$ST" --set run.strain="$strain" --set run.sample_strain="$strain" \
        "${sets[@]}" --set output.dir="$out" > "$out.log" 2>&1 || { tail "$out.log" >&2; return 1; }
}

# lub_cg_iterations LOG: scheme 2's mean CG iterations a step; lub_cg_max LOG: the most
lub_cg_iterations() { sed -n 's/.*lubrication solver: \([0-9.]*\) CG iterations.*/\1/p' "$1"; }
lub_cg_max() { sed -n 's/.*CG iterations per step (mean), \([0-9]*\) at most.*/\1/p' "$1"; }

# lub_median X...: the median of numbers
lub_median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END{print (NR%2)?a[(NR+1)/2]:(a[NR/2]+a[NR/2+1])/2}'; }

# lub_header BIN TITLE DETAILS: a benchmark table's first lines (when, where, which build, the scene)
lub_header() {
    echo "# $2, $(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
    echo "revision $("$1" --version | awk '{print $4}' | tr -d ')'), N $N, L_x $LX, k_n/P $KN, St $ST, $3"
    echo
}
