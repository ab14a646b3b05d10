"""run/campaigns/period_repeat.py: a time series that repeats each period reads ~0, one that
rearranges reads its noise (docs/paper.md, "Equilibration")."""

import importlib.util
import os

import numpy as np

from h5synth import write_run

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location(
    "period_repeat", os.path.join(HERE, "..", "..", "run", "campaigns", "period_repeat.py"))
period_repeat = importlib.util.module_from_spec(spec)
spec.loader.exec_module(period_repeat)


def _signals(noise):
    def fields(s):
        rng, n, th = s["rng"], s["n"], s["theta"]
        return {"H": 30.0 + 0.01 * np.sin(2 * th) + noise * rng.standard_normal(n),
                "sigma_xy": 0.3 * np.cos(th) + 0.1 * np.cos(3 * th) + noise * rng.standard_normal(n)}
    return fields


def test_a_periodic_state_repeats(tmp_path):
    write_run(tmp_path, periods=6, fields=_signals(0.0), seed=1)
    n, h, s = period_repeat.period_repeat(str(tmp_path))
    assert n == 6
    assert h < 1e-12 and s < 1e-9  # only the rounding of sin and cos at shifted times


def test_a_rearranging_state_does_not(tmp_path):
    write_run(tmp_path, periods=6, fields=_signals(0.02), seed=1)
    n, h, s = period_repeat.period_repeat(str(tmp_path))
    assert n == 6
    # the largest of 60 differences of two N(0, 0.02) samples, over rms(sigma) ~ 0.22
    assert 1e-3 < h < 1e-2 and 0.2 < s < 1.0


def test_fewer_than_two_periods_give_no_value(tmp_path):
    write_run(tmp_path, periods=1, fields=_signals(0.0), seed=1)
    assert period_repeat.period_repeat(str(tmp_path)) == (1, None, None)
