#!/usr/bin/env bash
# run.equilibrate's statistics in C (src/equilibrate.c) against
# shearcell-post's own (post/shearcell_post/steady.py, averages.py) on the
# same numbers: the drift test of many series (linear drifts, relaxations,
# noise, uneven steady blocks, a constant), the bulk-pressure test, and the
# drift blocks of oscillatory (half periods, whole periods with an odd
# samples_per_period, blocks of several periods at small gamma0) and steady
# windows.  Every value within 1e-9 (relative), every verdict equal.
source "$(dirname "$0")/common.sh"
DRIVER="${SHEARCELL_BUILD:-$ROOT/build}/tests/mpi_equil_stats"
[[ -x $DRIVER ]] || fail "$DRIVER is not built (make test builds it)"
PYTHONPATH="$ROOT/post" "$PY" - "$DRIVER" <<'PYEOF'
import math, subprocess, sys
import numpy as np
from shearcell_post import steady
from shearcell_post.averages import select_window
from shearcell_post.io import Run

driver = sys.argv[1]
rng = np.random.default_rng(17)
requests, expected = [], []

def linspace_blocks(n, nb):
    e = np.linspace(0, n, nb + 1).round().astype(int)
    return [(int(e[i]), int(e[i + 1])) for i in range(nb)]

def add_drift(values, times, blocks, rel_tol=0.0, rel=1e-9):
    n, nb = len(values), len(blocks)
    edges = [b[0] for b in blocks] + [blocks[-1][1]]
    requests.append(f"drift {n} {nb} {rel_tol!r} " + " ".join(repr(float(x)) for x in values) + " "
                    + " ".join(repr(float(x)) for x in times) + " " + " ".join(map(str, edges)))
    want = steady.drift_test(np.asarray(values), np.asarray(times), blocks, rel_tol=rel_tol)
    expected.append(("drift", dict(want, compare_rel=rel)))

t120 = np.arange(120) * 0.37 + 5.0
half = [(30 * i, 30 * i + 30) for i in range(4)]
add_drift(10 - 0.002 * np.arange(120) + 1e-3 * rng.standard_normal(120), t120, half)      # linear drift
add_drift(1 + 0.01 * rng.standard_normal(120), t120, half)                                 # noise
add_drift(0.7 + 0.05 * np.exp(-np.arange(120) / 40.0) + 1e-3 * rng.standard_normal(120), t120, half)  # relaxing
t600 = np.arange(600) * 0.05
add_drift(0.75 + 2e-6 * np.arange(600) + 1e-3 * rng.standard_normal(600), t600,
          [(30 * i, 30 * i + 30) for i in range(20)])                                      # slow drift, 20 blocks
t450 = np.arange(450) * 0.01
add_drift(1 + 0.02 * rng.standard_normal(450), t450, linspace_blocks(450, 4))              # uneven steady blocks
add_drift(1 + 0.02 * rng.standard_normal(450) + 0.0001 * np.arange(450), t450, linspace_blocks(450, 4))
add_drift(np.full(60, 23.5), np.arange(60.0), [(15 * i, 15 * i + 15) for i in range(4)])    # constant
add_drift(1 + 0.01 * rng.standard_normal(90), np.arange(90.0), [(30 * i, 30 * i + 30) for i in range(3)])  # 3 blocks
# a reversible state: a drift of 0.3 (passes on the tolerance) and 3 tolerances with block errors
# of ~1e-7 of the mean (t ~ 1e2-1e3), so that the t-test alone fails both; the OLS error of such
# a series is a difference of nearly equal numbers, so its values agree to 1e-6 here
for q, tol in steady.DRIFT_TOL.items():
    for f in (0.3, 3):
        add_drift(30 * (1 - f * tol * np.arange(120) / 120) + 3e-6 * rng.standard_normal(120), t120, half, tol,
                  rel=1e-6)
requests.append("tolerances")  # the C constants the run uses, against steady.DRIFT_TOL
expected.append(("tolerances", [steady.DRIFT_TOL[q] for q in steady.QUANTITIES]))
for mean, err in ((0.95, 0.005), (0.995, 0.001), (1.04, 0.02), (1.2, 0.01), (0.97, 0.0101)):
    requests.append(f"pressure {mean!r} {err!r}")
    expected.append(("pressure", steady.pressure_test(mean, err)))

def window_of(mode, spp, ss, gamma0, n):
    """The drift blocks shearcell-post forms for a measured stretch of n samples."""
    omega = 1.0 if mode else 0.0
    dt = 2 * math.pi / spp if mode else ss / 0.1
    t = np.arange(n) * dt
    data = {k: np.ones(n) for k in ("gamma", "gdot", "sigma_xy", "P", "phi", "Z", "Z_s", "H")}
    data.update(time=t, strain_abs=np.arange(n) * (4 * gamma0 / spp if mode else ss), measuring=np.ones(n, np.int8))
    attrs = {"mode": "oscillatory" if mode else "steady", "samples_per_period": spp if mode else 0,
             "omega": omega, "gamma0": gamma0 if mode else 0.0, "sample_strain": 0.0 if mode else ss}
    return select_window(Run("synthetic", attrs, data)).drift_blocks

for mode, spp, ss, gamma0, strain in ((1, 60, 0.01, 0.5, 4), (1, 61, 0.01, 0.5, 8), (1, 60, 0.01, 0.25, 3),
                                      (1, 24, 0.01, 0.01, 10), (1, 60, 0.01, 0.05, 8), (1, 60, 0.01, 0.0033, 10),
                                      (1, 61, 0.01, 0.1, 5), (0, 60, 0.01, 0.5, 4.5), (0, 60, 0.005, 0.5, 10),
                                      (0, 60, 0.03, 0.5, 7.1)):
    requests.append(f"blocks {mode} {spp} {ss!r} {gamma0!r} {strain!r}")
    expected.append(("blocks", (mode, spp, ss, gamma0)))

p = subprocess.run([driver], input="\n".join(requests) + "\n", capture_output=True, text=True)
assert p.returncode == 0, p.stderr
lines = p.stdout.splitlines()
assert len(lines) == len(expected), (len(lines), len(expected))

def close(a, b, rel=1e-9):
    if a is None or b is None or (isinstance(b, float) and math.isnan(b)):
        return (a is None or math.isnan(a)) and (b is None or math.isnan(b))
    return math.isclose(a, b, rel_tol=rel, abs_tol=1e-300) or (math.isinf(a) and math.isinf(b))

bad, verdicts = [], {True: 0, False: 0}
for line, (kind, want) in zip(lines, expected):
    got = line.split()
    assert got[0] == kind, (got[0], kind)
    if kind == "drift":
        vals = [float(x) for x in got[1:7]] + [bool(int(got[7]))]
        keys = ("mean", "block_err", "drift", "drift_err", "t_ratio", "t_crit")
        for k, v in zip(keys, vals):
            if not close(v, want[k], want["compare_rel"]):
                bad.append(f"drift {k}: C {v!r}, steady.py {want[k]!r}")
        if vals[6] != want["ok"]:
            bad.append(f"drift verdict: C {vals[6]}, steady.py {want['ok']} ({want})")
        verdicts[want["ok"]] += 1
    elif kind == "tolerances":
        if [float(x) for x in got[1:]] != want:
            bad.append(f"drift tolerances: C {got[1:]}, steady.py {want}")
    elif kind == "pressure":
        limit, ok = float(got[1]), bool(int(got[2]))
        if not close(limit, want["limit"]) or ok != want["ok"]:
            bad.append(f"pressure: C {limit!r} {ok}, steady.py {want}")
    else:
        mode, spp, ss, gamma0 = want
        W, nb, edges = int(got[1]), int(got[2]), [int(x) for x in got[3:]]
        blocks = window_of(mode, spp, ss, gamma0, W)
        if [b[0] for b in blocks] + [blocks[-1][1]] != edges:
            bad.append(f"blocks {want}: C {edges}, averages.py {blocks}")
assert verdicts[True] >= 5 and verdicts[False] >= 6, verdicts  # both verdicts exercised
assert not bad, "\n".join(bad)
print(f"equilibrate statistics: {len(lines)} requests agree with steady.py and averages.py")
PYEOF
