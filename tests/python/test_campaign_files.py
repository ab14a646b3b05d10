"""The campaign's sweep files (run/campaigns/*.ini) parse, and every start state they name
outside their own sweep directory (system.start_from into the committed run/campaigns/links/)
is there in a checkout, so a fresh clone can run them."""
import glob
import json
import os

import pytest

from helpers import REPO
from shearcell_sweep.spec import START_FROM, Sweep

FILES = sorted(glob.glob(os.path.join(REPO, "run", "campaigns", "*.ini")))


def test_there_are_campaign_files():
    assert any(os.path.basename(f) == "amplitude-lowJ-osc.ini" for f in FILES)


@pytest.mark.parametrize("path", FILES, ids=os.path.basename)
def test_campaign_file_parses_and_its_start_states_exist(path):
    sweep = Sweep(path)
    assert sweep.points(), path
    for key, value in sweep.fixed + [(k, v) for k, vs in sweep.grid for v in vs]:
        if key != START_FROM or "run/campaigns/links/" not in value:
            continue
        # relative to the point's directory, OUT/<point>/ (shearcell_sweep.spec's module doc)
        point_dir = os.path.join(REPO, sweep.out, "p000")
        assert os.path.isfile(os.path.normpath(os.path.join(point_dir, value))), f"{path}: {key} = {value}"


def test_campaign_status_works_before_anything_is_expanded():
    # a new checkout has no sweeps/: `status` says so for each part and expands nothing (expanding
    # would take bin/shearcell's configuration, not the campaign binary's)
    import subprocess
    script = os.path.join(REPO, "run", "campaigns", "amplitude-sweep.sh")
    parts = "steady osc-large osc-small size lowJ-steady lowJ-osc"
    before = {p: os.path.isfile(os.path.join(REPO, "sweeps", f"amplitude-{p}", "sweep.json")) for p in parts.split()}
    out = subprocess.run([script, "status"], env=dict(os.environ, PARTS=parts), capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    for p, expanded in before.items():
        if expanded:
            assert f"amplitude-{p}: " in out.stdout
        else:
            links = len(glob.glob(os.path.join(REPO, "run", "campaigns", "links", f"amplitude-{p}", "*", "")))
            assert f"amplitude-{p}: not started on this machine ({links} points in run/campaigns/links" in out.stdout
            assert not os.path.exists(os.path.join(REPO, "sweeps", f"amplitude-{p}", "sweep.json"))


def test_from_strain_points_recorded_so():
    # every point that `amplitude-sweep.sh paper` measures on the end of a continued run has its
    # chain state in links and a committed record measured with that --from-strain
    path = os.path.join(REPO, "run", "campaigns", "from-strain.txt")
    entries = [ln.split() for ln in open(path) if ln.strip() and not ln.startswith("#")]
    assert entries
    for where, skip in entries:
        sweep, point = where.split("/")
        assert os.path.isdir(os.path.join(REPO, "run", "campaigns", "links", sweep, point)), where
        records = [json.load(open(f)) for f in glob.glob(os.path.join(REPO, "run", "campaigns", "results", sweep, "*.json"))]
        mine = [r for r in records if r["run"] == point]
        assert len(mine) == 1, (where, len(mine))
        assert mine[0]["from_strain"] == float(skip), (where, mine[0]["from_strain"])
        assert mine[0]["steady_state"] is True, where


def test_campaign_paper_takes_its_own_sweeps_records_only(tmp_path):
    # run/campaigns/results/ also holds the lubricated campaigns' records (another scheme, which
    # `paper` refuses to pool): `amplitude-sweep.sh paper` gives it its own sweeps' directories
    import shutil
    import subprocess
    results = tmp_path / "results"
    for sweep in ("amplitude-steady", "lub-steady"):
        shutil.copytree(os.path.join(REPO, "run", "campaigns", "results", sweep), results / sweep)
    script = os.path.join(REPO, "run", "campaigns", "amplitude-sweep.sh")
    out = subprocess.run([script, "paper"], capture_output=True, text=True, timeout=600,
                         env=dict(os.environ, PARTS="steady", RESULTS=str(results),
                                  FIGURES=str(tmp_path / "fig"), MPLBACKEND="Agg"))
    assert out.returncode == 0, out.stderr
    paper = json.loads((tmp_path / "fig" / "paper.json").read_text())
    assert paper["inputs"] == [os.path.normpath(str(results / "amplitude-steady"))]
    assert paper["points"] and not any(p["name"].startswith("lub_") for p in paper["points"])
