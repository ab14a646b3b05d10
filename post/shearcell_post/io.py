"""Reading and validating ``timeseries.h5`` (docs/hdf5-schema.md) and run tables.

Everything that can go wrong with the input raises :class:`BadInput` with a
message meant for the user; the CLI turns it into exit code 2.
"""

from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import dataclass, field

import numpy as np

# The file layout comes from the C tables (include/h5_schema.h) through
# `shearcell --print-schema`, which the build writes to schema.json beside this
# module (tests/python/test_schema.py checks that they and the files agree).
# What the analysis needs is decided here.
with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "schema.json")) as _fh:
    SCHEMA = json.load(_fh)
_TS = SCHEMA["files"]["timeseries"]
SCHEMA_NAME = _TS["schema"]
SCHEMA_VERSION = _TS["version"]
FILE_NAME = _TS["file"]

# root attributes every file has, and their kinds (str, int, float)
ROOT_ATTRS = {a["name"]: a["kind"] for a in _TS["attributes"] if not a["optional"]}
# attributes the analysis cannot do without (others only warn when missing)
REQUIRED_ATTRS = (
    "schema", "schema_version", "mode", "J", "gamma0", "omega", "gdot0",
    "mu_p", "n_discs", "samples_per_period", "sample_strain", "n_fabric_bins",
)
FABRIC_EDGES = "fabric_theta_edges"
# 1-D datasets the analysis needs
NEEDED_SERIES = ("time", "gamma", "gdot", "strain_abs", "measuring", "sigma_xy", "P", "phi", "Z", "Z_s", "H")
# 1-D datasets: (units, needed by the analysis)
SERIES = {d["name"]: (d["units"], d["name"] in NEEDED_SERIES) for d in _TS["datasets"]
          if d["cols"] == 0 and not d["optional"] and not d["once"]}
# per-sample fabric rows (n_fabric_bins columns): units
FABRIC = {d["name"]: d["units"] for d in _TS["datasets"] if d["cols"] == "n_fabric_bins"}

# quantities that must be finite in the analysed window
FINITE_REQUIRED = ("time", "gamma", "gdot", "sigma_xy", "P", "phi", "Z", "Z_s", "H")


class BadInput(Exception):
    """The input cannot be analysed; the message says why."""


@dataclass
class Run:
    """One run's file, its root attributes and its datasets (all rows)."""

    path: str
    attrs: dict
    data: dict
    notes: list = field(default_factory=list)

    @property
    def mode(self) -> str:
        return self.attrs["mode"]

    def config(self, key: str, default=None):
        """'section.name' of the run's configuration (the root attribute config, every key as
        INI); default when the file has no config or the key is not in it."""
        import configparser
        cp = configparser.ConfigParser(interpolation=None)
        try:
            cp.read_string(self.attrs.get("config") or "")
        except configparser.Error:
            return default
        section, _, name = key.partition(".")
        return cp.get(section, name, fallback=default)

    @property
    def name(self) -> str:
        d = os.path.dirname(os.path.abspath(self.path))
        return os.path.basename(d) or d


def _norm_attr(value):
    """HDF5 attribute -> python scalar/str (fixed or variable length strings,
    0-d or 1-element arrays)."""
    if isinstance(value, np.ndarray):
        if value.size != 1:
            return value
        value = value.reshape(-1)[0]
    if isinstance(value, (bytes, np.bytes_)):
        return value.decode("utf-8", errors="replace").rstrip("\x00")
    if isinstance(value, np.generic):
        return value.item()
    return value


def _check_kind(name, value, kind, path):
    if kind == "str":
        if not isinstance(value, str):
            raise BadInput(f"{path}: root attribute '{name}' should be a string, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise BadInput(f"{path}: root attribute '{name}' should be a number, got {value!r}")
    if kind == "int":
        if not float(value).is_integer():
            raise BadInput(f"{path}: root attribute '{name}' should be an integer, got {value!r}")
        return int(value)
    value = float(value)
    if not math.isfinite(value):
        raise BadInput(f"{path}: root attribute '{name}' is not finite ({value!r})")
    return value


def find_file(run: str) -> str:
    """RUN_DIR (containing timeseries.h5) or the .h5 file itself -> file path."""
    if os.path.isdir(run):
        path = os.path.join(run, FILE_NAME)
        if not os.path.isfile(path):
            raise BadInput(f"{run}: no {FILE_NAME} in this run directory")
        return path
    if os.path.isfile(run):
        return run
    raise BadInput(f"{run}: no such run directory or file")


def read_run(run: str) -> Run:
    """Open, validate and load one run. Raises BadInput on any problem."""
    import h5py  # imported here so that `--help` stays fast

    path = find_file(run)
    notes = []
    try:
        with h5py.File(path, "r") as f:
            raw = {k: _norm_attr(v) for k, v in f.attrs.items()}
            if "schema" not in raw:
                raise BadInput(f"{path}: no 'schema' root attribute; not a {SCHEMA_NAME} file")
            if raw["schema"] != SCHEMA_NAME:
                raise BadInput(f"{path}: unknown schema {raw['schema']!r} (expected {SCHEMA_NAME!r})")
            if "schema_version" not in raw:
                raise BadInput(f"{path}: no 'schema_version' root attribute")
            version = raw["schema_version"]
            if isinstance(version, (int, float)) and not isinstance(version, bool) and version == SCHEMA_VERSION:
                pass
            else:
                raise BadInput(
                    f"{path}: unsupported schema_version {version!r} of {SCHEMA_NAME} "
                    f"(this tool reads version {SCHEMA_VERSION})")
            attrs = {}
            for name, kind in ROOT_ATTRS.items():
                if name not in raw:
                    if name in REQUIRED_ATTRS:
                        raise BadInput(f"{path}: missing root attribute '{name}'")
                    notes.append(f"missing root attribute '{name}' (not needed)")
                    continue
                attrs[name] = _check_kind(name, raw[name], kind, path)
            if attrs["mode"] not in ("steady", "oscillatory"):
                raise BadInput(f"{path}: unknown mode {attrs['mode']!r} (expected 'steady' or 'oscillatory')")

            data = {}
            for name, (_units, needed) in SERIES.items():
                if name not in f:
                    if needed:
                        raise BadInput(f"{path}: missing dataset '{name}'")
                    notes.append(f"missing dataset '{name}' (not needed)")
                    continue
                arr = f[name][()]
                if arr.ndim != 1:
                    raise BadInput(f"{path}: dataset '{name}' should be 1-D, has shape {arr.shape}")
                data[name] = np.asarray(arr, dtype=np.int8 if name == "measuring" else np.float64)
            nbins = attrs["n_fabric_bins"]
            have_fabric = nbins > 0 and all(k in f for k in FABRIC) and FABRIC_EDGES in f
            if nbins > 0 and not have_fabric:
                notes.append("fabric datasets missing; no fabric analysis")
            if have_fabric:
                for name in FABRIC:
                    arr = np.asarray(f[name][()], dtype=np.float64)
                    if arr.ndim != 2 or arr.shape[1] != nbins:
                        raise BadInput(f"{path}: dataset '{name}' should have shape (n, {nbins}), has {arr.shape}")
                    data[name] = arr
                edges = np.asarray(f[FABRIC_EDGES][()], dtype=np.float64)
                if edges.shape != (nbins + 1,):
                    raise BadInput(f"{path}: '{FABRIC_EDGES}' should have shape ({nbins + 1},), has {edges.shape}")
                if not np.all(np.diff(edges) > 0):
                    raise BadInput(f"{path}: '{FABRIC_EDGES}' is not increasing")
                data[FABRIC_EDGES] = edges
    except BadInput:
        raise
    except (OSError, KeyError, ValueError, RuntimeError, TypeError) as exc:
        raise BadInput(f"{path}: cannot read as HDF5 (truncated or corrupt file?): {exc}") from None

    # rows: datasets grow together; a killed run may leave them unequal
    lengths = {k: v.shape[0] for k, v in data.items() if k != FABRIC_EDGES}
    n = min(lengths.values())
    if max(lengths.values()) != n:
        notes.append(f"datasets have unequal lengths {sorted(set(lengths.values()))} "
                     f"(killed run?); using the first {n} rows common to all")
        for k in lengths:
            data[k] = data[k][:n]
    if n == 0:
        raise BadInput(f"{path}: the file holds no samples")
    return Run(path=path, attrs=attrs, data=data, notes=notes)


# ---------------------------------------------------------------- tables

def _fmt(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if not math.isfinite(value) else repr(value)
    return str(value)


def _parse(text: str):
    if text == "":
        return None
    low = text.lower()
    if low == "true":
        return True
    if low == "false":
        return False
    try:
        if low.lstrip("+-").isdigit():
            return int(text)
        return float(text)
    except ValueError:
        return text


def write_table(rows, columns, fh) -> None:
    w = csv.writer(fh, lineterminator="\n")
    w.writerow(columns)
    for row in rows:
        w.writerow([_fmt(row.get(c)) for c in columns])


def read_table(path: str):
    """CSV written by `table` -> list of dicts (numbers, booleans, None)."""
    if not os.path.isfile(path):
        raise BadInput(f"{path}: no such table file")
    try:
        with open(path, newline="") as fh:
            reader = csv.DictReader(fh)
            if reader.fieldnames is None:
                raise BadInput(f"{path}: empty table")
            rows = [{k: _parse(v if v is not None else "") for k, v in r.items()} for r in reader]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise BadInput(f"{path}: cannot read table: {exc}") from None
    required = {"mode", "mu_p", "gamma0"}
    missing = required - set(reader.fieldnames)
    if missing:
        raise BadInput(f"{path}: not a shearcell-post table (missing columns {sorted(missing)})")
    return rows
