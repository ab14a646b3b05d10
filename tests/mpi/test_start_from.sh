#!/usr/bin/env bash
# system.start_from = PATH starts a new run from another run's final state:
#  - the chained run (other J, no pre-shear) gives the same bits on 1 and 2
#    ranks from a checkpoint written on 2 (time series and checkpoint);
#  - its first sample is the file's state: H equals the saved wall
#    separation exactly, H and phi match the source's last sample, and time
#    and strain start at 0; the source is recorded in timeseries.h5 and run.ini;
#  - a restart of the chained run continues from its own checkpoint;
#  - an n_discs that differs from the file's is refused (exit 2, message
#    naming key, values and file) and writes nothing; so are a truncated
#    and a foreign file.
source "$(dirname "$0")/common.sh"
STEADY=("${SMALL[@]}" --set shear.mode=steady --set contact.mu_p=0.4 --set run.sample_strain=0.005
        --set output.snapshot_strain=0)
CK="$TMP/src/checkpoint.h5"
shear() { # np dir strain [extra...]: a steady run of STEADY
    local np=$1 dir=$2 strain=$3; shift 3
    "${MPIRUN[@]}" -np "$np" "$BIN" "${STEADY[@]}" --set run.strain="$strain" --set output.dir="$dir" "$@" \
        > "$dir.log" 2>&1 || { cat "$dir.log"; fail "run $dir on $np ranks"; }
}
shear 2 "$TMP/src" 0.08 --set shear.J=0.05 --set run.pre_strain=0.02
# the chained runs: another J, no pre-shear
CHAIN=(--set shear.J=0.02 --set run.pre_strain=0 --set system.start_from="$CK")
chain() { shear "$@" "${CHAIN[@]}"; }
chain 1 "$TMP/c1" 0.06
chain 2 "$TMP/c2" 0.06
grep -q "the state of '$CK'" "$TMP/c1.log" || { cat "$TMP/c1.log"; fail "no start-state message"; }
"$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/c1/timeseries.h5" "$TMP/c2/timeseries.h5" --min-rows 12 \
    || fail "chained run: 1 and 2 ranks differ"
grep -qx "start_from = $CK" "$TMP/c1/run.ini" || fail "run.ini does not record system.start_from"
"$PY" - "$TMP" "$CK" <<'PYEOF' || fail "the chained run's state or records"
import sys
import h5py, numpy as np
tmp, ck = sys.argv[1:3]
def tree(g, p=""):
    out = {}
    for k, v in g.items():
        out.update({p + k: v[()]} if isinstance(v, h5py.Dataset) else tree(v, p + k + "/"))
    return out
with h5py.File(f"{tmp}/c1/checkpoint.h5") as a, h5py.File(f"{tmp}/c2/checkpoint.h5") as b:
    ta, tb = tree(a), tree(b)
    assert sorted(ta) == sorted(tb)
    bad = [k for k in ta if not np.array_equal(ta[k], tb[k])]
    assert not bad, f"checkpoints of 1 and 2 ranks differ in {bad}"
with h5py.File(f"{tmp}/src/timeseries.h5") as s, h5py.File(f"{tmp}/c1/timeseries.h5") as c, h5py.File(ck) as k:
    assert k.attrs["n_history"] > 0, "the source holds no springs: the test would not carry any"
    H_file = k["walls/y"][1] - k["walls/y"][0]
    assert c["H"][0] == H_file, (c["H"][0], H_file)  # the state is the file's, bit for bit
    assert abs(c["H"][0] - s["H"][-1]) < 1e-4 * s["H"][-1], (c["H"][0], s["H"][-1])
    assert abs(c["phi"][0] - s["phi"][-1]) < 1e-3, (c["phi"][0], s["phi"][-1])
    # a new packing at this J would start near MODEL.md's phi(J) = 0.70, far from the source's
    assert abs(c["phi"][0] - (0.812 - 0.79 * 0.02 ** 0.5)) > 0.02, c["phi"][0]
    assert c["time"][0] == 0 and c["strain_abs"][0] == 0 and c["strain_abs"][1] > 0
    assert c["measuring"][0] == 1  # no pre-shear asked for
    a = c.attrs
    assert a["start_from"].decode() == ck, a["start_from"]
    assert a["start_from_revision"] == k.attrs["code_revision"]
    assert a["start_from_config"] == k.attrs["config"]
    assert a["start_from_step"] == k.attrs["step"] and a["start_from_strain"] == k.attrs["strain"]
    assert b"\nJ = 0.05" in a["start_from_config"]  # the source's own J, not this run's
PYEOF

# a restart of the chained run continues from its own checkpoint, not from start_from
chain 2 "$TMP/half" 0.03
"${MPIRUN[@]}" -np 1 "$BIN" --restart "$TMP/half/checkpoint.h5" --set run.strain=0.06 > "$TMP/half2.log" 2>&1 \
    || { cat "$TMP/half2.log"; fail "restart of the chained run"; }
"$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/c1/timeseries.h5" "$TMP/half/timeseries.h5" --min-rows 12 \
    || fail "chained run restarted differs from the uninterrupted one"

# refusals: exit 2, nothing written
expect_rc 2 "$TMP/r-n.log" "${MPIRUN[@]}" -np 2 "$BIN" "${STEADY[@]}" "${CHAIN[@]}" --set system.n_discs=301 --set output.dir="$TMP/bad"
grep -q "system.n_discs = 301 in this configuration but 300" "$TMP/r-n.log" && grep -q "$CK" "$TMP/r-n.log" \
    || { cat "$TMP/r-n.log"; fail "n_discs mismatch: message lacks the key, values or file"; }
[[ ! -e "$TMP/bad" ]] || fail "a refused start_from created output.dir"
cp "$CK" "$TMP/trunc.h5"; truncate -s $(( $(stat -c %s "$CK") / 2 )) "$TMP/trunc.h5"
expect_rc 2 "$TMP/r-t.log" "$BIN" "${STEADY[@]}" "${CHAIN[@]}" --set system.start_from="$TMP/trunc.h5" --set output.dir="$TMP/bad"
grep -q "system.start_from: checkpoint '$TMP/trunc.h5' refused" "$TMP/r-t.log" || { cat "$TMP/r-t.log"; fail "truncated source message"; }
expect_rc 2 "$TMP/r-f.log" "$BIN" "${STEADY[@]}" "${CHAIN[@]}" --set system.start_from="$TMP/src/timeseries.h5" --set output.dir="$TMP/bad"
grep -q "schema is 'shearcell-timeseries'" "$TMP/r-f.log" || { cat "$TMP/r-f.log"; fail "foreign source message"; }
[[ ! -e "$TMP/bad" ]] || fail "a refused start_from created output.dir"
echo "start_from: 1 and 2 ranks identical, first sample = the file's state, restart exact, mismatch/truncated/foreign refused"
