"""`extract`: the small record of a run (summary JSON + last periods CSV)."""

import csv
import json

import h5py
import numpy as np
import pytest

from h5synth import write_run
from helpers import cli

SPP = 60


def _sweep_files(d, walls=(100.0, 50.5), ranks=(1, 2)):
    (d / "point.json").write_text(json.dumps({"sweep": "quick", "index": 3, "name": d.name}))
    with open(d / "attempts.jsonl", "w") as fh:
        for w, r in zip(walls, ranks):
            fh.write(json.dumps({"wall_s": w, "ranks": r, "exit_status": 0, "particle_steps_per_s": 1.5e7}) + "\n")
        fh.write("not json\n")


def _run_record(d, *runs):
    """run-record.txt as shearcell writes it: (start, ranks, end, exit, wall_s) per run, the
    first a start and the others restarts."""
    lines = []
    for i, (start, ranks, end, rc, wall) in enumerate(runs):
        lines.append(f"{'restart' if i else 'start'} {start} host=h ranks={ranks} pid={i + 1} version=0.1.0 "
                     f"revision=x cwd=/ cmd: shearcell\n")
        lines.append(f"end {end} exit={rc} wall_s={wall:.3f}\n")
    (d / "run-record.txt").write_text("".join(lines))


def test_extract_oscillatory_fields_and_size(tmp_path):
    run = tmp_path / "p003_g10"

    def fields(s):
        return {"H": 30.0 + 0.05 * np.sin(7 * s["theta"])}

    write_run(run, gamma0=10.0, J=3.8e-3, periods=3, samples_per_period=SPP, n_discs=500, fields=fields,
              attrs={"equilibrate": np.int32(1), "equilibrated": np.int32(1), "equilibration_strain": 12.5,
                     "start_from": "../p002/checkpoint.h5", "start_from_strain": 30.0})
    _sweep_files(run)
    small = tmp_path / "small"
    p = cli("extract", run, "-o", small)
    assert p.returncode == 0, p.stderr
    name = "mu0.4_g10_J0.0038_N500"
    j, c = small / f"{name}.json", small / f"{name}.ts.csv"
    assert p.stdout.split() == [str(j), str(c)]
    rec = json.loads(j.read_text())
    # the summary --json, whole
    s = json.loads(cli("summary", run, "--json").stdout)
    for k in ("J_prime", "eta_abs", "eta_prime", "eta_dprime", "mu_abs", "mu_prime", "mu_dprime", "phi", "Z",
              "Z_s", "chi_s", "steady_state", "steady_state_reason", "steady_checks", "harmonics", "n_periods",
              "strain_used", "notes"):
        assert rec[k] == s[k], k
    for k in ("xi", "xi_prime", "fn", "ft", "fn_prime", "ft_prime", "theta_edges"):
        assert rec["fabric"][k] == s["fabric"][k] and len(rec["fabric"][k]) >= 36, k
    assert rec["extract"]["name"] == name and rec["extract"]["sweep"] == "quick"
    assert rec["extract"]["point"] == "p003_g10"
    assert rec["samples_per_period"] == SPP
    eq = rec["equilibration"]
    assert eq["strain"] == 12.5 and eq["attrs"]["equilibrated"] == 1 and eq["attrs"]["equilibrate"] == 1
    assert eq["start_from"]["start_from_strain"] == 30.0
    # pre-shear: one period of 40 absolute strain at gamma_0 = 10
    assert rec["pre_strain"] == pytest.approx(40.0, rel=1e-6)
    assert rec["cost"] == {"source": "attempts.jsonl", "n_attempts": 2, "wall_s": 150.5, "cpu_s": 201.0,
                           "particle_steps_per_s": 1.5e7}
    # the last 2 whole periods of the window, every sample
    rows = list(csv.reader(c.open()))
    assert rows[0] == ["time", "gamma", "gdot", "strain_abs", "sigma_xy", "P", "phi", "Z", "H"]
    assert len(rows) - 1 == 2 * SPP == rec["timeseries_csv"]["rows"]
    with h5py.File(run / "timeseries.h5") as f:
        t, H = f["time"][()], f["H"][()]
    got = np.array([[float(v) for v in r] for r in rows[1:]])
    np.testing.assert_allclose(got[:, 0], t[-2 * SPP:], rtol=1e-9)
    np.testing.assert_allclose(got[:, 8], H[-2 * SPP:], rtol=1e-9)
    # gamma_0 = 10 at 60 samples per period: a few tens of kB in all
    assert j.stat().st_size + c.stat().st_size < 40_000


def test_extract_steady_last_strain_and_run_record_cost(tmp_path):
    run = tmp_path / "st"
    write_run(run, "steady", J=2e-3, samples=1500, sample_strain=0.01)
    _run_record(run, ("2026-01-01T00:00:00Z", 2, "2026-01-01T00:01:00Z", 75, 60.0),
                ("2026-01-01T00:02:00Z", 1, "2026-01-01T00:03:00Z", 0, 40.0))
    small = tmp_path / "small"
    assert cli("extract", run, "-o", small, "--name", "dir").returncode == 0
    rec = json.loads((small / "st.json").read_text())
    assert rec["mode"] == "steady" and rec["mu"] == pytest.approx(0.3)
    assert rec["cost"]["source"] == "run-record.txt"
    assert rec["cost"]["wall_s"] == pytest.approx(100.0) and rec["cost"]["cpu_s"] == pytest.approx(160.0)
    assert rec["equilibration"]["attrs"] is None and rec["equilibration"]["strain"] is None
    rows = list(csv.reader((small / "st.ts.csv").open()))[1:]
    s = np.array([float(r[3]) for r in rows])
    assert len(rows) == 100 and s[-1] - s[0] == pytest.approx(0.99)   # the last 1 strain


def test_cost_counts_runs_by_hand(tmp_path):
    # a point run by the sweep tool and then continued by hand (a longer window): the hand run,
    # in run-record.txt only, is added to the attempts; the tool's own run is not counted twice
    run = tmp_path / "p022"
    write_run(run, gamma0=10.0, J=1.2e-3, periods=3, samples_per_period=SPP, n_discs=500)
    (run / "attempts.jsonl").write_text(json.dumps({"start": "2026-01-01T00:00:00+00:00", "wall_s": 60.5,
                                                    "ranks": 1, "particle_steps_per_s": 4e7}) + "\n")
    _run_record(run, ("2026-01-01T00:00:01Z", 1, "2026-01-01T00:01:00Z", 0, 60.0),
                ("2026-01-02T00:00:00Z", 2, "2026-01-02T00:10:00Z", 0, 600.0))
    small = tmp_path / "small"
    assert cli("extract", run, "-o", small, "--name", "dir").returncode == 0
    cost = json.loads((small / "p022.json").read_text())["cost"]
    assert cost == {"source": "attempts.jsonl + run-record.txt", "n_attempts": 2, "wall_s": 660.5,
                    "cpu_s": 1260.5, "particle_steps_per_s": 4e7}


def test_extract_never_overwrites_another_runs_record(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    write_run(a, periods=3, gamma0=0.33)
    write_run(b, periods=3, gamma0=0.33, seed=5)
    small = tmp_path / "small"
    assert cli("extract", a, "-o", small).returncode == 0
    assert cli("extract", a, "-o", small).returncode == 0          # the same run: refreshed
    p = cli("extract", b, "-o", small)                               # same parameters, other run
    assert p.returncode == 2 and "already holds the record of another run" in p.stderr
    assert json.loads((small / "mu0.4_g0.33_J0.001_N1000.json").read_text())["extract"]["point"] == "a"
    p = cli("extract", a, b, "-o", tmp_path / "s2")
    assert p.returncode == 2 and "both give the name" in p.stderr
    assert cli("extract", b, "-o", small, "--force").returncode == 0
    assert json.loads((small / "mu0.4_g0.33_J0.001_N1000.json").read_text())["extract"]["point"] == "b"


def test_extract_bad_run(tmp_path):
    (tmp_path / "empty").mkdir()
    p = cli("extract", tmp_path / "empty", "-o", tmp_path / "small")
    assert p.returncode == 2 and "no timeseries.h5" in p.stderr
    write_run(tmp_path / "ok", periods=2)
    p = cli("extract", tmp_path / "empty", tmp_path / "ok", "-o", tmp_path / "small", "--skip-bad")
    assert p.returncode == 0 and "skipped" in p.stderr and len(p.stdout.split()) == 2


def test_scheme_in_the_summary_and_the_stable_name(tmp_path):
    """integrator.scheme from the run's configuration: the summary says it, and the stable name of
    a lubricated run starts with lub_, so that the two schemes' records of one (mu_p, J, N) do not
    share a name; a configuration without the key is the engine's default, overdamped."""
    runs = {}
    for name, config in (("od", None), ("lub", "[integrator]\nscheme = lubrication\n")):
        runs[name] = tmp_path / name
        write_run(runs[name], "steady", J=2e-3, samples=1500, sample_strain=0.01,
                  attrs={"config": config} if config else None)
    small = tmp_path / "small"
    p = cli("extract", runs["od"], runs["lub"], "-o", small)
    assert p.returncode == 0, p.stderr
    od = json.loads((small / "mu0.4_steady_J0.002_N1000.json").read_text())
    lub = json.loads((small / "lub_mu0.4_steady_J0.002_N1000.json").read_text())
    assert (od["scheme"], lub["scheme"]) == ("overdamped", "lubrication")


def test_solver_iterations_from_the_log(tmp_path):
    """A lubricated run's record keeps the CG iterations bin/shearcell printed at the end of each
    run (shearcell.log, every run and restart); without such a line the field is null."""
    run = tmp_path / "lub"
    write_run(run, "steady", J=2e-3, samples=1500, sample_strain=0.01,
              attrs={"config": "[integrator]\nscheme = lubrication\n"})
    (run / "shearcell.log").write_text(
        "shearcell: lubrication solver: 5.81 CG iterations per step (mean), 18 at most\n"
        "particle-steps/s: 6e6\n"
        "shearcell: lubrication solver: 5.24 CG iterations per step (mean), 12 at most\n")
    plain = tmp_path / "od"
    write_run(plain, "steady", J=2e-3, samples=1500, sample_strain=0.01)
    small = tmp_path / "small"
    assert cli("extract", run, plain, "-o", small, "--name", "dir").returncode == 0
    assert json.loads((small / "lub.json").read_text())["solver"] == {"cg_per_step": [5.81, 5.24], "cg_max": 18}
    assert json.loads((small / "od.json").read_text())["solver"] is None
