"""Every bad sweep file: exit status 2 and one `socnav: error:` line naming the key, before any
trial starts (no sweep folder is made)."""

import os

import pytest
import yaml

from conftest import SOURCE, run, sweep_cmd, write_sweep

# The cases run the driver that `socnav sweep` execs (apps/sweep/sweep.py) directly: the same
# code, without the front's start-up per case; test_bad_yaml_and_arguments goes through the front.
DRIVER = os.path.join(SOURCE, "apps", "sweep", "sweep.py")

LR = "learner.actor_lr"
CASES = [
    # (what to change in tiny.yaml's sweep, what the message must name)
    ({"space": {"learner.actr_lr": {"type": "float", "low": 1e-4, "high": 1e-3}}},
     ["sweep.space.learner.actr_lr", "learner.actor_lr"]),
    ({"space": {LR: {"type": "float", "low": 1e-3, "high": 1e-4}}},
     [f"sweep.space.{LR}", "above high"]),
    ({"space": {LR: {"type": "float", "low": 0.0, "high": 1e-3, "log": True}}},
     [f"sweep.space.{LR}", "log range"]),
    ({"space": {"learner.feature_dim": {"type": "categorical", "choices": [64, "big"]}}},
     ["sweep.space.learner.feature_dim", "big"]),
    ({"space": {"learner.feature_dim": {"type": "float", "low": 32, "high": 64}}},
     ["sweep.space.learner.feature_dim", "integer"]),
    ({"space": {"learner.feature_dim": {"type": "int", "low": 32, "high": 64, "setp": 8}}},
     ["sweep.space.learner.feature_dim", "setp", "step"]),
    ({"space": {LR: {"type": "flaot", "low": 1e-4, "high": 1e-3}}},
     [f"sweep.space.{LR}.type", "float"]),
    ({"space": {"train.threads": {"type": "int", "low": 1, "high": 2}}},
     ["sweep.space.train.threads"]),
    ({"space": {LR: {"type": "float", "low": 1e-4, "high": 1e-3}}},  # grid needs steps
     [f"sweep.space.{LR}", "grid"]),
    ({"trails": 4}, ["sweep.trails", "trials"]),
    ({"trials": 0}, ["sweep.trials"]),
    ({"sampler": "tpee"}, ["sweep.sampler", "tpe"]),
    ({"objective": {"metric": "validation_sucess"}}, ["sweep.objective.metric", "validation_sr"]),
    ({"objective": {"metric": "validation_sr", "reduce": "median"}}, ["sweep.objective.reduce"]),
    ({"objective": {"metric": "validation_sr", "k": 2}}, ["sweep.objective.k"]),
    ({"pruner": {"type": "hyperband"}}, ["sweep.pruner.type"]),
    ({"pruner": {"type": "median", "warmup": 10}}, ["sweep.pruner.warmup", "warmup_steps"]),
    ({"trial_budget": {"steps": 0, "minutes": 0}}, ["sweep.trial_budget"]),
    ({"trial_budget": {"step": 100}}, ["sweep.trial_budget.step", "steps"]),
    ({"base": "/no/such/train.yaml"}, ["sweep.base", "/no/such/train.yaml"]),
    ({"overrides": {"env.scene": "proc"}}, ["sweep.base/overrides", "env.scene", "env.scenes"]),
    ({"seeds": 0}, ["sweep.seeds"]),
    ({"name": "a b"}, ["sweep.name"]),
    ({"storage": "not a url"}, ["sweep.storage"]),
]


@pytest.mark.parametrize("change,words", CASES, ids=[",".join(c) for c, _ in CASES])
def test_bad_sweep_file(tmp_path, socnav, change, words):
    sweep = write_sweep(tmp_path / "bad.yaml", **change)
    if "sampler" not in change and "space" in change and "grid" not in words:
        with open(sweep) as f:  # a sampler that takes any space, so only the named case fails
            tree = yaml.safe_load(f)
        tree["sweep"]["sampler"] = "random"
        with open(sweep, "w") as f:
            yaml.safe_dump(tree, f)
    out = tmp_path / "out"
    r = run(["/usr/bin/python3", DRIVER, "--socnav", socnav, sweep, "--out", str(out)])
    assert r.returncode == 2, r.stdout + r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("socnav: error: "), r.stderr
    for w in words:
        assert w in lines[0], lines[0]
    assert not os.path.exists(out)


def test_bad_yaml_and_arguments(tmp_path, socnav):
    bad = tmp_path / "bad.yaml"
    bad.write_text("sweep: {name: [unclosed\n")
    r = run(sweep_cmd(socnav, bad, tmp_path / "out"))
    assert r.returncode == 2 and "invalid YAML" in r.stderr, r.stderr
    r = run([socnav, "sweep", str(tmp_path / "missing.yaml")])
    assert r.returncode == 2 and "no such sweep file" in r.stderr, r.stderr
    # A sweep key on the command line is checked like one in the file.
    good = write_sweep(tmp_path / "good.yaml")
    r = run(sweep_cmd(socnav, good, tmp_path / "out", "sweep.pruner.type=asha"))
    assert r.returncode == 2 and "sweep.pruner.type" in r.stderr, r.stderr
    assert not os.path.exists(tmp_path / "out")
