"""The campaign's sweep files (run/campaigns/*.ini) parse, and every start state they name
outside their own sweep directory (system.start_from into the committed run/campaigns/links/)
is there in a checkout, so a fresh clone can run them."""
import glob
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
