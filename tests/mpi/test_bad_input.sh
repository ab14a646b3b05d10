#!/usr/bin/env bash
# Bad input: every error reported at once with key, value and allowed range;
# non-zero exit (2) from the job on 2 ranks; nothing written; existing
# results never overwritten without --force.
source "$(dirname "$0")/common.sh"
out="$TMP/never"
expect_rc 2 "$TMP/e1" "${MPIRUN[@]}" -np 2 "$BIN" --set output.dir="$out" --set shear.J=0 \
    --set contact.mu_p=-1 --set foo.bar=1 --set system.polydispersity=1 --set integrator.dt_over_t0=0.9
for want in "shear.J = 0 is out of range (allowed: (0, 1])" "contact.mu_p = -1 is out of range (allowed: [0, 10])" \
            "unknown key foo.bar" "system.polydispersity = 1 is out of range (allowed: [0, 1))" \
            "integrator.dt_over_t0 = 0.9 is out of range (allowed: (0, 0.3])"; do
    grep -qF "$want" "$TMP/e1" || { cat "$TMP/e1"; fail "missing message: $want"; }
done
[[ $(grep -c "configuration error" "$TMP/e1") -eq 5 ]] || { cat "$TMP/e1"; fail "expected 5 errors reported once each"; }
[[ ! -e "$out" ]] || fail "a bad configuration created $out"

cat > "$TMP/bad.ini" <<'INI'
[system]
n_discs = 300
n_discs = 400
length_x = 16x
[shear]
mode = sideways
INI
expect_rc 2 "$TMP/e2" "${MPIRUN[@]}" -np 2 "$BIN" "$TMP/bad.ini" --set output.dir="$out"
grep -qF "duplicate key system.n_discs" "$TMP/e2" || fail "duplicate key not reported"
grep -qF "system.length_x = '16x' is not a number" "$TMP/e2" || fail "malformed number not reported"
grep -qF "shear.mode = 'sideways' is not allowed (allowed: steady | oscillatory)" "$TMP/e2" || fail "bad enum not reported"

# too many ranks for the channel: refused before any work
expect_rc 2 "$TMP/e3" "${MPIRUN[@]}" -np 4 "$BIN" --set system.length_x=4 --set system.n_discs=300 --set output.dir="$out"
grep -q "narrower than the interaction range plus skin" "$TMP/e3" || { cat "$TMP/e3"; fail "too many ranks not reported"; }
[[ ! -e "$out" ]] || fail "a refused run created $out"

expect_rc 2 "$TMP/e4" "${MPIRUN[@]}" -np 2 "$BIN" "$TMP/does-not-exist.ini"
grep -q "cannot read configuration file" "$TMP/e4" || fail "missing file not reported"
# bad paths, not only bad contents: a directory, a FIFO (would block), an unreadable file (as an
# unprivileged user: root reads anything); as a configuration and as a checkpoint
mkdir -p "$TMP/a-directory"
mkfifo "$TMP/a-fifo"
for path in "$TMP/a-directory" "$TMP/a-fifo"; do
    expect_rc 2 "$TMP/e6" timeout -s KILL 60 "${MPIRUN[@]}" -np 2 "$BIN" "$path" --set output.dir="$out"
    grep -qE "cannot read configuration file '$path': (Is a directory|not a regular file)" "$TMP/e6" \
        || { cat "$TMP/e6"; fail "configuration path $path not refused"; }
    expect_rc 2 "$TMP/e7" timeout -s KILL 60 "${MPIRUN[@]}" -np 2 "$BIN" --restart "$path"
    grep -qE "checkpoint '$path' refused: (a directory|not a regular file), not a checkpoint file" "$TMP/e7" \
        || { cat "$TMP/e7"; fail "checkpoint path $path not refused"; }
    expect_rc 2 "$TMP/e8" timeout -s KILL 60 "$BIN" --set system.start_from="$path" --set output.dir="$out"
    grep -qF "system.start_from: checkpoint '$path' refused" "$TMP/e8" || { cat "$TMP/e8"; fail "start_from $path not refused"; }
done
[[ ! -e "$out" ]] || fail "a refused path created $out"
if [[ $(id -u) -eq 0 ]] && command -v setpriv >/dev/null; then
    printf '[run]\nstrain = 1\n' > "$TMP/unreadable.ini"; chmod 000 "$TMP/unreadable.ini"; chmod o+rx "$TMP"
    expect_rc 2 "$TMP/e9" setpriv --reuid=65534 --regid=65534 --clear-groups "$BIN" "$TMP/unreadable.ini" \
        --set output.dir="$out"
    grep -qF "cannot read configuration file '$TMP/unreadable.ini': Permission denied" "$TMP/e9" \
        || { cat "$TMP/e9"; fail "unreadable configuration not refused"; }
elif [[ $(id -u) -ne 0 ]]; then
    printf '[run]\nstrain = 1\n' > "$TMP/unreadable.ini"; chmod 000 "$TMP/unreadable.ini"
    expect_rc 2 "$TMP/e9" "$BIN" "$TMP/unreadable.ini" --set output.dir="$out"
    grep -qF "Permission denied" "$TMP/e9" || { cat "$TMP/e9"; fail "unreadable configuration not refused"; }
else
    echo "SKIP unreadable configuration file: running as root without setpriv (root reads any file)"
fi
expect_rc 2 "$TMP/e5" "$BIN" --frobnicate
grep -q "unknown option '--frobnicate'" "$TMP/e5" || fail "unknown option not reported"

# an existing run is never overwritten without --force
RUN=("${SMALL[@]}" --set shear.mode=steady --set shear.J=0.1 --set run.pre_strain=0 --set run.strain=0.004
     --set run.sample_strain=0.002 --set output.dir="$TMP/run")
expect_rc 0 "$TMP/r1" "${MPIRUN[@]}" -np 2 "$BIN" "${RUN[@]}"
sum_before=$(md5sum "$TMP/run/timeseries.h5" "$TMP/run/run.ini")
expect_rc 2 "$TMP/r2" "${MPIRUN[@]}" -np 2 "$BIN" "${RUN[@]}"
grep -q "already holds results" "$TMP/r2" || fail "overwrite not refused"
[[ "$(md5sum "$TMP/run/timeseries.h5" "$TMP/run/run.ini")" == "$sum_before" ]] || fail "refused run changed the files"
expect_rc 0 "$TMP/r3" "${MPIRUN[@]}" -np 2 "$BIN" "${RUN[@]}" --set run.strain=0.006 --force
grep -q "strain = 0.006" "$TMP/run/run.ini" || fail "--force did not replace the run"
echo "bad input: all refusals correct"
