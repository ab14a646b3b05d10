#!/usr/bin/env bash
# run.equilibrate = true: pre-shear until the trailing window passes the
# steady-state test, then measure that window.
#  - a dilute start (phi 0.58, no compaction flow) fails its first tests and
#    passes later: exit 0, the window's rows (only) flagged measuring, the
#    equilibrat* attributes, and shearcell-post's summary of the run agrees
#    that the window is steady;
#  - SIGUSR1 (forwarded by mpirun) in the middle of the equilibration, then a
#    restart: bitwise the uninterrupted run (1 rank against 2 then 1); the saved
#    state refuses another run.strain;
#  - a decided run extended with --restart --set run.strain measures on, and an
#    extension stopped part-way (SIGUSR1) restarts bitwise to the same end;
#  - with the compaction flow on (run.pre_strain = 1) the trajectory is a
#    plain run's with that pre-shear (the flow stops at run.pre_strain);
#  - a start that is still compacting at the cap: exit 0, the cap message,
#    equilibrated = 0, the summary flags the window not steady;
#  - impossible settings are refused (exit 2).
# (The statistics against steady.py: test_equilibrate_stats.sh; the
# decision logic: tests/unit/test_equilibrate.c.)
source "$(dirname "$0")/common.sh"
POST="$ROOT/bin/shearcell-post"
EQ=("${SMALL[@]}" --set contact.kn_over_P=1e3 --set shear.mode=steady --set shear.J=0.05
    --set run.sample_strain=0.05 --set run.strain=4 --set run.pre_strain=0 --set run.pre_shear_compaction=false
    --set run.equilibrate=true --set run.pre_strain_max=12 --set output.snapshot_strain=0)
PASS=(--set system.phi_start=0.58)
eq_run() { # np dir [extra...]
    local np=$1 dir=$2; shift 2
    "${MPIRUN[@]}" -np "$np" "$BIN" "${EQ[@]}" --set output.dir="$dir" "$@" > "$dir.log" 2>&1 \
        || { cat "$dir.log"; fail "run $dir on $np ranks"; }
}
eq_run 1 "$TMP/full" "${PASS[@]}"
grep -q "run.equilibrate: test 3 (window from strain 2 to" "$TMP/full.log" \
    || { cat "$TMP/full.log"; fail "the dilute start passed too early to test anything"; }
grep -q "run.equilibrate: steady after .* strain of pre-shear" "$TMP/full.log" || { cat "$TMP/full.log"; fail "no steady message"; }
# check.py DIR EQUILIBRATED: the window, the records, and shearcell-post's view of the run
cat > "$TMP/check.py" <<'PYEOF'
import json, subprocess, sys
import h5py, numpy as np
post, d, want = sys.argv[1], sys.argv[2], int(sys.argv[3])
p = subprocess.run([post, "summary", d, "--json"], capture_output=True, text=True)
assert p.returncode == 0, p.stderr
summary = json.loads(p.stdout)
with h5py.File(f"{d}/timeseries.h5") as f:
    a, m = f.attrs, f["measuring"][()]
    rows = np.flatnonzero(m)
    assert a["equilibrate"] == 1 and a["equilibrated"] == want, dict(a)
    assert a["equilibration_tests"] >= 3
    assert rows.size == 80 and rows[-1] == m.size - 1 and rows[-1] - rows[0] + 1 == rows.size  # the trailing window
    first = rows[0]
    assert np.isclose(f["strain_abs"][first], a["equilibration_strain"], rtol=1e-12)
    assert f["time"][first] == a["pre_shear_end_time"] and f["time"][-1] == a["measure_end_time"]
    assert (a["equilibration_reason"] == b"") == bool(want)
with h5py.File(f"{d}/checkpoint.h5") as k:
    e = k["equilibrate"].attrs
    assert e["decided"] == 1 and e["equilibrated"] == want and e["window_start"] == first
# shearcell-post measures the same window and (when steady) agrees
assert summary["n_samples_measured"] == 80, summary["n_samples_measured"]
assert summary["steady_state"] is bool(want), summary["steady_state_reason"]
PYEOF
"$PY" "$TMP/check.py" "$POST" "$TMP/full" 1 || fail "the equilibrated run's window and records"

# SIGUSR1 mid-equilibration (after the second test, well before the pass), restart on 1 rank
"${MPIRUN[@]}" -np 2 "$BIN" "${EQ[@]}" "${PASS[@]}" --set output.dir="$TMP/sig" > "$TMP/sig.log" 2>&1 &
job=$!
for _ in $(seq 1 1800); do grep -q "run.equilibrate: test 2 " "$TMP/sig.log" && break; sleep 0.1; done
grep -q "run.equilibrate: test 2 " "$TMP/sig.log" || { kill $job; cat "$TMP/sig.log"; fail "no second test in 3 minutes"; }
kill -USR1 $job
set +e; wait $job; rc=$?; set -e
[[ $rc -eq 75 ]] || { cat "$TMP/sig.log"; fail "SIGUSR1 gave exit code $rc, expected 75"; }
"$PY" -c "import h5py, sys; e = h5py.File(sys.argv[1])['equilibrate'].attrs
assert e['decided'] == 0 and e['n_tests'] >= 2, dict(e)" "$TMP/sig/checkpoint.h5" \
    || fail "the signal did not land in the middle of the equilibration"
cp "$TMP/sig/checkpoint.h5" "$TMP/sig-mid.h5"
expect_rc 2 "$TMP/sig-strain.log" "$BIN" --restart "$TMP/sig-mid.h5" --set output.dir="$TMP/sig" --set run.strain=5
grep -q "run.strain cannot change on --restart while run.equilibrate" "$TMP/sig-strain.log" \
    || { cat "$TMP/sig-strain.log"; fail "another run.strain mid-equilibration: no clear refusal"; }
expect_rc 0 "$TMP/sig2.log" "${MPIRUN[@]}" -np 1 "$BIN" --restart "$TMP/sig/checkpoint.h5"
"$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/full/timeseries.h5" "$TMP/sig/timeseries.h5" --min-rows 100 \
    || fail "interrupted + restarted (2 -> 1 ranks) differs from the uninterrupted run"
"$PY" - "$TMP/full" "$TMP/sig" <<'PYEOF' || fail "attributes of the restarted run differ"
import sys, h5py
a, b = (h5py.File(f"{d}/timeseries.h5").attrs for d in sys.argv[1:3])
for k in ("equilibrated", "equilibration_strain", "equilibration_tests", "pre_shear_end_time", "measure_end_time"):
    assert a[k] == b[k], (k, a[k], b[k])
PYEOF

# a decided run extended with --restart --set run.strain and stopped part-way through
# the extension (SIGUSR1) restarts and ends bitwise as the uninterrupted extension
cp -r "$TMP/full" "$TMP/x1" && cp -r "$TMP/full" "$TMP/x2"
expect_rc 0 "$TMP/x1.log" "$BIN" --restart "$TMP/x1/checkpoint.h5" --set output.dir="$TMP/x1" --set run.strain=12
"$BIN" --restart "$TMP/x2/checkpoint.h5" --set output.dir="$TMP/x2" --set run.strain=12 \
    --set run.progress_seconds=0.1 > "$TMP/x2.log" 2>&1 &
job=$!
for _ in $(seq 1 600); do grep -q "^shearcell: strain " "$TMP/x2.log" && break; sleep 0.1; done
kill -USR1 $job
set +e; wait $job; rc=$?; set -e
[[ $rc -eq 75 ]] || { cat "$TMP/x2.log"; fail "SIGUSR1 during the extension gave exit code $rc, expected 75"; }
"$PY" -c "import h5py, sys; e = h5py.File(sys.argv[1])['equilibrate'].attrs
assert e['decided'] == 1 and e['n_seen'] < e['window_start'] + e['window'], dict(e)" "$TMP/x2/checkpoint.h5" \
    || fail "the signal did not land part-way through the extension"
expect_rc 0 "$TMP/x2b.log" "$BIN" --restart "$TMP/x2/checkpoint.h5"
"$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/x1/timeseries.h5" "$TMP/x2/timeseries.h5" --min-rows 300 \
    || fail "an extension interrupted and restarted differs from the uninterrupted extension"

# a decided run continues its window with --restart --set run.strain
expect_rc 0 "$TMP/ext.log" "$BIN" --restart "$TMP/full/checkpoint.h5" --set run.strain=5
"$PY" -c "import h5py, numpy as np, sys
f, g = (h5py.File(p) for p in sys.argv[1:3]); r, r0 = (np.flatnonzero(h['measuring'][()]) for h in (f, g))
assert r.size == 100 and r[0] == r0[0] and r[-1] == f['measuring'].size - 1, (r.size, r[0], r0[0])
assert f.attrs['measure_end_time'] == f['time'][-1]" "$TMP/full/timeseries.h5" "$TMP/sig/timeseries.h5" \
    || fail "extending a decided run"

# with the compaction flow during run.pre_strain = 1: the same trajectory as a plain run with
# run.pre_strain = 1 as long (compaction stops at 1 strain in both; only `measuring` may differ)
eq_run 1 "$TMP/comp" "${PASS[@]}" --set run.pre_shear_compaction=true --set run.pre_strain=1
rows=$("$PY" -c "import h5py, sys; print(h5py.File(sys.argv[1])['time'].size)" "$TMP/comp/timeseries.h5")
eq_run 1 "$TMP/plain" "${PASS[@]}" --set run.pre_shear_compaction=true --set run.pre_strain=1 \
    --set run.equilibrate=false --set run.strain="$(awk -v n="$rows" 'BEGIN{print (n - 20) * 0.05}')"
"$PY" - "$TMP/comp" "$TMP/plain" <<'PYEOF' || fail "run.equilibrate changed the trajectory of a plain run"
import sys, h5py, numpy as np
a, b = (h5py.File(f"{d}/timeseries.h5") for d in sys.argv[1:3])
names = [k for k in a if isinstance(a[k], h5py.Dataset) and k != "measuring"]
assert a["time"].size == b["time"].size >= 100
bad = [k for k in names if not np.array_equal(a[k][()], b[k][()])]
assert not bad, bad
PYEOF

# still compacting at the cap (6 strain): exit 0, flagged
eq_run 1 "$TMP/cap" --set system.phi_start=0.55 --set run.pre_strain_max=6
grep -q "run.equilibrate: not steady after 6 strain (cap run.pre_strain_max = 6): .*; the window is flagged; raise the cap or start closer (system.start_from)" "$TMP/cap.log" \
    || { cat "$TMP/cap.log"; fail "no cap message"; }
"$PY" "$TMP/check.py" "$POST" "$TMP/cap" 0 || fail "the capped run's window and records"

# impossible settings
expect_rc 2 "$TMP/bad1.log" "$BIN" "${EQ[@]}" --set run.pre_strain=2 --set run.pre_strain_max=1 --set output.dir="$TMP/bad"
grep -q "run.pre_strain_max = 1 is below run.pre_strain = 2" "$TMP/bad1.log" || { cat "$TMP/bad1.log"; fail "cap below pre_strain"; }
expect_rc 2 "$TMP/bad2.log" "$BIN" "${EQ[@]}" --set run.strain=3 --set output.dir="$TMP/bad"
grep -q "drift block(s); the steady-state test needs 4" "$TMP/bad2.log" || { cat "$TMP/bad2.log"; fail "too short a window"; }
[[ ! -e "$TMP/bad" ]] || fail "a refused configuration wrote output"
echo "equilibrate: pass after failed tests (post agrees), SIGUSR1 + restart 2 -> 1 ranks exact, extension, compaction only in run.pre_strain, cap flagged, refusals"
