#!/usr/bin/env bash
# Hard cases run stably (docs/stability.md): J = 1e-5, gamma_0 = 1e-3 (on
# both schemes), mu_p = 0 and 1, a jammed overlapping start (phi_start = 0.9) and a step of
# the imposed pressure.  Each run must end normally (a NaN, an overlap beyond
# safety.max_overlap or a disc leaving the channel would stop it with exit
# code 3), its walls must settle (wall force per length -> P_ext, H steady)
# and its overlaps must relax; tests/mpi/stability_check.py reads the time
# series and the log and says why each tolerance is what it is.
# 160 discs, L_x = 10 (H ~ 17, a bulk of ~7 d), 1 rank, ~1e5 steps a case.
source "$(dirname "$0")/common.sh"
CHECK=("$PY" "$ROOT/tests/mpi/stability_check.py")
BASE=(--set system.n_discs=160 --set system.length_x=10 --set run.progress_seconds=0
      --set output.snapshot_strain=0 --set output.checkpoint_minutes=0)
STEADY=("${BASE[@]}" --set shear.mode=steady --set shear.J=1e-3 --set run.pre_strain=0.005
        --set run.strain=0.01 --set run.sample_strain=0.0005)
run_case() { # name args... : one run on 1 rank, log in $TMP/name.log
    local name=$1; shift
    expect_rc 0 "$TMP/$name.log" "${MPIRUN[@]}" -np 1 "$BIN" "$@" --set output.dir="$TMP/$name"
    echo "== $name"
}

# --- very low J: 1e-5, steady (one sample = 1e-5 strain = 7640 steps).  The
# wall-force window is the last 8 samples after 1e-4 strain of pre-shear
# (measured: both walls within 1% of P_ext, H moves 7e-5 H): tolerance 5%.
run_case lowJ "${BASE[@]}" --set shear.mode=steady --set shear.J=1e-5 --set run.pre_strain=1e-4 \
    --set run.strain=1e-4 --set run.sample_strain=1e-5
"${CHECK[@]}" "$TMP/lowJ" "$TMP/lowJ.log" --window 8 --force-tol 0.05 --h-tol 5e-4

# --- gamma_0 = 1e-3, oscillatory, J = 1e-2: one period is 4e-3 absolute
# strain, T = 0.628, 60 samples of 80 steps.  5 periods of pre-shear, 3
# measured; the window is the last period.  The packing still creeps (drag-
# limited consolidation, docs/stability.md): measured walls 0.94-0.95 P_ext
# with H moving 1e-4 H per period, so 10%.  phi_start = 0.78: the default
# estimate from the steady law (0.733 at J = 1e-2) is far too loose for a
# packing that barely rearranges at this amplitude.
run_case osc "${BASE[@]}" --set shear.mode=oscillatory --set shear.J=1e-2 --set shear.gamma0=1e-3 \
    --set system.phi_start=0.78 --set run.pre_strain=0.02 --set run.strain=0.012
"${CHECK[@]}" "$TMP/osc" "$TMP/osc.log" --window 60 --force-tol 0.10 --h-tol 5e-4
"$PY" - "$TMP/osc" <<'PY' || fail "gamma_0 = 1e-3: sampling or period logic"
import sys, h5py, numpy as np
with h5py.File(sys.argv[1] + "/timeseries.h5") as f:
    spp, g0 = int(f.attrs["samples_per_period"]), float(f.attrs["gamma0"])
    T = 2 * np.pi / float(f.attrs["omega"])
    t, gam, s, meas = f["time"][()], f["gamma"][()], f["strain_abs"][()], f["measuring"][()]
assert spp == 60 and g0 == 1e-3 and abs(T - 2 * np.pi * 1e-3 / 1e-2) < 1e-12, (spp, g0, T)
assert len(t) == 8 * spp and meas.sum() == 3 * spp, (len(t), meas.sum())  # 5 + 3 whole periods
assert np.flatnonzero(meas)[0] == 5 * spp                                  # pre-shear: 0.02 = 5 periods
assert np.allclose(np.diff(t), T / spp, rtol=1e-12, atol=0)               # evenly spaced, 60 a period
assert np.allclose(s[spp:] - s[:-spp], 4 * g0, rtol=1e-9, atol=0)         # 4 gamma_0 of strain a period
assert np.allclose(gam, g0 * np.sin(2 * np.pi * np.arange(len(t)) / spp), rtol=0, atol=1e-15)
assert abs(np.abs(gam).max() - g0) < 1e-15                                 # samples hit the peaks
print(f"gamma_0 = 1e-3: {len(t)} rows, {meas.sum()} measured, T = {T:.6g}, 4 gamma_0 per period, peaks sampled")
PY

# --- the same gamma_0 = 1e-3 case on scheme 2 (lubrication, St = 0.01): the
# implicit solve must keep it as stable; the same checks and tolerances.
run_case osc-lub "${BASE[@]}" --set shear.mode=oscillatory --set shear.J=1e-2 --set shear.gamma0=1e-3 \
    --set system.phi_start=0.78 --set run.pre_strain=0.02 --set run.strain=0.012 \
    --set integrator.scheme=lubrication --set integrator.stokes=0.01
"${CHECK[@]}" "$TMP/osc-lub" "$TMP/osc-lub.log" --window 60 --force-tol 0.10 --h-tol 5e-4

# --- mu_p = 0 (frictionless, no tangential spring) and mu_p = 1, steady J = 1e-3.
# phi_start near each one's flowing packing fraction (the default estimate is
# the frictional law).  mu_p = 0 is still consolidating after 0.015 strain
# (measured walls 0.93 and 0.91 P_ext, H creeping 1e-3 H over the window, the
# deficit carried by drag on the compacting discs: docs/stability.md), so
# 12% and 2e-3 H; mu_p = 1 settles (measured within 3%): 5%.
run_case mu0 "${STEADY[@]}" --set contact.mu_p=0 --set system.phi_start=0.81 --set run.pre_strain=0.01 \
    --set run.strain=0.005
"${CHECK[@]}" "$TMP/mu0" "$TMP/mu0.log" --window 8 --force-tol 0.12 --h-tol 2e-3
run_case mu1 "${STEADY[@]}" --set contact.mu_p=1 --set system.phi_start=0.76
"${CHECK[@]}" "$TMP/mu1" "$TMP/mu1.log" --window 8 --force-tol 0.05 --h-tol 5e-4

# --- jammed, overlapping start: phi_start = 0.9 is above jamming.  The
# compression stops where the packing resists (wall pressure > 10 P_ext) and
# the largest overlap reached half of safety.max_overlap, with a note; under
# P_ext the walls then push out and the overlaps relax.
run_case jam "${STEADY[@]}" --set system.phi_start=0.9
grep -q "note: system.phi_start = 0.9 lies above the jamming point of this packing: compression stopped at phi = " \
    "$TMP/jam.log" || { cat "$TMP/jam.log"; fail "jammed start: no note"; }
"${CHECK[@]}" "$TMP/jam" "$TMP/jam.log" --window 8 --force-tol 0.05 --h-tol 5e-4 --jammed-start
# the early stop is an all-rank decision: on 2 ranks the prepared state (row 0:
# H, wall forces, bulk P and phi after the preparation) has the same bits
expect_rc 0 "$TMP/jam2.log" "${MPIRUN[@]}" -np 2 "$BIN" "${STEADY[@]}" --set system.phi_start=0.9 \
    --set run.pre_strain=0 --set run.strain=0.001 --set output.dir="$TMP/jam2"
[[ $(grep -o "compression stopped at phi = [0-9.]*" "$TMP/jam.log") == \
   $(grep -o "compression stopped at phi = [0-9.]*" "$TMP/jam2.log") ]] || fail "jammed start: 2 ranks stopped elsewhere"
"$PY" - "$TMP/jam" "$TMP/jam2" <<'PY' || fail "jammed start differs between 1 and 2 ranks"
import sys, h5py, numpy as np
a, b = (h5py.File(d + "/timeseries.h5") for d in sys.argv[1:])
for k in ("H", "P", "wall_top_fy", "wall_bot_fy", "phi"):
    assert a[k][0] == b[k][0], (k, a[k][0], b[k][0])
print("jammed start: the prepared state on 1 and 2 ranks is bitwise equal")
PY

# --- a step of the imposed pressure: P_ext 1 -> 2 at absolute strain 0.01.
# Measured: wall force/L 1.98-2.03 one sample (0.5 time units) after the
# step, window means within 1.5% of 2: tolerance 5%; before the step the
# same test against P_ext = 1.
run_case pstep "${STEADY[@]}" --set system.phi_start=0.78 --set run.strain=0.015 \
    --set pressure.step_factor=2 --set pressure.step_strain=0.01
"${CHECK[@]}" "$TMP/pstep" "$TMP/pstep.log" --window 8 --force-tol 0.05 --h-tol 5e-4 --step
# P_ext is a function of the step's time alone: a run stopped before the step
# and restarted on 2 ranks across it gives the same bits as the run above
expect_rc 0 "$TMP/ps_half.log" "${MPIRUN[@]}" -np 1 "$BIN" "${STEADY[@]}" --set system.phi_start=0.78 \
    --set run.strain=0.0045 --set pressure.step_factor=2 --set pressure.step_strain=0.01 --set output.dir="$TMP/ps_half"
expect_rc 0 "$TMP/ps_restart.log" "${MPIRUN[@]}" -np 2 "$BIN" --restart "$TMP/ps_half/checkpoint.h5" --set run.strain=0.015
"$PY" "$ROOT/tests/mpi/h5_equal.py" "$TMP/pstep/timeseries.h5" "$TMP/ps_half/timeseries.h5" --min-rows 40 \
    || fail "pressure step: the restart across the step (1 -> 2 ranks) differs"
# a factor without a strain, or out of range: refused up front, key and range named
expect_rc 2 "$TMP/bad.log" "${MPIRUN[@]}" -np 1 "$BIN" "${BASE[@]}" --set pressure.step_factor=2 \
    --set output.dir="$TMP/never"
grep -qF "pressure.step_factor = 2 needs pressure.step_strain > 0" "$TMP/bad.log" || { cat "$TMP/bad.log"; fail "no refusal"; }
expect_rc 2 "$TMP/bad2.log" "${MPIRUN[@]}" -np 1 "$BIN" "${BASE[@]}" --set pressure.step_factor=20 \
    --set pressure.step_strain=1 --set output.dir="$TMP/never"
grep -qF "pressure.step_factor = 20 is out of range (allowed: [0.1, 10])" "$TMP/bad2.log" || { cat "$TMP/bad2.log"; fail "no range refusal"; }
[[ ! -e "$TMP/never" ]] || fail "a refused run wrote output"
echo "stability: J = 1e-5, gamma_0 = 1e-3, mu_p = 0 and 1, jammed start, pressure step: stable, walls settled, overlaps relaxed"
