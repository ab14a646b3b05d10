"""The validation driver's Cox-Merz analysis (tests/validation/validate.py) on
synthetic oscillations whose stress follows a known steady curve."""

import importlib.util
import os

import numpy as np
import pytest

from h5synth import write_run
from shearcell_post.summary import summarize

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location(
    "validate", os.path.join(HERE, "..", "validation", "validate.py"))
validate = importlib.util.module_from_spec(spec)
spec.loader.exec_module(validate)

JC = np.array([1e-3, 1e-2, 1e-1, 1.0])


def mu_curve(J):
    # linear in log J (so the driver's interpolation is exact), >= 0 as mu_interp clips
    return np.maximum(0.3 + 0.1 * np.log10(np.asarray(J) / 1e-3), 0.0)


def test_mu_interp_is_linear_in_log_J_and_extrapolates():
    muc = mu_curve(JC)
    J = np.array([3e-3, 5e-2, 1e-4, 3.0, 1e-7])
    assert validate.mu_interp(JC, muc, J) == pytest.approx(mu_curve(J))


def _quasi_steady(P_of_t):
    def fields(s):
        gdot = s["gdot"]
        P = P_of_t(s)
        J = np.abs(gdot) / P
        return {"P": P, "sigma_xy": np.sign(gdot) * mu_curve(np.maximum(J, 1e-12)) * P}
    return fields


@pytest.mark.parametrize("wobble", [0.0, 0.4])
def test_cox_merz_of_a_quasi_steady_oscillation_is_exact(tmp_path, wobble):
    # sigma(t) = mu(J(t)) P(t) sign(gdot) exactly, with P constant or swinging by +-40 %
    write_run(tmp_path, gamma0=3.0, J=0.05, periods=3,
              fields=_quasi_steady(lambda s: 1.0 + wobble * np.cos(2 * s["theta"])))
    st = {"summary": summarize(tmp_path), "from_strain": 0.0}
    c = validate.cox_merz(str(tmp_path), st, JC, mu_curve(JC))
    assert c["dev_mu_prime_pct"] == pytest.approx(0.0, abs=1e-9)
    assert c["dev_mu_abs_pct"] == pytest.approx(0.0, abs=1e-9)
    assert c["dev_eta_pred_pct"] == pytest.approx(0.0, abs=1e-9)
    assert c["rms_inst"] == pytest.approx(0.0, abs=1e-12)
    if wobble == 0.0:  # constant P: |eta*| is mu averaged over the cycle over J'
        assert c["eta_abs"] < c["eta_ss_at_Jp"]
    assert c["P_min"] == pytest.approx(1.0 - wobble, abs=1e-3)


def test_record_wall_sums_end_lines(tmp_path):
    (tmp_path / "run-record.txt").write_text(
        "start x\nend 2026 exit=75 wall_s=10.5\nrestart y\nend 2026 exit=0 wall_s=2.25\n")
    assert validate.record_wall(str(tmp_path)) == pytest.approx(12.75)
    assert validate.record_wall(str(tmp_path / "nope")) is None
