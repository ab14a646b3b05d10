"""Jamming fits recover known parameters from noisy synthetic data."""

import csv
import json

import numpy as np
import pytest

from helpers import cli
from shearcell_post.fits import fit_table, power_fit, tanh_fit

TRUE_PHI = (0.812, 0.79, 0.5)
TRUE_MU = (0.28, 2.5, 0.5)
TRUE_Z = (3.18, 5.2, 0.41)


def _within(res, true, k=3.0):
    assert res["ok"], res
    for (name, v), t in zip(res["params"].items(), true):
        e = res["errors"][name]
        assert e > 0 and np.isfinite(e)
        assert abs(v - t) < k * e, (name, v, t, e)


def test_power_fit_recovers_parameters_within_errors():
    rng = np.random.default_rng(1234)
    J = np.logspace(-5, -2.05, 14)
    for true, kind, s, noise in ((TRUE_PHI, "phi", -1, 1e-3), (TRUE_MU, "mu", 1, 3e-3),
                                 (TRUE_Z, "Z", -1, 0.01)):
        y = true[0] + s * true[1] * J ** true[2] + noise * rng.standard_normal(J.size)
        res = power_fit(J, y, np.full(J.size, noise), kind)
        _within(res, true)
        # the error bars are informative, not huge
        assert res["errors"][list(res["params"])[0]] < 20 * noise
        assert 0.2 < res["chi2_red"] < 3


def test_power_fit_refuses_too_few_points():
    res = power_fit([1e-4, 1e-3, 5e-3], [0.8, 0.79, 0.76], None, "phi")
    assert res["ok"] is False and "need at least 4" in res["reason"]


def test_fixed_exponent_fit_where_the_free_one_cannot_be_made():
    """Three points over a decade, exponent fixed at the steady law's: c and a within their
    errors of the truth (and the errors match the spread over noise realisations); two
    points are refused; a wrong fixed exponent is seen in chi2."""
    rng = np.random.default_rng(7)
    J = np.array([8e-4, 2.5e-3, 8e-3])
    noise = 5e-4
    cs = []
    for _ in range(200):
        y = 0.835 - 0.9 * J ** 0.5 + noise * rng.standard_normal(J.size)
        res = power_fit(J, y, np.full(J.size, noise), "phi", n=0.5)
        assert res["ok"] and res["exponent_fixed"] == 0.5 and res["params"]["n_phi"] == 0.5
        cs.append(res["params"]["phi_c"])
    e = power_fit(J, 0.835 - 0.9 * J ** 0.5, np.full(J.size, noise), "phi", n=0.5)["errors"]["phi_c"]
    assert np.std(cs) == pytest.approx(e, rel=0.2)     # the stated error is the real scatter
    assert abs(np.mean(cs) - 0.835) < 3 * e / np.sqrt(len(cs))
    assert power_fit(J, 0.835 - 0.9 * J ** 0.5, None, "phi")["ok"] is False   # free: needs 4
    two = power_fit(J[:2], [0.81, 0.79], None, "phi", n=0.5)
    assert two["ok"] is False and "need at least 3" in two["reason"]
    wrong = power_fit(J, 0.835 - 0.9 * J ** 0.5 + 1e-6, np.full(J.size, 1e-5), "phi", n=1.5)
    assert wrong["chi2_red"] > 100


def test_tanh_fit_recovers_parameters():
    rng = np.random.default_rng(7)
    g0 = np.array([0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, np.inf])
    A, k1, k2 = 0.28, 0.5, 0.2
    err = np.full(g0.size, 2e-3)
    y = A * (1 - k1 * np.tanh(k2 / g0)) + err * rng.standard_normal(g0.size)
    res = tanh_fit(g0, y, err, "mu")
    _within(res, (A, k1, k2))
    assert set(res["params"]) == {"mu_c_SS", "k_1", "k_2"}


def _synthetic_table(path, rng, n_per_group=8, gammas=(0.1, 1.0), n_small=None):
    cols = ["run", "mode", "mu_p", "gamma0", "J", "J_prime", "steady_state",
            "phi", "phi_err", "mu", "mu_err", "mu_abs", "mu_abs_err", "Z", "Z_err"]
    rows = []
    for g in (None,) + tuple(gammas):
        n = n_small if (n_small and g == gammas[-1]) else n_per_group
        for i, x in enumerate(np.logspace(-5, -2.1, n)):
            phi = 0.812 - 0.79 * x ** 0.5 + 1e-3 * rng.standard_normal()
            mu = 0.28 * (1 - 0.3 * np.tanh(0.5 / g) if g else 1) + 2.5 * x ** 0.5 + 2e-3 * rng.standard_normal()
            Z = 3.18 - 5.2 * x ** 0.41 + 0.01 * rng.standard_normal()
            r = {"run": f"g{g}_{i}", "mode": "steady" if g is None else "oscillatory", "mu_p": 0.4,
                 "gamma0": 0.0 if g is None else g, "steady_state": "true",
                 "phi": phi, "phi_err": 1e-3, "Z": Z, "Z_err": 0.01}
            if g is None:
                r.update(J=x, mu=mu, mu_err=2e-3)
            else:
                r.update(J=1e-3, J_prime=x, mu_abs=mu, mu_abs_err=2e-3)
            rows.append(r)
    rows.append({"run": "drifting", "mode": "steady", "mu_p": 0.4, "gamma0": 0.0, "J": 1e-3,
                 "steady_state": "false", "phi": 0.5, "mu": 9.0, "Z": 1.0})
    rows.append({"run": "fast", "mode": "steady", "mu_p": 0.4, "gamma0": 0.0, "J": 0.05,
                 "steady_state": "true", "phi": 0.7, "mu": 0.9, "Z": 2.0})
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, cols)
        w.writeheader()
        for r in rows:
            w.writerow(r)
    return path


def test_fit_cli_json(tmp_path):
    rng = np.random.default_rng(42)
    t = _synthetic_table(tmp_path / "table.csv", rng)
    p = cli("fit", t, "--json")
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    groups = {(g["mode"], g["gamma0"]): g for g in res["groups"]}
    assert set(groups) == {("steady", 0.0), ("oscillatory", 0.1), ("oscillatory", 1.0)}
    st = groups[("steady", 0.0)]
    assert st["n_runs"] == 8  # the drifting run is excluded, the J >= 1e-2 one is out of range
    _within(st["fits"]["phi"], TRUE_PHI)
    _within(st["fits"]["mu"], TRUE_MU)
    _within(st["fits"]["Z"], TRUE_Z)
    assert any(e["run"] == "drifting" for e in res["excluded"])
    # three gamma0 values for the tanh fit: refused (needs 4)
    tanh = res["tanh"][0]
    assert tanh["mu"]["ok"] is False and "need at least 4" in tanh["mu"]["reason"]
    # text output has the refusal too
    p = cli("fit", t)
    assert p.returncode == 0 and "refused" in p.stdout and "phi_c=" in p.stdout


def test_fit_group_refused_when_too_few_points(tmp_path):
    rng = np.random.default_rng(3)
    t = _synthetic_table(tmp_path / "table.csv", rng, n_small=3)
    res = fit_table(__import__("shearcell_post.io", fromlist=["read_table"]).read_table(str(t)))
    g = [g for g in res["groups"] if g["gamma0"] == 1.0][0]
    assert g["n_runs"] == 3
    assert all(f["ok"] is False and "refused" in f["reason"] for f in g["fits"].values())
    g = [g for g in res["groups"] if g["gamma0"] == 0.1][0]
    assert all(f["ok"] for f in g["fits"].values())


def test_fit_cli_all_refused_exits_nonzero(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("run,mode,mu_p,gamma0,J,steady_state,phi,mu,Z\n"
                    "a,steady,0.4,0,1e-4,true,0.8,0.3,3.1\n")
    p = cli("fit", path)
    assert p.returncode == 3
    assert "refused" in p.stderr and "Traceback" not in p.stderr


def test_fit_cli_bad_table(tmp_path):
    p = cli("fit", tmp_path / "missing.csv")
    assert p.returncode == 2 and "no such table" in p.stderr
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    p = cli("fit", bad)
    assert p.returncode == 2 and "missing columns" in p.stderr
