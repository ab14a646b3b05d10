#!/usr/bin/env bash
# Smoke: a small scene on 2 ranks, steady and oscillatory, in seconds; the
# time series has the scheduled rows, finite values, and the run reports
# its speed.
source "$(dirname "$0")/common.sh"
"${MPIRUN[@]}" -np 2 "$BIN" "${SMALL[@]}" --set shear.mode=steady --set shear.J=0.1 \
    --set run.pre_strain=0.01 --set run.strain=0.05 --set run.sample_strain=0.005 \
    --set output.dir="$TMP/steady" > "$TMP/s.log" 2>&1 || { cat "$TMP/s.log"; fail "steady run"; }
"${MPIRUN[@]}" -np 2 "$BIN" "${SMALL[@]}" --set shear.mode=oscillatory --set shear.J=0.1 \
    --set shear.gamma0=0.01 --set run.pre_strain=0 --set run.strain=0.04 --set run.samples_per_period=30 \
    --set output.dir="$TMP/osc" > "$TMP/o.log" 2>&1 || { cat "$TMP/o.log"; fail "oscillatory run"; }
grep -Eq "^particle-steps/s: [0-9.e+]+$" "$TMP/s.log" || fail "no particle-steps/s line"
"$PY" - "$TMP" <<'PY'
import sys, h5py, numpy as np
tmp = sys.argv[1]
with h5py.File(f"{tmp}/steady/timeseries.h5") as f:
    assert f.attrs["schema"] == b"shearcell-timeseries" or f.attrs["schema"] == "shearcell-timeseries"
    n = f["time"].shape[0]
    assert n == 2 + 10 + 0, n  # ceil(0.01/0.005) pre + 10 measured
    assert f["measuring"][()].sum() == 10
    for k in ["P", "sigma_xy", "phi", "Z", "H"]:
        v = f[k][()]
        assert np.all(np.isfinite(v)), k
        assert f[k].attrs["units"] and f[k].attrs["description"], k
    assert 0.3 < f["P"][-1] < 3.0, f["P"][-1]
    assert 0.6 < f["phi"][-1] < 0.9, f["phi"][-1]
    assert "n_discs = 300" in (f.attrs["config"].decode() if isinstance(f.attrs["config"], bytes) else f.attrs["config"])
with h5py.File(f"{tmp}/osc/timeseries.h5") as f:
    assert f["time"].shape[0] == 30, f["time"].shape  # one whole period
    g = f["gdot"][()]
    assert g[0] > 0 and g.min() < 0, "gdot must reverse within a period"
    t = f["time"][()]
    assert np.allclose(np.diff(t), t[1] - t[0], rtol=1e-12), "samples evenly spaced"
print("smoke: steady and oscillatory time series well formed")
PY
