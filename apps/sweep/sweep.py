#!/usr/bin/python3
"""The driver behind `socnav sweep` (apps/sweep/README.md): an Optuna study (ask/tell, the
samplers, the median pruner from trial.report/should_prune) whose trials are `socnav train` run
folders under DIR/trials/. Run by apps/socnav/cmd_sweep.cc as
    /usr/bin/python3 sweep.py --socnav BIN <sweep.yaml> [key=value ...] [--out DIR] [--workers K]
        [--threads N] [--status]
"""

import argparse
import os
import shlex
import signal
import sys
import time
import warnings

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import report  # noqa: E402
import spec  # noqa: E402
import store  # noqa: E402
import trials  # noqa: E402
from spec import SweepError  # noqa: E402

# Trials at a time on this machine when --workers is not given: one per this many threads of the
# budget (measured on the 2-core machine, apps/sweep/README.md "Workers and threads": 2 trials of
# 1 thread gave 100-120 trials/hour where 1 trial of 2 threads gave 83-115).
THREADS_PER_WORKER = 1
# The importances and the pictures are rewritten at the end and at most this often.
FULL_REPORT_S = 300

masker = store.Masker("")


def say(msg):
    print(masker.mask(f"sweep: {msg}"), flush=True)


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="socnav sweep")
    ap.add_argument("--socnav", required=True, help="the socnav executable")
    ap.add_argument("args", nargs="*", help="sweep.yaml, then key=value")
    ap.add_argument("--out")
    ap.add_argument("--workers", type=int, default=0)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--status", action="store_true")
    return ap.parse_args(argv)


def command_line(a):
    """The command as the user typed it, for summary.md (passwords masked)."""
    words = ["socnav", "sweep", *a.args]
    for flag in ("out", "workers", "threads"):
        v = getattr(a, flag)
        if v:
            words += [f"--{flag}", str(v)]
    return masker.mask(" ".join(shlex.quote(w) for w in words))


class Sweeper:
    def __init__(self, a):
        global masker
        self.a = a
        positional = [x for x in a.args if "=" not in x]
        if not positional or "=" in a.args[0]:
            raise SweepError("sweep: expected a sweep file first (e.g. experiments/sweeps/"
                             "smoke.yaml)")
        if len(positional) > 1:
            raise SweepError(f"sweep: unexpected argument '{positional[1]}' (overrides are "
                             "key=value)")
        for x in a.args[1:]:  # mask a password given on the command line from the start
            if "://" in x:
                masker = store.Masker(x.split("=", 1)[1])
        self.sweep = spec.load(a.args[0], a.args[1:])
        self.out = os.path.abspath(a.out or os.path.join("sweeps", self.sweep.name))
        self.url = store.resolve_url(self.sweep.storage, self.out)
        masker = store.Masker(self.url)
        self.masker = masker
        self.socnav = os.path.abspath(a.socnav)
        if a.workers < 0 or a.threads < 0:
            raise SweepError("sweep: --workers and --threads must be at least 1")
        self.threads = a.threads or len(os.sched_getaffinity(0))
        self.workers = a.workers or max(1, self.threads // THREADS_PER_WORKER)
        share = max(1, self.threads // self.workers)
        # A share of one thread: the synchronous mode, where collection and the updates take
        # turns on one thread (the default mode needs one thread for each).
        self.thread_overrides = [f"train.threads={share}"] + \
            (["train.synchronous=true"] if share == 1 else [])
        if share == 1 and any(o.replace(" ", "") in ("train.synchronous=false",
                                                     "train.synchronous=False")
                              for o in self.sweep.overrides):
            raise SweepError("sweep.overrides.train.synchronous: false needs 2 threads per trial"
                             f" ({self.workers} workers on {self.threads} threads give 1)")
        self.share = share
        self.stop_signal = 0
        self.jobs = []
        self.last_report = 0.0
        self.last_full_report = time.time()

    # -- the study -------------------------------------------------------------------------------
    def open_study(self, create):
        import optuna
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
        sw = self.sweep
        kwargs = {}
        if store.kind(self.url) == "sqlite":
            kwargs = {"connect_args": {"timeout": 60}}
        elif store.kind(self.url) == "postgresql":
            kwargs = {"pool_pre_ping": True}
        seed = sw.sampler["seed"]
        if sw.sampler["type"] == "tpe":
            sampler = optuna.samplers.TPESampler(
                seed=seed, n_startup_trials=sw.sampler["startup_trials"], constant_liar=True)
        else:  # random; the grid's points are queued when the study is created
            sampler = optuna.samplers.RandomSampler(seed=seed)
        if sw.pruner["type"] == "median":
            pruner = optuna.pruners.MedianPruner(n_startup_trials=sw.pruner["startup_trials"],
                                                 n_warmup_steps=sw.pruner["warmup_steps"])
        else:
            pruner = optuna.pruners.NopPruner()
        try:
            self.cs = store.CriticalSection(self.url, sw.name)
            with self.cs.held():  # two processes creating the tables at once would collide
                storage = optuna.storages.RDBStorage(self.url, engine_kwargs=kwargs)
        except Exception as e:
            raise SweepError(f"sweep.storage: cannot open {self.masker.masked_url}: "
                             + self.masker.mask(str(e).splitlines()[0])) from None
        with self.cs.held():
            if not create:
                try:
                    self.study = optuna.load_study(study_name=sw.name, storage=storage,
                                                   sampler=sampler, pruner=pruner)
                except KeyError:
                    return False
                return True
            try:
                self.study = optuna.create_study(
                    study_name=sw.name, storage=storage, sampler=sampler, pruner=pruner,
                    direction=sw.objective["direction"], load_if_exists=True)
            except ValueError as e:
                raise SweepError(f"sweep.name: study '{sw.name}': {e}") from None
            desc = {"space": sw.description(), "sampler": sw.sampler["type"],
                    "seeds": sw.seeds, "metric": sw.objective["metric"]}
            have = self.study.user_attrs.get("sweep")
            if have is None:
                self.study.set_user_attr("sweep", desc)
                if self.study.direction.name.lower() != sw.objective["direction"]:
                    raise SweepError(f"sweep.name: study '{sw.name}' exists with direction "
                                     f"{self.study.direction.name.lower()}")
                for e in sw.enqueue:
                    self.study.enqueue_trial({k: sw.param(k).encode(v) for k, v in e.items()})
                if sw.sampler["type"] == "grid":
                    import itertools
                    points = itertools.product(*[p.grid() for p in sw.params])
                    for point in itertools.islice(points, max(0, sw.total() - len(sw.enqueue))):
                        self.study.enqueue_trial(dict(zip([p.key for p in sw.params], point)))
            elif have != desc:
                raise SweepError(f"sweep.name: the study '{sw.name}' in "
                                 f"{self.masker.masked_url} was made by another sweep file "
                                 "(space, sampler, seeds or metric differ); use another name")
        return True

    def acquire(self):
        """The next trial for this process: one whose worker is gone (resumed from its
        checkpoints, the same number and folder), else a new one while the study is short of its
        total. None when there is neither."""
        import optuna
        from optuna.trial import TrialState
        mine = {j.number for j in self.jobs}
        with self.cs.held():
            all_trials = self.study.get_trials(deepcopy=False)
            for t in all_trials:
                if t.state == TrialState.RUNNING and t.number not in mine and \
                        store.lease_is_dead(t.user_attrs.get("lease")):
                    trial = optuna.trial.Trial(self.study, t._trial_id)
                    trial.set_user_attr("lease", store.new_lease(self.sweep.lease_seconds))
                    job = trials.Job(self.sweep, trial, self.out, self.socnav,
                                     self.thread_overrides, frozen=t)
                    say(f"trial {t.number}: taken over from "
                        f"{store.describe_lease(t.user_attrs.get('lease'))}, resumed from its "
                        "checkpoints")
                    return job
            started = sum(1 for t in all_trials if t.state != TrialState.WAITING)
            if started >= self.sweep.total():
                return None
            trial = self.study.ask()
            trial.set_user_attr("lease", store.new_lease(self.sweep.lease_seconds))
            job = trials.Job(self.sweep, trial, self.out, self.socnav, self.thread_overrides)
            trial.set_user_attr("runs", job.summaries())
        say(f"trial {job.number}: " + " ".join(job.param_overrides) + f" -> "
            f"{trials.run_folder(job.number, 0, self.sweep.seeds)}"
            + (f" (+{self.sweep.seeds - 1} seeds)" if self.sweep.seeds > 1 else ""))
        return job

    # -- the loop --------------------------------------------------------------------------------
    def on_signal(self, sig, _frame):
        if self.stop_signal:  # a second one: stop the runs the hard way
            for j in self.jobs:
                for r in j.runs:
                    if r.proc is not None and r.proc.poll() is None:
                        r.proc.kill()
        self.stop_signal = sig

    def run(self):
        sw = self.sweep
        spec.check_with_socnav(sw, self.socnav)
        os.makedirs(self.out, exist_ok=True)
        if store.kind(self.url) == "sqlite":
            self.lock = store.SqliteLock(store.sqlite_path(self.url))
        self.open_study(create=True)
        self.write_resolved_sweep()
        signal.signal(signal.SIGINT, self.on_signal)
        signal.signal(signal.SIGTERM, self.on_signal)
        say(f"study {sw.name} in {self.masker.masked_url}: {sw.total()} trials, "
            f"{self.workers} at a time with {self.share} thread(s) each, in {self.out}")
        exhausted_at = None
        last_renew = time.time()
        while True:
            stopping = bool(self.stop_signal)
            for j in list(self.jobs):
                if stopping:
                    for r in j.runs:
                        r.stop()
                for r in j.runs:
                    r.poll()
                if not stopping and not getattr(j, "pruning", False):
                    self.report_values(j)
                if getattr(j, "pruning", False):
                    if not j.running():
                        self.finish(j, "pruned")
                elif j.finished():
                    self.finish(j, "failed" if any(r.state == "failed" for r in j.runs)
                                else "complete")
                elif not j.running() and any(r.state == "failed" for r in j.runs):
                    for r in j.runs:
                        if r.state != "failed" and r.state != "done":
                            r.state = "failed"
                    self.finish(j, "failed")
            if stopping:
                if not any(j.running() for j in self.jobs):
                    break
            else:
                free = self.workers - sum(len(j.running()) for j in self.jobs)
                while free > 0:
                    nxt = next((r for j in self.jobs if not getattr(j, "pruning", False)
                                and not any(r.state == "failed" for r in j.runs)
                                for r in j.pending()), None)
                    if nxt is not None:
                        nxt.start()
                        free -= 1
                        continue
                    if exhausted_at and time.time() - exhausted_at < sw.lease_seconds / 2:
                        break
                    job = self.acquire()
                    if job is None:
                        exhausted_at = time.time()
                        break
                    exhausted_at = None
                    self.jobs.append(job)
                if not self.jobs and exhausted_at:
                    break
            if time.time() - last_renew > sw.lease_seconds / 4:
                last_renew = time.time()
                for j in self.jobs:
                    j.trial.set_user_attr("lease", store.new_lease(sw.lease_seconds))
                    j.trial.set_user_attr("runs", j.summaries())
            if time.time() - self.last_report > 60:
                self.write_reports(full=time.time() - self.last_full_report > FULL_REPORT_S)
            time.sleep(0.25)

        if self.stop_signal:
            stopped = []
            for j in self.jobs:
                j.trial.set_user_attr("runs", j.summaries())
                j.trial.set_user_attr("lease", store.released_lease())
                stopped.append(str(j.number))
            self.write_reports(full=True)
            what = "interrupted" if self.stop_signal == signal.SIGINT else "terminated"
            say(f"{what}; " + (f"trial(s) {', '.join(stopped)} stopped with checkpoints; "
                               if stopped else "") + "the same command resumes the sweep")
            return 128 + self.stop_signal
        self.write_reports(full=True)
        rs = report.rows(self.study, sw, {})
        say(f"done: {len(rs)} of {sw.total()} trials in the study; {self.out}/summary.md")
        return 0

    def report_values(self, j):
        from optuna.trial import TrialState  # noqa: F401
        for step, value in j.new_intermediate():
            j.trial.report(value, step)
            j.reported.add(step)
            if self.sweep.pruner["type"] != "none" and j.trial.should_prune():
                say(f"trial {j.number}: pruned at {step} env steps ({self.sweep.objective['metric']}"
                    f" {value:g}, below the median of the finished trials)")
                j.pruning = True
                for r in j.runs:
                    if r.state in ("pending", "stopped", "running"):
                        r.state = "pruned"
                        r.stop()
                        r.save()
                return

    def finish(self, j, state):
        from optuna.trial import TrialState
        value = j.objective()
        if state == "complete" and value is None:
            state = "failed"
            j.error = "no validation values (validation.jsonl)"
        j.trial.set_user_attr("runs", j.summaries())
        if j.error:
            j.trial.set_user_attr("error", self.masker.mask(j.error))
        if state == "complete":
            self.study.tell(j.trial, value)
        else:
            self.study.tell(j.trial, state=TrialState.PRUNED if state == "pruned"
                            else TrialState.FAIL)
        self.jobs.remove(j)
        say(f"trial {j.number}: {state}" + (f", {self.sweep.objective['metric']} {value:g}"
                                            if value is not None else "")
            + (f" ({j.error})" if state == "failed" and j.error else ""))
        self.write_reports(full=time.time() - self.last_full_report > FULL_REPORT_S)

    # -- outputs ---------------------------------------------------------------------------------
    def write_resolved_sweep(self):
        import yaml
        sw = self.sweep
        d = {"sweep": {"name": sw.name, "base": sw.base, "overrides": sw.overrides,
                       "space": {p.key: {k: v for k, v in {
                           "type": p.type, "low": getattr(p, "low", None),
                           "high": getattr(p, "high", None), "log": p.log or None,
                           "step": p.step, "choices": p.choices, "also": p.also or None}.items()
                           if v is not None} for p in sw.params},
                       "sampler": sw.sampler, "trials": sw.trials, "seeds": sw.seeds,
                       "seed_keys": sw.seed_keys,
                       "trial_budget": {"steps": sw.budget_steps, "minutes": sw.budget_minutes},
                       "objective": sw.objective, "pruner": sw.pruner,
                       "storage": self.masker.masked_url, "enqueue": sw.enqueue,
                       "lease_seconds": sw.lease_seconds}}
        text = "# The resolved sweep (storage password masked; written by socnav sweep)\n" + \
            yaml.safe_dump(d, sort_keys=False)
        trials.write_atomic(os.path.join(self.out, "sweep.yaml"), self.masker.mask(text))

    def eval_hint(self, row):
        """`socnav eval` on the trial's best checkpoint; `sac:` applies the sensor settings the
        policy was trained with, so none are repeated."""
        folder = trials.run_folder(row.number, 0, self.sweep.seeds)
        ckpt = os.path.join(self.out, folder, "checkpoints", "best.ckpt")
        return f"socnav eval configs/eval/val.yaml --local {shlex.quote('sac:' + ckpt)}"

    def best_config(self, row):
        import yaml
        cache = getattr(self, "_best_cache", {})
        if row.number in cache:
            return cache[row.number]
        path = os.path.join(self.out, trials.run_folder(row.number, 0, self.sweep.seeds),
                            "config.yaml")
        cfg = None
        if os.path.exists(path):
            with open(path) as f:
                cfg = yaml.safe_load(f)
        else:  # the trial ran on another machine: resolve the same config here
            sw = self.sweep
            ov = [o for p in sw.params if p.key in row.params
                  for o in p.overrides(p.encode(row.params[p.key]))]
            seeds = [f"{k}={trials.seed_value(row.number, 0)}" for k in sw.seed_keys]
            cfg, _ = spec.print_config(self.socnav, sw.base,
                                       sw.overrides + ov + seeds + self.thread_overrides)
        cache[row.number] = cfg
        self._best_cache = cache
        return cfg

    def write_reports(self, full):
        """trials.csv, summary.md and best.yaml; with `full` also the importances (fANOVA fits a
        forest) and the pictures, at the end and at most every FULL_REPORT_S seconds."""
        sw = self.sweep
        self.last_report = time.time()
        if full:
            self.last_full_report = time.time()
        live = {j.number: j.summaries() for j in self.jobs}
        rs = report.rows(self.study, sw, live)
        out = self.out
        trials.write_atomic(os.path.join(out, "trials.csv"),
                            self.masker.mask(report.trials_csv(rs, sw)))
        trials.write_atomic(os.path.join(out, "summary.md"), self.masker.mask(report.summary_md(
            rs, sw, self.study if full else None, self.masker.masked_url, command_line(self.a),
            out, self.eval_hint)))
        b = report.best_row(rs, sw.objective["direction"])
        if b is not None:
            cfg = self.best_config(b)
            if cfg:
                header = [f"The best trial of sweep {sw.name}: trial {b.number}, "
                          f"{sw.objective['metric']} {report.fmt(b.objective)} "
                          f"({sw.objective['reduce']}, mean of {b.n} seed(s)).",
                          "Its run's resolved config, with the trial's budget; the thread "
                          "counts are 0 (derived from the machine's cores).",
                          f"socnav train best.yaml --out runs/{sw.name}-best"]
                trials.write_atomic(os.path.join(out, "best.yaml"), self.masker.mask(
                    report.best_yaml(cfg, b, sw, header)))
        if full:
            report.plots(rs, sw, out)

    def status(self):
        if store.kind(self.url) == "sqlite" and not os.path.exists(store.sqlite_path(self.url)):
            print(f"no study '{self.sweep.name}' yet ({self.masker.masked_url})")
            return 0
        if not self.open_study(create=False):
            print(f"no study '{self.sweep.name}' yet in {self.masker.masked_url}")
            return 0
        rs = report.rows(self.study, self.sweep, {})
        sys.stdout.write(self.masker.mask(report.status_table(rs, self.sweep,
                                                               self.sweep.total())))
        return 0


def main(argv):
    # What socnav sets for itself before its runtimes start (apps/socnav/main.cc): set here, its
    # processes (every trial, every config check) start without re-executing themselves.
    os.environ.setdefault("OMP_WAIT_POLICY", "passive")
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    a = parse_args(argv)
    try:
        s = Sweeper(a)
        try:  # after the sweep file's checks, which do without it
            import optuna  # noqa: F401
        except ImportError as e:
            raise SweepError(f"sweep: {sys.executable} lacks {e.name} (scripts/setup.sh installs "
                             "python3-optuna, python3-matplotlib, python3-sklearn)") from None
        return s.status() if a.status else s.run()
    except SweepError as e:
        print(masker.mask(f"socnav: error: {e}"), file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # Ctrl-C before the trials started (their handler is not set yet)
        print("sweep: interrupted before any trial started", file=sys.stderr)
        return 130
    except Exception as e:  # the storage went away, ...: one line, without the password
        import traceback
        if os.environ.get("SOCNAV_SWEEP_DEBUG"):
            traceback.print_exc()
        print(masker.mask(f"socnav: error: sweep: {type(e).__name__}: {e}"), file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
