"""run/campaigns/lub_report.py: docs/lubrication.md's generated tables of issue 21's lubricated
points follow their committed extract records."""

import json
import os
import shutil
import subprocess
import sys

from helpers import REPO

SCRIPT = os.path.join(REPO, "run", "campaigns", "lub_report.py")
RESULTS = os.path.join(REPO, "run", "campaigns", "results")


def report(tmp_path, steady, osc):
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, SCRIPT, "--steady", str(steady), "--osc", str(osc), "-o", str(out),
                        "--no-figure"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    return (out / "lub-tables.md").read_text()


def test_committed_tables_are_the_records(tmp_path):
    """The committed lub-tables.md is what the script makes of the committed records: rerun
    lub_report.py after recording a point."""
    md = report(tmp_path, os.path.join(RESULTS, "lub-steady"), os.path.join(RESULTS, "lub-osc"))
    with open(os.path.join(REPO, "docs", "lubrication", "lub-tables.md")) as fh:
        assert fh.read() == md


def test_unsteady_and_nonpositive_P_are_marked(tmp_path):
    """A record that fails the current steady rule reads **no**; a lubricated oscillatory record
    whose window has samples with bulk P <= 0 has its J' and |mu*| marked with their count."""
    st, osc = tmp_path / "st", tmp_path / "osc"
    st.mkdir()
    osc.mkdir()
    src = os.path.join(RESULTS, "lub-osc", "lub_mu0.4_g0.33_J0.0038_N500.json")
    shutil.copy(src, osc)
    with open(os.path.join(RESULTS, "lub-steady", "lub_mu0.4_steady_J0.01_N1000.json")) as fh:
        r = json.load(fh)
    r["steady_checks"]["H"].update(drift=1.0, drift_err=0.01, t_ratio=100.0)
    (st / "x.json").write_text(json.dumps(r))
    md = report(tmp_path, st, osc)
    steady_row = [ln for ln in md.splitlines() if ln.startswith("| lubrication | 0.01 |")]
    assert len(steady_row) == 1 and "| **no** |" in steady_row[0]
    osc_row = [ln for ln in md.splitlines() if ln.startswith("| lubrication | 0.33 |")]
    assert len(osc_row) == 1 and osc_row[0].count("(P <= 0 in 17 samples)") == 2


def test_figures_from_the_committed_records(tmp_path):
    """The flow-curve and Lissajous figures are drawn from the committed records (PNG and PDF)."""
    out = tmp_path / "fig"
    p = subprocess.run([sys.executable, SCRIPT, "-o", str(out)], capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, MPLBACKEND="Agg"))
    assert p.returncode == 0, p.stderr
    for stem in ("flow-curve", "osc-lissajous"):
        for ext in ("png", "pdf"):
            f = out / f"{stem}.{ext}"
            assert f.is_file() and f.stat().st_size > 10000, f
