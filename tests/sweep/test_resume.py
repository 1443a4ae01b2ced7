"""Stop and resume: SIGTERM in the middle of a sweep stops the running trial with a checkpoint;
the same command again resumes it from there and runs the rest, none twice, up to the total."""

import signal

from conftest import csv_rows, read, run, sessions, start, sweep_cmd, wait_for, write_sweep


def test_sigterm_then_resume(tmp_path, socnav, killer):
    sweep = write_sweep(tmp_path / "grid.yaml", trials=3, trial_budget={"steps": 4000})
    out = tmp_path / "out"
    cmd = sweep_cmd(socnav, sweep, out, "--workers", 1, "--threads", 1)
    log = tmp_path / "first.log"
    p = start(cmd, log)
    killer.append(p)
    # Stop once the second trial has a checkpoint (the first one is complete by then).
    latest = out / "trials" / "1" / "checkpoints" / "latest"
    wait_for(lambda: latest.exists() or p.poll() is not None, 150, "trial 1's first checkpoint")
    assert p.poll() is None, read(log)
    p.send_signal(signal.SIGTERM)
    assert p.wait(60) == 128 + signal.SIGTERM, read(log)
    first = read(log)
    assert "terminated; trial(s) 1 stopped with checkpoints" in first, first
    rows = {int(r["number"]): r for r in csv_rows(out)}
    assert rows[0]["state"] == "complete" and rows[1]["state"] == "running", rows
    stopped_at = int(rows[1]["env_steps"])
    assert 0 < stopped_at < 4000
    assert "checkpoint saved" in read(out / "trials" / "1" / "sweep-train.log")
    status = run(sweep_cmd(socnav, sweep, out, "--status"))
    assert "2 of 3 trials: 1 complete, 0 pruned, 0 failed, 1 running" in status.stdout
    assert "stopped" in status.stdout

    r = run(cmd)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "trial 1: taken over from stopped" in r.stdout, r.stdout
    rows = csv_rows(out)
    assert sorted(int(x["number"]) for x in rows) == [0, 1, 2]
    assert all(x["state"] == "complete" and int(x["env_steps"]) == 4000 for x in rows), rows
    points = {(x["params.learner.actor_lr"], x["params.train.updates_per_step"]) for x in rows}
    assert len(points) == 3
    # Trial 0 ran once; trial 1 twice, the second session resuming its checkpoint; trial 2 once.
    assert len(sessions(out / "trials" / "0")) == 1
    s1 = sessions(out / "trials" / "1")
    assert len(s1) == 2 and "--resume" in s1[1] and "--resume" not in s1[0]
    assert len(sessions(out / "trials" / "2")) == 1
