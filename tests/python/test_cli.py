"""The command line: JSON keys, trimming, bad input, table."""

import csv
import io
import json

import h5py
import numpy as np
import pytest

from h5synth import truncate, write_run
from helpers import cli, cli_json

OSC_KEYS = ["J_prime", "eta_prime", "eta_dprime", "eta_abs", "mu_prime", "mu_dprime",
            "mu_abs", "phi", "Z", "Z_s", "chi_s"]
STEADY_KEYS = ["J", "mu", "eta", "phi", "Z", "Z_s", "chi_s"]
INPUTS = ["mode", "gamma0", "J", "mu_p", "N", "n_periods", "strain_used"]


def test_summary_json_keys_oscillatory(tmp_path):
    write_run(tmp_path, periods=4)
    s, _ = cli_json("summary", tmp_path)
    for k in OSC_KEYS:
        assert isinstance(s[k], float), k
        assert k + "_err" in s
    for k in INPUTS + ["steady_state", "steady_state_reason", "trimmed", "fabric", "harmonics"]:
        assert k in s, k
    assert s["n_periods"] == 4 and s["mode"] == "oscillatory"
    assert {"xi", "xi_prime", "fn", "ft", "anisotropy", "theta_edges"} <= set(s["fabric"])
    assert {"I3_I1", "I5_I1", "I7_I1", "I9_I1", "e1", "e3", "v1", "v3",
            "e1_mu", "e3_mu", "v1_mu", "v3_mu"} <= set(s["harmonics"])


def test_summary_json_keys_steady(tmp_path):
    write_run(tmp_path, "steady", samples=1500, fixed_strings=False)  # variable-length strings
    s, _ = cli_json("summary", tmp_path)
    for k in STEADY_KEYS:
        assert isinstance(s[k], float) and k + "_err" in s, k
    assert s["mode"] == "steady" and s["n_periods"] is None
    assert s["strain_used"] == pytest.approx(15.0)
    assert s["J"] == pytest.approx(1e-3) and s["mu"] == pytest.approx(0.3)
    assert s["eta"] == pytest.approx(300.0)


def test_text_summary(tmp_path):
    write_run(tmp_path, periods=4)
    p = cli("summary", tmp_path)
    assert p.returncode == 0, p.stderr
    assert "eta_prime" in p.stdout and "steady_state   true" in p.stdout


def test_partial_period_trimmed_and_said(tmp_path):
    # 2.5 measured periods; the last half period carries a huge stress that
    # would change every average if it were used
    A = 0.3

    def fields(s):
        k = np.arange(s["n"])
        sig = A * np.cos(s["theta"])
        sig[k >= (1 + 2) * 60] = 100.0
        return {"sigma_xy": sig}

    write_run(tmp_path, periods=2.5, samples_per_period=60, fields=fields)
    s, p = cli_json("summary", tmp_path)
    assert s["n_periods"] == 2
    assert s["n_samples_used"] == 120 and s["n_samples_measured"] == 150
    assert s["trimmed"] is True and s["trimmed_samples"] == 30
    assert any("trimmed" in n for n in s["notes"])
    assert "trimmed" in p.stderr
    assert s["eta_prime"] == pytest.approx(A / 1e-3, rel=1e-12)
    assert s["strain_used"] == pytest.approx(2 * 4 * 1.0)
    t = cli("summary", tmp_path)
    assert "trimmed        yes: 30 samples" in t.stdout


def _assert_bad(p, *words):
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert "Traceback" not in p.stderr and "Traceback" not in p.stdout
    assert p.stderr.startswith("shearcell-post: error:")
    for w in words:
        assert w in p.stderr, (w, p.stderr)


def test_missing_run_dir(tmp_path):
    _assert_bad(cli("summary", tmp_path / "nope"), "no such run directory")


def test_run_dir_without_file(tmp_path):
    _assert_bad(cli("summary", tmp_path), "no timeseries.h5")


@pytest.mark.parametrize("fraction", [0.5, 0.02])
def test_truncated_file(tmp_path, fraction):
    path = write_run(tmp_path, periods=4)
    truncate(path, fraction)
    _assert_bad(cli("summary", tmp_path), "truncated")


def test_not_hdf5(tmp_path):
    (tmp_path / "timeseries.h5").write_text("hello\n")
    _assert_bad(cli("summary", tmp_path), "cannot read as HDF5")


def test_no_whole_period(tmp_path):
    write_run(tmp_path, periods=0.5)
    _assert_bad(cli("summary", tmp_path), "no whole period")


def test_only_pre_shear(tmp_path):
    write_run(tmp_path, periods=0)
    _assert_bad(cli("summary", tmp_path), "no measured samples")


def test_unknown_schema_version(tmp_path):
    write_run(tmp_path, attrs={"schema_version": np.int32(2)})
    _assert_bad(cli("summary", tmp_path), "schema_version 2")


def test_unknown_schema_name(tmp_path):
    write_run(tmp_path, attrs={"schema": "something-else"})
    _assert_bad(cli("summary", tmp_path), "unknown schema")


def test_missing_dataset(tmp_path):
    write_run(tmp_path, drop=("sigma_xy",))
    _assert_bad(cli("summary", tmp_path), "missing dataset 'sigma_xy'")


def test_unknown_mode(tmp_path):
    write_run(tmp_path, attrs={"mode": "creep"})
    _assert_bad(cli("summary", tmp_path), "unknown mode")


def test_nan_in_window(tmp_path):
    def fields(s):
        P = np.ones(s["n"])
        P[-5] = np.nan
        return {"P": P}
    write_run(tmp_path, fields=fields)
    _assert_bad(cli("summary", tmp_path), "non-finite")


def test_unequal_lengths_use_common_rows(tmp_path):
    path = write_run(tmp_path, periods=3.5)
    with h5py.File(path, "a") as f:  # a killed run: one dataset a bit shorter
        f["H"].resize((f["H"].shape[0] - 40,))
    s, p = cli_json("summary", tmp_path)
    assert any("unequal lengths" in n for n in s["notes"])
    # 3.5 measured periods = 210 rows, 40 lost -> 170 rows: 2 periods + 50 trimmed
    assert s["n_periods"] == 2 and s["trimmed_samples"] == 50


def test_strict_exit_code(tmp_path):
    write_run(tmp_path, periods=1)  # too few blocks -> not steady
    assert cli("summary", tmp_path, "--strict").returncode == 3
    assert cli("summary", tmp_path).returncode == 0


def test_table(tmp_path):
    write_run(tmp_path / "osc", periods=4, gamma0=1.0)
    write_run(tmp_path / "st", "steady", samples=1500)
    out = tmp_path / "table.csv"
    p = cli("table", tmp_path / "osc", tmp_path / "st", "-o", out)
    assert p.returncode == 0, p.stderr
    rows = list(csv.DictReader(io.StringIO(out.read_text())))
    assert [r["run"] for r in rows] == ["osc", "st"]
    assert rows[0]["mode"] == "oscillatory" and rows[1]["mode"] == "steady"
    assert rows[0]["steady_state"] == "true"
    assert float(rows[0]["eta_prime"]) > 0 and rows[0]["mu"] == ""
    assert float(rows[1]["mu"]) == pytest.approx(0.3) and rows[1]["eta_prime"] == ""
    assert float(rows[0]["fabric_xi_prime_a"]) == pytest.approx(0.3, abs=1e-5)
    # a bad run fails the table unless --skip-bad
    (tmp_path / "empty").mkdir()
    p = cli("table", tmp_path / "osc", tmp_path / "empty")
    assert p.returncode == 2 and "no timeseries.h5" in p.stderr
    p = cli("table", tmp_path / "osc", tmp_path / "empty", "--skip-bad")
    assert p.returncode == 0 and len(list(csv.reader(io.StringIO(p.stdout)))) == 2


def test_usage_error_exit_code():
    p = cli("frobnicate")
    assert p.returncode == 2 and "Traceback" not in p.stderr
