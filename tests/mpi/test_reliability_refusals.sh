#!/usr/bin/env bash
# Hostile files (complements test_restart_refusals.sh): for EVERY dataset of a
# checkpoint, a wrong dtype, a wrong shape and its absence; truncation at
# several lengths; an HDF5 file that is not a checkpoint.  Each --restart must
# exit 2 with a "refused" message naming the dataset, and nothing is written
# (timeseries.h5 unchanged).  Then the post tool's timeseries reader
# (shearcell-post summary) on truncated, other-version, wrong-dtype,
# wrong-shape, missing-dataset and NaN files: exit 2, a message, no traceback.
source "$(dirname "$0")/common.sh"
CASE=("${SMALL[@]}" --set shear.mode=steady --set shear.J=0.05 --set contact.mu_p=0.4
      --set run.pre_strain=0.02 --set run.sample_strain=0.005 --set output.snapshot_strain=0)
"${MPIRUN[@]}" -np 1 "$BIN" "${CASE[@]}" --set run.strain=0.05 --set output.dir="$TMP/run" > "$TMP/a.log" 2>&1 \
    || { cat "$TMP/a.log"; fail "the run that makes the files"; }
cp "$TMP/run/checkpoint.h5" "$TMP/good.h5"
cp "$TMP/run/timeseries.h5" "$TMP/ts-before.h5"
"$PY" - "$TMP" "$BIN" <<'PYEOF' || fail "checkpoint refusals"
import os, shutil, subprocess, sys
import h5py, numpy as np
tmp, binary = sys.argv[1:3]
good = f"{tmp}/good.h5"
with h5py.File(good, "r") as f:
    names = []
    f.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
cases = []
def variant(tag, fn):
    p = f"{tmp}/bad-{tag.replace('/', '_')}.h5"
    shutil.copy(good, p)
    with h5py.File(p, "r+") as f:
        fn(f)
    cases.append((tag, p))
for n in names:
    def dtype(f, n=n):
        d = f[n][()]; attrs = dict(f[n].attrs); del f[n]
        f[n] = d.astype(np.int32 if d.dtype.kind == "f" else np.float64) if d.dtype.kind != "f" or True else d
        if d.dtype.kind == "f": del f[n]; f[n] = d.astype(np.float32)
        for k, v in attrs.items(): f[n].attrs[k] = v
    def shape(f, n=n):
        d = f[n][()]; attrs = dict(f[n].attrs); del f[n]
        f[n] = np.stack([d, d], axis=1) if d.size else np.zeros((1, 2), d.dtype)
        for k, v in attrs.items(): f[n].attrs[k] = v
    def length(f, n=n):
        d = f[n][()]; attrs = dict(f[n].attrs); del f[n]
        f[n] = np.concatenate([d, d[:1] if d.size else np.zeros(1, d.dtype)])
        for k, v in attrs.items(): f[n].attrs[k] = v
    def missing(f, n=n):
        del f[n]
    for kind, fn in (("dtype", dtype), ("shape", shape), ("length", length), ("missing", missing)):
        variant(f"{n}:{kind}", fn)
def not_ckpt(f):
    for k in list(f.attrs): del f.attrs[k]
variant("no-attributes", not_ckpt)
size = os.path.getsize(good)
for frac in (0.05, 0.3, 0.6, 0.9, 0.99):
    p = f"{tmp}/trunc{frac}.h5"
    shutil.copy(good, p); os.truncate(p, int(size * frac)); cases.append((f"truncated {frac}", p))
bad = 0
for tag, p in cases:
    r = subprocess.run([binary, "--restart", p, "--set", f"output.dir={tmp}/run"], capture_output=True, text=True)
    msg = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else ""
    ds = tag.split(":")[0]
    named = ("refused" in msg) and (ds in msg or ":" not in tag or "'/" + ds in msg or "/" + ds in msg
                                    or "/history" in msg and "history" in ds)
    ok = r.returncode == 2 and named
    # a changed history length changes n_history consistency: naming a history dataset is enough
    if not ok and r.returncode == 2 and "refused" in msg and ds.startswith(("history", "snapshots", "walls")):
        ok = ds.split("/")[0] in msg
    print(("ok  " if ok else "BAD ") + f"{tag:34s} rc={r.returncode} {msg[:150]}")
    bad += not ok
print(f"{len(cases)} hostile checkpoints, {bad} not refused properly")
sys.exit(1 if bad else 0)
PYEOF
cmp -s "$TMP/run/timeseries.h5" "$TMP/ts-before.h5" || fail "a refused restart changed timeseries.h5"

# ---------- the post tool's reader
POST="$ROOT/bin/shearcell-post"
"$PY" - "$TMP" <<'PYEOF'
import os, shutil, sys
import h5py, numpy as np
tmp = sys.argv[1]
good = f"{tmp}/ts-before.h5"
def variant(tag, fn):
    d = f"{tmp}/post-{tag}"; os.makedirs(d); shutil.copy(good, f"{d}/timeseries.h5")
    if fn:
        with h5py.File(f"{d}/timeseries.h5", "r+") as f: fn(f)
def trunc(tag, frac):
    d = f"{tmp}/post-{tag}"; os.makedirs(d); p = f"{d}/timeseries.h5"; shutil.copy(good, p)
    os.truncate(p, int(os.path.getsize(p) * frac))
def redo(f, n, arr):
    del f[n]; f[n] = arr
variant("version", lambda f: f.attrs.__setitem__("schema_version", np.int64(7)))
variant("schema", lambda f: f.attrs.__setitem__("schema", "something-else"))
variant("dtype", lambda f: redo(f, "sigma_xy", np.array([b"x"] * f["sigma_xy"].shape[0])))
variant("shape", lambda f: redo(f, "P", np.zeros((f["P"].shape[0], 2))))
variant("missing", lambda f: f.__delitem__("sigma_xy"))
variant("nan", lambda f: f["sigma_xy"].__setitem__(slice(-3, None), np.nan))
# (unequal lengths are accepted by design: a killed run; the common rows are used)
trunc("trunc", 0.5); trunc("trunc-head", 0.02)
PYEOF
for tag in version schema dtype shape missing nan trunc trunc-head; do
    set +e; "$POST" summary "$TMP/post-$tag" > "$TMP/p-$tag.log" 2>&1; rc=$?; set -e
    if [[ $rc -ne 2 ]] || grep -q "Traceback" "$TMP/p-$tag.log"; then
        cat "$TMP/p-$tag.log"; fail "post reader, $tag: exit $rc (expected 2, no traceback)"; fi
    echo "post $tag: $(tail -n 1 "$TMP/p-$tag.log" | cut -c1-150)"
done
echo "hostile files: every checkpoint dataset with wrong dtype/shape/length/missing, truncations, and 8 broken time series refused cleanly"
