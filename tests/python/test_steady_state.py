"""Drift detection and the bulk-P check (MODEL.md "Reaching steady state")."""

import numpy as np

from h5synth import write_run
from helpers import cli_json
from shearcell_post import steady
from shearcell_post.summary import summarize


def _noisy(drift_H=0.0, drift_phi=0.0, P0=1.0):
    def fields(s):
        rng, n = s["rng"], s["n"]
        m = s["measuring"].astype(bool)
        frac = np.zeros(n)
        frac[m] = np.linspace(0.0, 1.0, m.sum())  # 0 -> 1 over the measured window
        return {
            "H": 30.0 * (1.0 - drift_H * frac) + 0.05 * rng.standard_normal(n),
            "phi": 0.80 + drift_phi * frac + 0.002 * rng.standard_normal(n),
            "P": P0 + 0.03 * rng.standard_normal(n),
            "sigma_xy": 0.3 + 0.01 * rng.standard_normal(n),
        }
    return fields


def test_stationary_noisy_steady_run_passes(tmp_path):
    write_run(tmp_path, "steady", samples=3000, fields=_noisy(), seed=5)
    r = summarize(tmp_path)
    assert r["steady_state"] is True, r["steady_state_reason"]
    assert r["steady_state_reason"] is None
    for q in ("H", "phi", "P"):
        c = r["steady_checks"][q]
        assert c["ok"] and c["n_blocks"] == 30 and c["t_ratio"] <= c["t_crit"]
    assert r["steady_checks"]["P_ext_match"]["ok"]


def test_stationary_noisy_oscillatory_run_passes(tmp_path):
    write_run(tmp_path, periods=12, fields=_noisy(), seed=6)
    r = summarize(tmp_path)
    assert r["steady_state"] is True, r["steady_state_reason"]
    assert r["steady_checks"]["H"]["n_blocks"] == 24  # half periods


def test_linear_drift_in_H_is_flagged(tmp_path):
    # H falls by 3% over the window (MODEL.md's example of a compacting run)
    write_run(tmp_path, "steady", samples=3000, fields=_noisy(drift_H=0.03), seed=5)
    r = summarize(tmp_path)
    assert r["steady_state"] is False
    assert "H:" in r["steady_state_reason"]
    assert r["steady_checks"]["H"]["ok"] is False
    assert r["steady_checks"]["H"]["drift"] < 0
    assert r["steady_checks"]["phi"]["ok"] is True


def test_linear_drift_in_phi_is_flagged_oscillatory(tmp_path):
    write_run(tmp_path, periods=12, fields=_noisy(drift_phi=0.01), seed=6)
    r = summarize(tmp_path)
    assert r["steady_state"] is False
    assert "phi:" in r["steady_state_reason"]
    assert r["steady_checks"]["phi"]["drift"] > 0


def test_bulk_pressure_far_from_P_ext_is_flagged(tmp_path):
    # the bulk P 30% below P_ext while everything is stationary
    write_run(tmp_path, "steady", samples=3000, fields=_noisy(P0=0.7), seed=5)
    r = summarize(tmp_path)
    assert r["steady_state"] is False
    assert "P_ext" in r["steady_state_reason"]
    assert r["steady_checks"]["P_ext_match"]["ok"] is False
    assert r["steady_checks"]["P"]["ok"] is True  # no drift, only the level is wrong


def test_not_steady_is_in_json_and_stderr(tmp_path):
    write_run(tmp_path, "steady", samples=3000, fields=_noisy(drift_H=0.03), seed=5)
    s, p = cli_json("summary", tmp_path)
    assert s["steady_state"] is False and "H" in s["steady_state_reason"]
    assert "NOT in steady state" in p.stderr


def test_too_few_blocks_is_not_steady(tmp_path):
    # one period = two half-period blocks: drift cannot be tested
    write_run(tmp_path, periods=1)
    r = summarize(tmp_path)
    assert r["steady_state"] is False
    assert "drift blocks" in r["steady_state_reason"]
    assert r["eta_prime_err"] is None  # one period: no block error


def _wandering(spp, periods_per_state, amp=0.02):
    """H, phi, P that stay constant for `periods_per_state` periods at a time
    and then jump to a new random level: the structure at small amplitude
    wanders over strains, not periods."""
    def fields(s):
        rng, n = s["rng"], s["n"]
        states = rng.standard_normal(n // (spp * periods_per_state) + 2)
        level = states[np.arange(n) // (spp * periods_per_state)]
        return {
            "H": 30.0 * (1.0 + amp * 1e-2 * level) + 1e-4 * rng.standard_normal(n),
            "phi": 0.83 + amp * 1e-2 * level + 1e-6 * rng.standard_normal(n),
            "P": 1.0 + amp * level + 1e-4 * rng.standard_normal(n),
            "sigma_xy": 0.3 + 0.01 * rng.standard_normal(n),
        }
    return fields


def test_small_amplitude_error_blocks_cover_the_block_strain(tmp_path):
    # gamma0 = 0.01: a period is 0.04 absolute strain, so a 1-strain error
    # block holds 25 periods; 200 periods = 8 blocks, used for the drift test too
    write_run(tmp_path, gamma0=0.01, periods=200, samples_per_period=20,
              fields=_wandering(20, 25), seed=3)
    r = summarize(tmp_path)
    assert r["n_error_blocks"] == 8
    assert r["steady_checks"]["H"]["n_blocks"] == 8
    # levels that change every 25 periods are independent between blocks:
    # no drift is found and the error of <P> is that of 8 independent levels
    assert r["steady_state"] is True, r["steady_state_reason"]
    assert 0.02 / np.sqrt(8) / 3 < r["P_err"] < 0.02 / np.sqrt(8) * 3
    # one-period blocks would see 400 half-period blocks of only 8 levels and
    # call the wandering a drift (the error that made small amplitudes
    # unpassable); block_strain = 0.04 restores them
    r1 = summarize(tmp_path, block_strain=0.04)
    assert r1["steady_checks"]["H"]["n_blocks"] == 400
    assert r1["P_err"] < r["P_err"] / 2


def _retracing(drift_H):
    """A packing that repeats itself each period (block errors ~1e-8) with a tiny H drift."""
    def fields(s):
        n, m = s["n"], s["measuring"].astype(bool)
        frac = np.zeros(n)
        frac[m] = np.linspace(0.0, 1.0, m.sum())
        wave = np.cos(4 * np.pi * np.arange(n) / 20)  # the same in every half-period block
        return {"H": 30.0 * (1.0 - drift_H * frac) + 1e-3 * wave, "phi": 0.83 + 1e-5 * wave,
                "P": 1.0 + 0.01 * wave, "sigma_xy": 0.2 + 0.01 * wave}
    return fields


def test_drift_below_the_tolerance_counts_as_none(tmp_path):
    # H falls by 1e-6 of its mean: a t of thousands, but under DRIFT_TOL["H"] = 1e-4
    write_run(tmp_path, periods=12, samples_per_period=20, fields=_retracing(1e-6), seed=1)
    c = summarize(tmp_path)["steady_checks"]["H"]
    assert c["t_ratio"] > 100 * c["t_crit"] and c["ok"] is True
    # 1e-3 of the mean is ten times the tolerance: flagged
    d = tmp_path / "big"
    write_run(d, periods=12, samples_per_period=20, fields=_retracing(1e-3), seed=1)
    r = summarize(d)
    assert r["steady_checks"]["H"]["ok"] is False and "tolerance 0.01%" in r["steady_state_reason"]


def test_recheck_judges_stored_statistics_under_the_current_rule(tmp_path):
    write_run(tmp_path, periods=12, samples_per_period=20, fields=_retracing(1e-6), seed=1)
    r = summarize(tmp_path)
    # a fresh record keeps its verdict and reasons
    assert steady.recheck(r["steady_checks"])[:2] == (r["steady_state"], r["steady_state_reason"])
    # a record extracted before the tolerance (no "tol", verdict by the t-test alone) is passed
    old = {q: {k: v for k, v in c.items() if k != "tol"} for q, c in r["steady_checks"].items()}
    old["H"].update(ok=False, reason="drift ... (limit 3.5)")
    ok, reason, checks = steady.recheck(old)
    assert ok is True and reason is None and checks["H"]["ok"] is True
    assert old["H"]["ok"] is False  # the stored record is not changed
    # a drift above the tolerance stays a drift; a t stored as null (JSON's inf) is infinite
    old["H"].update(drift=-1e-2 * old["H"]["mean"], t_ratio=None)
    ok, reason, _ = steady.recheck(old)
    assert ok is False and reason.startswith("H: drift") and "inf x" in reason
    # the bulk-P check is kept as stored
    old["H"].update(drift=0.0, t_ratio=0.0)
    old["P_ext_match"] = dict(old["P_ext_match"], ok=False, reason="bulk P = 0.9 ...")
    assert steady.recheck(old)[:2] == (False, "bulk P = 0.9 ...")
