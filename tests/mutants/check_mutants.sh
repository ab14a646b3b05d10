#!/usr/bin/env bash
# make check-mutants (CI): every deliberate physics error in tests/mutants/*.patch
# must still apply to the sources and must be caught by the tests of `make test`
# that its "Killed-by:" line names (unit/NAME: build/tests/NAME; mpi/NAME:
# tests/mpi/NAME.sh).  A copy of this checkout (tracked and untracked files, not
# the ignored ones) is built once; the named tests must pass on it unpatched
# (the control); then each patch is applied, the copy rebuilt (only what the
# patch touches), every named test run and required to FAIL, and the patch
# reverted.  Exit 1 when a patch no longer applies, does not build, or survives
# one of its killers: a refactor has to carry the mutants along.
#   MUTANTS="torque_sign drag_x2" bash tests/mutants/check_mutants.sh   # a subset
set -uo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
cd "$repo"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
copy=$(mktemp -d)
trap 'rm -rf "$copy"' EXIT
git ls-files -z -co --exclude-standard | tar --null -T - -cf - | tar -xf - -C "$copy"
ln -s "$repo/.venv" "$copy/.venv"
log=$copy/mutants.log
build() { make -C "$copy" -j2 test-bin > "$log" 2>&1 || { tail -n 30 "$log"; return 1; }; }
run_test() { # killer name: runs it in the copy, returns its exit code
    case $1 in
    unit/*) "$copy/build/tests/${1#unit/}" > "$log" 2>&1 ;;
    mpi/*) bash "$copy/tests/mpi/${1#mpi/}.sh" > "$log" 2>&1 ;;
    *) echo "unknown killer $1 (unit/NAME or mpi/NAME)" > "$log"; return 2 ;;
    esac
}
patches=()
for p in tests/mutants/*.patch; do
    name=$(basename "$p" .patch)
    [[ -n ${MUTANTS:-} && " $MUTANTS " != *" $name "* ]] && continue
    patches+=("$p")
done
killers_of() { sed -n 's/^Killed-by: *//p' "$1" | head -1; }
echo "check-mutants: building a copy of the checkout"
build || { echo "check-mutants: FAILED (the unpatched copy does not build)"; exit 1; }
# the control: every killer passes unpatched, or its failure under a mutant proves nothing
all_killers=$(for p in "${patches[@]}"; do killers_of "$p"; done | tr ' ' '\n' | sort -u)
for k in $all_killers; do
    run_test "$k" || { tail -n 20 "$log"; echo "check-mutants: FAILED (control: $k fails unpatched)"; exit 1; }
done
echo "control: $(echo $all_killers | wc -w) killer tests pass unpatched"
rc_all=0
for p in "${patches[@]}"; do
    name=$(basename "$p" .patch)
    killers=$(killers_of "$p")
    t0=$(date +%s)
    if [[ -z $killers ]]; then
        result="ERROR (no Killed-by: line)"
    elif ! (cd "$copy" && git apply --check "$repo/$p" 2> "$log"); then
        result="ERROR (no longer applies: $(head -1 "$log"))"
    else
        (cd "$copy" && git apply "$repo/$p")
        if ! build; then
            result="ERROR (does not build)"
        else
            survived=() killed=()
            for k in $killers; do
                if run_test "$k"; then survived+=("$k"); else killed+=("$k"); fi
            done
            if ((${#survived[@]})); then result="SURVIVED ${survived[*]}${killed[*]:+ (killed by ${killed[*]})}"
            else result="killed by ${killed[*]}"; fi
        fi
        (cd "$copy" && git apply -R "$repo/$p")
    fi
    [[ $result == killed* ]] || rc_all=1
    printf '%-30s %s [%d s]\n' "$name" "$result" $(($(date +%s) - t0))
done
if ((rc_all)); then echo "check-mutants: FAILED (a mutant survived, does not apply or does not build)"
else echo "check-mutants: all ${#patches[@]} mutants killed by the tests they name"; fi
exit $rc_all
