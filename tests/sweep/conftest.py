"""Shared pieces of the `socnav sweep` tests: the socnav binary (CTest passes $SOCNAV), the tiny
sweep file, and running a sweep in a temporary folder."""

import os
import signal
import subprocess
import sys
import time

import pytest
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(SOURCE, "apps", "sweep"))


def socnav_binary():
    b = os.environ.get("SOCNAV")
    if b:
        return b
    for d in ("build", "build-sweep"):
        p = os.path.join(SOURCE, d, "apps", "socnav", "socnav")
        if os.path.exists(p):
            return p
    pytest.skip("no socnav binary (set SOCNAV)")


@pytest.fixture
def socnav():
    return socnav_binary()


# OMP_WAIT_POLICY as socnav sets it for itself, so that it does not re-execute itself each start.
ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_WAIT_POLICY="passive",
           PYTHONDONTWRITEBYTECODE="1")


def write_sweep(path, **changes):
    """tests/sweep/tiny.yaml with its sweep keys changed (None deletes one); the base is made
    absolute so the sweep runs from any folder."""
    with open(os.path.join(HERE, "tiny.yaml")) as f:
        tree = yaml.safe_load(f)
    s = tree["sweep"]
    s["base"] = os.path.join(SOURCE, s["base"])
    for k, v in changes.items():
        if v is None:
            s.pop(k, None)
        else:
            s[k] = v
    with open(path, "w") as f:
        yaml.safe_dump(tree, f, sort_keys=False)
    return str(path)


def sweep_cmd(socnav, sweep_file, out, *extra):
    return [socnav, "sweep", str(sweep_file), "--out", str(out), *map(str, extra)]


def run(cmd, timeout=240, **kw):
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          env=kw.pop("env", ENV), timeout=timeout, cwd=kw.pop("cwd", SOURCE),
                          **kw)


def start(cmd, log_path, env=None):
    log = open(log_path, "w")
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env or ENV,
                            cwd=SOURCE)


def wait_for(pred, timeout, what):
    end = time.time() + timeout
    while time.time() < end:
        if pred():
            return
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def read(path):
    with open(path) as f:
        return f.read()


def csv_rows(out):
    import csv
    with open(os.path.join(out, "trials.csv")) as f:
        return list(csv.DictReader(f))


def sessions(run_dir):
    """The socnav train commands a run folder saw (one line per session in sweep-train.log)."""
    return [ln for ln in read(os.path.join(run_dir, "sweep-train.log")).splitlines()
            if ln.startswith("# ")]


@pytest.fixture
def killer():
    procs = []
    yield procs
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGKILL)
            p.wait()
