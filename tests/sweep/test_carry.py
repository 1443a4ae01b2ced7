"""experiments/sweeps/carry.sh: a stopped sweep's study carried to a new sweep folder (a machine
whose sweep folder did not survive) goes on there: finished trials are kept, the trial that was
running starts again from scratch, none is counted twice."""

import os
import signal

from conftest import SOURCE, csv_rows, read, run, sessions, start, sweep_cmd, wait_for, \
    write_sweep

CARRY = os.path.join(SOURCE, "experiments", "sweeps", "carry.sh")


def test_a_carried_study_goes_on_in_a_new_folder(tmp_path, socnav, killer):
    sweep = write_sweep(tmp_path / "grid.yaml", trials=3, trial_budget={"steps": 3000})
    first, record, second = tmp_path / "first", tmp_path / "record", tmp_path / "second"
    p = start(sweep_cmd(socnav, sweep, first, "--workers", 1, "--threads", 1), tmp_path / "1.log")
    killer.append(p)
    latest = first / "trials" / "1" / "checkpoints" / "latest"
    wait_for(lambda: latest.exists() or p.poll() is not None, 150, "trial 1's first checkpoint")
    # A snapshot while the sweep runs is consistent (SQLite's online backup).
    saved = run(["bash", CARRY, "save", str(first), str(record)])
    assert saved.returncode == 0, saved.stderr
    p.send_signal(signal.SIGTERM)
    assert p.wait(60) == 128 + signal.SIGTERM, read(tmp_path / "1.log")

    assert run(["bash", CARRY, "restore", str(second), str(tmp_path / "none")]).returncode == 2
    restored = run(["bash", CARRY, "restore", str(second), str(record)])
    assert restored.returncode == 0, restored.stderr
    again = run(["bash", CARRY, "restore", str(second), str(record)])
    assert again.returncode == 2 and "not overwritten" in again.stderr

    r = run(sweep_cmd(socnav, sweep, second, "--workers", 1, "--threads", 1))
    assert r.returncode == 0, r.stdout + r.stderr
    rows = {int(x["number"]): x for x in csv_rows(second)}
    assert sorted(rows) == [0, 1, 2]
    assert all(x["state"] == "complete" and int(x["env_steps"]) == 3000 for x in rows.values())
    # Trial 0 finished before the snapshot: kept, not run again here. Trial 1 was running: it
    # starts again without its checkpoints; trial 2 is new.
    assert not (second / "trials" / "0").exists()
    s1 = sessions(second / "trials" / "1")
    assert len(s1) == 1 and "--resume" not in s1[0]
    assert len(sessions(second / "trials" / "2")) == 1
