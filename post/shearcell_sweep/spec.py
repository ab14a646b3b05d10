"""Sweep files: parsing, expansion into points, and the on-disk layout.

A sweep file (INI, or TOML when its name ends in .toml) has the sections

    [sweep]  name, out, base, ranks, measure_strain, measure_periods, description, chain
    [grid]   one axis per line: KEY = v1, v2, ...   (TOML: an array)
    [set]    fixed configuration keys for every point: section.key = value
    [slurm]  options of the job-array script (see slurm.py)

Grid and set keys are configuration keys of bin/shearcell (section.key); the
aliases mu_p, gamma0 (gamma_0), J and seed stand for contact.mu_p,
shear.gamma0, shear.J and system.seed.  Points are the Cartesian product of
the axes in the order they are written (the last axis varies fastest); the
point index (0-based) is also the SLURM array task id of an unchained sweep.

Chains ([sweep] chain = AXIS [asc|desc]): the points that differ only along
AXIS form a chain, ordered as the axis values are written (asc/desc: sorted
numerically).  Every point but the first of its chain gets
system.start_from = ../<previous point>/checkpoint.h5 (relative to its own
directory, which is both the directory of its config.ini and the working
directory of every run, so a moved sweep directory still works).  Chains are
numbered in the order of their first point; in an unchained sweep every point
is a chain of its own.

Layout of the sweep directory OUT:

    OUT/sweep.json          manifest: name, source file, points (index, name, dir, params)
    OUT/points.txt          line i+1 = directory of point i
    OUT/chains.txt          line c+1 = directories of chain c in chain order (read by the SLURM script)
    OUT/sweep.ini|.toml     copy of the sweep file that was expanded
    OUT/<point>/config.ini  the full configuration of the point (defaults filled in,
                            output.dir = . : the runner always sets output.dir=OUT/<point>)
"""

from __future__ import annotations

import configparser
import concurrent.futures
import itertools
import json
import os
import re
import shutil
import subprocess
import sys

try:  # Python >= 3.11
    import tomllib
except ImportError:  # pragma: no cover
    tomllib = None

ALIASES = {
    "mu_p": "contact.mu_p",
    "mu": "contact.mu_p",
    "gamma0": "shear.gamma0",
    "gamma_0": "shear.gamma0",
    "J": "shear.J",
    "seed": "system.seed",
}
# short names used in point directory names
SHORT = {"contact.mu_p": "mu", "shear.gamma0": "g", "shear.J": "J", "system.seed": "s"}

SWEEP_KEYS = {"name", "description", "out", "base", "ranks", "measure_strain", "measure_periods", "chain"}
MANIFEST = "sweep.json"
POINTS_TXT = "points.txt"
CHAINS_TXT = "chains.txt"
START_FROM = "system.start_from"
EQ_CAP = "run.pre_strain_max"  # the cap of run.equilibrate's pre-shear
CHAIN_ORDERS = ("asc", "desc")
CONFIG_NAME = "config.ini"


class SweepError(Exception):
    """Bad sweep file or sweep directory (exit code 2)."""


def repo_root():
    """The checkout this package runs from (it is its post/shearcell_sweep/), or None for a
    pip-installed copy (`pip install ./post`, docs/workflow.md)."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    return root if os.path.isfile(os.path.join(root, "post", "pyproject.toml")) else None


def shearcell_bin():
    """$SHEARCELL_BIN, else the checkout's bin/shearcell, else `shearcell` on the PATH."""
    root = repo_root()
    return (os.environ.get("SHEARCELL_BIN") or (root and os.path.join(root, "bin", "shearcell"))
            or shutil.which("shearcell") or "shearcell")


def post_command():
    """How gather runs shearcell-post: $SHEARCELL_POST, else the checkout's bin/shearcell-post,
    else the shearcell_post package installed beside this one, in this Python."""
    root = repo_root()
    if os.environ.get("SHEARCELL_POST"):
        return [os.environ["SHEARCELL_POST"]]
    return [os.path.join(root, "bin", "shearcell-post")] if root else [sys.executable, "-m", "shearcell_post"]


def _value_str(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.17g}" if v != float(f"{v:g}") else f"{v:g}"
    return str(v).strip()


def _split_list(text):
    return [p.strip() for p in re.split(r"[,\s]+", text.strip()) if p.strip()]


def full_key(key):
    key = key.strip()
    key = ALIASES.get(key, key)
    if not re.fullmatch(r"[a-z_]+\.[A-Za-z0-9_]+", key):
        raise SweepError(f"'{key}' is not a configuration key (section.key, or one of {', '.join(ALIASES)})")
    return key


class Sweep:
    """A parsed sweep file."""

    def __init__(self, path):
        self.path = os.path.abspath(path)
        if not os.path.isfile(self.path):
            raise SweepError(f"sweep file '{path}' not found")
        raw = self._read(self.path)
        unknown = set(raw) - {"sweep", "grid", "set", "slurm"}
        if unknown:
            raise SweepError(f"{path}: unknown section(s) {sorted(unknown)} (allowed: sweep, grid, set, slurm)")
        sw = raw.get("sweep", {})
        bad = set(sw) - SWEEP_KEYS
        if bad:
            raise SweepError(f"{path}: unknown key(s) in [sweep]: {sorted(bad)} (allowed: {sorted(SWEEP_KEYS)})")
        stem = os.path.splitext(os.path.basename(self.path))[0]
        self.name = str(sw.get("name", stem)).strip()
        if not re.fullmatch(r"[A-Za-z0-9._+-]+", self.name):
            raise SweepError(f"{path}: sweep name '{self.name}' may only hold letters, digits and . _ + -")
        self.description = str(sw.get("description", "")).strip()
        self.out = str(sw.get("out", os.path.join("sweeps", self.name))).strip()
        base = str(sw.get("base", "")).strip()
        self.base = os.path.join(os.path.dirname(self.path), base) if base else None
        if self.base and not os.path.isfile(self.base):
            raise SweepError(f"{path}: base configuration '{base}' not found (paths are relative to the sweep file)")
        try:
            self.ranks = int(sw.get("ranks", 1))
            self.measure_strain = float(sw["measure_strain"]) if "measure_strain" in sw else None
            self.measure_periods = float(sw["measure_periods"]) if "measure_periods" in sw else None
        except ValueError as e:
            raise SweepError(f"{path}: [sweep]: {e}") from None
        if self.ranks < 1:
            raise SweepError(f"{path}: [sweep] ranks must be >= 1")
        self.grid = []  # [(full key, [value strings])]
        for k, v in raw.get("grid", {}).items():
            vals = [_value_str(x) for x in v] if isinstance(v, list) else _split_list(_value_str(v))
            if not vals:
                raise SweepError(f"{path}: [grid] {k} has no values")
            fk = full_key(k)
            if any(fk == g[0] for g in self.grid):
                raise SweepError(f"{path}: [grid] {k} given twice")
            if len(set(vals)) != len(vals):
                raise SweepError(f"{path}: [grid] {k} repeats a value")
            self.grid.append((fk, vals))
        self.fixed = [(full_key(k), _value_str(v)) for k, v in raw.get("set", {}).items()]
        clash = {k for k, _ in self.fixed} & {k for k, _ in self.grid}
        if clash:
            raise SweepError(f"{path}: key(s) {sorted(clash)} both in [grid] and [set]")
        if any(k == "output.dir" for k, _ in self.fixed + self.grid):
            raise SweepError(f"{path}: output.dir is set by the sweep (one directory per point); remove it")
        self.chain, self.chain_order = self._chain(path, str(sw.get("chain", "")).strip())
        self.slurm = {k: _value_str(v) for k, v in raw.get("slurm", {}).items()}

    def _chain(self, path, text):
        """[sweep] chain = AXIS [asc|desc] -> (full key or None, None | 'asc' | 'desc')."""
        if not text:
            return None, None
        words = text.split()
        order = words[1] if len(words) > 1 else None
        if len(words) > 2 or (order is not None and order not in CHAIN_ORDERS):
            raise SweepError(f"{path}: [sweep] chain = {text}: give one [grid] axis, optionally followed by "
                             f"asc or desc (default: the order of its values as written)")
        try:
            key = full_key(words[0])
        except SweepError:
            key = words[0]
        axes = [k for k, _ in self.grid]
        if key not in axes:
            raise SweepError(f"{path}: [sweep] chain = {text}: '{words[0]}' is not a [grid] axis "
                             f"(axes: {', '.join(axes) or 'none'})")
        if any(k == START_FROM for k, _ in self.fixed + self.grid):
            raise SweepError(f"{path}: {START_FROM} is set by the chain (each point starts from the one "
                             "before it); remove it from [set]/[grid] or remove [sweep] chain")
        if order:
            try:
                [float(v) for v in dict(self.grid)[key]]
            except ValueError:
                raise SweepError(f"{path}: [sweep] chain = {text}: {order} needs numeric values of "
                                 f"{key}, got {', '.join(dict(self.grid)[key])}") from None
        return key, order

    @staticmethod
    def _read(path):
        if path.endswith(".toml"):
            if tomllib is None:
                raise SweepError("TOML sweep files need Python >= 3.11 (tomllib)")
            try:
                with open(path, "rb") as f:
                    data = tomllib.load(f)
            except tomllib.TOMLDecodeError as e:
                raise SweepError(f"{path}: {e}") from None
            out = {}
            for sec, body in data.items():
                if not isinstance(body, dict):
                    raise SweepError(f"{path}: top-level key '{sec}' is not a table")
                flat = {}
                for k, v in body.items():  # [set] contact.mu_p = 0.4 parses as nested tables
                    if isinstance(v, dict):
                        for k2, v2 in v.items():
                            flat[f"{k}.{k2}"] = v2
                    else:
                        flat[k] = v
                out[sec] = flat
            return out
        cp = configparser.ConfigParser(interpolation=None, inline_comment_prefixes=(";", "#"))
        cp.optionxform = str  # keys are case-sensitive (J)
        try:
            with open(path) as f:
                cp.read_file(f)
        except configparser.Error as e:
            raise SweepError(f"{path}: {e}") from None
        return {s: dict(cp.items(s)) for s in cp.sections()}

    # ------------------------------------------------------------------ points
    def points(self):
        """[{index, name, params, chain, link, previous}], params: full key -> value string (grid
        values only); chain: its chain's number, link: its place in the chain, previous: the index
        of the point it starts from (None for the first of a chain)."""
        keys = [k for k, _ in self.grid]
        pts = []
        for i, combo in enumerate(itertools.product(*[v for _, v in self.grid])):
            params = dict(zip(keys, combo))
            parts = [f"{SHORT.get(k, k.split('.')[-1])}{v}" for k, v in params.items()]
            name = re.sub(r"[^A-Za-z0-9._+-]", "_", "_".join(parts)) or "point"
            pts.append({"index": i, "name": f"p{i:03d}_{name}" if parts else "p000", "params": params,
                        "chain": i, "link": 0, "previous": None})
        if self.chain:
            values = dict(self.grid)[self.chain]
            if self.chain_order:
                values = sorted(values, key=float, reverse=self.chain_order == "desc")
            chains = {}  # the other axes' values -> points, in order of the first point
            for p in pts:
                rest = tuple(v for k, v in p["params"].items() if k != self.chain)
                chains.setdefault(rest, []).append(p)
            for c, members in enumerate(chains.values()):
                members.sort(key=lambda p: values.index(p["params"][self.chain]))
                for k, p in enumerate(members):
                    p.update(chain=c, link=k, previous=members[k - 1]["index"] if k else None)
        return pts

    def overrides(self, params, mode=None, gamma0=None, previous=None):
        """--set list for a point: [set] keys, grid values, start_from the previous point of its
        chain (its directory name), derived run.strain."""
        sets = list(self.fixed) + list(params.items())
        if previous:
            sets.append((START_FROM, start_from_path(previous)))
        keys = {k for k, _ in sets}
        if "run.strain" not in keys and (self.measure_strain or self.measure_periods):
            strain = self.measure_strain or 0.0
            if mode == "oscillatory" and self.measure_periods:
                strain = max(strain, self.measure_periods * 4 * float(gamma0))
            sets.append(("run.strain", _value_str(float(strain))))
        return [f"{k}={v}" for k, v in sets] + ["output.dir=."]


def start_from_path(previous_dir):
    """system.start_from of a chained point: relative to its own directory (see the module doc)."""
    return f"../{previous_dir}/checkpoint.h5"


def _print_config(base, sets):
    cmd = [shearcell_bin()] + ([base] if base else [])
    for s in sets:
        cmd += ["--set", s]
    cmd.append("--print-config")
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    except OSError as e:
        raise SweepError(f"cannot run the simulator {cmd[0]} ({e.strerror}): build it with `make` in the "
                         "checkout, or name it with SHEARCELL_BIN=PATH or put it on the PATH") from None
    if p.returncode != 0:
        raise SweepError(f"bin/shearcell refused the configuration {' '.join(sets)}:\n{p.stderr.strip()}")
    return p.stdout


def parse_ini_text(text):
    cp = configparser.ConfigParser(interpolation=None)
    cp.optionxform = str
    cp.read_string(text)
    return {f"{s}.{k}": v for s in cp.sections() for k, v in cp.items(s)}


def expand(sweep, out=None):
    """Write OUT/<point>/config.ini for every point, OUT/sweep.json, points.txt and chains.txt.

    Idempotent: an existing point whose config.ini differs from the one the
    sweep file gives now is an error (the sweep file changed under finished
    runs); remove that directory or use another OUT."""
    out = os.path.abspath(out or sweep.out)
    os.makedirs(os.path.join(out, "slurm-logs"), exist_ok=True)  # sbatch --output needs it to exist
    pts = sweep.points()

    def make(p):
        prev = pts[p["previous"]]["name"] if p["previous"] is not None else None
        mode = gamma0 = None
        if sweep.measure_strain or sweep.measure_periods:  # run.strain from the point's mode and gamma0
            mode, gamma0 = _mode_gamma0(sweep, p, prev)
        sets = sweep.overrides(p["params"], mode, gamma0, previous=prev)
        return sets, _print_config(sweep.base, sets)

    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, os.cpu_count() or 1)) as ex:
        made = list(ex.map(make, pts))
    for p, (sets, cfg) in zip(pts, made):
        d = os.path.join(out, p["name"])
        path = os.path.join(d, CONFIG_NAME)
        if os.path.exists(path):
            with open(path) as f:
                old = f.read()
            if old != cfg and not _same_config(old, cfg, sets):
                raise SweepError(f"{path} exists with another configuration than the sweep file now gives; "
                                 "remove that point directory (or choose another --out) to re-expand")
            continue  # kept as it is: the configuration its run was given
        os.makedirs(d, exist_ok=True)
        _atomic_write(path, cfg)
        _atomic_write(os.path.join(d, "point.json"),
                      json.dumps({"sweep": sweep.name, "index": p["index"], "name": p["name"],
                                  "params": p["params"], **_chain_fields(p, pts), "overrides": sets},
                                 indent=1) + "\n")
    flat_all = [parse_ini_text(cfg) for _, cfg in made]
    manifest = {
        "schema": "shearcell-sweep",
        "schema_version": 1,
        "name": sweep.name,
        "description": sweep.description,
        "source": sweep.path,
        "base": sweep.base,
        "ranks": sweep.ranks,
        "grid": [{"key": k, "values": v} for k, v in sweep.grid],
        "set": dict(sweep.fixed),
        "slurm": sweep.slurm,
        "chain": {"axis": sweep.chain, "order": sweep.chain_order or "as written"} if sweep.chain else None,
        "points": [{"index": p["index"], "name": p["name"], "dir": p["name"], "params": p["params"],
                    **_chain_fields(p, pts), "config": {k: f[k] for k in COST_KEYS if k in f}}
                   for p, f in zip(pts, flat_all)],
    }
    _atomic_write(os.path.join(out, MANIFEST), json.dumps(manifest, indent=1) + "\n")
    _atomic_write(os.path.join(out, POINTS_TXT), "".join(p["name"] + "\n" for p in pts))
    write_chains_txt(out, manifest["points"])
    ext = ".toml" if sweep.path.endswith(".toml") else ".ini"
    shutil.copyfile(sweep.path, os.path.join(out, "sweep" + ext))
    return SweepDir(out)


def _mode_gamma0(sweep, p, prev):
    """shear.mode and shear.gamma0 of a point: from [set] and [grid] when given there, else from
    bin/shearcell (base file and defaults) with run.strain left out and run.equilibrate off, so a
    window that only the derived run.strain makes long enough is not refused before it is derived."""
    given = dict(sweep.fixed)
    given.update(p["params"])
    mode = given.get("shear.mode")
    if mode is not None and (mode != "oscillatory" or "shear.gamma0" in given):
        return mode, given.get("shear.gamma0", "0")
    sets = [s for s in sweep.overrides(p["params"], previous=prev) if not s.startswith("run.strain=")]
    flat = parse_ini_text(_print_config(sweep.base, sets + ["run.equilibrate=false"]))
    return flat["shear.mode"], flat["shear.gamma0"]


def _same_value(a, b):
    if a == b:
        return True
    try:
        return float(a) == float(b)
    except (TypeError, ValueError):
        return False


def _same_config(old, new, sets):
    """True when config.ini text `old` differs from `new` only in how a number is written or by
    keys that a newer bin/shearcell prints and the sweep does not set (so they are at their
    defaults, which keep the old behaviour): a sweep expanded before a key existed, or before
    run.strain was written by the binary instead of the sweep tool, resumes from its sweep file."""
    a, b = parse_ini_text(old), parse_ini_text(new)
    given = {s.split("=", 1)[0] for s in sets}
    return all(_same_value(b.get(k), v) for k, v in a.items()) and not (set(b) - set(a)) & given


def _chain_fields(p, pts):
    prev = p["previous"]
    return {"chain": p["chain"], "link": p["link"], "previous": prev,
            "start_from": start_from_path(pts[prev]["name"]) if prev is not None else None}


def chains(points):
    """Chains of a manifest's points: [[point, ...] in chain order], numbered as in sweep.json
    (a manifest written before chains existed: every point alone)."""
    out = {}
    for p in points:
        out.setdefault(p.get("chain", p["index"]), []).append(p)
    return [sorted(c, key=lambda p: p.get("link", 0)) for _, c in sorted(out.items())]


def write_chains_txt(out, points):
    """OUT/chains.txt: line c+1 = the directories of chain c, in chain order (the SLURM script's input)."""
    _atomic_write(os.path.join(out, CHAINS_TXT), "".join(" ".join(p["dir"] for p in c) + "\n"
                                                         for c in chains(points)))


COST_KEYS = ("system.n_discs", "system.length_x", "shear.mode", "shear.J", "shear.gamma0", "contact.mu_p",
             "contact.kn_over_P", "fluid.phi0", "integrator.scheme", "integrator.dt_over_t0", "run.pre_strain",
             "run.strain", "system.seed", START_FROM, "run.equilibrate", EQ_CAP, "run.sample_strain")


def _atomic_write(path, text):
    tmp = f"{path}.tmp.{os.getpid()}"
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


class SweepDir:
    """An expanded sweep directory (holds sweep.json)."""

    def __init__(self, path):
        self.path = os.path.abspath(path)
        mpath = os.path.join(self.path, MANIFEST)
        if not os.path.isfile(mpath):
            raise SweepError(f"'{path}' is not an expanded sweep directory (no {MANIFEST}); "
                             "run `shearcell-sweep expand SWEEP_FILE` first")
        with open(mpath) as f:
            self.manifest = json.load(f)
        if self.manifest.get("schema") != "shearcell-sweep":
            raise SweepError(f"{mpath}: not a shearcell-sweep manifest")
        self.name = self.manifest["name"]
        self.ranks = int(self.manifest.get("ranks", 1))
        self.slurm = self.manifest.get("slurm", {})
        self.points = self.manifest["points"]
        for p in self.points:
            p["path"] = os.path.join(self.path, p["dir"])
        self.chains = chains(self.points)

    def previous(self, p):
        """The point p starts from (None: first of its chain, or no chain)."""
        i = p.get("previous")
        return self.points[i] if i is not None else None

    def select(self, only=None):
        if not only:
            return list(self.points)
        sel = []
        for i in only:
            if not 0 <= i < len(self.points):
                raise SweepError(f"point index {i} out of range 0..{len(self.points) - 1}")
            sel.append(self.points[i])
        return sel


def resolve(arg, out=None, expand_file=True):
    """SWEEP argument -> SweepDir: a sweep directory, or a sweep file (expanded when expand_file)."""
    if os.path.isdir(arg):
        return SweepDir(arg)
    sweep = Sweep(arg)
    target = os.path.abspath(out or sweep.out)
    if expand_file:
        return expand(sweep, target)
    return SweepDir(target)
