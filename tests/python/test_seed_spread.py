"""run/campaigns/seed_spread.py: records grouped by (mu_p, gamma_0, peak J), and the spread over
them against the median block error (docs/paper.md, "Equilibration", the seeds check)."""

import importlib.util
import json
import os

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location(
    "seed_spread", os.path.join(HERE, "..", "..", "run", "campaigns", "seed_spread.py"))
seed_spread = importlib.util.module_from_spec(spec)
spec.loader.exec_module(seed_spread)


def _checks(h_drift):
    """steady_checks as extract stores them: H drifts by h_drift (t = 80, far above its limit),
    phi and P do not, the bulk P matches."""
    def q(mean, drift, t):
        return {"mean": mean, "drift": drift, "drift_err": abs(drift) / t if drift else 1e-9, "t_ratio": t,
                "t_crit": 3.5, "ok": t <= 3.5, "reason": None}
    return {"H": q(30.0, h_drift, 80.0), "phi": q(0.83, 0.0, 0.2), "P": q(1.0, 0.0, 0.2),
            "P_ext_match": {"mean": 1.0, "err": 1e-4, "deviation": 0.0, "limit": 0.01, "ok": True, "reason": None}}


def _record(d, name, mu, err, g0=0.033, J=0.015, mode="oscillatory", h_drift=0.0):
    rec = {"extract": {"name": name}, "mode": mode, "mu_p": 0.0, "gamma0": g0, "J_input": J,
           "steady_state": False, "steady_checks": _checks(h_drift)}  # the stored verdict is not what is shown
    for q in seed_spread.QUANTITIES:
        rec[q], rec[q + "_err"] = mu, err
    (d / f"{name}.json").write_text(json.dumps(rec))


def test_spread_over_seeds_against_the_block_error(tmp_path, capsys):
    for i, mu in enumerate((0.30, 0.32, 0.34)):
        _record(tmp_path, f"s{i}", mu, 1e-4)
    _record(tmp_path, "other_gamma0", 0.9, 1e-4, g0=0.0033)   # a group of one: no spread
    _record(tmp_path, "steady", 0.9, 1e-4, mode="steady")     # not oscillatory: left out
    groups = seed_spread.load([str(tmp_path)])
    assert sorted(groups) == [(0.0, 0.0033, 0.015), (0.0, 0.033, 0.015)]
    s = seed_spread.spread(groups[(0.0, 0.033, 0.015)])
    mean, sd, ratio = s["mu_abs"]
    assert mean == pytest.approx(0.32) and sd == pytest.approx(0.02) and ratio == pytest.approx(200)
    seed_spread.main([str(tmp_path / "s0.json"), str(tmp_path / "s1.json"), str(tmp_path / "s2.json")])
    out = capsys.readouterr().out
    assert "| mean ± sd (3) |" in out and out.count("mean ± sd") == 1


def test_steady_is_the_current_rule_on_the_stored_statistics(tmp_path, capsys):
    # a reversible state's H drift of 1e-6 of the mean (t = 80) passes the 1e-4 tolerance; 1e-3 does not
    _record(tmp_path, "retraces", 0.3, 1e-5, h_drift=3e-5)
    _record(tmp_path, "relaxes", 0.3, 1e-5, h_drift=3e-2, g0=0.0033)
    seed_spread.main([str(tmp_path)])
    rows = {ln.split(" | ")[3]: ln for ln in capsys.readouterr().out.splitlines() if " | 0.015 | " in ln}
    assert rows["retraces"].endswith("| yes |") and rows["relaxes"].endswith("| no |")
