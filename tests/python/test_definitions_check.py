"""run/campaigns/definitions_check.py: the three divisions of sigma give MODEL.md's values where
they must agree, the analytic ones where they must not, and its fit finds a known mu_c from
records written as `shearcell-post extract` writes them (docs/paper.md, the definitions check)."""

import importlib.util
import json
import math
import os

import numpy as np
import pytest

from shearcell_post import averages, extract
from h5synth import write_run

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location(
    "definitions_check", os.path.join(HERE, "..", "..", "run", "campaigns", "definitions_check.py"))
definitions_check = importlib.util.module_from_spec(spec)
spec.loader.exec_module(definitions_check)

SPP = 60
TH = 2 * np.pi * np.arange(2 * SPP) / SPP
ABS_COS = np.mean(np.abs(np.cos(TH)))  # 60 samples a period: 0.6361, not quite 2/pi


def _series(m=0.3, g0=0.1, gdot0=1e-3, pressure=lambda th: np.ones_like(th)):
    """Two periods of a viscous response whose sigma/P(t) is exactly m cos(theta)."""
    th = TH
    P = pressure(th)
    return {"gamma": g0 * np.sin(th), "gdot": gdot0 * np.cos(th), "sigma_xy": m * np.cos(th) * P, "P": P}


def test_a_constant_pressure_gives_one_value_for_every_definition():
    ts = _series()
    values = [definitions_check.friction_and_rate(ts, d) for d in definitions_check.DEFINITIONS]
    for mu, j in values:  # <cos^2> / <|cos|> for both (pi/4 in the continuum)
        assert mu == pytest.approx(0.3 * 0.5 / ABS_COS, rel=1e-12)
        assert j == pytest.approx(1e-3 * 0.5 / ABS_COS, rel=1e-12)


def test_a_pressure_that_swings_with_the_rate_separates_them():
    ts = _series(pressure=lambda th: 1.0 + 0.5 * np.cos(2 * th))
    mu_t, _ = definitions_check.friction_and_rate(ts, "P(t)")
    mu_ext, _ = definitions_check.friction_and_rate(ts, "P_ext")
    assert mu_t == pytest.approx(0.3 * 0.5 / ABS_COS, rel=1e-12)
    # sigma / P_ext = m cos (1 + cos(2 theta)/2): <cos^2 (1 + cos 2 theta / 2)> = 1/2 + 1/8
    assert mu_ext == pytest.approx(0.3 * 0.625 / ABS_COS, rel=1e-12)


def _write_point(d, name, j, mu, steady=True, mu_p=0.4):
    """A record as `shearcell-post extract` writes it (the fields paper.load and fit_table read)."""
    ts = _series(m=mu * ABS_COS / 0.5, gdot0=j * ABS_COS / 0.5)
    rec = {"extract": {"schema": extract.SCHEMA, "version": extract.VERSION, "name": name},
           "mode": "oscillatory", "mu_p": mu_p, "gamma0": 0.1, "steady_state": steady,
           "J_prime": j, "mu_abs": mu, "mu_abs_err": 0.002, "phi": 0.83, "phi_err": 1e-4,
           "Z": 3.0, "Z_err": 0.01, "timeseries_csv": {"file": f"{name}.ts.csv"}}
    (d / f"{name}.json").write_text(json.dumps(rec))
    n = len(ts["P"])
    full = {c: ts.get(c, np.zeros(n)) for c in extract.TS_COLUMNS}
    rows = [",".join(f"{full[c][i]:.17g}" for c in extract.TS_COLUMNS) for i in range(n)]
    (d / f"{name}.ts.csv").write_text(",".join(extract.TS_COLUMNS) + "\n" + "\n".join(rows) + "\n")


def test_the_fit_finds_mu_c_from_the_records(tmp_path):
    d = tmp_path / "amplitude-osc-small"
    d.mkdir()
    for i, j in enumerate((4e-4, 1e-3, 2.5e-3, 6e-3, 2e-2)):  # the last is above 1e-2: not fitted
        _write_point(d, f"p{i}", j, 0.25 + 2.0 * math.sqrt(j) + (0.1 if j > 1e-2 else 0.0))
    _write_point(d, "unsteady", 5e-4, 0.9, steady=False)
    _write_point(d, "frictionless", 5e-4, 0.9, mu_p=0.0)
    for d_ in definitions_check.DEFINITIONS:  # P = 1 throughout: every definition the same
        fits_by_g0 = definitions_check.jamming_friction(str(tmp_path), 0.4, d_)
        assert set(fits_by_g0) == {0.1}
        fit = fits_by_g0[0.1]
        assert fit["ok"] and fit["n_points"] == 4
        assert fit["params"]["mu_c"] == pytest.approx(0.25, abs=1e-9)


def _wall_run(tmp_path, mode, share):
    """A run whose walls carry `share` of the bulk shear stress (with the signs of a real run: the
    flowing discs hold the top wall back, F_x(top) = -sigma L_x) and exactly the bulk pressure."""
    length_x = 32.0

    def fields(c):
        P = 1.0 + 0.3 * np.cos(2 * c["theta"])
        sig = 0.3 * np.cos(c["theta"]) * P + 0.1 * np.sin(c["theta"]) if mode == "oscillatory" \
            else np.full(c["n"], 0.3)
        return {"P": P, "sigma_xy": sig,
                "wall_top_fx": -share * sig * length_x, "wall_bot_fx": share * sig * length_x,
                "wall_top_fy": P * length_x, "wall_bot_fy": -P * length_x}
    return write_run(str(tmp_path / mode), mode, gamma0=0.1, length_x=length_x, fields=fields)


@pytest.mark.parametrize("mode", ["oscillatory", "steady"])
def test_the_walls_give_the_bulk_friction_scaled_by_their_share(tmp_path, mode):
    _wall_run(tmp_path, mode, 1.0)
    run, bulk, walls = definitions_check.bulk_and_wall(str(tmp_path / mode))
    assert walls == pytest.approx(bulk, rel=1e-12)
    # the bulk numbers are the summary's own (shearcell-post's window and MODEL.md's averages)
    values, _ = (averages.oscillatory_averages if mode == "oscillatory" else averages.steady_averages)(
        run, averages.select_window(run))
    mu = "mu_prime" if mode == "oscillatory" else "mu"
    assert bulk[0] == pytest.approx(values[mu], rel=1e-12)
    if mode == "oscillatory":
        assert bulk[1] == pytest.approx(values["mu_dprime"], rel=1e-12)
        assert bulk[1] > 0.05  # the sin part is there, so mu'' is tested too
    _wall_run(tmp_path, mode, 0.8)
    _, bulk, walls = definitions_check.bulk_and_wall(str(tmp_path / mode))
    assert walls[0] == pytest.approx(0.8 * bulk[0], rel=1e-12)
    assert walls[1] == pytest.approx(0.8 * bulk[1], rel=1e-12, abs=1e-15)
