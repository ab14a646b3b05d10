#!/usr/bin/env bash
# Checkpoints that are truncated, corrupt (one flipped bit), of another
# schema version, non-finite, of the wrong shape, or for another
# configuration (a CONFIG.ini or a time series that does not match), and
# --set keys that fix the physics, are refused with exit code 2 and a
# clear message.
source "$(dirname "$0")/common.sh"
CASE=("${SMALL[@]}" --set shear.mode=steady --set shear.J=0.05 --set contact.mu_p=0.4
      --set run.pre_strain=0.02 --set run.sample_strain=0.005 --set output.snapshot_strain=0)
# --- refused checkpoints (exit 2, clear message, nothing half-read)
"${MPIRUN[@]}" -np 1 "$BIN" "${CASE[@]}" --set run.strain=0.02 --set output.dir="$TMP/k9" > "$TMP/a.log" 2>&1 \
    || { cat "$TMP/a.log"; fail "the run that makes the checkpoint"; }
good="$TMP/k9-before.h5"
cp "$TMP/k9/checkpoint.h5" "$good"
cp "$good" "$TMP/trunc.h5"; truncate -s $(( $(stat -c %s "$good") / 2 )) "$TMP/trunc.h5"
expect_rc 2 "$TMP/r1.log" "${MPIRUN[@]}" -np 2 "$BIN" --restart "$TMP/trunc.h5"
grep -q "refused" "$TMP/r1.log" || { cat "$TMP/r1.log"; fail "truncated: no clear message"; }
"$PY" - "$good" "$TMP" <<'PYEOF'
import shutil, sys
import h5py, numpy as np
good, tmp = sys.argv[1:3]
shutil.copy(good, f"{tmp}/flip.h5")
with h5py.File(f"{tmp}/flip.h5", "r") as f:
    off = f["discs/position"].id.get_offset()
with open(f"{tmp}/flip.h5", "r+b") as f:  # one bit of one x, behind HDF5's back
    f.seek(off + 8 * 34 + 3); b = f.read(1); f.seek(off + 8 * 34 + 3); f.write(bytes([b[0] ^ 4]))
shutil.copy(good, f"{tmp}/version.h5")
with h5py.File(f"{tmp}/version.h5", "r+") as f:
    f.attrs["schema_version"] = np.int64(99)
shutil.copy(good, f"{tmp}/nan.h5")
with h5py.File(f"{tmp}/nan.h5", "r+") as f:
    f["discs/velocity"][5, 1] = np.nan
shutil.copy(good, f"{tmp}/shape.h5")
with h5py.File(f"{tmp}/shape.h5", "r+") as f:
    del f["history/xi"]; f["history/xi"] = np.zeros(3)
PYEOF
for bad in flip:checksum version:schema_version nan:non-finite shape:shape; do
    expect_rc 2 "$TMP/r-${bad%:*}.log" "$BIN" --restart "$TMP/${bad%:*}.h5" \
        --set output.dir="$TMP/k9"
    grep -q "${bad#*:}" "$TMP/r-${bad%:*}.log" || { cat "$TMP/r-${bad%:*}.log"; fail "${bad%:*}: message lacks '${bad#*:}'"; }
done
# a configuration file that is not the checkpoint's
printf '[contact]\nmu_p = 0.1\n' > "$TMP/other.ini"
expect_rc 2 "$TMP/r-cfg.log" "$BIN" --restart "$good" "$TMP/other.ini"
grep -q "another configuration" "$TMP/r-cfg.log" || { cat "$TMP/r-cfg.log"; fail "config mismatch message"; }
# a time series from another run
"${MPIRUN[@]}" -np 1 "$BIN" "${CASE[@]}" --set contact.mu_p=0.2 --set run.strain=0.02 --set output.dir="$TMP/other" > "$TMP/o.log" 2>&1 || true
expect_rc 2 "$TMP/r-ts.log" "$BIN" --restart "$good" --set output.dir="$TMP/other" --set run.strain=0.2
grep -q "another configuration" "$TMP/r-ts.log" || { cat "$TMP/r-ts.log"; fail "time series mismatch message"; }
# keys that fix the physics cannot change on restart
expect_rc 2 "$TMP/r-key.log" "${MPIRUN[@]}" -np 2 "$BIN" --restart "$good" --set contact.mu_p=0.2
grep -q "cannot change on --restart" "$TMP/r-key.log" || fail "forbidden key message"
# a checkpoint of another code revision is accepted, and the restart says so
cp -r "$TMP/k9" "$TMP/rev" && cp "$good" "$TMP/rev/checkpoint.h5"
"$PY" -c "import h5py, numpy as np, sys; h5py.File(sys.argv[1], 'r+').attrs.create('code_revision', np.bytes_('0000000'))" "$TMP/rev/checkpoint.h5"
expect_rc 0 "$TMP/r-rev.log" "$BIN" --restart "$TMP/rev/checkpoint.h5" --set output.dir="$TMP/rev" --set run.strain=0.03
grep -q "written by code revision 0000000, this is revision" "$TMP/r-rev.log" || { cat "$TMP/r-rev.log"; fail "no note of the other revision"; }
echo "refusals: truncated, corrupt, other version, non-finite, wrong shape, other configuration, forbidden keys; another revision noted"
