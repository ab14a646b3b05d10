"""MODEL.md oscillation and steady averages on constructed signals."""

import math

import numpy as np
import pytest

from h5synth import write_run
from shearcell_post.summary import summarize

J, GAMMA0 = 1e-3, 0.5
GDOT0 = J
OMEGA = GDOT0 / GAMMA0


def test_eta_prime_dprime_exact(tmp_path):
    A, B = 0.31, 0.07
    write_run(tmp_path, J=J, gamma0=GAMMA0, periods=5,
              fields=lambda s: {"sigma_xy": A * np.cos(s["theta"]) + B * np.sin(s["theta"])})
    r = summarize(tmp_path)
    assert r["n_periods"] == 5 and r["trimmed"] is False
    assert r["eta_prime"] == pytest.approx(A / GDOT0, rel=1e-12)
    assert r["eta_dprime"] == pytest.approx(B / GDOT0, rel=1e-12)
    assert r["eta_abs"] == pytest.approx(math.hypot(A, B) / GDOT0, rel=1e-12)
    # a noise-free periodic signal: every period is identical, errors vanish
    assert r["eta_prime_err"] < 1e-9 * r["eta_prime"]
    # mu' = int(sigma/P gdot)/int|gdot| with P = 1: continuum A*pi/4, discrete sums exactly
    th = 2 * math.pi * np.arange(60) / 60
    c = np.cos(th)
    assert r["mu_prime"] == pytest.approx(A * np.sum(c * c) / np.sum(np.abs(c)), rel=1e-12)
    s_ = np.sin(th)
    assert r["mu_dprime"] == pytest.approx(B * np.sum(s_ * s_) / np.sum(np.abs(s_)), rel=1e-12)
    assert r["J_prime"] == pytest.approx(GDOT0 * np.sum(c * c) / np.sum(np.abs(c)), rel=1e-12)
    assert r["mu_abs"] == pytest.approx(math.hypot(r["mu_prime"], r["mu_dprime"]), rel=1e-12)
    # inputs reported
    assert (r["mode"], r["gamma0"], r["J"], r["mu_p"], r["N"]) == ("oscillatory", GAMMA0, J, 0.4, 1000)
    assert r["strain_used"] == pytest.approx(4 * GAMMA0 * 5)


def test_purely_viscous_has_no_elastic_part(tmp_path):
    mu0 = 0.4

    def fields(s):
        P = 1.0 + 0.2 * np.cos(2 * s["theta"])  # dilatancy at 2w
        return {"P": P, "sigma_xy": mu0 * P * np.cos(s["theta"])}

    write_run(tmp_path, J=J, gamma0=GAMMA0, periods=3, fields=fields)
    r = summarize(tmp_path)
    assert abs(r["mu_dprime"]) < 1e-14
    assert abs(r["eta_dprime"]) < 1e-12 * r["eta_prime"]
    assert r["mu_prime"] > 0.3
    assert r["mu_abs"] == pytest.approx(abs(r["mu_prime"]), rel=1e-12)
    h = r["harmonics"]
    assert abs(h["e1_mu"]) < 1e-14 and abs(h["e3_mu"]) < 1e-14
    assert h["v1_mu"] == pytest.approx(mu0 / GDOT0, rel=1e-12)


def test_phi_Z_weighting(tmp_path):
    # phi(t) chosen so that the (|gdot| + |w gamma|) weight matters
    def fields(s):
        th = s["theta"]
        return {"phi": 0.8 + 0.01 * np.cos(th) ** 2, "Z": 3.0 + np.sin(th) ** 2,
                "Z_s": 0.5 + 0.0 * th}

    write_run(tmp_path, J=J, gamma0=GAMMA0, periods=2, fields=fields)
    r = summarize(tmp_path)
    th = 2 * math.pi * np.arange(60) / 60
    w = np.abs(GDOT0 * np.cos(th)) + np.abs(OMEGA * GAMMA0 * np.sin(th))
    assert r["phi"] == pytest.approx(np.sum(w * (0.8 + 0.01 * np.cos(th) ** 2)) / np.sum(w), rel=1e-12)
    Z = np.sum(w * (3.0 + np.sin(th) ** 2)) / np.sum(w)
    assert r["Z"] == pytest.approx(Z, rel=1e-12)
    assert r["chi_s"] == pytest.approx(0.5 / Z, rel=1e-12)


def test_steady_mu_J_eta(tmp_path):
    mu0, Jin = 0.35, 2e-3
    store = {}

    def fields(s):
        rng = s["rng"]
        P = 1.0 + 0.02 * rng.standard_normal(s["n"])
        sig = mu0 * P + 0.01 * rng.standard_normal(s["n"])
        phi = 0.8 + 0.001 * rng.standard_normal(s["n"])
        store.update(P=P, sig=sig, phi=phi, m=s["measuring"].astype(bool))
        return {"P": P, "sigma_xy": sig, "phi": phi}

    write_run(tmp_path, "steady", J=Jin, sample_strain=0.01, pre_samples=100, samples=2000,
              fields=fields, seed=3)
    r = summarize(tmp_path, block_strain=1.0)
    m = store["m"]
    Pm, sm = store["P"][m].mean(), store["sig"][m].mean()
    assert r["mode"] == "steady" and r["n_samples_used"] == 2000
    assert r["mu"] == pytest.approx(sm / Pm, rel=1e-12)
    assert r["J"] == pytest.approx(Jin / Pm, rel=1e-12)
    assert r["eta"] == pytest.approx((sm / Pm) / (Jin / Pm), rel=1e-12)
    assert r["J_input"] == Jin and r["gamma0"] == 0.0
    # block errors: 20 blocks of strain 1 (100 samples each); for a plain mean the
    # jackknife error is std(block means)/sqrt(nb)
    assert r["n_error_blocks"] == 20
    bm = store["phi"][m].reshape(20, 100).mean(axis=1)
    assert r["phi_err"] == pytest.approx(bm.std(ddof=1) / math.sqrt(20), rel=1e-9)
    # and the estimate is within its error bar of the truth (3 sigma)
    assert abs(r["mu"] - mu0) < 3 * r["mu_err"]
    assert 0 < r["mu_err"] < 1e-3


def test_errors_reflect_period_to_period_scatter(tmp_path):
    A = 0.3

    def fields(s):
        rng = s["rng"]
        return {"sigma_xy": A * np.cos(s["theta"]) + 0.05 * rng.standard_normal(s["n"])}

    write_run(tmp_path, J=J, gamma0=GAMMA0, periods=20, fields=fields, seed=11)
    r = summarize(tmp_path)
    assert r["eta_prime_err"] > 0 and r["eta_dprime_err"] > 0
    assert abs(r["eta_prime"] - A / GDOT0) < 4 * r["eta_prime_err"]
    assert abs(r["eta_dprime"]) < 4 * r["eta_dprime_err"]


def test_nonpositive_P_samples_are_counted_and_taken_as_zero(tmp_path):
    """Lubrication can take the bulk P to 0 or below at the reversals: the summary counts the
    window's samples with P <= 0 (n_samples_P_nonpositive), and mu' takes sigma/P as 0 there,
    as docs/post.md says.  Samples at theta = pi/2 (+- one sample) of each period get P = -1."""
    spp, periods = 60, 5

    def fields(s):
        k = np.arange(len(s["theta"])) % spp
        P = np.where(np.abs(k - spp // 4) <= 1, -1.0, 1.0)
        return {"P": P, "sigma_xy": 0.3 * np.cos(s["theta"]) * np.abs(P)}

    write_run(tmp_path, J=J, gamma0=GAMMA0, periods=periods, samples_per_period=spp, fields=fields)
    r = summarize(tmp_path)
    assert r["n_samples_P_nonpositive"] == 3 * periods
    th = 2 * math.pi * np.arange(spp) / spp
    c = np.cos(th)
    keep = np.abs(np.arange(spp) - spp // 4) > 1
    assert r["mu_prime"] == pytest.approx(0.3 * np.sum((c * c)[keep]) / np.sum(np.abs(c)), rel=1e-12)
    # one note, with the field's count
    assert [n for n in r["notes"] if "P <= 0" in n] == [
        f"{3 * periods} sample(s) with bulk P <= 0: sigma/P and gdot/P taken as 0 there"]
    write_run(tmp_path / "clean", J=J, gamma0=GAMMA0, periods=periods)
    clean = summarize(tmp_path / "clean")
    assert clean["n_samples_P_nonpositive"] == 0
    assert not [n for n in clean["notes"] if "P <= 0" in n]
