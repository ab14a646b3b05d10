#!/usr/bin/env bash
# Numerical faults stop the run with exit code 3, a message naming the
# discs, the step and the absolute strain (or the preparation phase), and
# OUTPUT_DIR/fault-snapshot.h5 in the snapshot schema (docs/reliability.md):
#  - NaN: test hook SHEARCELL_TEST_INJECT_NAN=STEP:GID sets x of disc GID to
#    NaN before shear step STEP; the contact law then gives a non-finite force;
#  - overlap beyond safety.max_overlap (tiny, so the compression trips it).
source "$(dirname "$0")/common.sh"
CASE=("${SMALL[@]}" --set shear.mode=steady --set shear.J=0.05 --set contact.mu_p=0.4
      --set run.pre_strain=0.02 --set run.sample_strain=0.005 --set output.snapshot_strain=0
      --set run.strain=0.05)
check_dump() { # dir fault-substring
    "$PY" - "$1" "$2" <<'PYEOF' || fail "fault snapshot in $1 unreadable or incomplete"
import sys
import h5py, numpy as np
d, want = sys.argv[1:3]
with h5py.File(f"{d}/fault-snapshot.h5", "r") as f:
    assert f.attrs["schema"] in (b"shearcell-snapshot", "shearcell-snapshot"), f.attrs["schema"]
    assert int(f.attrs["schema_version"]) == 1
    note = f.attrs["fault"]
    note = note.decode() if isinstance(note, bytes) else note
    assert want in note, note
    n = int(f.attrs["n_total"])
    assert f["discs/position"].shape == (n, 2) and f["discs/gid"].shape == (n,)
    assert np.array_equal(f["discs/gid"][()], np.arange(n))
    for k in ("velocity", "angular_velocity", "diameter", "wall"):
        assert f["discs"][k].shape[0] == n, k
    print("fault snapshot:", n, "discs;", note)
PYEOF
}
for np_ in 1 2; do
    # --- NaN at shear step 60 in disc 7
    SHEARCELL_TEST_INJECT_NAN=60:7 expect_rc 3 "$TMP/nan$np_.log" \
        "${MPIRUN[@]}" -np $np_ "$BIN" "${CASE[@]}" --set output.dir="$TMP/nan$np_"
    log="$TMP/nan$np_.log"
    # disc 7 and its neighbours get non-finite forces; the order they are listed in is the contact loop's
    grep -qE "non-finite force \(disc 7,|also disc 7: non-finite force" "$log" || { cat "$log"; fail "NaN: the disc is not named"; }
    grep -q "run stopped at step 60, time [0-9.e-]*, absolute strain [0-9.e-]*" "$log" \
        || { cat "$log"; fail "NaN: step/strain not named"; }
    grep -q "fault-snapshot.h5" "$log" || fail "NaN: dump not named"
    check_dump "$TMP/nan$np_" "at step 60"
    [[ -z $(ls "$TMP/nan$np_" | grep -E 'fault-dump|\.tmp$') ]] || fail "stray text dumps or temporaries"

    # --- overlap beyond safety.max_overlap
    expect_rc 3 "$TMP/ov$np_.log" "${MPIRUN[@]}" -np $np_ "$BIN" "${CASE[@]}" \
        --set safety.max_overlap=1e-6 --set output.dir="$TMP/ov$np_"
    log="$TMP/ov$np_.log"
    grep -qE "overlap beyond safety.max_overlap \(disc [0-9]+, value [0-9.e-]+\)" "$log" \
        || { cat "$log"; fail "overlap: disc not named"; }
    grep -q "run stopped while preparing the packing (before shear, strain 0)" "$log" \
        || { cat "$log"; fail "overlap: phase not named"; }
    check_dump "$TMP/ov$np_" "preparing the packing"
done
echo "faults: NaN (hook) and overlap beyond safety.max_overlap on 1 and 2 ranks -> exit 3, discs/step/strain named, fault-snapshot.h5 readable"
