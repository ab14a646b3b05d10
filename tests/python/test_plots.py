"""plot produces non-empty PNG and PDF files."""

import numpy as np

from h5synth import write_run
from helpers import cli


def _check(path, magic):
    assert path.is_file(), path
    data = path.read_bytes()
    assert len(data) > 1000 and data.startswith(magic), path


def test_plot_runs_png_pdf(tmp_path):
    def fields(s):
        P = 1.0 + 0.05 * np.cos(2 * s["theta"])
        return {"P": P, "sigma_xy": np.sign(s["gdot"]) * (0.28 + 2.5 * np.sqrt(np.abs(s["gdot"]) / P)) * P}

    write_run(tmp_path / "osc", periods=4, gamma0=3.0, J=1e-3, fields=fields)
    write_run(tmp_path / "osc2", periods=4, gamma0=0.3, J=1e-3)
    write_run(tmp_path / "st", "steady", samples=1500)
    out = tmp_path / "fig"
    p = cli("plot", tmp_path / "osc", tmp_path / "osc2", tmp_path / "st", "-o", out,
            "--format", "png,pdf")
    assert p.returncode == 0, p.stderr
    for stem in ("osc_timeseries", "osc_lissajous", "osc_fabric", "st_timeseries", "st_fabric",
                 "runs_mu_J", "runs_phi_J", "runs_Z_J", "runs_eta_phi", "runs_viscous_fraction"):
        _check(out / f"{stem}.png", b"\x89PNG")
        _check(out / f"{stem}.pdf", b"%PDF")
    listed = p.stdout.split()
    assert len(listed) == 2 * (3 + 3 + 2 + 5)  # per-run figures (osc, osc2, st) + collection


def test_plot_table(tmp_path):
    write_run(tmp_path / "a", periods=4, gamma0=1.0)
    write_run(tmp_path / "b", periods=4, gamma0=1.0, J=3e-3)
    t = tmp_path / "t.csv"
    assert cli("table", tmp_path / "a", tmp_path / "b", "-o", t).returncode == 0
    p = cli("plot", t, "-o", tmp_path / "f", "--format", "png")
    assert p.returncode == 0, p.stderr
    _check(tmp_path / "f" / "runs_mu_J.png", b"\x89PNG")
    assert not (tmp_path / "f" / "runs_mu_J.pdf").exists()


def test_plot_bad_format(tmp_path):
    write_run(tmp_path / "a", periods=4)
    p = cli("plot", tmp_path / "a", "-o", tmp_path / "f", "--format", "bmpx")
    assert p.returncode == 2 and "unsupported format" in p.stderr
