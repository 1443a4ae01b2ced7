"""A 4-trial grid on SQLite in a temporary folder, 2 workers: every point once, the outputs,
and best.yaml trains."""

import re
import shlex

from conftest import SOURCE, csv_rows, read, run, sessions, sweep_cmd, write_sweep


def test_grid_two_workers(tmp_path, socnav):
    sweep = write_sweep(tmp_path / "grid.yaml")
    out = tmp_path / "out"
    r = run(sweep_cmd(socnav, sweep, out, "--workers", 2, "--threads", 2))
    assert r.returncode == 0, r.stdout + r.stderr
    # Every grid point once, each in its own run folder, trained once to the budget.
    rows = csv_rows(out)
    points = sorted((row["params.learner.actor_lr"], row["params.train.updates_per_step"])
                    for row in rows)
    assert points == sorted([(a, u) for a in ("0.003", "0.001") for u in ("0.25", "0.5")])
    assert sorted(int(row["number"]) for row in rows) == [0, 1, 2, 3]
    for row in rows:
        assert row["state"] == "complete", row
        assert int(row["env_steps"]) == 2000, row
        assert row["objective"] != ""
        folder = out / "trials" / row["number"]
        assert (folder / "checkpoints" / "best.ckpt").exists()
        assert len(sessions(folder)) == 1
        # The trial's parameters reached its run (the resolved config of the run folder).
        cfg = read(folder / "config.yaml")
        assert re.search(r"actor_lr: " + row["params.learner.actor_lr"], cfg), cfg
        assert "synchronous: true" in cfg  # one thread per trial: the synchronous mode
    # Two trials ran at a time: the second started before the first finished.
    log = r.stdout
    assert log.index("trial 1: learner") < log.index("trial 0: complete"), log

    summary = read(out / "summary.md")
    assert "socnav sweep" in summary and "--workers 2" in summary
    ranked = re.findall(r"^\| (\d+) \| (\d+) \| complete \| ([0-9.]+) \|", summary, re.M)
    assert [int(x[0]) for x in ranked] == [1, 2, 3, 4]
    values = [float(x[2]) for x in ranked]
    assert values == sorted(values, reverse=True)
    assert "## Parameter importances" in summary
    for png in ("objective_vs_trial.png", "objective_vs_params.png"):
        assert read_bytes(out / png)[:8] == b"\x89PNG\r\n\x1a\n"

    # best.yaml is the best trial's config and trains as it is.
    best_number = int(ranked[0][1])
    best = read(out / "best.yaml")
    assert f"trial {best_number}" in best
    best_row = next(row for row in rows if int(row["number"]) == best_number)
    assert re.search(r"actor_lr: " + best_row["params.learner.actor_lr"], best)
    t = run([socnav, "train", str(out / "best.yaml"), "--budget-steps", "1000", "--quiet",
             "--out", str(tmp_path / "best-run")])
    assert t.returncode == 0, t.stdout + t.stderr
    assert "1000 env steps" in t.stdout
    # The eval command summary.md gives, as a shell reads it, on the best trial's checkpoint
    # (one short episode); the policy brings its own sensor settings.
    ckpt = out / "trials" / str(best_number) / "checkpoints" / "best.ckpt"
    hint = next(ln for ln in summary.splitlines() if ln.startswith("socnav eval "))
    words = shlex.split(hint)
    assert words[:3] == ["socnav", "eval", "configs/eval/val.yaml"] and f"sac:{ckpt}" in words
    e = run([socnav] + words[1:] + ["episode.max_steps=60", "--episodes", "1", "--quiet",
                                    "--out", str(tmp_path / "eval")], cwd=SOURCE)
    assert e.returncode == 0, e.stdout + e.stderr

    # --status: the table, from the study alone.
    s = run(sweep_cmd(socnav, sweep, out, "--status"))
    assert s.returncode == 0, s.stderr
    assert "4 of 4 trials: 4 complete" in s.stdout
    assert len([ln for ln in s.stdout.splitlines() if " complete " in ln]) == 4

    # The same command again: the study has its total, nothing runs.
    again = run(sweep_cmd(socnav, sweep, out, "--workers", 2, "--threads", 2))
    assert again.returncode == 0, again.stderr
    assert "learner.actor_lr=" not in again.stdout
    assert all(len(sessions(out / "trials" / str(n))) == 1 for n in range(4))


def read_bytes(p):
    with open(p, "rb") as f:
        return f.read()
