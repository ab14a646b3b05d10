"""shearcell-sweep: expansion, the resumable local queue (interrupt + resume), gather,
the SLURM job-array script (bash -n, a stand-in sbatch, one task run with stand-in
srun/scontrol through SIGTERM -> 75 -> requeue -> restart), the cost estimate.

Needs bin/shearcell (make all); tiny runs (250 discs, ~1-2 s each)."""

import csv
import json
import os
import signal
import subprocess
import sys
import time

import h5py
import pytest

from helpers import POST, REPO

SWEEP_BIN = os.path.join(REPO, "bin", "shearcell-sweep")
SHEARCELL = os.path.join(REPO, "bin", "shearcell")
RUN = os.path.join(REPO, "run")
pytestmark = pytest.mark.skipif(not os.access(SHEARCELL, os.X_OK), reason="bin/shearcell not built (make all)")

TINY = """\
[sweep]
name = tiny
out = {out}
ranks = 1

[grid]
mu_p = 0.4, 0
J = 0.1, 0.05

[set]
system.n_discs = 200
system.length_x = 16
shear.mode = steady
run.pre_strain = 0.02
run.strain = {strain}
run.sample_strain = 0.005
run.progress_seconds = 0
output.snapshot_strain = 0

[slurm]
time = 01:30:00
signal_lead = 150
"""


def sweep_cli(*args, env=None, **kw):
    e = dict(os.environ, PYTHONPATH=POST, MPLBACKEND="Agg", OMPI_ALLOW_RUN_AS_ROOT="1",
             OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    e.update(env or {})
    return subprocess.run([sys.executable, "-m", "shearcell_sweep", *map(str, args)], capture_output=True,
                          text=True, env=e, timeout=120, **kw)


def write_sweep(tmp_path, strain=0.3, name="tiny.ini"):
    out = tmp_path / "out"
    f = tmp_path / name
    f.write_text(TINY.format(out=out, strain=strain))
    return f, out


def run_json(d):
    return json.loads((d / "run.json").read_text())


def attempts(d):
    return [json.loads(line) for line in (d / "attempts.jsonl").read_text().splitlines()]


def wait_for(cond, seconds, what):
    t = time.time() + seconds
    while time.time() < t:
        if cond():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def interrupt(cmd, env, ready, what, seconds=20, settle=0.2):
    """Start cmd, wait until ready(), give it `settle` s, SIGTERM it; -> (exit code, output)."""
    q = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    try:
        wait_for(ready, seconds, what)
        time.sleep(settle)
        q.send_signal(signal.SIGTERM)
        o, _ = q.communicate(timeout=30)
    finally:
        if q.poll() is None:
            q.kill()
    return q.returncode, o


def n_rows(d):
    with h5py.File(d / "timeseries.h5", "r") as f:
        return len(f["strain_abs"]) if "strain_abs" in f else len(f[list(f.keys())[0]])


def test_expand_points_and_configs(tmp_path):
    f, out = write_sweep(tmp_path)
    p = sweep_cli("expand", f)
    assert p.returncode == 0, p.stderr
    m = json.loads((out / "sweep.json").read_text())
    names = [q["name"] for q in m["points"]]
    assert names == ["p000_mu0.4_J0.1", "p001_mu0.4_J0.05", "p002_mu0_J0.1", "p003_mu0_J0.05"]
    assert (out / "points.txt").read_text().split() == names
    cfg = (out / names[3] / "config.ini").read_text()
    assert "mu_p = 0" in cfg and "J = 0.05" in cfg and "n_discs = 200" in cfg and "dir = ." in cfg
    assert "mode = steady" in cfg
    # idempotent; a changed sweep file under existing points is refused
    assert sweep_cli("expand", f).returncode == 0
    f.write_text(f.read_text().replace("n_discs = 200", "n_discs = 210"))
    p = sweep_cli("expand", f)
    assert p.returncode == 2 and "another configuration" in p.stderr


def test_bad_sweep_files(tmp_path):
    f, _ = write_sweep(tmp_path)
    f.write_text(f.read_text().replace("[set]", "[set]\nsystem.nonsense = 3"))
    p = sweep_cli("expand", f)
    assert p.returncode == 2 and "nonsense" in p.stderr
    g = tmp_path / "g.ini"
    g.write_text("[sweep]\nname = x\n[grid]\nfoo = 1\n")
    p = sweep_cli("expand", g)
    assert p.returncode == 2 and "not a configuration key" in p.stderr
    h = tmp_path / "h.ini"
    h.write_text("[sweep]\nname = x\n[set]\noutput.dir = here\n")
    assert sweep_cli("expand", h).returncode == 2


def test_toml_sweep_file(tmp_path):
    f = tmp_path / "osc.toml"
    f.write_text(f"""
[sweep]
name = "osc"
out = "{tmp_path / 'osc'}"
measure_strain = 0.2
measure_periods = 2

[grid]
gamma0 = [0.1, 1.0]
J = [0.05]
seed = [1, 2]

[set]
"system.n_discs" = 250
"system.length_x" = 16
"shear.mode" = "oscillatory"
""")
    p = sweep_cli("expand", f)
    assert p.returncode == 0, p.stderr
    m = json.loads((tmp_path / "osc" / "sweep.json").read_text())
    assert [q["name"] for q in m["points"]] == ["p000_g0.1_J0.05_s1", "p001_g0.1_J0.05_s2",
                                                "p002_g1_J0.05_s1", "p003_g1_J0.05_s2"]
    # run.strain = max(measure_strain, measure_periods * 4 gamma0)
    assert float(m["points"][0]["config"]["run.strain"]) == pytest.approx(0.8)
    assert float(m["points"][2]["config"]["run.strain"]) == pytest.approx(8.0)
    p = sweep_cli("cost", tmp_path / "osc", "--speed", "1e7")
    assert p.returncode == 0 and "4 point(s)" in p.stdout, p.stderr


def test_local_queue_interrupt_resume_gather(tmp_path):
    f, out = write_sweep(tmp_path, strain=0.3)
    env = dict(os.environ, PYTHONPATH=POST, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    log = open(tmp_path / "queue1.log", "w")
    q = subprocess.Popen([SWEEP_BIN, "run", f, "--jobs", "1"], stdout=log, stderr=subprocess.STDOUT, env=env)
    p0, p1 = out / "p000_mu0.4_J0.1", out / "p001_mu0.4_J0.05"
    try:
        wait_for(lambda: (p0 / "run.json").exists() and run_json(p0)["state"] == "done", 40, "point 0 done")
        wait_for(lambda: (p1 / "shearcell.log").exists() and b"packing ready" in (p1 / "shearcell.log").read_bytes(),
                 30, "point 1 running")
        q.send_signal(signal.SIGTERM)  # the queue forwards it: point 1 checkpoints and exits 75
        rc = q.wait(timeout=60)
    finally:
        if q.poll() is None:
            q.kill()
        log.close()
    text = (tmp_path / "queue1.log").read_text()
    assert rc == 75, text
    r1 = run_json(p1)
    assert r1["state"] == "checkpointed" and r1["exit_status"] == 75, text
    assert (p1 / "checkpoint.h5").exists()
    st = json.loads(sweep_cli("status", out, "--json").stdout)
    assert [s["state"] for s in st] == ["done", "checkpointed", "pending", "pending"]

    # resume: point 0 skipped, point 1 restarted from its checkpoint, 2 and 3 run
    p = subprocess.run([SWEEP_BIN, "run", f, "--jobs", "2"], capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "p000_mu0.4_J0.1: done, skipped" in p.stdout
    a1 = attempts(p1)
    assert [a["exit_status"] for a in a1] == [75, 0]
    assert a1[1]["restart"] and "--restart" in a1[1]["command"]
    assert a1[1]["command"][a1[1]["command"].index("--restart") + 1] == str(p1 / "checkpoint.h5")
    assert len(attempts(p0)) == 1
    for d in sorted(out.glob("p00*")):
        r = run_json(d)
        assert r["state"] == "done" and r["exit_status"] == 0
        la = r["last_attempt"]
        for k in ("command", "host", "ranks", "wall_s", "code_version", "start", "end"):
            assert la[k] not in (None, ""), k
        assert la["code_version"].startswith("shearcell ")
    # bin/shearcell's own record: start, end exit=75, restart, end exit=0
    rec = [line.split()[0] + (" " + line.split()[2] if line.startswith("end") else "")
           for line in (p1 / "run-record.txt").read_text().splitlines()]
    assert rec == ["start", "end exit=75", "restart", "end exit=0"], rec
    # the restarted point has the whole time series, like the uninterrupted ones
    assert n_rows(p1) == n_rows(p0)
    # a third call has nothing to do
    p = subprocess.run([SWEEP_BIN, "run", f], capture_output=True, text=True, env=env, timeout=60)
    assert p.returncode == 0 and p.stdout.count("skipped") == 4

    g = subprocess.run([SWEEP_BIN, "gather", out, "--block-strain", "0.05", "--format", "png"],
                       capture_output=True, text=True, env=env, timeout=120)
    assert g.returncode == 0, g.stdout + g.stderr
    res = out / "results"
    rows = list(csv.DictReader(open(res / "table.csv")))
    assert len(rows) == 4 and {r["mu_p"] for r in rows} == {"0.4", "0.0"}
    fit = json.loads((res / "fit.json").read_text())
    assert "groups" in fit and "excluded" in fit
    assert list((res / "figures").glob("runs_mu_J.png"))
    rep = json.loads((res / "gather.json").read_text())
    assert len(rep["runs"]) == 4 and rep["not_finished"] == []
    assert [s["step"] for s in rep["steps"]] == ["table", "fit", "plot"]


def test_queue_signal_before_checkpoint_is_not_a_failure(tmp_path):
    """A run killed by the forwarded SIGTERM before it could checkpoint (here a stand-in binary
    that just sleeps) is recorded 'interrupted', not failed: the next queue runs it again."""
    f, out = write_sweep(tmp_path)
    assert sweep_cli("expand", f).returncode == 0
    fake = tmp_path / "fake-shearcell"
    fake.write_text('#!/bin/sh\ncase "$1" in --version) echo "shearcell fake"; exit 0;; esac\nexec sleep 30\n')
    fake.chmod(0o755)
    env = dict(os.environ, PYTHONPATH=POST, SHEARCELL_BIN=str(fake))
    d = out / "p002_mu0_J0.1"
    rc, o = interrupt([sys.executable, "-m", "shearcell_sweep", "run", out, "--only", "2", "-j", "1"], env,
                      lambda: (d / "run.json").exists(), "the point to start")
    assert rc == 75, o
    r = run_json(d)
    assert r["state"] == "interrupted" and r["exit_status"] == -signal.SIGTERM, r
    st = json.loads(sweep_cli("status", out, "--json").stdout)
    assert st[2]["state"] == "pending"


FAKE_SBATCH = r"""#!/bin/bash
# stand-in sbatch: checks the script's #SBATCH options and the command line
set -u
log=$FAKE_LOG
script=${@: -1}
echo "ARGS $*" >> "$log"
[[ -f $script ]] || { echo "no script" >&2; exit 1; }
bash -n "$script" || exit 1
array=$(sed -n 's/^#SBATCH --array=//p' "$script")
for a in "$@"; do [[ $a == --array=* ]] && array=${a#--array=}; done
[[ $array == "$WANT_ARRAY" ]] || { echo "array '$array' != '$WANT_ARRAY'" >&2; exit 1; }
grep -q '^#SBATCH --time=01:30:00$' "$script" || { echo "no --time" >&2; exit 1; }
grep -q '^#SBATCH --signal=B:TERM@150$' "$script" || { echo "no --signal" >&2; exit 1; }
grep -q '^#SBATCH --requeue$' "$script" || { echo "no --requeue" >&2; exit 1; }
echo "12345"
"""


def _fake_bin(tmp_path, name, text):
    d = tmp_path / "fakebin"
    d.mkdir(exist_ok=True)
    p = d / name
    p.write_text(text)
    p.chmod(0o755)
    return d


def test_slurm_script_and_fake_sbatch(tmp_path):
    f, out = write_sweep(tmp_path)
    fb = _fake_bin(tmp_path, "sbatch", FAKE_SBATCH)
    env = {"PATH": f"{fb}:{os.environ['PATH']}", "FAKE_LOG": str(tmp_path / "sbatch.log"), "WANT_ARRAY": "0-3"}
    p = sweep_cli("slurm", f, "--submit", env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "12345" in p.stdout
    script = out / "tiny.sbatch"
    assert subprocess.run(["bash", "-n", script]).returncode == 0
    text = script.read_text()
    for s in ("#SBATCH --array=0-3", "#SBATCH --ntasks=1", "--restart", "scontrol requeue", "checkpoint.h5",
              "trap 'forward TERM' TERM", "kill -USR1"):
        assert s in text, s
    # resubmission of the unfinished points only
    (out / "p001_mu0.4_J0.05" / "run.json").write_text('{"state": "done"}')
    env["WANT_ARRAY"] = "0,2-3"
    p = sweep_cli("slurm", out, "--submit", "--unfinished", env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "--array=0,2-3" in (tmp_path / "sbatch.log").read_text()
    # a wrong array range is caught by the stand-in
    env["WANT_ARRAY"] = "0-4"
    assert sweep_cli("slurm", f, "--submit", env=env).returncode == 1


FAKE_SRUN = """#!/bin/bash
# stand-in srun: drop srun options, run the command (signals reach it through exec)
while [[ $1 == -* ]]; do shift; done
exec "$@"
"""
FAKE_SCONTROL = """#!/bin/bash
echo "$*" >> "$FAKE_LOG"
"""


def test_slurm_task_sigterm_requeue_restart(tmp_path):
    """One array task run by bash with stand-in srun and scontrol: SIGTERM to the batch shell ->
    forwarded, checkpoint, exit 75, `scontrol requeue JOB_TASK`; the requeued task restarts."""
    f, out = write_sweep(tmp_path, strain=0.6)
    assert sweep_cli("slurm", f).returncode == 0
    script = out / "tiny.sbatch"
    fb = _fake_bin(tmp_path, "srun", FAKE_SRUN)
    _fake_bin(tmp_path, "scontrol", FAKE_SCONTROL)
    env = dict(os.environ, PATH=f"{fb}:{os.environ['PATH']}", FAKE_LOG=str(tmp_path / "scontrol.log"),
               SLURM_ARRAY_TASK_ID="1", SLURM_ARRAY_JOB_ID="777", SLURM_JOB_ID="778", SLURM_NTASKS="1")
    d = out / "p001_mu0.4_J0.05"
    job = subprocess.Popen(["bash", script], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env, text=True)
    try:
        wait_for(lambda: (d / "shearcell.log").exists() and "packing ready" in (d / "shearcell.log").read_text(),
                 30, "the task's run")
        job.send_signal(signal.SIGTERM)
        o, _ = job.communicate(timeout=60)
    finally:
        if job.poll() is None:
            job.kill()
    assert job.returncode == 0, o  # requeued: the task itself ends cleanly
    assert "exit 75 (checkpointed)" in o, o
    assert (tmp_path / "scontrol.log").read_text().split() == ["requeue", "777_1"]
    r = run_json(d)
    assert r["state"] == "checkpointed" and r["exit_status"] == 75
    a = r["last_attempt"]
    assert a["signal_forwarded"] == "USR1" and a["scheduler"] == "slurm" and a["slurm_array_task_id"] == 1
    assert a["host"] and a["ranks"] == 1 and a["code_version"].startswith("shearcell")

    p = subprocess.run(["bash", script], capture_output=True, text=True, env=env, timeout=60)
    assert p.returncode == 0, p.stdout + p.stderr
    at = attempts(d)
    assert [x["exit_status"] for x in at] == [75, 0] and at[1]["restart"] and "--restart" in at[1]["command"]
    assert run_json(d)["state"] == "done" and run_json(d)["n_attempts"] == 2
    # a done task exits at once
    p = subprocess.run(["bash", script], capture_output=True, text=True, env=env, timeout=30)
    assert p.returncode == 0 and "is done" in p.stdout
    # the sweep tool reads the records the script wrote
    st = json.loads(sweep_cli("status", out, "--json").stdout)
    assert st[1]["state"] == "done" and st[0]["state"] == "pending"


def test_example_sweeps(tmp_path):
    from shearcell_sweep.spec import Sweep  # post/ is on sys.path (conftest.py)
    sizes = {}
    for f in sorted(os.listdir(os.path.join(RUN, "sweeps"))):
        if f.endswith((".ini", ".toml")):
            sizes[f] = len(Sweep(os.path.join(RUN, "sweeps", f)).points())
    assert sizes["steady.ini"] == 14 and sizes["oscillatory.ini"] == 35
    g0 = {p["params"]["shear.gamma0"] for p in Sweep(os.path.join(RUN, "sweeps", "oscillatory.ini")).points()}
    assert g0 == {"10", "3.3", "1", "0.33", "0.1", "0.033", "0.0033"}
    # the small ones are expanded for real (every point validated by bin/shearcell --print-config)
    for f in ("demo.ini",):
        p = sweep_cli("cost", os.path.join(RUN, "sweeps", f), "--out", tmp_path / f, "-q")
        assert p.returncode == 0 and "core-h" in p.stdout, p.stderr


def test_kept_slurm_example_is_current():
    """run/slurm/steady.sbatch is what `shearcell-sweep slurm --relative` writes (up to date and code line)."""
    path = os.path.join(RUN, "slurm", "steady.sbatch")
    text = open(path).read()
    assert subprocess.run(["bash", "-n", path]).returncode == 0
    for s in ("#SBATCH --array=0-13", "#SBATCH --time=04:00:00", "#SBATCH --signal=B:TERM@120",
              "#SBATCH --requeue", 'SWEEP_DIR=${SWEEP_DIR:-"$SUBMIT_DIR/sweeps/steady"}',
              '"$SWEEP_DIR/chains.txt"', "skips its done points"):
        assert s in text, s
    # a warning signal that comes before the first point (short limits, requeued tasks) is trapped
    assert text.index("trap 'forward TERM' TERM") < text.index("version=$(")


def test_a_run_keeps_the_queues_autogroup_nice(tmp_path):
    """A run starts in a session of its own, whose autogroup the kernel starts at nice 0: the
    queue writes its own value into the run's (a fake /proc here; the real one below)."""
    from shearcell_sweep.local import inherit_autogroup
    (tmp_path / "self").mkdir()
    (tmp_path / "4242").mkdir()
    (tmp_path / "self" / "autogroup").write_text("/autogroup-17 nice 10\n")
    (tmp_path / "4242" / "autogroup").write_text("/autogroup-18 nice 0\n")
    assert inherit_autogroup(4242, proc=str(tmp_path)) == 10
    assert (tmp_path / "4242" / "autogroup").read_text() == "10"
    (tmp_path / "self" / "autogroup").write_text("/autogroup-17 nice 0\n")
    (tmp_path / "4242" / "autogroup").write_text("untouched")
    assert inherit_autogroup(4242, proc=str(tmp_path)) is None  # nothing to keep
    assert (tmp_path / "4242" / "autogroup").read_text() == "untouched"
    assert inherit_autogroup(1, proc=str(tmp_path / "absent")) is None


@pytest.mark.skipif(not os.access("/proc/self/autogroup", os.W_OK), reason="no writable autogroup here")
def test_a_run_keeps_the_queues_autogroup_nice_on_this_kernel():
    code = (
        "import subprocess, sys\n"
        "try:\n"
        "    with open('/proc/self/autogroup', 'w') as f:\n"
        "        f.write('7')\n"
        "except OSError:\n"
        "    print('cannot set'); sys.exit(0)\n"
        "from shearcell_sweep.local import inherit_autogroup\n"
        "p = subprocess.Popen(['sleep', '5'], start_new_session=True)\n"
        "print(open(f'/proc/{p.pid}/autogroup').read().split()[-1], inherit_autogroup(p.pid),"
        " open(f'/proc/{p.pid}/autogroup').read().split()[-1])\n"
        "p.kill()\n")
    env = dict(os.environ, PYTHONPATH=os.path.join(REPO, "post"))
    # a session of its own, so that its '7' does not lower the tests' own autogroup
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, start_new_session=True)
    if out.stdout.strip() == "cannot set":
        pytest.skip("this kernel refuses to set an autogroup's nice here")
    assert out.stdout.split() == ["0", "7", "7"]  # a new session starts at 0; the queue's 7 is kept


def test_cost_predicts_the_time_series_rows_and_bytes(tmp_path):
    """cost's time-series size (rows from the strain and the sampling, bytes a row from the schema)
    against the file a real run writes: an oscillatory point without run.equilibrate, so least = most."""
    from shearcell_sweep.cli import timeseries_rows_and_bytes
    from shearcell_sweep.spec import parse_ini_text
    from shearcell_post.io import SCHEMA
    f = tmp_path / "osc1.ini"
    f.write_text(f"""[sweep]
name = osc1
out = {tmp_path / 'out'}
ranks = 1
measure_strain = 0.4

[grid]
gamma0 = 0.1
J = 0.05

[set]
system.n_discs = 200
system.length_x = 16
shear.mode = oscillatory
run.pre_strain = 0.2
run.samples_per_period = 24
run.progress_seconds = 0
output.snapshot_strain = 0
""")
    p = sweep_cli("run", f, "--jobs", "1")
    assert p.returncode == 0, p.stdout + p.stderr
    d = tmp_path / "out" / "p000_g0.1_J0.05"
    (rows, rows_hi), (size, size_hi) = timeseries_rows_and_bytes(parse_ini_text((d / "config.ini").read_text()))
    assert rows == rows_hi and size == size_hi
    with h5py.File(d / "timeseries.h5", "r") as h:
        n = len(h["time"])
        once = {c["name"] for c in SCHEMA["files"]["timeseries"]["datasets"] if c["once"]}
        assert once == {"fabric_theta_edges"}  # the schema marks the bin edges as written once
        written = sum(h[k].size * h[k].dtype.itemsize for k in h if k not in once)
    assert rows == n == 12 + 24  # half a period of pre-shear (0.2 of 0.4 a period) and one period
    assert size == written
    p = sweep_cli("cost", tmp_path / "out", "--speed", "1e7")
    assert p.returncode == 0 and f"time series {size / 1e6:.3g} MB" in p.stdout, p.stdout + p.stderr


def test_cost_prices_lubrication_apart(tmp_path):
    """cost prices an integrator.scheme = lubrication point at --lubrication-speed, by default
    --speed / LUBRICATION_COST_RATIO, and a scheme-1 point of the same strain at --speed."""
    from shearcell_sweep.cli import LUBRICATION_COST_RATIO
    f = tmp_path / "schemes.ini"
    f.write_text(f"""[sweep]
name = schemes
out = {tmp_path / 'out'}
ranks = 1
measure_strain = 1

[grid]
integrator.scheme = overdamped, lubrication
J = 0.01

[set]
system.n_discs = 200
system.length_x = 16
run.pre_strain = 1
""")

    def seconds(*speeds):
        p = sweep_cli("cost", f, *speeds)
        assert p.returncode == 0, p.stdout + p.stderr
        rows = [line.split("steps")[1].split("time series")[0].strip() for line in p.stdout.splitlines()
                if line.lstrip().startswith("[")]
        return [float(r.split()[0]) * {"s": 1, "min": 60, "h": 3600}[r.split()[1]] for r in rows]

    od, lub = seconds("--speed", "1e6")
    assert lub / od == pytest.approx(LUBRICATION_COST_RATIO, rel=0.02)
    od2, lub2 = seconds("--speed", "1e6", "--lubrication-speed", "5e5")
    assert od2 == pytest.approx(od) and lub2 / od2 == pytest.approx(2.0, rel=0.02)
