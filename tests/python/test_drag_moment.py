"""run/campaigns/drag_moment.py on a synthetic snapshot whose bulk shears slower than imposed:
the drag moment, its mean-profile part and the bulk shear rate against the analytic values."""

import importlib.util
import math
import os

import h5py
import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location(
    "drag_moment", os.path.join(HERE, "..", "..", "run", "campaigns", "drag_moment.py"))
drag_moment = importlib.util.module_from_spec(spec)
spec.loader.exec_module(drag_moment)


def _snapshot(path, lag, n=4000, H=30.0, Lx=16.0, gdot=1e-3):
    y = np.linspace(0.0, H, n + 2)[1:-1] + 2.0   # y_bottom = 2, uniform in y
    ym = 2.0 + H / 2
    vx = gdot * (y - ym) * (1 - lag)
    pos = np.column_stack([np.zeros(n), y])
    vel = np.column_stack([vx, np.zeros(n)])
    with h5py.File(path, "w") as f:
        for k, v in {"y_bottom": 2.0, "y_top": 2.0 + H, "H": H, "gdot": gdot, "length_x": Lx, "time": 1.0,
                     "config": "[fluid]\nphi0 = 0.76\n"}.items():
            f.attrs[k] = v
        f["discs/wall"] = np.zeros(n, dtype=np.int8)
        f["discs/position"] = pos
        f["discs/velocity"] = vel
    return y, ym


def test_a_bulk_that_lags_the_affine_flow(tmp_path):
    lag = 0.02
    y, ym = _snapshot(tmp_path / "s.h5", lag)
    moment, mean_part, rate, profile, _ = drag_moment.drag_moment(str(tmp_path / "s.h5"))
    zeta = 3 * math.pi / (1 - 0.76)
    expect = zeta * lag * 1e-3 * np.sum((y - ym) ** 2) / (16.0 * 30.0)  # -zeta sum (y-ym) du / A, du = -lag gdot (y-ym)
    assert moment == pytest.approx(expect, rel=1e-12) and moment > 0  # the bulk carries more than the walls
    assert mean_part == pytest.approx(expect, rel=1e-2)  # the slabs' means of a straight profile
    assert rate == pytest.approx(1 - lag, rel=1e-12)
    assert len(profile) == drag_moment.SLABS and profile[0] > 0 > profile[-1]


def test_an_affine_flow_has_no_moment(tmp_path):
    _snapshot(tmp_path / "s.h5", 0.0)
    moment, mean_part, rate, _, _ = drag_moment.drag_moment(str(tmp_path / "s.h5"))
    assert abs(moment) < 1e-12 and abs(mean_part) < 1e-12 and rate == pytest.approx(1.0, rel=1e-12)
