"""The HDF5 schema is described once, in the C tables (include/h5_schema.h):
`shearcell --print-schema` prints it, post/shearcell_post/schema.json (which
the Python reader uses) must be that output, and the files a run writes must
hold exactly the datasets, types, shapes, units, descriptions and root
attributes it lists, for every file kind."""
import json
import os
import re
import subprocess

import h5py
import numpy as np
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.path.join(REPO, "bin", "shearcell")
SCHEMA_JSON = os.path.join(REPO, "post", "shearcell_post", "schema.json")
needs_bin = pytest.mark.skipif(not os.access(BIN, os.X_OK), reason="bin/shearcell is not built")
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1", OMPI_MCA_btl="self,vader",
           OMPI_MCA_btl_vader_single_copy_mechanism="none")
KIND = {"f64": "f", "i64": "i", "i8": "i"}
SIZE = {"f64": 8, "i64": 8, "i8": 1}


def load_schema():
    with open(SCHEMA_JSON) as f:
        return json.load(f)


@needs_bin
def test_packaged_schema_is_the_binarys():
    out = subprocess.run([BIN, "--print-schema"], capture_output=True, text=True, env=ENV, timeout=60)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == load_schema(), "post/shearcell_post/schema.json is stale: run make"


def test_python_reader_takes_the_schema():
    from shearcell_post import io
    ts = load_schema()["files"]["timeseries"]
    assert (io.SCHEMA_NAME, io.SCHEMA_VERSION) == (ts["schema"], ts["version"])
    names = {d["name"]: d for d in ts["datasets"]}
    for name, (units, _needed) in io.SERIES.items():
        assert names[name]["units"] == units and names[name]["cols"] == 0
    assert set(io.FABRIC) == {n for n, d in names.items() if d["cols"] == "n_fabric_bins"}
    assert set(io.ROOT_ATTRS) == {a["name"] for a in ts["attributes"] if not a["optional"]}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    if not os.access(BIN, os.X_OK):
        pytest.skip("bin/shearcell is not built")
    out = tmp_path_factory.mktemp("schema") / "run"
    cmd = ["mpirun", "--oversubscribe", "-np", "2", BIN,
           "--set", "system.n_discs=250", "--set", "system.length_x=16", "--set", "run.progress_seconds=0",
           "--set", "shear.gamma0=0.05", "--set", "shear.J=0.05", "--set", "run.pre_strain=0.1",
           "--set", "run.strain=0.2", "--set", "output.snapshot_strain=0.05", "--set", "output.contacts=true",
           "--set", "diagnostics.all=true", "--set", f"output.dir={out}"]
    if os.geteuid() == 0:
        cmd.insert(1, "--allow-run-as-root")
    r = subprocess.run(cmd, capture_output=True, text=True, env=ENV, timeout=300)
    assert r.returncode == 0, r.stderr
    return out


def pattern(path):
    """A path as the schema names it: snapshot numbers as NNNNNN."""
    return re.sub(r"_\d{6}", "_NNNNNN", path)


def check_file(path, spec, n_fabric_bins=None):
    with h5py.File(path, "r") as f:
        attrs = set(f.attrs)
        listed = {a["name"]: a for a in spec["attributes"]}
        assert attrs <= set(listed), f"{path}: attributes not in the schema: {attrs - set(listed)}"
        missing = {n for n, a in listed.items() if not a["optional"]} - attrs
        assert not missing, f"{path}: attributes of the schema missing: {missing}"
        for name in attrs:
            v = f.attrs[name]
            kind = listed[name]["kind"]
            if kind == "str":
                assert isinstance(v, (str, bytes, np.bytes_)), (name, v)
            else:
                assert np.asarray(v).dtype.kind == ("i" if kind == "int" else "f"), (name, v)
        assert f.attrs["schema"] in (spec["schema"], spec["schema"].encode())
        assert f.attrs["schema_version"] == spec["version"]
        found = {}
        f.visititems(lambda n, o: found.__setitem__(pattern(n), o) if isinstance(o, h5py.Dataset) else None)
        datasets = {d["name"]: d for d in spec["datasets"]}
        assert set(found) <= set(datasets), f"{path}: datasets not in the schema: {set(found) - set(datasets)}"
        for name, ds in found.items():
            d = datasets[name]
            assert ds.dtype.kind == KIND[d["type"]] and ds.dtype.itemsize == SIZE[d["type"]], (name, ds.dtype)
            cols = n_fabric_bins if d["cols"] == "n_fabric_bins" else d["cols"]
            if cols != "shaped":
                assert ds.shape[1:] == ((cols,) if cols else ()), (name, ds.shape)
            assert ds.attrs["units"] in (d["units"], d["units"].encode()), name
            assert ds.attrs["description"] in (d["description"], d["description"].encode()), name
        return set(found)


def test_every_file_kind_matches_the_schema(run_dir):
    files = load_schema()["files"]
    with h5py.File(run_dir / "timeseries.h5") as f:
        nb = int(f.attrs["n_fabric_bins"])
    seen = check_file(run_dir / "timeseries.h5", files["timeseries"], nb)
    assert {"psi6_global", "fabric_count", "sigma_xy", "measuring"} <= seen
    snaps = sorted(p for p in os.listdir(run_dir) if p.startswith("snapshot_") and p.endswith(".h5"))
    assert len(snaps) >= 3
    seen = check_file(run_dir / snaps[-1], files["snapshot"])
    assert seen == {d["name"] for d in files["snapshot"]["datasets"]}  # contacts on: every one
    seen = check_file(run_dir / "checkpoint.h5", files["checkpoint"])
    assert {"discs/position", "history/xi", "walls/y", "snapshots/index"} <= seen
    seen = check_file(run_dir / "diagnostics.h5", files["diagnostics"])
    assert {"periods/eta_prime", "structure/kx", "structure/snapshot_NNNNNN/S_k",
            "structure/phase_average/S_k"} <= seen


def test_docs_name_every_dataset():
    """docs/hdf5-schema.md and docs/checkpoint.md explain the files in prose
    tables; every dataset of the schema must appear there (in backticks), so
    a new one cannot go undocumented."""
    text = ""
    for doc in ("hdf5-schema.md", "checkpoint.md"):
        with open(os.path.join(REPO, "docs", doc)) as f:
            text += f.read()
    missing = []
    for kind, spec in load_schema()["files"].items():
        for d in spec["datasets"]:
            leaf = d["name"].split("/")[-1]
            if f"`{leaf}`" not in text and f"`{d['name']}`" not in text and f"`/{d['name']}`" not in text \
                    and f"/{leaf}`" not in text:
                missing.append(f"{kind}: {d['name']}")
    assert not missing, f"datasets the docs do not name: {missing}"
