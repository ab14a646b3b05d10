"""Test helper: write a synthetic ``timeseries.h5`` exactly per docs/hdf5-schema.md.

Every root attribute and every dataset of schema version 1 is written, each
dataset with its `units` and `description` attributes. Signals default to a
stationary, noise-free state; pass ``fields=callable`` to override any
dataset: it receives a dict with t, gamma, gdot, theta (= w t), measuring,
rng and returns a dict of arrays to replace.
"""

from __future__ import annotations

import math
import os

import h5py
import numpy as np

UNITS = {
    "time": ("eta_f/P_ext", "time t since shear start (pre-shear included)"),
    "gamma": ("1", "imposed strain gamma(t)"),
    "gdot": ("P_ext/eta_f", "imposed shear rate gdot(t)"),
    "strain_abs": ("1", "absolute strain, integral of abs(gdot) dt since shear start"),
    "measuring": ("1", "1 once t >= pre_shear_end_time, else 0"),
    "sigma_xx": ("P_ext", "bulk contact stress xx, tensile positive"),
    "sigma_xy": ("P_ext", "bulk contact stress xy, tensile positive"),
    "sigma_yx": ("P_ext", "bulk contact stress yx, tensile positive"),
    "sigma_yy": ("P_ext", "bulk contact stress yy, tensile positive"),
    "P": ("P_ext", "bulk pressure -sigma_yy"),
    "phi": ("1", "bulk packing fraction"),
    "Z": ("1", "contacts per disc (centres in the bulk region)"),
    "Z_s": ("1", "sliding contacts per disc"),
    "n_bulk": ("1", "number of disc centres in the bulk region"),
    "H": ("d", "wall separation y_top - y_bot"),
    "wall_bot_fx": ("P_ext d", "total x force of flowing discs on the bottom wall"),
    "wall_bot_fy": ("P_ext d", "total y force of flowing discs on the bottom wall"),
    "wall_top_fx": ("P_ext d", "total x force of flowing discs on the top wall"),
    "wall_top_fy": ("P_ext d", "total y force of flowing discs on the top wall"),
    "fabric_count": ("1", "contacts (contact point in bulk) per angle bin"),
    "fabric_fn": ("P_ext d", "mean normal force per bin (0 where empty)"),
    "fabric_ft": ("P_ext d", "mean tangential force per bin (0 where empty)"),
    "fabric_theta_edges": ("rad", "bin edges over [0, pi]"),
}

# default anisotropic fabric for gdot > 0 (mirrored for gdot < 0)
FAB_A, FAB_THETA = 0.3, 3 * math.pi / 4
FN_A, FN_THETA = 0.5, 3 * math.pi / 4
FT_A, FT_THETA = 0.2, 3 * math.pi / 4
FAB_TOTAL = 10 ** 6


def _strain_abs_osc(x, gamma0):
    """gamma0 * int_0^x |cos u| du."""
    m = np.floor(x / math.pi)
    r = x - m * math.pi
    part = np.where(r <= math.pi / 2, np.sin(r), 2.0 - np.sin(r))
    return gamma0 * (2.0 * m + part)


def _fabric(theta_c, gdot, nbins):
    edges = np.linspace(0.0, math.pi, nbins + 1)
    th = 0.5 * (edges[1:] + edges[:-1])
    n = gdot.size
    count = np.zeros((n, nbins), dtype=np.int32)
    fn = np.zeros((n, nbins))
    ft = np.zeros((n, nbins))
    pos = gdot > 0
    for mask, mirror in ((pos, False), (~pos, True)):
        tt = (math.pi - th) if mirror else th
        dens = 1.0 + FAB_A * np.cos(2 * (tt - FAB_THETA))
        c = np.rint(FAB_TOTAL * dens / dens.sum()).astype(np.int32)
        f_n = 1.0 + FN_A * np.cos(2 * (tt - FN_THETA))
        f_t = -FT_A * np.sin(2 * (tt - FT_THETA))
        if mirror:
            f_t = -f_t
        count[mask] = c
        fn[mask] = f_n
        ft[mask] = f_t
    return edges, count, fn, ft


def write_run(directory, mode="oscillatory", *, J=1e-3, gamma0=1.0, mu_p=0.4, n_discs=1000,
              length_x=32.0, samples_per_period=60, pre_periods=1, periods=4.0,
              sample_strain=0.01, pre_samples=50, samples=2000, nbins=36, fields=None,
              seed=0, fixed_strings=True, attrs=None, drop=(), file_name="timeseries.h5"):
    """Write <directory>/timeseries.h5 and return its path.

    oscillatory: samples_per_period samples per period, pre_periods of
    pre-shear then `periods` (may be fractional) measured periods.
    steady: pre_samples + samples samples every sample_strain.
    """
    os.makedirs(directory, exist_ok=True)
    rng = np.random.default_rng(seed)
    gdot0 = J  # eta_f = P_ext = 1
    if mode == "oscillatory":
        omega = gdot0 / gamma0
        T = 2 * math.pi / omega
        n = int(round((pre_periods + periods) * samples_per_period))
        k = np.arange(n)
        t = k * (T / samples_per_period)
        theta = omega * t
        gamma = gamma0 * np.sin(theta)
        gdot = gdot0 * np.cos(theta)
        strain_abs = _strain_abs_osc(theta, gamma0)
        pre_end = pre_periods * T
        measuring = (k >= pre_periods * samples_per_period).astype(np.int8)
        spp, ds = samples_per_period, 0.0
        measure_end = (pre_periods + periods) * T
    else:
        omega = 0.0
        dt = sample_strain / gdot0
        n = pre_samples + samples
        k = np.arange(n)
        t = k * dt
        theta = np.zeros(n)
        gdot = np.full(n, gdot0)
        gamma = gdot0 * t
        strain_abs = gdot0 * t
        pre_end = pre_samples * dt
        measuring = (k >= pre_samples).astype(np.int8)
        spp, ds = 0, sample_strain
        measure_end = n * dt
        gamma0 = 0.0

    P = np.ones(n)
    data = {
        "time": t, "gamma": gamma, "gdot": gdot, "strain_abs": strain_abs, "measuring": measuring,
        "P": P, "sigma_xy": 0.3 * (gdot / gdot0) * P, "phi": np.full(n, 0.8), "Z": np.full(n, 3.5),
        "Z_s": np.full(n, 0.7), "H": np.full(n, 30.0), "n_bulk": np.full(n, 600.0),
    }
    if fields is not None:
        data.update(fields({"t": t, "gamma": gamma, "gdot": gdot, "theta": theta,
                            "measuring": measuring, "rng": rng, "n": n}))
    P = data["P"]
    data.setdefault("sigma_yy", -P)
    data.setdefault("sigma_xx", -P)
    data.setdefault("sigma_yx", data["sigma_xy"])
    data.setdefault("wall_bot_fx", -data["sigma_xy"] * length_x)
    data.setdefault("wall_top_fx", data["sigma_xy"] * length_x)
    data.setdefault("wall_bot_fy", -P * length_x)
    data.setdefault("wall_top_fy", P * length_x)
    edges, count, fn, ft = _fabric(FAB_THETA, gdot, nbins)
    data.setdefault("fabric_count", count)
    data.setdefault("fabric_fn", fn)
    data.setdefault("fabric_ft", ft)
    data.setdefault("fabric_theta_edges", edges)

    root = {
        "schema": "shearcell-timeseries", "schema_version": np.int32(1),
        "code_version": "0.1.0", "code_revision": "synthetic",
        "config": f"[run]\nmode = {mode}\nJ = {J}\ngamma0 = {gamma0}\nmu_p = {mu_p}\n",
        "mode": mode, "J": float(J), "gamma0": float(gamma0), "omega": float(omega),
        "gdot0": float(gdot0), "mu_p": float(mu_p), "n_discs": np.int32(n_discs),
        "length_x": float(length_x), "pre_shear_end_time": float(pre_end),
        "measure_end_time": float(measure_end), "samples_per_period": np.int32(spp),
        "sample_strain": float(ds), "n_fabric_bins": np.int32(nbins),
        "dt": float(t[1] - t[0]) / 100 if n > 1 else 0.0,  # 100 steps per sample
        "steps_per_sample": np.int32(100), "bulk_margin": 5.0,
    }
    root.update(attrs or {})
    path = os.path.join(directory, file_name)
    with h5py.File(path, "w") as f:
        for key, v in root.items():
            if key in drop:
                continue
            if isinstance(v, str) and fixed_strings:
                v = np.bytes_(v)  # fixed-length ASCII, as a C writer does
            f.attrs[key] = v
        for name, (units, desc) in UNITS.items():
            if name in drop:
                continue
            arr = np.asarray(data[name])
            if name == "measuring":
                arr = arr.astype(np.int8)
            elif name != "fabric_count":
                arr = arr.astype(np.float64)
            maxshape = arr.shape if name == "fabric_theta_edges" else (None,) + arr.shape[1:]
            dset = f.create_dataset(name, data=arr, maxshape=maxshape,
                                    chunks=True if name != "fabric_theta_edges" else None)
            dset.attrs["units"] = np.bytes_(units) if fixed_strings else units
            dset.attrs["description"] = np.bytes_(desc) if fixed_strings else desc
    return path


def truncate(path, fraction=0.5):
    size = os.path.getsize(path)
    with open(path, "r+b") as fh:
        fh.truncate(int(size * fraction))
    return path
