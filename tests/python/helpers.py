import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
POST = os.path.join(REPO, "post")


def cli(*args):
    """Run `python -m shearcell_post ARGS` as the launcher does; -> CompletedProcess."""
    env = dict(os.environ, PYTHONPATH=POST, MPLBACKEND="Agg")
    env.pop("SHEARCELL_POST_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "shearcell_post", *map(str, args)],
                          capture_output=True, text=True, env=env, timeout=300)


def cli_json(*args):
    p = cli(*args, "--json")
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout), p
