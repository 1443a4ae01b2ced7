"""kill -9 of the sweep process: its trial does not stay running for ever; the same command
again finds it (its lease names a process that is gone), resumes it from its checkpoint in the
same folder under the same number, and counts it once."""

import json
import os
import signal
import time

from conftest import csv_rows, read, run, sessions, start, sweep_cmd, wait_for, write_sweep


def test_kill9_recovery(tmp_path, socnav, killer):
    sweep = write_sweep(tmp_path / "grid.yaml", trials=2, trial_budget={"steps": 4000})
    out = tmp_path / "out"
    cmd = sweep_cmd(socnav, sweep, out, "--workers", 1, "--threads", 1)
    log = tmp_path / "first.log"
    p = start(cmd, log)
    killer.append(p)
    run0 = out / "trials" / "0"
    wait_for(lambda: (run0 / "checkpoints" / "latest").exists() or p.poll() is not None, 150,
             "trial 0's first checkpoint")
    assert p.poll() is None, read(log)
    train = json.loads(read(run0 / "sweep-run.json"))
    p.send_signal(signal.SIGKILL)
    p.wait()
    # The orphaned socnav train is told (SIGTERM on its parent's death): it saves and exits.
    pid = train["train_pid"]
    wait_for(lambda: not os.path.exists(f"/proc/{pid}") or
             read(f"/proc/{pid}/stat").split(")")[1].split()[0] == "Z", 60,
             "the orphaned socnav train to exit")
    status = run(sweep_cmd(socnav, sweep, out, "--status"))
    assert "(gone)" in status.stdout, status.stdout

    r = run(cmd)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "trial 0: taken over from" in r.stdout, r.stdout
    rows = csv_rows(out)
    assert sorted(int(x["number"]) for x in rows) == [0, 1], rows
    assert all(x["state"] == "complete" and int(x["env_steps"]) == 4000 for x in rows), rows
    s0 = sessions(run0)
    assert len(s0) == 2 and "--resume" in s0[1], s0
    assert len(sessions(out / "trials" / "1")) == 1
    assert "2 of 2 trials: 2 complete" in run(sweep_cmd(socnav, sweep, out, "--status")).stdout
