"""--from-strain: measure on the steady part of a continued run (MODEL.md
"Reaching steady state": never average over a drift silently)."""

import numpy as np
import pytest

from h5synth import write_run
from helpers import cli, cli_json
from shearcell_post.summary import summarize


def _compacting_then_steady(s):
    """H falls linearly over the first 40% of the measured stretch, then stays."""
    rng, n = s["rng"], s["n"]
    m = s["measuring"].astype(bool)
    frac = np.zeros(n)
    frac[m] = np.linspace(0.0, 1.0, m.sum())
    ramp = np.clip(1.0 - frac / 0.4, 0.0, 1.0)  # 1 -> 0 over the first 40%, then 0
    return {
        "H": 30.0 + 1.0 * ramp + 0.05 * rng.standard_normal(n),
        "phi": 0.80 - 0.01 * ramp + 0.002 * rng.standard_normal(n),
        "P": 1.0 - 0.3 * ramp + 0.03 * rng.standard_normal(n),
        "sigma_xy": 0.3 + 0.01 * rng.standard_normal(n),
    }


def test_from_strain_skips_the_drift_steady(tmp_path):
    # 3000 measured samples every 0.01 strain = 30 strain; the drift ends at 12
    write_run(tmp_path, "steady", samples=3000, fields=_compacting_then_steady, seed=3)
    full = summarize(tmp_path)
    assert full["steady_state"] is False
    assert full["from_strain"] == 0.0
    late = summarize(tmp_path, from_strain=13.0)
    assert late["steady_state"] is True, late["steady_state_reason"]
    assert late["n_samples_used"] == 3000 - 1300
    assert late["strain_used"] == pytest.approx(17.0)
    assert late["from_strain"] == 13.0
    assert late["H"] == pytest.approx(30.0, abs=0.01)
    assert late["P"] == pytest.approx(1.0, abs=0.01)
    assert any("window starts 13" in n for n in late["notes"])


def test_from_strain_zero_is_the_whole_window(tmp_path):
    write_run(tmp_path, "steady", samples=500, seed=4)
    a, b = summarize(tmp_path), summarize(tmp_path, from_strain=0.0)
    assert a["mu"] == b["mu"] and a["n_samples_used"] == b["n_samples_used"] == 500


def test_from_strain_oscillatory_skips_whole_periods(tmp_path):
    # gamma0 = 1: one period is 4 strain; 2.5 strain -> skip ceil(2.5/4) = 1 period
    write_run(tmp_path, periods=6, gamma0=1.0, seed=5)
    a = summarize(tmp_path)
    b = summarize(tmp_path, from_strain=2.5)
    assert a["n_periods"] == 6 and b["n_periods"] == 5
    assert b["strain_used"] == pytest.approx(20.0)
    c = summarize(tmp_path, from_strain=8.0)  # exactly two periods
    assert c["n_periods"] == 4


def test_from_strain_cli_and_too_far(tmp_path):
    write_run(tmp_path, "steady", samples=1000, seed=6)
    s, _ = cli_json("summary", tmp_path, "--from-strain", "4")
    assert s["n_samples_used"] == 600 and s["from_strain"] == 4.0
    p = cli("summary", tmp_path, "--from-strain", "50")
    assert p.returncode == 2 and "leaves no measured sample" in p.stderr
    p = cli("table", tmp_path, "--from-strain", "4")
    assert p.returncode == 0, p.stderr
