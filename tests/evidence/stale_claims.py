#!/usr/bin/env python3
"""Which measured claims in docs/ are stale (make check-evidence; CI runs it).

docs/evidence.md has one table, under "## Claims", one row a claim:

    | claim | where | what it says | command | commit | date | sources | kind |

`commit` is the commit the figures were measured at (a hash, then optional
words: "(text)" where the document names no commit and the hash is that of
the claim's text, "(newest of ...)" for figures measured over several
commits), `sources` the paths
(space-separated, directories or files) whose change can move them.  A claim
is stale when a commit after `commit` touched one of its sources; this
script lists each claim as current or stale (with the commits that touched
its sources since).  `kind` is `bits` (figures read from a run's outputs) or
`code` (timings, behaviour); the commits in the table under "## Same-bits
commits" (| commit | shown by |: changes shown to keep every output bit) do
not make a `bits` claim stale.  It exits 1 when the table is malformed: a row
without its eight cells, a kind other than those two, a commit that does not exist, a source path or a document
that is not in the tree, or a claim named twice; and, with --strict, when a
claim is stale.  In a shallow clone it says it cannot tell and exits 0.

    python3 tests/evidence/stale_claims.py [--evidence docs/evidence.md] [--strict]
"""
import argparse
import os
import re
import subprocess
import sys

COLUMNS = ["claim", "where", "what it says", "command", "commit", "date", "sources", "kind"]
KINDS = ("bits", "code")
HASH = re.compile(r"`?([0-9a-fA-F]{7,40})\b")  # a cell that starts with a commit hash


def git(root, *args, check=True):
    r = subprocess.run(["git", "-C", root, *args], capture_output=True, text=True)
    if check and r.returncode:
        raise RuntimeError(f"git {' '.join(args)}: {r.stderr.strip()}")
    return r


def cells(line):
    """The cells of one markdown table row (backticks stripped)."""
    parts = [c.strip() for c in line.strip().strip("|").split("|")]
    return [c.strip("`").strip() for c in parts]


def table_rows(path, heading):
    """(line number, cells) of every table row under the '## heading' section."""
    in_section = False
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            if line.startswith("## "):
                in_section = line.strip() == "## " + heading
            elif in_section and line.lstrip().startswith("|"):
                yield n, cells(line)


def same_bits_commits(path, root, problems):
    """Full hashes of the commits listed under '## Same-bits commits'."""
    out = set()
    for n, c in table_rows(path, "Same-bits commits"):
        m = HASH.match(c[0]) if c else None
        if not m:
            continue  # header, separator
        r = git(root, "rev-parse", "--verify", "--quiet", m.group(1) + "^{commit}", check=False)
        if r.returncode:
            problems.append(f"{path}:{n}: same-bits commit {m.group(1)!r} does not exist")
        else:
            out.add(r.stdout.strip())
    return out


def parse(path):
    """Rows of the table under '## Claims': a list of dicts, and the problems found."""
    rows, problems, header = [], [], None
    for n, c in table_rows(path, "Claims"):
        if header is None:
            header = [h.lower() for h in c]
            if header != COLUMNS:
                problems.append(f"{path}:{n}: header {header}, expected {COLUMNS}")
                return rows, problems
            continue
        if all(re.fullmatch(r":?-+:?", x) for x in c):
            continue  # the separator row
        if len(c) != len(COLUMNS):
            problems.append(f"{path}:{n}: {len(c)} cells, expected {len(COLUMNS)}")
            continue
        row = dict(zip(COLUMNS, c))
        # the commit cell: a hash, then optional words ("(text)": the doc names no commit,
        # this is the commit of its text; "(newest of ...)": measured over several)
        m = HASH.match(row["commit"])
        row["commit"] = m.group(1) if m else row["commit"]
        row["line"] = n
        rows.append(row)
    if header is None:
        problems.append(f"{path}: no table under '## Claims'")
    return rows, problems


def check(root, rows, same_bits=frozenset()):
    """Adds 'state' and 'since' to each row; returns the problems."""
    problems, seen = [], set()
    for r in rows:
        where = f"line {r['line']} ({r['claim']})"
        if r["claim"] in seen:
            problems.append(f"{where}: claim named twice")
        seen.add(r["claim"])
        doc = r["where"].split("#")[0].strip()
        if not os.path.exists(os.path.join(root, doc)):
            problems.append(f"{where}: document {doc!r} is not in the tree")
        if r["kind"] not in KINDS:
            problems.append(f"{where}: kind {r['kind']!r}, expected one of {KINDS}")
        sources = r["sources"].split()
        missing = [s for s in sources if not os.path.exists(os.path.join(root, s))]
        if not sources or missing:
            problems.append(f"{where}: source paths not in the tree: {missing or '(none given)'}")
            continue
        if git(root, "cat-file", "-e", r["commit"] + "^{commit}", check=False).returncode:
            problems.append(f"{where}: commit {r['commit']!r} does not exist")
            continue
        log = git(root, "log", "--format=%H %h %cs", f"{r['commit']}..HEAD", "--", *sources).stdout
        since = [x.split(" ", 1) for x in log.splitlines() if x]
        r["since"] = [short for full, short in since if not (r["kind"] == "bits" and full in same_bits)]
        r["state"] = "stale" if r["since"] else "current"
    return problems


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--evidence", default=None, help="the claims table (default docs/evidence.md)")
    ap.add_argument("--strict", action="store_true", help="exit 1 when a claim is stale")
    a = ap.parse_args()
    here = os.path.dirname(os.path.abspath(a.evidence or __file__))
    root = git(here, "rev-parse", "--show-toplevel").stdout.strip()  # the repository the table is in
    path = os.path.abspath(a.evidence) if a.evidence else os.path.join(root, "docs", "evidence.md")
    if git(root, "rev-parse", "--is-shallow-repository").stdout.strip() == "true":
        print("stale-claims: shallow clone, the history to tell stale claims is missing (git fetch --unshallow)")
        return 0
    rows, problems = parse(path)
    problems += check(root, rows, same_bits_commits(path, root, problems))
    stale = [r for r in rows if r.get("state") == "stale"]
    for r in rows:
        if "state" not in r:
            continue
        if r["state"] == "current":
            print(f"current  {r['claim']}  ({r['commit']}, {r['date']})")
        else:
            print(f"STALE    {r['claim']}  ({r['commit']}, {r['date']}): {len(r['since'])} commit(s) "
                  f"since touched {r['sources']}, the latest {r['since'][0]}")
    for p in problems:
        print(f"ERROR    {p}")
    print(f"stale-claims: {len(rows)} claims, {len(stale)} stale, {len(problems)} problems in {os.path.relpath(path, root)}")
    if problems or (a.strict and stale):
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
