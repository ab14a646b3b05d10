#!/usr/bin/env bash
# [diagnostics] in a run: (1) diagnostics.all on 1 and 2 ranks gives
# identical diagnostics.h5 and psi_6 columns (NaN-aware, bitwise), and the
# observables of a run with every diagnostic off are bitwise those of the
# run with them on (the diagnostics only read); (2) the live per-period
# harmonics averaged over the measured periods equal shearcell-post's
# eta', eta'', I1 and I3/I1 (same samples, same sums: tolerance 1e-9
# relative, i.e. summation-order rounding); (3) a dilute channel (discs out
# of contact follow the affine flow) returns every disc after two pre-shear
# periods (which relax the few touching pairs of the generated scene): stroboscopic MSD
# below 1e-10 d^2 in periods without a transient touch (below 1e-6 in all) (residual: the walls' drift moves y_mid by ~1e-3 d per
# period, giving ~gamma0 * 1e-3 d), return fraction 1.
source "$(dirname "$0")/common.sh"
OSC=("${SMALL[@]}" --set shear.mode=oscillatory --set shear.J=0.1 --set shear.gamma0=0.05
     --set run.pre_strain=0.2 --set run.strain=0.4 --set run.samples_per_period=20
     --set output.snapshot_strain=0.2)
for np in 1 2; do
    "${MPIRUN[@]}" -np $np "$BIN" "${OSC[@]}" --set diagnostics.all=true --set output.dir="$TMP/on$np" \
        > "$TMP/log$np" 2>&1 || { cat "$TMP/log$np"; fail "diagnostics run on $np ranks"; }
done
# each diagnostic alone on 2 ranks (their gathers are collective: a schedule known to rank 0
# only would hang here, hence the timeout)
for d in structure reversibility; do
    timeout 120 "${MPIRUN[@]}" -np 2 "$BIN" "${OSC[@]}" --set diagnostics.$d=true --set output.dir="$TMP/only_$d" \
        > "$TMP/log_$d" 2>&1 || { tail -5 "$TMP/log_$d"; fail "diagnostics.$d alone on 2 ranks"; }
done
"${MPIRUN[@]}" -np 1 "$BIN" "${OSC[@]}" --set output.dir="$TMP/off" > "$TMP/logoff" 2>&1 \
    || { cat "$TMP/logoff"; fail "run without diagnostics"; }
grep -q "time diagnostics" "$TMP/log1" || fail "no diagnostics timer line"
[[ ! -e "$TMP/off/diagnostics.h5" ]] || fail "diagnostics.h5 written with every diagnostic off"
"${MPIRUN[@]}" -np 1 "$BIN" "${SMALL[@]}" --set system.n_discs=200 --set system.phi_start=0.2 \
    --set shear.mode=oscillatory --set shear.J=0.1 --set shear.gamma0=0.01 --set run.pre_strain=0.08 \
    --set run.strain=0.12 --set run.samples_per_period=20 --set output.snapshot_strain=0 \
    --set diagnostics.reversibility=true --set output.dir="$TMP/dilute" > "$TMP/logd" 2>&1 \
    || { cat "$TMP/logd"; fail "dilute run"; }
"$ROOT/bin/shearcell-post" summary "$TMP/on1" --json > "$TMP/post.json" 2> "$TMP/post.err" \
    || { cat "$TMP/post.err"; fail "shearcell-post on a file with diagnostic columns"; }
"$PY" - "$TMP" <<'PY' || fail "diagnostics checks"
import json, sys
import h5py, numpy as np
tmp = sys.argv[1]

def all_datasets(f):
    out = {}
    f.visititems(lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)
    return out

# (1) rank independence of everything the diagnostics write
for name in ("diagnostics.h5", "timeseries.h5"):
    with h5py.File(f"{tmp}/on1/{name}") as a, h5py.File(f"{tmp}/on2/{name}") as b:
        da, db = all_datasets(a), all_datasets(b)
        assert sorted(da) == sorted(db), (name, sorted(da), sorted(db))
        for k in da:
            assert da[k].shape == db[k].shape and np.array_equal(da[k], db[k], equal_nan=True), f"{name}:{k} differs"
with h5py.File(f"{tmp}/on1/timeseries.h5") as on, h5py.File(f"{tmp}/off/timeseries.h5") as off:
    extra = sorted(set(on) - set(off))
    assert extra == ["hexatic_fraction", "psi6_global", "psi6_local"], extra
    for k in off:
        if isinstance(off[k], h5py.Dataset):
            assert np.array_equal(on[k][()], off[k][()]), f"{k}: diagnostics changed the run"
    psi = on["psi6_global"][()]
    assert np.all(np.isfinite(psi)) and np.all((psi >= 0) & (psi <= 1))
with h5py.File(f"{tmp}/on1/diagnostics.h5") as f:
    schema = f.attrs["schema"]
    schema = schema.decode() if isinstance(schema, bytes) else str(schema)
    assert schema == "shearcell-diagnostics" and f.attrs["schema_version"] == 1, (schema, f.attrs["schema_version"])
    pa = f["structure/phase_average"]
    assert pa["S_k"].shape[0] == 4 and np.all(pa["n_evaluations"][()] >= 1)
    assert len([k for k in f["structure"] if k.startswith("snapshot_")]) >= 2
    p = f["periods"]
    m = p["measuring"][()] == 1
    c = lambda k: p[k][()][m] @ np.array([1, 1j])
    live = {"eta_prime": p["eta_prime"][()][m].mean(), "eta_dprime": p["eta_dprime"][()][m].mean(),
            "I1": abs(c("sigma_c1").mean()), "I3_I1": abs(c("sigma_c3").mean()) / abs(c("sigma_c1").mean())}
    assert np.all(np.isfinite(p["msd"][()][1:])) and np.all(p["n_tracked"][()][1:] > 0)
post = json.load(open(f"{tmp}/post.json"))
ref = {"eta_prime": post["eta_prime"], "eta_dprime": post["eta_dprime"],
       "I1": post["harmonics"]["I1"], "I3_I1": post["harmonics"]["I3_I1"]}
assert m.sum() == post["n_periods"], (m.sum(), post["n_periods"])
for k in ref:
    assert abs(live[k] - ref[k]) <= 1e-9 * abs(ref[k]) + 1e-14, (k, live[k], ref[k])
print("live vs post:", {k: (live[k], ref[k]) for k in ref})
# (3) dilute: affine oscillation returns every disc
with h5py.File(f"{tmp}/dilute/diagnostics.h5") as f:
    p = f["periods"]
    # measured periods only: the pre-shear relaxes the few touching pairs the generator left
    meas = p["measuring"][()] == 1
    msd, ret = p["msd"][()][meas], p["return_fraction"][()][meas]
    assert p["period"][0] == 1, "period 0 has no earlier reference: no row"
    # every disc returns; the MSD is round-off (<1e-10 d^2) except in a period where a
    # transient touch between two discs happens (seen: 6e-8 d^2 once), hence the bound 1e-6
    assert len(msd) >= 3 and np.all(msd < 1e-6) and np.sum(msd < 1e-10) >= 2 and np.all(ret == 1), (msd, ret)
    print("dilute strobe MSD", msd, "returned", ret)
PY
echo "diagnostics: rank-independent, off = no change, live harmonics = post, affine flow returns"
