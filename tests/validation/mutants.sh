#!/bin/bash
# make validate-mutants: each tests/mutants/*.patch (a deliberate
# physics error) is applied to HEAD's sources in a temporary `git worktree`,
# built, and the quick validation tier is run against that binary (the driver,
# post-processing and tolerances come from this checkout). Every mutant must
# FAIL the quick tier; a mutant that passes ("survived") makes this script
# exit 1. First a control: HEAD unpatched, built the same way, must PASS (else
# the tolerances, not the mutants, are what fails; CONTROL=0 skips it).
# Results: validation-out/mutants/summary.txt. Not part of make test.
#   MUTANTS="drag_x2 no_torque" CONTROL=0 bash tests/validation/mutants.sh   # a subset
set -u
repo=$(cd "$(dirname "$0")/../.." && pwd)
cd "$repo"
py="$repo/.venv/bin/python"
out="$repo/validation-out/mutants"
mkdir -p "$out"
summary="$out/summary.txt"
: > "$summary"
rc_all=0
list=""
[ "${CONTROL:-1}" = 1 ] && list="control"
for patch in tests/mutants/*.patch; do
    list="$list $patch"
done
for patch in $list; do
    name=$(basename "$patch" .patch)
    if [ -n "${MUTANTS:-}" ] && ! [[ " $MUTANTS " == *" $name "* ]]; then continue; fi
    wt=$(mktemp -d)  # mktemp picks the name (under $TMPDIR or /tmp)
    rmdir "$wt"
    t0=$(date +%s)
    git worktree add --detach -q "$wt" HEAD || { echo "$name: worktree failed" | tee -a "$summary"; rc_all=1; continue; }
    result=""
    if [ "$name" != control ] && ! git -C "$wt" apply "$repo/$patch"; then
        result="ERROR (patch does not apply to HEAD)"
    elif ! make -C "$wt" -j2 bin/shearcell > "$out/$name.build.log" 2>&1; then
        result="ERROR (build failed, see $out/$name.build.log)"
    else
        rm -rf "$out/$name"
        "$py" tests/validation/validate.py quick --bin "$wt/bin/shearcell" --out "$out/$name" --fresh --fail-fast \
            > "$out/$name.log" 2>&1
        rc=$?
        failed=$(grep -o 'FAILED: .*' "$out/$name.log" | head -1)
        if [ "$name" = control ]; then
            if [ $rc -eq 0 ]; then result="control passed (HEAD unpatched)"
            else result="CONTROL FAILED (HEAD unpatched fails the quick tier: ${failed:-exit $rc})"; fi
        elif [ $rc -eq 0 ]; then
            result="SURVIVED (quick tier passed: the tolerances do not catch this mutant)"
        else
            result="killed (quick tier exit $rc; ${failed:-see $out/$name.log})"
        fi
    fi
    case "$result" in killed*|"control passed"*) ;; *) rc_all=1 ;; esac
    echo "$name: $result [$(( $(date +%s) - t0 )) s]" | tee -a "$summary"
    git worktree remove --force "$wt"
done
git worktree prune
if [ $rc_all -eq 0 ]; then echo "validate-mutants: every mutant was killed" | tee -a "$summary"
else echo "validate-mutants: FAILED (a mutant survived or could not be tested)" | tee -a "$summary"; fi
exit $rc_all
