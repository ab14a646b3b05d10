"""shearcell-sweep chains ([sweep] chain = AXIS): expansion (start_from of every point, chain
order, errors), the local queue's order (a point starts after the one before it; a failed point
blocks the rest of its chain; two chains side by side), --only, resumption, the SLURM script (one
task per chain, requeued mid-chain), and the cost estimate's range under run.equilibrate and the
measured cost.

Runs a stand-in binary (FAKE_SHEARCELL, a bash script, via SHEARCELL_BIN): seconds in all.  The tests at
the end run the real bin/shearcell once it knows system.start_from and run.equilibrate."""

import json
import os
import re
import subprocess
import sys

import h5py
import pytest

from helpers import POST, REPO
from shearcell_sweep.local import sweep_states  # post/ is on sys.path (conftest.py)
from shearcell_sweep.spec import SweepDir
from test_sweep import FAKE_SBATCH, FAKE_SCONTROL, FAKE_SRUN, _fake_bin, interrupt, sweep_cli

SHEARCELL = os.path.join(REPO, "bin", "shearcell")

FAKE_SHEARCELL = r'''#!/bin/bash
# Stand-in for bin/shearcell in the sweep-chain tests (SHEARCELL_BIN): fast, and it checks what a
# chained point needs.
#   --version                one version line
#   --print-config           an INI configuration from a few defaults and the --set arguments
#   CONFIG [--force] --set output.dir=D   a run; --restart D/checkpoint.h5 --set output.dir=D continues one
# A run appends JSON events to $FAKE_ORDER (start/restart/end/... with the point, its start_from,
# working directory and the time), writes stand-in run.ini and timeseries.h5 files at once, sleeps
# $FAKE_SLEEP s ($FAKE_SLOW_S for the points named in $FAKE_SLOW=NAME,...), then writes
# checkpoint.h5 holding 'final' and exits 0.  SIGTERM or SIGUSR1 meanwhile: checkpoint.h5 holding
# 'partial', exit 75.  $FAKE_FAIL=NAME,...: those points exit 1.  A point with system.start_from
# (relative to the working directory) refuses to start (exit 2) unless that file holds 'final',
# so running a chain out of order fails.
set -u
sets=() restart= print=
while (($#)); do
    case $1 in
    --version) echo "shearcell fake (revision fake)"; exit 0 ;;
    --set) sets+=("$2"); shift 2 ;;
    --restart) restart=$2; shift 2 ;;
    --print-config) print=1; shift ;;
    *) shift ;;
    esac
done
if [[ -n $print ]]; then
    declare -A cfg=([system.n_discs]=1000 [system.length_x]=32 [system.seed]=1 [contact.kn_over_P]=30000
        [contact.mu_p]=0.4 [fluid.phi0]=0.76 [shear.mode]=steady [shear.J]=0.02 [shear.gamma0]=0.5
        [integrator.dt_over_t0]=0.1 [run.pre_strain]=1 [run.strain]=4 [run.equilibrate]=false
        [run.pre_strain_max]=50 [output.dir]=shearcell-out)
    for s in "${sets[@]}"; do
        key=${s%%=*}
        case ${key%%.*} in system | contact | fluid | shear | integrator | run | output) ;;
        *) echo "fake shearcell: unknown section in --set $s" >&2; exit 2 ;; esac
        cfg[$key]=${s#*=}
    done
    for sec in system contact fluid shear integrator run output; do
        echo "[$sec]"
        for key in $(printf '%s\n' "${!cfg[@]}" | sort); do
            [[ $key == "$sec".* ]] && echo "${key#*.} = ${cfg[$key]}"
        done
        echo
    done
    exit 0
fi
for s in "${sets[@]}"; do [[ $s == output.dir=* ]] && d=${s#output.dir=}; done
name=${d##*/}
start_from=$(sed -n 's/^start_from = //p' "$d/config.ini")
event() { printf '{"event": "%s", "point": "%s", "t": %s, "start_from": "%s", "cwd": "%s"}\n' \
    "$1" "$name" "$(date +%s.%N)" "$start_from" "$PWD" >> "$FAKE_ORDER"; }
listed() { [[ ,$1, == *",$name,"* ]]; }
if [[ -n $restart ]]; then
    event restart
    if grep -q '^final' "$restart"; then echo "nothing to do: the run is complete"; exit 0; fi
else
    event start
    if [[ -n $start_from ]] && ! grep -qs '^final' "$start_from"; then
        echo "fake shearcell: system.start_from = $start_from: no final checkpoint there" >&2
        event refused; exit 2
    fi
fi
echo fake > "$d/run.ini"; echo fake > "$d/timeseries.h5"
stop() { kill "$pid" 2>/dev/null; echo "partial $name" > "$d/checkpoint.h5"; event checkpointed; exit 75; }
trap stop TERM USR1
echo "packing ready"
if listed "${FAKE_FAIL:-}"; then event failed; exit 1; fi
if listed "${FAKE_SLOW:-}"; then sleep "$FAKE_SLOW_S" & else sleep "${FAKE_SLEEP:-0.3}" & fi
pid=$!
wait "$pid"
trap '' TERM USR1
echo "final $name" > "$d/checkpoint.h5"
echo "particle-steps/s: 1.5e6"
event end
'''

CHAIN = """\
[sweep]
name = ch
out = {out}
ranks = 1
chain = {chain}

[grid]
{grid}

[set]
shear.mode = steady
run.pre_strain = 1
run.strain = 4
{extra}
[slurm]
time = 01:30:00
signal_lead = 150
"""
GRID = "mu_p = 0.4, 0\nJ = 0.1, 0.05, 0.02"
A = ["p000_mu0.4_J0.1", "p001_mu0.4_J0.05", "p002_mu0.4_J0.02"]  # chain 0
B = ["p003_mu0_J0.1", "p004_mu0_J0.05", "p005_mu0_J0.02"]  # chain 1


def fake_env(tmp_path, **kw):
    fake = tmp_path / "fake-shearcell"
    if not fake.exists():
        fake.write_text(FAKE_SHEARCELL)
        fake.chmod(0o755)
    env = {"SHEARCELL_BIN": str(fake), "FAKE_ORDER": str(tmp_path / "order.jsonl"), "FAKE_SLEEP": "0.3"}
    env.update({k: str(v) for k, v in kw.items()})
    return env


def write_chain(tmp_path, chain="J", grid=GRID, extra="", name="ch.ini"):
    out = tmp_path / "out"
    f = tmp_path / name
    f.write_text(CHAIN.format(out=out, chain=chain, grid=grid, extra=extra))
    return f, out


def events(tmp_path):
    path = tmp_path / "order.jsonl"
    return [json.loads(x) for x in path.read_text().splitlines()] if path.exists() else []


def started(tmp_path, name):
    return any(e["point"] == name for e in events(tmp_path))


def manifest(out):
    return json.loads((out / "sweep.json").read_text())


def states(out):
    """{point name: state} as `status` computes it (in this process: faster than the command)."""
    sd = SweepDir(out)
    st = sweep_states(sd)
    return {p["name"]: st[p["index"]] for p in sd.points}


def test_chain_expansion_start_from(tmp_path):
    env = fake_env(tmp_path)
    f, out = write_chain(tmp_path)
    p = sweep_cli("expand", f, env=env)
    assert p.returncode == 0, p.stderr
    m = manifest(out)
    pts = m["points"]
    assert [q["name"] for q in pts] == A + B
    assert m["chain"] == {"axis": "shear.J", "order": "as written"}
    assert [(q["chain"], q["link"], q["previous"]) for q in pts] == [
        (0, 0, None), (0, 1, 0), (0, 2, 1), (1, 0, None), (1, 1, 3), (1, 2, 4)]
    # start_from: the previous point's checkpoint, relative to the point's own directory
    for q in pts:
        cfg = (out / q["name"] / "config.ini").read_text()
        pj = json.loads((out / q["name"] / "point.json").read_text())
        if q["previous"] is None:
            assert "start_from" not in cfg and q["start_from"] is None
            assert not any(s.startswith("system.start_from=") for s in pj["overrides"])
        else:
            want = f"../{pts[q['previous']]['name']}/checkpoint.h5"
            assert f"start_from = {want}\n" in cfg and q["start_from"] == want
            assert f"system.start_from={want}" in pj["overrides"] and pj["previous"] == q["previous"]
            assert (out / q["name"] / want).resolve() == (out / pts[q["previous"]]["name"] / "checkpoint.h5")
    assert (out / "chains.txt").read_text() == " ".join(A) + "\n" + " ".join(B) + "\n"
    # idempotent (the relative start_from does not depend on where OUT is)
    assert sweep_cli("expand", f, env=env).returncode == 0


def test_chain_order_asc_desc_and_axis_first(tmp_path):
    env = fake_env(tmp_path)
    f, out = write_chain(tmp_path, chain="J asc")
    assert sweep_cli("expand", f, env=env).returncode == 0, "asc"
    pts = manifest(out)["points"]
    # J ascending: 0.02 (p002) first, then 0.05 (p001), then 0.1 (p000); indices stay as written
    assert [(q["index"], q["link"], q["previous"]) for q in pts[:3]] == [(0, 2, 1), (1, 1, 2), (2, 0, None)]
    assert (out / "chains.txt").read_text().split("\n")[0] == "p002_mu0.4_J0.02 p001_mu0.4_J0.05 p000_mu0.4_J0.1"
    # desc of values written descending = as written; the chain axis first in [grid]: chains interleave
    f, out = write_chain(tmp_path, chain="shear.J desc", grid="J = 0.1, 0.05\nmu_p = 0.4, 0", name="c2.ini")
    out2 = tmp_path / "out2"
    assert sweep_cli("expand", f, "--out", out2, env=env).returncode == 0
    pts = manifest(out2)["points"]
    assert [q["name"] for q in pts] == ["p000_J0.1_mu0.4", "p001_J0.1_mu0", "p002_J0.05_mu0.4", "p003_J0.05_mu0"]
    assert [(q["chain"], q["previous"]) for q in pts] == [(0, None), (1, None), (0, 0), (1, 1)]


@pytest.mark.parametrize("chain,extra,words", [
    ("gamma0", "", ["chain = gamma0", "'gamma0' is not a [grid] axis", "shear.J"]),
    ("foo", "", ["'foo' is not a [grid] axis"]),
    ("J sideways", "", ["chain = J sideways", "asc or desc"]),
    ("J", "system.start_from = /x/checkpoint.h5", ["system.start_from is set by the chain"]),
    ("shear.mode asc", "", ["asc needs numeric values of shear.mode"]),
])
def test_chain_errors(tmp_path, chain, extra, words):
    grid = GRID + ("\nshear.mode = steady, oscillatory" if "mode" in chain else "")
    f, out = write_chain(tmp_path, chain=chain, extra=extra,
                         grid=grid)
    if "mode" in chain:
        f.write_text(f.read_text().replace("shear.mode = steady\n", "", 1))
    p = sweep_cli("expand", f, env=fake_env(tmp_path))
    assert p.returncode == 2, p.stdout + p.stderr
    for w in words:
        assert w in p.stderr, (w, p.stderr)
    assert not (out / "sweep.json").exists()


def test_queue_chain_order_and_two_chains_at_once(tmp_path):
    env = fake_env(tmp_path)
    f, out = write_chain(tmp_path)
    p = sweep_cli("run", f, "-j", "2", env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    ev = events(tmp_path)
    assert not [e for e in ev if e["event"] == "refused"], ev
    t = {(e["point"], e["event"]): e["t"] for e in ev}
    for chain in (A, B):
        for a, b in zip(chain, chain[1:]):  # each point starts after the one before it ended
            assert t[(b, "start")] >= t[(a, "end")], (a, b)
    # the two chains ran side by side: B's first point started before A's first ended
    assert t[(B[0], "start")] < t[(A[0], "end")]
    # each started from its predecessor's final checkpoint, run in the point's own directory
    starts = {e["point"]: e for e in ev if e["event"] == "start"}
    assert starts[A[1]]["start_from"] == f"../{A[0]}/checkpoint.h5" and starts[A[0]]["start_from"] == ""
    assert starts[B[2]]["cwd"] == str(out / B[2])
    assert set(states(out).values()) == {"done"}
    assert "from [0] p000_mu0.4_J0.1" in p.stdout


def test_queue_failed_point_blocks_its_chain(tmp_path):
    env = fake_env(tmp_path, FAKE_FAIL=A[0])
    f, out = write_chain(tmp_path)
    p = sweep_cli("run", f, "-j", "2", env=env)
    assert p.returncode == 1, p.stdout + p.stderr
    started = [e["point"] for e in events(tmp_path) if e["event"] == "start"]
    assert A[1] not in started and A[2] not in started and set(B) <= set(started)
    assert f"[1] {A[1]}: blocked: [0] {A[0]} is failed" in p.stdout
    assert f"[2] {A[2]}: blocked: [1] {A[1]} is blocked" in p.stdout
    assert "2 point(s) blocked" in p.stdout
    st = states(out)
    assert [st[n] for n in A] == ["failed", "blocked", "blocked"] and {st[n] for n in B} == {"done"}
    text = sweep_cli("status", out, env=env).stdout
    assert "blocked" in text and "after [1]" in text
    js = json.loads(sweep_cli("status", out, "--json", env=env).stdout)
    assert [(s["state"], s["chain"], s["link"], s["previous"]) for s in js[:3]] == [
        ("failed", 0, 0, None), ("blocked", 0, 1, 0), ("blocked", 0, 2, 1)]
    # run again: still blocked, still exit 1, nothing runs
    n = len(events(tmp_path))
    p = sweep_cli("run", out, env=env)
    assert p.returncode == 1 and len(events(tmp_path)) == n, p.stdout
    # gather lists the failed and blocked points as not finished (stand-in shearcell-post)
    post = tmp_path / "fake-post"
    post.write_text("#!/bin/sh\n[ \"$1\" = fit ] && echo '{\"n_fits_ok\": 0}'\n"
                    "while [ $# -gt 0 ]; do [ \"$1\" = -o ] && mkdir -p \"$(dirname \"$2\")\" && : > \"$2\"; shift; done\n")
    post.chmod(0o755)
    g = sweep_cli("gather", out, env=dict(env, SHEARCELL_POST=str(post)))
    assert g.returncode == 0, g.stdout + g.stderr
    rep = json.loads((out / "results" / "gather.json").read_text())
    assert rep["runs"] == B and [(m["name"], m["state"]) for m in rep["not_finished"]] == [
        (A[0], "failed"), (A[1], "blocked"), (A[2], "blocked")]
    assert f"not finished: [1] {A[1]} (blocked)" in g.stderr
    # --retry-failed with the fault gone: the chain completes in order
    env.pop("FAKE_FAIL")
    p = sweep_cli("run", out, "--retry-failed", env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert set(states(out).values()) == {"done"}
    assert [e["point"] for e in events(tmp_path)[n:] if e["event"] == "start"] == A


def test_only_needs_the_predecessor(tmp_path):
    env = fake_env(tmp_path)
    f, out = write_chain(tmp_path)
    p = sweep_cli("run", f, "--only", "1", env=env)
    assert p.returncode == 2, p.stdout + p.stderr
    assert f"point [1] {A[1]} starts from [0] {A[0]}, which is pending" in p.stderr and "--only 0,1" in p.stderr
    assert events(tmp_path) == []
    p = sweep_cli("run", out, "--only", "0-1", env=env)  # with its predecessor: both, in order
    assert p.returncode == 0, p.stdout + p.stderr
    assert [e["point"] for e in events(tmp_path) if e["event"] == "start"] == A[:2]
    p = sweep_cli("run", out, "--only", "2", env=env)  # predecessor done now
    assert p.returncode == 0, p.stdout + p.stderr
    assert states(out)[A[2]] == "done" and states(out)[B[0]] == "pending"


def test_queue_interrupted_mid_chain_resumes(tmp_path):
    """SIGTERM to the queue while a chain's second point runs: it checkpoints; the next queue
    restarts it from its own checkpoint, then starts the third from the second's final state."""
    env = fake_env(tmp_path, FAKE_SLOW=A[1], FAKE_SLOW_S=30)
    f, out = write_chain(tmp_path, grid="mu_p = 0.4\nJ = 0.1, 0.05, 0.02")
    rc, o = interrupt([sys.executable, "-m", "shearcell_sweep", "run", f, "-j", "1"],
                      dict(os.environ, PYTHONPATH=POST, **env), lambda: started(tmp_path, A[1]), "point 1 to start")
    assert rc == 75, o
    assert [states(out)[n] for n in A] == ["done", "checkpointed", "pending"]
    env.pop("FAKE_SLOW")
    p = sweep_cli("run", out, env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    ev = [(e["point"], e["event"]) for e in events(tmp_path) if e["event"] in ("start", "restart", "refused")]
    assert ev == [(A[0], "start"), (A[1], "start"), (A[1], "restart"), (A[2], "start")]
    assert set(states(out).values()) == {"done"}


def test_max_points_follows_chain_positions(tmp_path):
    """--max-points takes every chain's first point before any second one."""
    env = fake_env(tmp_path)
    f, out = write_chain(tmp_path)
    p = sweep_cli("run", f, "--max-points", "3", "-j", "1", env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert [e["point"] for e in events(tmp_path) if e["event"] == "start"] == [A[0], B[0], A[1]]


def test_slurm_chain_script_requeue_mid_chain(tmp_path):
    """One array task per chain: --array=0-1; task 0 gets SIGTERM while its second point runs ->
    checkpoint, exit 75, `scontrol requeue JOB_0`, the task ends 0 with the third point untouched;
    the requeued task skips the done point, restarts the second from its checkpoint and runs the
    third from the second's final state.  A failing point ends its task with the rest not run."""
    env0 = fake_env(tmp_path, FAKE_SLOW=A[1], FAKE_SLOW_S=30)
    f, out = write_chain(tmp_path)
    fb = _fake_bin(tmp_path, "sbatch", FAKE_SBATCH)
    _fake_bin(tmp_path, "srun", FAKE_SRUN)
    _fake_bin(tmp_path, "scontrol", FAKE_SCONTROL)
    path = f"{fb}:{os.environ['PATH']}"
    p = sweep_cli("slurm", f, "--submit", env=dict(env0, PATH=path, FAKE_LOG=str(tmp_path / "sbatch.log"),
                                                  WANT_ARRAY="0-1"))
    assert p.returncode == 0, p.stdout + p.stderr
    assert "2 array task(s), one per chain of 6 points" in p.stdout
    script = out / "ch.sbatch"
    text = script.read_text()
    assert "#SBATCH --array=0-1\n" in text and "chains.txt" in text and "2 chain(s) of 3" in text

    env = dict(os.environ, PATH=path, FAKE_LOG=str(tmp_path / "scontrol.log"), SLURM_ARRAY_TASK_ID="0",
               SLURM_ARRAY_JOB_ID="777", SLURM_JOB_ID="778", SLURM_NTASKS="1", SHEARCELL=env0["SHEARCELL_BIN"],
               **env0)
    rc, o = interrupt(["bash", script], env, lambda: started(tmp_path, A[1]), "the chain's second point")
    assert rc == 0, o
    assert (tmp_path / "scontrol.log").read_text().split() == ["requeue", "777_0"]
    assert [states(out)[n] for n in A] == ["done", "checkpointed", "pending"], o
    r = json.loads((out / A[1] / "run.json").read_text())
    assert r["index"] == 1 and r["exit_status"] == 75 and r["last_attempt"]["signal_forwarded"] == "USR1"
    assert r["last_attempt"]["slurm_array_task_id"] == 0

    env.pop("FAKE_SLOW")  # the requeued task
    p = subprocess.run(["bash", script], capture_output=True, text=True, env=env, timeout=60)
    assert p.returncode == 0, p.stdout + p.stderr
    ev = [(e["point"], e["event"]) for e in events(tmp_path) if e["event"] in ("start", "restart", "refused")]
    assert ev == [(A[0], "start"), (A[1], "start"), (A[1], "restart"), (A[2], "start")]
    assert [states(out)[n] for n in A] == ["done"] * 3 and states(out)[B[0]] == "pending"
    assert [a["exit_status"] for a in map(json.loads, (out / A[1] / "attempts.jsonl").read_text().splitlines())] \
        == [75, 0]
    assert json.loads((out / A[2] / "run.json").read_text())["index"] == 2

    # task 1 with its middle point failing: exit 1, the last point not run, shown blocked
    env.update(SLURM_ARRAY_TASK_ID="1", FAKE_FAIL=B[1])
    p = subprocess.run(["bash", script], capture_output=True, text=True, env=env, timeout=60)
    assert p.returncode == 1, p.stdout + p.stderr
    assert "the rest of chain 1 is blocked" in p.stderr
    assert [states(out)[n] for n in B] == ["done", "failed", "blocked"]
    assert not any(e["point"] == B[2] for e in events(tmp_path))
    # resubmitting the unfinished chains: none left (chain 1 is failed/blocked)
    p = sweep_cli("slurm", out, "--submit", "--unfinished", env=dict(env0, PATH=path))
    assert p.returncode == 0 and "nothing to submit" in p.stdout, p.stdout + p.stderr


def test_cost_range_with_equilibrate(tmp_path):
    """run.equilibrate: pre-shear anywhere from run.pre_strain to run.pre_strain_max."""
    env = fake_env(tmp_path)
    f, out = write_chain(tmp_path, grid="J = 0.01", chain="J",
                         extra="system.n_discs = 100\nrun.equilibrate = true\nrun.pre_strain_max = 21\n")
    p = sweep_cli("cost", f, "--speed", "1e6", env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    dt = 0.1 * 3 * 3.141592653589793 / (0.24 * 3e4)
    lo, hi = 5 / (0.01 * dt), 25 / (0.01 * dt)  # (1 + 4) and (21 + 4) strain units
    assert f"{lo:.3g} .. {hi:.3g} steps" in p.stdout, p.stdout
    assert f"{100 * lo / 1e6 / 60:.1f} min .. {100 * hi / 1e6 / 60:.1f} min" in p.stdout, p.stdout
    assert "least .. most" in p.stdout
    # without run.equilibrate: one number, as before
    f.write_text(f.read_text().replace("run.equilibrate = true", "run.equilibrate = false"))
    p = sweep_cli("cost", f, "--speed", "1e6", "--out", tmp_path / "o2", env=env)
    assert p.returncode == 0 and f"{lo:.3g} steps" in p.stdout and " .. " not in p.stdout, p.stdout


def test_pre_shear_range_follows_the_test_schedule():
    """The range's ends are where src/equilibrate.c can stop: the first test window starts at
    run.pre_strain (oscillatory: the next whole period), tests follow every ceil(n/4) units of an
    n-unit window, and the last is the first test start at or past run.pre_strain_max."""
    from shearcell_sweep.cli import pre_shear_range
    osc = {"shear.mode": "oscillatory", "shear.gamma0": "0.25", "run.strain": "8", "run.pre_strain": "0.3",
           "run.equilibrate": "true", "run.pre_strain_max": "6"}
    assert pre_shear_range(osc) == pytest.approx((1.0, 7.0))  # period 1, window 8 periods: every 2
    assert pre_shear_range(dict(osc, **{"run.pre_strain_max": "5"})) == pytest.approx((1.0, 5.0))
    steady = {"shear.mode": "steady", "run.strain": "10", "run.sample_strain": "0.01", "run.pre_strain": "2",
              "run.equilibrate": "true", "run.pre_strain_max": "10"}
    assert pre_shear_range(steady) == pytest.approx((2.0, 11.0))  # 10 blocks of 1: every 3
    assert pre_shear_range(dict(steady, **{"run.equilibrate": "false"})) == (2.0, 2.0)


def test_cost_measured(tmp_path):
    """cost --measured: per done point wall and CPU time (wall_s x ranks summed over attempts) and
    the equilibration strain (timeseries.h5 attribute, else run.pre_strain); totals."""
    env = fake_env(tmp_path)
    f, out = write_chain(tmp_path, grid="J = 0.1, 0.05, 0.02")
    assert sweep_cli("run", f, env=env).returncode == 0
    d0, d1 = out / "p000_J0.1", out / "p001_J0.05"
    (d0 / "attempts.jsonl").write_text(json.dumps({"wall_s": 100.0, "ranks": 2}) + "\n"
                                       + json.dumps({"wall_s": 50.5, "ranks": 4}) + "\n")
    with h5py.File(d1 / "timeseries.h5", "w") as h:
        h.attrs["equilibrate"] = True
        h.attrs["equilibrated"] = False
        h.attrs["equilibration_strain"] = 7.25
    (out / "p002_J0.02" / "run.json").unlink()  # not finished any more
    p = sweep_cli("cost", out, "--measured", "--json", env=env)
    assert p.returncode == 0, p.stderr
    m = json.loads(p.stdout)
    rows = {r["name"]: r for r in m["points"]}
    assert rows["p000_J0.1"]["wall_s"] == 150.5 and rows["p000_J0.1"]["cpu_s"] == 402.0
    assert rows["p000_J0.1"]["equilibration_strain"] == 1.0
    assert rows["p000_J0.1"]["equilibration_source"] == "run.pre_strain"
    assert rows["p001_J0.05"]["equilibration_strain"] == 7.25 and rows["p001_J0.05"]["equilibrated"] is False
    assert rows["p001_J0.05"]["attempts"] == 1 and rows["p001_J0.05"]["particle_steps_per_s"] == 1.5e6
    assert [x["name"] for x in m["not_finished"]] == ["p002_J0.02"]
    assert m["total"]["cpu_s"] == pytest.approx(402.0 + rows["p001_J0.05"]["cpu_s"])
    t = sweep_cli("cost", out, "--measured", env=env).stdout
    assert "equilibration strain 7.25 (cap reached)" in t and "not finished (checkpointed)" in t
    assert "2 finished point(s)" in t and "core-h" in t


# ---------------------------------------------------------------- the real bin/shearcell
def _unknown_key(key, value):
    """Why bin/shearcell cannot take `key` yet (None once it can)."""
    if not os.access(SHEARCELL, os.X_OK):
        return "bin/shearcell not built (make all)"
    p = subprocess.run([SHEARCELL, "--print-config", "--set", f"{key}={value}"], capture_output=True, text=True,
                       timeout=60)
    if p.returncode != 0 and f"unknown key {key}" in p.stderr:
        return f"bin/shearcell does not know {key} yet (being added to src/)"
    return None


REAL = """\
system.n_discs = 200
system.length_x = 16
run.sample_strain = 0.005
run.progress_seconds = 0
output.snapshot_strain = 0
"""


NO_START_FROM = _unknown_key("system.start_from", "x")
NO_EQUILIBRATE = _unknown_key("run.equilibrate", "true")


@pytest.mark.skipif(NO_START_FROM is not None, reason=str(NO_START_FROM))
def test_real_chain_runs_from_the_previous_state_after_a_move(tmp_path):
    """A 2-point chain with bin/shearcell: the second point starts from the first's final state
    (timeseries.h5 start_from* attributes), also after the sweep directory was moved."""
    f, out = write_chain(tmp_path, grid="J = 0.1, 0.05", extra=REAL)
    f.write_text(f.read_text().replace("run.pre_strain = 1\nrun.strain = 4", "run.pre_strain = 0.02\nrun.strain = 0.1"))
    p = sweep_cli("run", f, "--only", "0")
    assert p.returncode == 0, p.stdout + p.stderr
    moved = tmp_path / "moved"
    os.rename(out, moved)
    p = sweep_cli("run", moved)
    assert p.returncode == 0, p.stdout + p.stderr
    d0, d1 = moved / "p000_J0.1", moved / "p001_J0.05"
    assert "start_from = ../p000_J0.1/checkpoint.h5" in (d1 / "run.ini").read_text()
    with h5py.File(d1 / "timeseries.h5", "r") as h, h5py.File(d0 / "timeseries.h5", "r") as h0:
        a = {k: v.decode() if isinstance(v, bytes) else v for k, v in h.attrs.items()}
        assert a["start_from"] == "../p000_J0.1/checkpoint.h5"
        assert float(re.search(r"^J = (\S+)$", a["start_from_config"], re.M).group(1)) == 0.1
        assert a["start_from_strain"] == pytest.approx(h0["strain_abs"][-1], rel=0.05)
    with h5py.File(d0 / "timeseries.h5", "r") as h:
        assert "start_from" not in h.attrs
    assert set(states(moved).values()) == {"done"}


@pytest.mark.skipif(NO_EQUILIBRATE is not None, reason=str(NO_EQUILIBRATE))
def test_real_equilibrate_cost_range_and_measured(tmp_path):
    """run.equilibrate with bin/shearcell: cost gives the range from its own configuration
    (run.pre_strain .. the cap), and after the run cost --measured reads the equilibration strain."""
    f, out = write_chain(tmp_path, grid="J = 0.3", extra=REAL + "run.equilibrate = true\nrun.pre_strain_max = 1\n")
    # steady: the shortest window the test takes is 4 blocks of 1 strain
    f.write_text(f.read_text().replace("run.pre_strain = 1\n", "run.pre_strain = 0.05\n"))
    p = sweep_cli("cost", f, "--speed", "1e6")
    assert p.returncode == 0, p.stdout + p.stderr
    assert " .. " in p.stdout and "least .. most" in p.stdout
    cfg = manifest(out)["points"][0]["config"]
    assert cfg["run.equilibrate"] == "true" and float(cfg["run.pre_strain_max"]) == 1
    assert sweep_cli("run", out).returncode == 0
    m = json.loads(sweep_cli("cost", out, "--measured", "--json").stdout)
    r = m["points"][0]
    # pre-shear: from 0.05 to the first test past the cap (tests every block of 1 strain: 1.05);
    # cost's range holds what the run measured
    assert r["predicted_pre_strain"] == pytest.approx([0.05, 1.05])
    assert r["equilibration_source"] == "timeseries.h5"
    assert 0.05 - 1e-9 <= r["equilibration_strain"] <= 1.05 + 1e-9
    assert r["cpu_s"] > 0 and r["equilibrated"] in (True, False)


def test_expand_accepts_keys_added_to_the_binary_since(tmp_path):
    """A point expanded by an older bin/shearcell lacks the keys added since (here start_from and
    equilibrate): re-expanding with the newer one keeps its config.ini, unless the sweep sets one."""
    env = fake_env(tmp_path)
    f, out = write_chain(tmp_path, chain="J")
    assert sweep_cli("expand", f, env=env).returncode == 0
    cfg1, cfg0 = out / A[1] / "config.ini", out / A[0] / "config.ini"
    old0 = cfg0.read_text().replace("equilibrate = false\n", "")
    cfg0.write_text(old0)
    cfg1.write_text(cfg1.read_text().replace("equilibrate = false\n", "").replace("strain = 4\n", "strain = 4.0\n"))
    p = sweep_cli("expand", f, env=env)  # and the same number written otherwise is the same
    assert p.returncode == 0, p.stderr
    assert cfg0.read_text() == old0  # left as its run was given it
    # a key the sweep sets (start_from, by the chain) missing from the old file: refused
    cfg1.write_text("".join(x for x in cfg1.read_text().splitlines(True) if not x.startswith("start_from")))
    p = sweep_cli("expand", f, env=env)
    assert p.returncode == 2 and f"{A[1]}/config.ini exists with another configuration" in p.stderr


@pytest.mark.skipif(NO_EQUILIBRATE is not None, reason=str(NO_EQUILIBRATE))
def test_real_measure_periods_with_equilibrate(tmp_path):
    """run.strain derived from measure_periods (8 at gamma0 = 1) is what bin/shearcell validates:
    measure_strain alone (4, one period) would be too short a window to test."""
    f = tmp_path / "mp.ini"
    f.write_text(f"[sweep]\nname = mp\nout = {tmp_path / 'mp'}\nmeasure_strain = 4\nmeasure_periods = 2\n"
                 "[grid]\ngamma0 = 1, 0.05\n[set]\nshear.mode = oscillatory\nrun.equilibrate = true\n")
    p = sweep_cli("expand", f)
    assert p.returncode == 0, p.stderr
    pts = manifest(tmp_path / "mp")["points"]
    assert [float(q["config"]["run.strain"]) for q in pts] == [8.0, 4.0]


def test_links_save_and_restore_resume_a_chain_elsewhere(tmp_path):
    """`links save` keeps what a new checkout needs: the done point's records and (last done of
    its chain) checkpoint, the stopped point's checkpoint and time series, nothing of the pending
    one; `links restore` into another sweep directory resumes the chain where it stopped there
    and never writes over a point that has its own state."""
    env = fake_env(tmp_path, FAKE_SLOW=A[1], FAKE_SLOW_S=30)
    f, out = write_chain(tmp_path, grid="mu_p = 0.4\nJ = 0.1, 0.05, 0.02")
    rc, o = interrupt([sys.executable, "-m", "shearcell_sweep", "run", f, "-j", "1"],
                      dict(os.environ, PYTHONPATH=POST, **env), lambda: started(tmp_path, A[1]), "point 1 to start")
    assert rc == 75, o
    root = tmp_path / "links"
    p = sweep_cli("links", "save", f, root, "--ts-max-mb", "0")  # the stopped point's series is too large
    assert p.returncode == 0, p.stdout + p.stderr
    assert f"not saved ch: {A[1]}" in p.stdout
    assert sorted(os.listdir(root / "ch")) == [A[0]]
    p = sweep_cli("links", "save", f, root)
    assert p.returncode == 0, p.stdout + p.stderr
    saved = {n: sorted(os.listdir(root / "ch" / n)) for n in os.listdir(root / "ch")}
    assert set(saved) == {A[0], A[1]}, saved
    assert "checkpoint.h5" in saved[A[0]] and "timeseries.h5" not in saved[A[0]]
    assert {"checkpoint.h5", "timeseries.h5", "run.json", "config.ini"} <= set(saved[A[1]])
    assert (root / "ch" / A[1] / "checkpoint.h5").read_text().startswith("partial")

    out2 = tmp_path / "elsewhere"
    p = sweep_cli("links", "restore", f, tmp_path / "no-such-links", "--out", out2)  # a mistyped ROOT
    assert p.returncode == 2 and "no-such-links" in p.stderr and not out2.exists(), p.stdout + p.stderr
    p = sweep_cli("links", "restore", f, root, "--out", out2)
    assert p.returncode == 0 and "2 point(s) restored" in p.stdout, p.stdout + p.stderr
    env.pop("FAKE_SLOW")
    n_before = len(events(tmp_path))
    p = sweep_cli("run", f, "--out", out2, "-j", "1", env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert f"[0] {A[0]}: done, skipped" in p.stdout
    new = [(e["point"], e["event"]) for e in events(tmp_path)[n_before:] if e["event"] in ("start", "restart")]
    assert new == [(A[1], "restart"), (A[2], "start")], new  # from the stopped point's own checkpoint
    assert set(states(out2).values()) == {"done"}
    assert (out2 / A[2] / "checkpoint.h5").read_text().startswith("final")
    # a second restore writes over nothing: every point there has its own run.json
    before = (out2 / A[1] / "checkpoint.h5").read_text()
    p = sweep_cli("links", "restore", f, root, "--out", out2)
    assert "0 point(s) restored" in p.stdout
    assert (out2 / A[1] / "checkpoint.h5").read_text() == before
    # a sweep not run here (no sweep directory) has nothing to save, and says so
    p = sweep_cli("links", "save", f, root, "--out", tmp_path / "never-run")
    assert p.returncode == 0 and "nothing to save" in p.stdout, p.stdout + p.stderr
    # once the chain is done, only its last point keeps a checkpoint
    p = sweep_cli("links", "save", out2, root)
    assert p.returncode == 0, p.stdout + p.stderr
    assert [n for n in sorted(os.listdir(root / "ch")) if (root / "ch" / n / "checkpoint.h5").exists()] == [A[2]]


def test_status_shows_where_a_stopped_point_got_to(tmp_path):
    """status names the absolute strain of a checkpointed point's checkpoint.h5 (its root attribute
    strain), in text and JSON; a checkpoint it cannot read (the fake's text one) shows nothing."""
    env = fake_env(tmp_path, FAKE_SLOW=A[1], FAKE_SLOW_S=30)
    f, out = write_chain(tmp_path, grid="mu_p = 0.4\nJ = 0.1, 0.05, 0.02")
    rc, o = interrupt([sys.executable, "-m", "shearcell_sweep", "run", f, "-j", "1"],
                      dict(os.environ, PYTHONPATH=POST, **env), lambda: started(tmp_path, A[1]), "point 1 to start")
    assert rc == 75, o
    p = sweep_cli("status", out, "--json")
    assert [r["checkpoint_strain"] for r in json.loads(p.stdout)] == [None, None, None]  # unreadable, or none
    with h5py.File(out / A[1] / "checkpoint.h5", "w") as h:
        h.attrs["strain"] = 16.767
    p = sweep_cli("status", out)
    line = [ln for ln in p.stdout.splitlines() if A[1] in ln][0]
    assert "checkpointed" in line and "checkpoint at strain 16.77" in line, p.stdout
    p = sweep_cli("status", out, "--json")
    assert [r["checkpoint_strain"] for r in json.loads(p.stdout)] == [None, 16.767, None]
    # cost --measured: the time left from there, the rest of the point's predicted strain (1 + 4 here)
    with h5py.File(out / A[1] / "checkpoint.h5", "w") as h:
        h.attrs["strain"] = 2.5
    p = sweep_cli("cost", out, "--measured", "--json", "--speed", "1e6")
    left = {m["name"]: m for m in json.loads(p.stdout)["not_finished"]}
    from shearcell_sweep.cli import point_cost
    full = point_cost(SweepDir(out).points[1]["config"], 1e6)[1]
    assert left[A[1]]["checkpoint_strain"] == 2.5
    assert left[A[1]]["left_s"] == pytest.approx([x / 2 for x in full], rel=1e-6)
    assert "left_s" not in left[A[2]]  # pending: no checkpoint
