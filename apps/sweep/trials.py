"""One trial: its seed runs (each a `socnav train` run folder), their validation values as they
come, the objective, and what is recorded of them in the run folder and the study."""

import ctypes
import json
import os
import re
import shlex
import signal
import statistics
import subprocess
import time

import store

RUN_FILE = "sweep-run.json"  # in each run folder: state, minutes, env steps (written atomically)
LOG_FILE = "sweep-train.log"  # socnav train's stdout and stderr, appended per session


def write_atomic(path, text):
    tmp = f"{path}.tmp.{os.getpid()}"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def read_json(path, default=None):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return default


def run_folder(number, seed_index, seeds):
    return os.path.join("trials", str(number) + (f"-s{seed_index}" if seeds > 1 else ""))


def seed_value(number, seed_index):
    """The seeds of a run, from (trial number, seed index): trial 7's second seed is 701."""
    return number * 100 + seed_index


def reduce_values(values, reduce, direction, k):
    """values: [(step, value)] in step order."""
    if not values:
        return None
    v = [x for _, x in values]
    if reduce == "last":
        return v[-1]
    if reduce == "mean_last_k":
        return statistics.fmean(v[-k:])
    return max(v) if direction == "maximize" else min(v)


_libc = None


def _child_setup(parent):
    """In the child before exec: its own session (a terminal's Ctrl-C reaches the sweep only,
    which stops the runs itself), and SIGTERM when the sweep process dies (kill -9 too), so an
    orphaned run checkpoints and exits instead of training on alone."""
    os.setsid()
    if _libc is not None:
        _libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG
    if os.getppid() != parent:
        os._exit(1)


try:
    _libc = ctypes.CDLL(None, use_errno=True)
except OSError:
    _libc = None


# A run folder held by another process (socnav train's run-folder lock): not a failure of the
# trial, the run is started again a little later.
LOCKED = re.compile(r"lock|held by|in use", re.I)


class Run:
    def __init__(self, job, seed_index):
        self.job = job
        self.seed_index = seed_index
        self.seed = seed_value(job.number, seed_index)
        self.rel = run_folder(job.number, seed_index, job.sweep.seeds)
        self.dir = os.path.join(job.out, self.rel)
        rec = read_json(os.path.join(self.dir, RUN_FILE), {})
        # A run that finished (or was pruned) in an earlier session stays finished.
        self.state = rec.get("state") if rec.get("state") in ("done", "pruned", "failed") \
            else "pending"
        self.minutes_before = float(rec.get("minutes", 0.0))
        self.env_steps = int(rec.get("env_steps", 0))
        self.rc = rec.get("rc")
        self.proc = None
        self.started = None
        self.lock_retries = 0
        self.not_before = 0.0
        self.values = {}  # step -> value
        self.offset = 0
        self.interval = None
        self.stop_sent = False

    # -- the process -----------------------------------------------------------------------------
    def minutes(self):
        return self.minutes_before + ((time.time() - self.started) / 60 if self.started else 0)

    def command(self):
        sw = self.job.sweep
        cmd = [self.job.socnav, "train", sw.base, *sw.overrides, *self.job.param_overrides,
               *[f"{k}={self.seed}" for k in sw.seed_keys], *self.job.thread_overrides,
               "--out", self.dir, "--quiet"]
        if sw.budget_steps:
            cmd += ["--budget-steps", str(sw.budget_steps)]
        if sw.budget_minutes:
            cmd += ["--budget-minutes", f"{max(sw.budget_minutes - self.minutes_before, 0.01):.4f}"]
        if os.path.exists(os.path.join(self.dir, "checkpoints", "latest")):
            cmd.append("--resume")
        return cmd

    def start(self):
        os.makedirs(self.dir, exist_ok=True)
        self.wait_for_previous_holder()
        cmd = self.command()
        log = open(os.path.join(self.dir, LOG_FILE), "a")
        log.write(f"# {time.strftime('%Y-%m-%d %H:%M:%S')} {store.HOST}:{os.getpid()}: "
                  + shlex.join(cmd) + "\n")
        log.flush()
        parent = os.getpid()
        self.proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL,
                                     preexec_fn=lambda: _child_setup(parent))
        log.close()
        self.started = time.time()
        self.stop_sent = False
        self.state = "running"
        self.save()

    def wait_for_previous_holder(self):
        """A run taken over from a sweep process that died: its socnav train got SIGTERM with
        that process's death and is saving a checkpoint; wait for it to finish first (on this
        machine; on another one socnav train's run-folder lock refuses us and we retry)."""
        rec = read_json(os.path.join(self.dir, RUN_FILE), {})
        pid, start = rec.get("train_pid"), rec.get("train_start")
        if rec.get("host") != store.HOST or not pid or pid == (self.proc and self.proc.pid):
            return
        deadline = time.time() + 120
        while store.process_alive(pid, start) and time.time() < deadline:
            time.sleep(0.2)
        if store.process_alive(pid, start):
            os.kill(pid, signal.SIGKILL)

    def stop(self):
        if self.proc and self.proc.poll() is None and not self.stop_sent:
            self.proc.send_signal(signal.SIGTERM)
            self.stop_sent = True

    def poll(self):
        """Called in the loop: returns True when the process ended in this call."""
        self.read_values()
        if self.proc is None or self.proc.poll() is None:
            return False
        rc = self.proc.returncode
        self.minutes_before = self.minutes()
        self.started = None
        self.proc = None
        self.rc = rc
        self.read_values()
        self.env_steps = max(self.env_steps, self.final_steps())
        tail = self.log_tail()
        if self.state == "pruned":
            pass
        elif rc == 0:
            self.state = "done"
        elif self.stop_sent and rc in (0, 128 + signal.SIGTERM, -signal.SIGTERM, 3):
            self.state = "stopped" if self.state == "running" else self.state
        elif rc == 2 and LOCKED.search(tail) and self.lock_retries < 30:
            self.lock_retries += 1
            self.state = "pending"
            self.not_before = time.time() + 2
        else:
            self.state = "failed"
            self.job.error = f"{self.rel}: socnav train exit status {rc}: {tail}"
        self.save()
        return True

    def log_tail(self):
        """The last line socnav train wrote (its error, when it failed)."""
        lines = [ln for ln in self.log_text_tail().splitlines()
                 if ln.strip() and not ln.startswith("# ")]
        return lines[-1] if lines else ""

    def final_steps(self):
        m = re.findall(r"train: .*?: (\d+) env steps", self.log_text_tail())
        return int(m[-1]) if m else 0

    def log_text_tail(self):
        try:
            with open(os.path.join(self.dir, LOG_FILE), "rb") as f:
                f.seek(0, 2)
                f.seek(max(0, f.tell() - 4000))
                return f.read().decode(errors="replace")
        except OSError:
            return ""

    def save(self):
        if not os.path.isdir(self.dir):
            return
        rec = {"state": self.state, "minutes": round(self.minutes(), 4),
               "env_steps": self.env_steps, "rc": self.rc, "seed": self.seed,
               "host": store.HOST, "pid": os.getpid()}
        if self.proc is not None:
            rec["train_pid"] = self.proc.pid
            rec["train_start"] = store.process_start(self.proc.pid)
        write_atomic(os.path.join(self.dir, RUN_FILE), json.dumps(rec, indent=1) + "\n")

    # -- the values ------------------------------------------------------------------------------
    def read_values(self):
        """New complete lines of validation.jsonl (appended as the run validates); the step of
        each is rounded to the validation interval, so that runs whose batches end a little
        past it still line up at the same step for the pruner."""
        path = os.path.join(self.dir, "validation.jsonl")
        if self.interval is None:
            cfg = os.path.join(self.dir, "config.yaml")
            if os.path.exists(cfg):
                import yaml
                with open(cfg) as f:
                    c = yaml.safe_load(f) or {}
                self.interval = int((c.get("validation") or {}).get("interval_steps") or 0)
        try:
            with open(path, "rb") as f:
                f.seek(self.offset)
                data = f.read()
        except OSError:
            return
        end = data.rfind(b"\n")
        if end < 0:
            return
        self.offset += end + 1
        field = self.job.sweep.objective["metric"][len("validation_"):]
        for line in data[:end].decode(errors="replace").splitlines():
            try:
                d = json.loads(line)
            except ValueError:
                continue
            if "baseline" in d or "env_steps" not in d:
                continue
            v = (d.get("pooled") or {}).get(field)
            if v is None:
                continue
            step = int(d["env_steps"])
            if self.interval:
                step = max(1, round(step / self.interval)) * self.interval
            self.values[step] = float(v)
            self.env_steps = max(self.env_steps, int(d["env_steps"]))
        metrics = self.last_metrics_steps()
        if metrics:
            self.env_steps = max(self.env_steps, metrics)

    def last_metrics_steps(self):
        try:
            with open(os.path.join(self.dir, "metrics.jsonl"), "rb") as f:
                f.seek(0, 2)
                f.seek(max(0, f.tell() - 4000))
                lines = f.read().decode(errors="replace").splitlines()
            for ln in reversed(lines[1:] if len(lines) > 1 else lines):
                try:
                    return int(json.loads(ln)["env_steps"])
                except (ValueError, KeyError):
                    continue
        except OSError:
            pass
        return 0

    def objective(self):
        o = self.job.sweep.objective
        return reduce_values(sorted(self.values.items()), o["reduce"], o["direction"], o["k"])

    def summary(self):
        return {"seed": self.seed_index, "seed_value": self.seed, "state": self.state,
                "objective": self.objective(), "env_steps": self.env_steps,
                "minutes": round(self.minutes(), 3), "folder": self.rel, "host": store.HOST}


class Job:
    """A trial this sweep process runs: an Optuna trial and its seed runs."""

    def __init__(self, sweep, trial, out, socnav, thread_overrides, frozen=None):
        self.sweep = sweep
        self.trial = trial
        self.number = trial.number
        self.out = out
        self.socnav = socnav
        self.thread_overrides = thread_overrides
        self.resumed = frozen is not None
        self.error = None
        self.params = {}
        self.param_overrides = []
        for p in sweep.params:
            if frozen is not None and p.key in frozen.params:
                value = frozen.params[p.key]
            elif p.type == "categorical":
                value = trial.suggest_categorical(p.key, p.encoded)
            elif p.type == "int":
                value = trial.suggest_int(p.key, p.low, p.high, step=p.step or 1, log=p.log)
            else:
                value = trial.suggest_float(p.key, p.low, p.high, step=p.step, log=p.log)
            self.params[p.key] = value
            self.param_overrides += p.overrides(value)
        self.runs = [Run(self, i) for i in range(sweep.seeds)]
        self.reported = set(frozen.intermediate_values) if frozen is not None else set()
        for r in self.runs:
            r.read_values()

    def pending(self):
        now = time.time()
        return [r for r in self.runs if r.state in ("pending", "stopped") and r.not_before <= now]

    def running(self):
        return [r for r in self.runs if r.proc is not None]

    def finished(self):
        return all(r.state in ("done", "failed", "pruned") for r in self.runs)

    def new_intermediate(self):
        """Steps that every seed has reached and that are not yet reported: (step, mean)."""
        common = set.intersection(*[set(r.values) for r in self.runs])
        return [(s, statistics.fmean(r.values[s] for r in self.runs))
                for s in sorted(common - self.reported)]

    def objective(self):
        v = [r.objective() for r in self.runs]
        v = [x for x in v if x is not None]
        return statistics.fmean(v) if len(v) == len(self.runs) else None

    def summaries(self):
        return [r.summary() for r in self.runs]
