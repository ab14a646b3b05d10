"""Snapshots: every dataset of docs/hdf5-schema.md with its name, shape,
dtype and units; rows sorted by global id; the XDMF sidecar parses and
points at datasets that exist with the declared dimensions."""
import os
import subprocess
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.path.join(REPO, "bin", "shearcell")

DISCS = {  # name: (columns or None, dtype kind, units)
    "gid": (None, "i", "1"),
    "position": (2, "f", "d"),
    "velocity": (2, "f", "d P_ext/eta_f"),
    "angular_velocity": (None, "f", "P_ext/eta_f"),
    "diameter": (None, "f", "d"),
    "wall": (None, "i", "1"),
}
CONTACTS = {
    "pairs": (2, "i", "1"),
    "normal_force": (None, "f", "P_ext d"),
    "tangential_force": (None, "f", "P_ext d"),
    "sliding": (None, "i", "1"),
}
HEADER = ["schema", "schema_version", "code_version", "code_revision", "config", "index", "time",
          "step", "strain", "gamma", "gdot", "phase", "length_x", "y_bottom", "y_top", "H",
          "X_bottom", "X_top", "n_discs", "n_wall_bottom", "n_wall_top", "n_total", "n_contacts"]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    if not os.access(BIN, os.X_OK):
        pytest.skip("bin/shearcell is not built")
    out = tmp_path_factory.mktemp("snap") / "run"
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1", OMPI_MCA_btl="self,vader",
               OMPI_MCA_btl_vader_single_copy_mechanism="none")
    cmd = ["mpirun", "--oversubscribe", "-np", "2", BIN,
           "--set", "system.n_discs=250", "--set", "system.length_x=16",
           "--set", "run.progress_seconds=0", "--set", "shear.mode=steady", "--set", "shear.J=0.05",
           "--set", "run.pre_strain=0.01", "--set", "run.strain=0.03", "--set", "run.sample_strain=0.005",
           "--set", "output.snapshot_strain=0.01", "--set", "output.contacts=true",
           "--set", f"output.dir={out}"]
    if os.geteuid() == 0:
        cmd.insert(1, "--allow-run-as-root")
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "snapshots:" in r.stderr
    return out


def snapshots(run_dir):
    names = sorted(p for p in os.listdir(run_dir) if p.startswith("snapshot_") and p.endswith(".h5"))
    assert len(names) >= 3, names
    return [os.path.join(run_dir, n) for n in names]


def test_header_and_datasets(run_dir):
    for path in snapshots(run_dir):
        with h5py.File(path, "r") as f:
            for k in HEADER:
                assert k in f.attrs, (path, k)
            assert f.attrs["schema"] == b"shearcell-snapshot" or f.attrs["schema"] == "shearcell-snapshot"
            assert int(f.attrs["schema_version"]) == 1
            n_total = int(f.attrs["n_total"])
            N = int(f.attrs["n_discs"])
            assert N == 250
            assert n_total == N + int(f.attrs["n_wall_bottom"]) + int(f.attrs["n_wall_top"])
            assert np.isclose(f.attrs["H"], f.attrs["y_top"] - f.attrs["y_bottom"])
            for group, spec, rows in (("discs", DISCS, n_total), ("contacts", CONTACTS, int(f.attrs["n_contacts"]))):
                assert sorted(f[group]) == sorted(spec), (group, list(f[group]))
                for name, (cols, kind, units) in spec.items():
                    ds = f[group][name]
                    assert ds.shape == ((rows,) if cols is None else (rows, cols)), (name, ds.shape)
                    assert ds.dtype.kind == kind, (name, ds.dtype)
                    u = ds.attrs["units"]
                    assert (u.decode() if isinstance(u, bytes) else u) == units, (name, u)
                    assert len(ds.attrs["description"]) > 10
                    assert "checksum" in ds.attrs
            d = f["discs"]
            assert np.array_equal(d["gid"][()], np.arange(n_total))  # sorted by id, rank-count free
            x = d["position"][:, 0]
            assert np.all((x >= 0) & (x < f.attrs["length_x"]))
            wall = d["wall"][()]
            assert np.all(wall[:N] == 0) and np.all(wall[N:N + int(f.attrs["n_wall_bottom"])] == 1)
            assert np.all(wall[N + int(f.attrs["n_wall_bottom"]):] == 2)
            y = d["position"][:, 1]
            assert np.all(y[N:][wall[N:] == 1] == f.attrs["y_bottom"])
            assert np.all(d["angular_velocity"][N:] == 0)
            p = f["contacts/pairs"][()]
            assert np.all(p[:, 0] < p[:, 1]) and np.all(p[:, 0] < N)
            order = np.lexsort((p[:, 1], p[:, 0]))
            assert np.array_equal(order, np.arange(len(p)))
            assert np.all(f["contacts/normal_force"][()] > 0)
            assert set(np.unique(f["contacts/sliding"][()])) <= {0, 1}


def test_snapshot_times_follow_strain(run_dir):
    strains = []
    for path in snapshots(run_dir):
        with h5py.File(path, "r") as f:
            strains.append(float(f.attrs["strain"]))
            assert int(os.path.basename(path)[9:15]) == int(f.attrs["index"])
    assert np.all(np.diff(strains) > 0)
    assert np.allclose(np.diff(strains), 0.01, rtol=0.6)


def test_xdmf_points_at_existing_datasets(run_dir):
    tree = ET.parse(os.path.join(run_dir, "snapshots.xdmf"))
    root = tree.getroot()
    assert root.tag == "Xdmf"
    coll = root.find("Domain/Grid")
    assert coll.get("GridType") == "Collection" and coll.get("CollectionType") == "Temporal"
    grids = coll.findall("Grid")
    assert len(grids) == len(snapshots(run_dir))
    times = [float(g.find("Time").get("Value")) for g in grids]
    assert times == sorted(times)
    for g in grids:
        topo = g.find("Topology")
        assert topo.get("TopologyType") == "Polyvertex"
        # explicit connectivity (vertex i = row i): without it ParaView's Xdmf3 reader makes no cells
        conn = topo.find("DataItem")
        assert conn is not None and conn.text.strip().endswith(":/discs/gid"), ET.tostring(topo)
        assert g.find("Geometry").get("GeometryType") == "XY"
        names = {a.get("Name") for a in g.findall("Attribute")}
        assert {"diameter", "velocity", "angular_velocity", "gid", "wall"} <= names
        for item in g.iter("DataItem"):
            assert item.get("Format") == "HDF"
            fname, dset = item.text.strip().split(":")
            with h5py.File(os.path.join(run_dir, fname), "r") as f:
                assert dset in f, dset
                dims = tuple(int(v) for v in item.get("Dimensions").split())
                assert f[dset].shape == dims, (dset, dims)
                assert int(topo.get("NumberOfElements")) == f[dset].shape[0]
                assert int(item.get("Precision")) == f[dset].dtype.itemsize


def test_schema_documented():
    doc = open(os.path.join(REPO, "docs", "hdf5-schema.md")).read()
    assert "shearcell-snapshot" in doc and "shearcell-checkpoint" in doc
    for name in list(DISCS) + list(CONTACTS):
        assert f"`{name}`" in doc, name
