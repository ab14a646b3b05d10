# Shared by the MPI test scripts: paths, mpirun as root, a small scene.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BIN="${SHEARCELL_BIN:-$ROOT/bin/shearcell}"  # make check-sanitize: the sanitized build
PY="$ROOT/.venv/bin/python"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1
# keep Open MPI quiet and local on CI machines
export OMPI_MCA_btl=self,vader OMPI_MCA_btl_vader_single_copy_mechanism=none
MPIRUN=(mpirun --oversubscribe)
[[ $(id -u) -eq 0 ]] && MPIRUN+=(--allow-run-as-root)
TMP=$(mktemp -d)  # under $TMPDIR or /tmp
trap 'rm -rf "$TMP"' EXIT
# a small dense frictional scene that shears in seconds
SMALL=(--set system.n_discs=300 --set system.length_x=16 --set run.progress_seconds=0)
fail() { echo "FAIL: $*" >&2; exit 1; }
# expect_rc CODE LOG COMMAND...: runs COMMAND (output to LOG), fails unless it exits CODE
expect_rc() {
    local want=$1 log=$2; shift 2
    set +e; "$@" > "$log" 2>&1; local rc=$?; set -e
    [[ $rc -eq $want ]] || { cat "$log"; fail "exit code $rc, expected $want: $*"; }
}
