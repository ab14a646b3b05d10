"""tests/evidence/stale_claims.py: a claim turns stale when its sources change
after its commit, and a malformed table is refused."""
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "tests", "evidence", "stale_claims.py")


def sh(repo, *args):
    return subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True, text=True).stdout.strip()


def table(rows, same_bits=()):
    head = ("| claim | where | what it says | command | commit | date | sources | kind |\n"
            "| --- | --- | --- | --- | --- | --- | --- | --- |\n")
    tail = "\n## Same-bits commits\n\n| commit | shown by |\n| --- | --- |\n" + "".join(
        f"| `{c}` | compare_builds |\n" for c in same_bits)
    return ("# Evidence\n\n## Claims\n\n" + head + "".join(f"| {' | '.join(r)} |\n" for r in rows)
            + tail + "\n## Other\n| x |\n")


def run(repo, *extra):
    r = subprocess.run([sys.executable, SCRIPT, "--evidence", str(repo / "docs" / "evidence.md"), *extra],
                       capture_output=True, text=True)
    return r.returncode, r.stdout


@pytest.fixture
def repo(tmp_path):
    sh(tmp_path, "init", "-q")
    sh(tmp_path, "config", "user.email", "t@example.org")
    sh(tmp_path, "config", "user.name", "t")
    for d in ("src", "tests", "docs"):
        (tmp_path / d).mkdir()
    (tmp_path / "src" / "a.c").write_text("int a;\n")
    (tmp_path / "tests" / "t.sh").write_text("true\n")
    (tmp_path / "docs" / "perf.md").write_text("fast\n")
    (tmp_path / "docs" / "evidence.md").write_text("# Evidence\n")  # each test writes its table
    sh(tmp_path, "add", "-A")
    sh(tmp_path, "commit", "-qm", "one")
    return tmp_path


def test_current_then_stale(repo):
    c = sh(repo, "rev-parse", "--short", "HEAD")
    (repo / "docs" / "evidence.md").write_text(table([
        ["speed", "docs/perf.md#Speed", "1e7 steps/s", "make bench", c, "2026-12-17", "src/", "code"],
        ["tests", "docs/perf.md", "all pass", "make test", c, "2026-12-17", "tests/t.sh", "code"],
    ]))
    sh(repo, "commit", "-qam", "table")
    rc, out = run(repo, "--strict")
    assert rc == 0, out
    assert "current  speed" in out and "current  tests" in out
    (repo / "src" / "a.c").write_text("int a, b;\n")  # the engine changes: speed is stale, tests are not
    sh(repo, "commit", "-qam", "engine")
    rc, out = run(repo)
    assert rc == 0, out
    assert "STALE    speed" in out and "1 commit(s)" in out and "current  tests" in out
    assert "1 stale" in out
    rc, out = run(repo, "--strict")
    assert rc == 1


def test_same_bits_commit_keeps_bits_claims_current(repo):
    c = sh(repo, "rev-parse", "--short", "HEAD")
    rows = [["mu", "docs/perf.md", "mu = 0.5", "make validate", c, "2026-12-17", "src/", "bits"],
            ["speed", "docs/perf.md", "1e7 steps/s", "make bench", c, "2026-12-17", "src/", "code"]]
    (repo / "src" / "a.c").write_text("int a; /* refactored */\n")
    sh(repo, "commit", "-qam", "refactor")
    r = sh(repo, "rev-parse", "--short", "HEAD")
    (repo / "docs" / "evidence.md").write_text(table(rows))
    rc, out = run(repo)
    assert "STALE    mu" in out and "STALE    speed" in out, out  # not declared: both stale
    (repo / "docs" / "evidence.md").write_text(table(rows, same_bits=[r]))
    rc, out = run(repo)
    assert rc == 0 and "current  mu" in out and "STALE    speed" in out, out
    (repo / "docs" / "evidence.md").write_text(table(rows, same_bits=["0123abc"]))
    rc, out = run(repo)
    assert rc == 1 and "same-bits commit" in out, out


@pytest.mark.parametrize("row, why", [
    (["x", "docs/perf.md", "y", "z", "0123abc", "2026-12-17", "src/", "code"], "does not exist"),
    (["x", "docs/perf.md", "y", "z", "HEAD", "2026-12-17", "src/gone.c", "code"], "not in the tree"),
    (["x", "docs/gone.md", "y", "z", "HEAD", "2026-12-17", "src/", "code"], "document"),
    (["x", "docs/perf.md", "y", "HEAD", "2026-12-17", "src/", "code"], "cells"),
    (["x", "docs/perf.md", "y", "z", "HEAD", "2026-12-17", "src/", "physics"], "kind"),
])
def test_malformed_rows_are_refused(repo, row, why):
    (repo / "docs" / "evidence.md").write_text(table([row]))
    rc, out = run(repo)
    assert rc == 1 and why in out, out


def test_duplicate_claim_refused(repo):
    row = ["x", "docs/perf.md", "y", "z", "HEAD", "2026-12-17", "src/", "code"]
    (repo / "docs" / "evidence.md").write_text(table([row, row]))
    rc, out = run(repo)
    assert rc == 1 and "named twice" in out, out


def test_project_table_is_well_formed():
    """docs/evidence.md itself: every row parses, every commit and path exists."""
    if subprocess.run(["git", "-C", ROOT, "rev-parse", "--is-shallow-repository"], capture_output=True,
                      text=True).stdout.strip() == "true":
        pytest.skip("shallow clone: commits of the claims are not here")
    r = subprocess.run([sys.executable, SCRIPT], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout
    assert " claims, " in r.stdout
