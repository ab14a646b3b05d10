"""Point states, one run of a point with its record, and the local queue.

State of a point directory (state()):

    done          run.json says the last run exited 0
    failed        run.json says it exited 1, 2, 3 or was killed (rerun only with --retry-failed);
                  a run that died of the signal the queue forwarded is 'interrupted' instead,
                  and its state then follows from its files like any unfinished one
    checkpointed  checkpoint.h5 exists (exit 75, or the queue itself died): restart with
                  bin/shearcell --restart DIR/checkpoint.h5
    started       results but no checkpoint (killed before the first one): rerun with --force
    pending       nothing yet
    blocked       (chains, sweep_states()) pending or started, and the point it starts from
                  failed or is blocked itself: not run until that one is done

Records written around each run (by this module locally, by the job script on SLURM):

    DIR/run.json        the point's state and its last attempt (atomic rewrite)
    DIR/attempts.jsonl  one JSON line per attempt (start, restart, exit status, wall time...)
    DIR/shearcell.log   stdout and stderr of every attempt, appended
"""

from __future__ import annotations

import datetime
import fcntl
import json
import os
import re
import shlex
import signal
import socket
import subprocess
import sys
import threading
import time

from . import EXIT_CHECKPOINTED
from .spec import CONFIG_NAME, SweepError, _atomic_write, shearcell_bin

RUN_JSON = "run.json"
ATTEMPTS = "attempts.jsonl"
LOG = "shearcell.log"
CHECKPOINT = "checkpoint.h5"


def now_iso():
    return datetime.datetime.now().astimezone().isoformat(timespec="seconds")


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def state(d):
    rec = read_json(os.path.join(d, RUN_JSON)) or {}
    st = rec.get("state")
    if st == "done":
        return "done"
    if st == "failed":
        return "failed"
    if os.path.exists(os.path.join(d, CHECKPOINT)):
        return "checkpointed"
    if any(os.path.exists(os.path.join(d, f)) for f in ("timeseries.h5", "run.ini", "snapshots.xdmf")):
        return "started"
    return "pending"


def sweep_states(sd):
    """{index: state} of every point of SweepDir sd, with 'blocked' for a chained point that
    cannot start because the point before it failed or is blocked (a checkpointed one can: it
    continues from its own checkpoint)."""
    out = {}
    for c in sd.chains:
        for p in c:
            st = state(p["path"])
            prev = sd.previous(p)
            if st in ("pending", "started") and prev is not None and out[prev["index"]] in ("failed", "blocked"):
                st = "blocked"
            out[p["index"]] = st
    return out


def check_selection(sd, selected):
    """--only: refuse a chained point that must start fresh while the point before it is not done
    and not selected too (it could only be blocked or wait forever)."""
    chosen = {p["index"] for p in selected}
    for p in selected:
        prev = sd.previous(p)
        if prev is None or prev["index"] in chosen or state(p["path"]) not in ("pending", "started"):
            continue
        st = state(prev["path"])
        if st != "done":
            raise SweepError(f"point [{p['index']}] {p['name']} starts from [{prev['index']}] {prev['name']}, "
                             f"which is {st}, not done: select it too (--only {prev['index']},{p['index']}) "
                             "or run it first")


def state_of_exit(rc):
    if rc == 0:
        return "done"
    if rc == EXIT_CHECKPOINTED:
        return "checkpointed"
    return "failed"


_version_cache = {}


def code_version(binary):
    if binary not in _version_cache:
        try:
            p = subprocess.run([binary, "--version"], capture_output=True, text=True, timeout=60)
            _version_cache[binary] = p.stdout.strip() or p.stderr.strip()
        except OSError as e:
            _version_cache[binary] = f"unknown ({e})"
    return _version_cache[binary]


def source_revision():
    """git describe of the checkout holding the sweep tool (the binary's own revision may be 'unknown')."""
    if "src" not in _version_cache:
        from .spec import repo_root
        root, _version_cache["src"] = repo_root(), None
        try:
            if root:  # a pip-installed copy has no checkout
                p = subprocess.run(["git", "-C", root, "describe", "--always", "--dirty"],
                                   capture_output=True, text=True, timeout=30)
                _version_cache["src"] = p.stdout.strip() or None
        except OSError:
            pass
    return _version_cache["src"]


def revision_of(version_line):
    m = re.search(r"\(revision ([^)]*)\)", version_line or "")
    return m.group(1) if m else None


def launcher_words(launcher, ranks):
    """Command prefix for `ranks` ranks; launcher 'auto' runs 1 rank without mpirun."""
    if launcher in (None, "", "auto"):
        if ranks == 1:
            return []
        launcher = "mpirun"
    words = shlex.split(launcher)
    if os.path.basename(words[0]) == "mpirun":
        if ranks > 1:
            words.append("--oversubscribe")
        if os.geteuid() == 0:
            words.append("--allow-run-as-root")
        words += ["-np", str(ranks)]
    elif os.path.basename(words[0]) == "srun":
        words += ["--ntasks", str(ranks)]
    return words


def point_command(d, st, ranks, launcher, binary):
    d = os.path.abspath(d)
    words = launcher_words(launcher, ranks) + [binary]
    if st == "checkpointed":
        words += ["--restart", os.path.join(d, CHECKPOINT)]
    else:
        words += [os.path.join(d, CONFIG_NAME)]
        if st != "pending":
            words.append("--force")
    return words + ["--set", f"output.dir={d}"]


def inherit_autogroup(pid, proc="/proc"):
    """Give a run started in a session of its own the queue's autogroup nice value. The kernel
    shares the cores between autogroups (one a session) before it looks at a process's nice, and
    a new session's group starts at nice 0: without this a queue lowered with `nice` and
    /proc/self/autogroup (amplitude-sweep.sh) still takes a full share from the foreground.
    Returns the value written, or None where there is no autogroup or it cannot be set."""
    try:
        with open(os.path.join(proc, "self", "autogroup")) as f:
            m = re.search(r"nice\s+(-?\d+)", f.read())
        if not m or int(m.group(1)) == 0:
            return None
        with open(os.path.join(proc, str(pid), "autogroup"), "w") as f:
            f.write(m.group(1))
        return int(m.group(1))
    except OSError:
        return None


class PointRun:
    """One attempt at one point: the child process and its record."""

    def __init__(self, point, ranks=1, launcher="auto", binary=None, sweep_name=None, scheduler="local"):
        self.point = point
        self.dir = point["path"]
        self.ranks = ranks
        self.launcher = launcher
        self.binary = binary or shearcell_bin()
        self.sweep_name = sweep_name
        self.scheduler = scheduler
        self.proc = None
        self.lock_fd = None
        self.signalled = None

    def lock(self):
        """Exclusive lock on DIR/.lock (two queues never run one point); False if held elsewhere."""
        fd = os.open(os.path.join(self.dir, ".lock"), os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            return False
        self.lock_fd = fd
        return True

    def unlock(self):
        if self.lock_fd is not None:
            os.close(self.lock_fd)
            self.lock_fd = None

    def start(self):
        self.before = state(self.dir)
        self.cmd = point_command(self.dir, self.before, self.ranks, self.launcher, self.binary)
        self.version = code_version(self.binary)
        self.t_start = time.time()
        self.started_at = now_iso()
        self.log = open(os.path.join(self.dir, LOG), "ab")
        self.log.write(f"=== {self.started_at} shearcell-sweep: {shlex.join(self.cmd)}\n".encode())
        self.log.flush()
        env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
        self.write_record("running", None)
        # own process group: a Ctrl-C on the terminal reaches the queue, which forwards it once
        self.proc = subprocess.Popen(self.cmd, cwd=self.dir, stdout=self.log, stderr=subprocess.STDOUT,
                                     env=env, start_new_session=True)
        inherit_autogroup(self.proc.pid)
        return self

    def forward(self, signum=signal.SIGTERM):
        """Ask the run to checkpoint and exit 75: SIGTERM to a lone rank, SIGUSR1 to mpirun/srun
        (both forward SIGUSR1 to the ranks; the simulator treats it like SIGTERM)."""
        if self.proc and self.proc.poll() is None:
            sig = signal.SIGUSR1 if launcher_words(self.launcher, self.ranks) else signum
            self.signalled = signal.Signals(sig).name
            try:
                self.proc.send_signal(sig)
            except ProcessLookupError:
                pass

    def finish(self):
        rc = self.proc.wait()
        wall = time.time() - self.t_start
        self.log.close()
        speed = None
        try:
            with open(os.path.join(self.dir, LOG), "rb") as f:
                f.seek(max(0, os.path.getsize(f.name) - 20000))
                m = re.findall(rb"particle-steps/s: ([0-9.eE+-]+)", f.read())
                speed = float(m[-1]) if m else None
        except (OSError, ValueError):
            pass
        st = state_of_exit(rc)
        if st == "failed" and self.signalled:
            # stopped by the signal we forwarded before it could checkpoint (e.g. still starting):
            # not a failure of the point; the next run continues from whatever files it left
            st = "interrupted"
        self.final_state = st
        self.write_record(st, rc, wall, speed)
        return rc

    def write_record(self, st, rc, wall=None, speed=None):
        attempt = {
            "start": self.started_at,
            "end": now_iso() if rc is not None else None,
            "wall_s": round(wall, 3) if wall is not None else None,
            "exit_status": rc,
            "state": st,
            "restart": self.before == "checkpointed",
            "state_before": self.before,
            "command": self.cmd,
            "command_line": shlex.join(self.cmd),
            "cwd": self.dir,
            "host": socket.gethostname(),
            "ranks": self.ranks,
            "launcher": self.launcher,
            "scheduler": self.scheduler,
            "code_version": self.version,
            "code_revision": revision_of(self.version),
            "particle_steps_per_s": speed,
            "signal_forwarded": self.signalled,
            "sweep_tool": shlex.join(["shearcell-sweep"] + sys.argv[1:]),
            "source_revision": source_revision(),
            "pid": os.getpid(),
        }
        prev = read_json(os.path.join(self.dir, RUN_JSON)) or {}
        n = int(prev.get("n_attempts", 0)) + (1 if rc is not None else 0)
        total = float(prev.get("total_wall_s", 0.0)) + (wall or 0.0)
        rec = {
            "sweep": self.sweep_name,
            "index": self.point["index"],
            "name": self.point["name"],
            "params": self.point["params"],
            "config": CONFIG_NAME,
            "state": st,
            "exit_status": rc,
            "n_attempts": n if rc is not None else int(prev.get("n_attempts", 0)),
            "total_wall_s": round(total, 3),
            "last_attempt": attempt,
        }
        _atomic_write(os.path.join(self.dir, RUN_JSON), json.dumps(rec, indent=1) + "\n")
        if rc is not None:
            with open(os.path.join(self.dir, ATTEMPTS), "a") as f:
                f.write(json.dumps(attempt) + "\n")


def run_queue(sd, jobs=None, ranks=None, launcher="auto", retry_failed=False, only=None, max_points=None,
              binary=None, out=sys.stdout):
    """Run every unfinished point of SweepDir sd, `jobs` at a time.

    A chained point starts only once the point before it is done (or at once if it has a
    checkpoint of its own); when that one fails, it and the rest of its chain are blocked.
    Points are taken chain position by chain position (every chain's first point, then every
    second...), so independent chains run side by side.
    SIGTERM/SIGINT/SIGHUP to the queue: no new point starts, running points are asked to
    checkpoint (exit 75) and the queue exits 75 once they have; a second signal is forwarded
    again.  Returns the exit code: 0 all selected points done, 75 interrupted, 1 a point failed
    or is blocked."""
    ranks = ranks or sd.ranks
    ncpu = os.cpu_count() or 1
    jobs = jobs or max(1, ncpu // ranks)
    selected = sd.select(only)
    if only:
        check_selection(sd, selected)
    to_run, skipped = [], []
    for p in sorted(selected, key=lambda p: (p.get("link", 0), p.get("chain", p["index"]))):
        st = state(p["path"])
        if st == "done" or (st == "failed" and not retry_failed):
            skipped.append((p, st))
        else:
            to_run.append(p)
    if max_points is not None:
        to_run = to_run[:max_points]  # chain position order: a point's predecessor comes before it
    for p, st in sorted(skipped, key=lambda x: x[0]["index"]):
        print(f"[{p['index']}] {p['name']}: {st}, skipped" + (" (--retry-failed reruns it)" if st == "failed" else ""),
              file=out, flush=True)
    stop = threading.Event()
    running = []

    def on_signal(signum, _frame):
        if not stop.is_set():
            print(f"shearcell-sweep: {signal.Signals(signum).name}: checkpointing {len(running)} running point(s), "
                  "starting no new one", file=out, flush=True)
        stop.set()
        for r in running:
            r.forward()

    def readiness(p, queued):
        """'ready', 'wait' (its predecessor is queued or running here), 'blocked' or 'elsewhere'."""
        prev = sd.previous(p)
        if prev is None or state(p["path"]) == "checkpointed":
            return "ready"
        st = state(prev["path"])
        if st == "done":
            return "ready"
        if prev["index"] in queued or any(r.point["index"] == prev["index"] for r in running):
            return "wait"
        return "blocked" if st == "failed" or prev["index"] in blocked else "elsewhere"

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)}
    failed = 0
    blocked = {}  # index -> the failed or blocked point it starts from
    try:
        queue = list(to_run)
        while queue or running:
            for p in list(queue):  # in chain order: a blocked point blocks the next one in this pass
                why = readiness(p, {q["index"] for q in queue})
                if why in ("blocked", "elsewhere"):
                    queue.remove(p)
                    prev = sd.previous(p)
                    if why == "blocked":
                        blocked[p["index"]] = prev
                    print(f"[{p['index']}] {p['name']}: " + (
                        f"blocked: [{prev['index']}] {prev['name']} is {'blocked' if prev['index'] in blocked else 'failed'}"
                        if why == "blocked" else
                        f"not started: it starts from [{prev['index']}] {prev['name']}, which is "
                        f"{state(prev['path'])} and not in this queue"), file=out, flush=True)
            while len(running) < jobs and not stop.is_set():
                queued = {q["index"] for q in queue}
                p = next((q for q in queue if readiness(q, queued) == "ready"), None)
                if p is None:
                    break
                queue.remove(p)
                r = PointRun(p, ranks=ranks, launcher=launcher, binary=binary, sweep_name=sd.name)
                if not r.lock():
                    print(f"[{p['index']}] {p['name']}: locked by another queue, skipped", file=out, flush=True)
                    continue
                try:
                    r.start()
                except OSError as e:
                    r.unlock()
                    print(f"[{p['index']}] {p['name']}: cannot start: {e}", file=out, flush=True)
                    failed += 1
                    continue
                running.append(r)
                prev = sd.previous(p)
                after = f", from [{prev['index']}] {prev['name']}" if prev and r.before != "checkpointed" else ""
                print(f"[{p['index']}] {p['name']}: {'restart' if r.before == 'checkpointed' else 'start'} "
                      f"({r.before}{after}): {shlex.join(r.cmd)}", file=out, flush=True)
            if stop.is_set():
                queue.clear()
            time.sleep(0.05)
            for r in list(running):
                if r.proc.poll() is None:
                    continue
                rc = r.finish()
                r.unlock()
                running.remove(r)
                st = r.final_state
                failed += st == "failed"
                print(f"[{r.point['index']}] {r.point['name']}: exit {rc} ({st}) after "
                      f"{time.time() - r.t_start:.1f} s", file=out, flush=True)
                if st == "checkpointed" and not stop.is_set():
                    queue.insert(0, r.point)  # stopped by someone else: continue it now
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    if blocked:
        print(f"shearcell-sweep: {len(blocked)} point(s) blocked (not run: the point each starts from failed): "
              + ", ".join(f"[{i}]" for i in sorted(blocked)), file=out, flush=True)
    unfinished = [p for p in to_run if p["index"] not in blocked and state(p["path"]) not in ("done", "failed")]
    if stop.is_set() or unfinished:
        print("shearcell-sweep: interrupted; run the same command again to resume "
              "(finished points are skipped, checkpointed ones restart)", file=out, flush=True)
        return EXIT_CHECKPOINTED
    return 1 if failed or blocked else 0
