"""The derivation checks of tests/derivations/ run with the tests: the
tangential lubrication law of scheme 2 against a quadrature of the 2D
Reynolds equation (docs/lubrication.md, "Tangential lubrication")."""
import os
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_reynolds_tangential_law():
    script = os.path.join(REPO, "tests", "derivations", "reynolds_tangential.py")
    r = subprocess.run([sys.executable, script], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
