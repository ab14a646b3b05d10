"""Contact and force fabrics: shear-rate averages, xi' flip, anisotropies."""

import math

import numpy as np
import pytest

import h5synth
from h5synth import write_run
from shearcell_post.summary import summarize


def test_oscillatory_fabric_flip(tmp_path):
    # h5synth: anisotropic fabric along 135 deg while gdot > 0, mirrored while gdot <= 0
    write_run(tmp_path, periods=4, nbins=36)
    f = summarize(tmp_path)["fabric"]
    an = f["anisotropy"]
    # xi' (shear-relative) keeps the anisotropy; xi (lab frame) averages it out
    assert an["xi_prime"]["a"] == pytest.approx(h5synth.FAB_A, abs=1e-5)
    assert an["xi_prime"]["theta_deg"] == pytest.approx(135.0, abs=1e-3)
    assert an["xi"]["a"] < 1e-5
    assert an["fn_prime"]["a"] == pytest.approx(h5synth.FN_A, rel=1e-9)
    assert an["fn_prime"]["theta_deg"] == pytest.approx(135.0, abs=1e-6)
    assert an["ft_prime"]["a"] == pytest.approx(h5synth.FT_A, rel=1e-9)
    assert an["ft_prime"]["theta_deg"] == pytest.approx(135.0, abs=1e-6)
    # a normalised density over [0, pi)
    dth = np.diff(f["theta_edges"])
    assert np.sum(np.array(f["xi_prime"]) * dth) == pytest.approx(1.0, rel=1e-12)
    assert len(f["xi"]) == 36 and f["weight"] == "|gdot|"


def test_fabric_is_rate_weighted(tmp_path):
    # all contacts in bin 0 while |gdot| is large, in the last bin otherwise
    nb = 18

    def fields(s):
        big = np.abs(np.cos(s["theta"])) > math.cos(math.pi / 4)
        c = np.zeros((s["n"], nb), dtype=np.int32)
        c[big, 0] = 10
        c[~big, nb - 1] = 10
        return {"fabric_count": c, "fabric_fn": (c > 0) * 1.0, "fabric_ft": np.zeros((s["n"], nb))}

    write_run(tmp_path, periods=2, nbins=nb, samples_per_period=60, fields=fields)
    f = summarize(tmp_path)["fabric"]
    th = 2 * math.pi * np.arange(60) / 60
    w = np.abs(np.cos(th))
    big = w > math.cos(math.pi / 4)
    dth = math.pi / nb
    assert f["xi"][0] == pytest.approx(np.sum(w[big]) / np.sum(w) / dth, rel=1e-12)
    assert f["xi"][-1] == pytest.approx(np.sum(w[~big]) / np.sum(w) / dth, rel=1e-12)


def test_fold_amplitudes_recover_a_four_and_a_six_fold_density():
    """xi = (1/pi) [1 + 0.3 cos 4(theta - 10 deg) + 0.2 cos 6(theta - 50 deg)] on 36 bins: the midpoint
    sums are exact for these harmonics, so each a_m and theta_m comes back, and m = 2 is absent."""
    from shearcell_post.fabric import fold_amplitudes
    edges = np.linspace(0.0, math.pi, 37)
    th = 0.5 * (edges[1:] + edges[:-1])
    xi = (1 + 0.3 * np.cos(4 * (th - math.radians(10))) + 0.2 * np.cos(6 * (th - math.radians(50)))) / math.pi
    h = fold_amplitudes(xi, edges)
    assert set(h) == {2, 4, 6}
    assert h[2]["a"] < 1e-12
    assert h[4]["a"] == pytest.approx(0.3, rel=1e-12) and h[4]["theta_deg"] == pytest.approx(10.0, abs=1e-9)
    # theta_6 is defined modulo 60 deg: 50 deg stays 50
    assert h[6]["a"] == pytest.approx(0.2, rel=1e-12) and h[6]["theta_deg"] == pytest.approx(50.0, abs=1e-9)
