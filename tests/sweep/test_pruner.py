"""The median pruner stops a trial that is clearly below the finished trials (a learning rate of
0 leaves the policy where it started), and the study records it as pruned."""

import re

from conftest import csv_rows, read, run, sessions, sweep_cmd, write_sweep


def test_median_pruner_stops_lr0(tmp_path, socnav):
    sweep = write_sweep(
        tmp_path / "prune.yaml", name="prune",
        space={"learner.actor_lr": {"type": "categorical", "choices": [0.003, 0.002, 0.0]}},
        trials=3, trial_budget={"steps": 4000},
        pruner={"type": "median", "warmup_steps": 1000, "startup_trials": 2})
    out = tmp_path / "out"
    # One thread: the synchronous mode, where a run is a pure function of its config.
    r = run(sweep_cmd(socnav, sweep, out, "--workers", 1, "--threads", 1))
    assert r.returncode == 0, r.stdout + r.stderr
    rows = {float(x["params.learner.actor_lr"]): x for x in csv_rows(out)}
    assert rows[0.003]["state"] == "complete" and rows[0.002]["state"] == "complete", rows
    assert float(rows[0.003]["objective"]) > 0  # the working rates do learn something
    bad = rows[0.0]
    assert bad["state"] == "pruned", (rows, r.stdout)
    assert int(bad["env_steps"]) < 4000
    assert re.search(r"trial 2: pruned at \d+ env steps", r.stdout)
    folder = sweep.replace("prune.yaml", "") + "out/trials/2"
    assert len(sessions(folder)) == 1
    assert "pruned" in read(out / "summary.md")
