"""FT rheology harmonic ratios and Chebyshev coefficients of constructed signals."""

import math

import numpy as np
import pytest

from h5synth import write_run
from shearcell_post.summary import summarize

J, GAMMA0 = 1e-2, 2.0
GDOT0 = J
A, B, C3, D3, C5 = 0.5, 0.2, 0.06, -0.04, 0.01


def _signal(th):
    return (A * np.cos(th) + B * np.sin(th) + C3 * np.sin(3 * th) + D3 * np.cos(3 * th)
            + C5 * np.sin(5 * th))


def test_harmonic_ratios(tmp_path):
    write_run(tmp_path, J=J, gamma0=GAMMA0, periods=3, samples_per_period=64,
              fields=lambda s: {"sigma_xy": _signal(s["theta"])})
    h = summarize(tmp_path)["harmonics"]
    I1 = math.hypot(A, B)
    assert h["I1"] == pytest.approx(I1, rel=1e-12)
    assert h["I3_I1"] == pytest.approx(math.hypot(C3, D3) / I1, rel=1e-10)
    assert h["I5_I1"] == pytest.approx(C5 / I1, rel=1e-9)
    assert h["I7_I1"] < 1e-12 and h["I9_I1"] < 1e-12


def test_chebyshev_coefficients(tmp_path):
    write_run(tmp_path, J=J, gamma0=GAMMA0, periods=2, samples_per_period=60,
              fields=lambda s: {"sigma_xy": _signal(s["theta"]), "P": np.full(s["n"], 2.0)})
    r = summarize(tmp_path)
    h = r["harmonics"]
    omega = GDOT0 / GAMMA0
    assert h["e1"] == pytest.approx(B / GAMMA0, rel=1e-12)
    assert h["e3"] == pytest.approx(-C3 / GAMMA0, rel=1e-12)
    assert h["v1"] == pytest.approx(A / GDOT0, rel=1e-12)
    assert h["v3"] == pytest.approx(D3 / (GAMMA0 * omega), rel=1e-12)
    # the same on sigma/P with P = 2
    assert h["e1_mu"] == pytest.approx(h["e1"] / 2, rel=1e-12)
    assert h["v3_mu"] == pytest.approx(h["v3"] / 2, rel=1e-12)
    # v1 is eta' and e1 is w eta'' (first harmonic)
    assert h["v1"] == pytest.approx(r["eta_prime"], rel=1e-12)
    assert h["e1"] == pytest.approx(omega * r["eta_dprime"], rel=1e-12)


def test_chebyshev_reconstructs_elastic_and_viscous_stress(tmp_path):
    """Independent of the sign convention: the elastic stress (odd in gamma at
    fixed gdot) is gamma0 * sum e_n T_n(gamma/gamma0), the viscous one
    gdot0 * sum v_n T_n(gdot/gdot0)."""
    sig = lambda th: (A * np.cos(th) + B * np.sin(th) + C3 * np.sin(3 * th)  # noqa: E731
                      + D3 * np.cos(3 * th))
    write_run(tmp_path, J=J, gamma0=GAMMA0, periods=2,
              fields=lambda s: {"sigma_xy": sig(s["theta"])})
    h = summarize(tmp_path)["harmonics"]
    th = np.linspace(0, 2 * np.pi, 101)
    x, y = np.sin(th), np.cos(th)          # gamma/gamma0, gdot/gdot0
    elastic = 0.5 * (sig(th) - sig(-th))   # (gamma, gdot) -> (-gamma, gdot) is th -> -th
    viscous = 0.5 * (sig(th) + sig(-th))
    T3 = lambda u: 4 * u ** 3 - 3 * u      # noqa: E731
    np.testing.assert_allclose(GAMMA0 * (h["e1"] * x + h["e3"] * T3(x)), elastic, atol=1e-12)
    np.testing.assert_allclose(GDOT0 * (h["v1"] * y + h["v3"] * T3(y)), viscous, atol=1e-12)
