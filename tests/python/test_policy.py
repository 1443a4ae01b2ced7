"""socnav.Policy on a checkpoint trained here by a tiny `socnav train` run, and `evaluate` with
it against `socnav eval`."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import socnav

SOURCE = os.path.join(os.path.dirname(__file__), "..", "..")
QUICK_TRAIN = os.path.join(SOURCE, "configs", "train", "quick.yaml")
QUICK_EVAL = os.path.join(SOURCE, "configs", "eval", "quick.yaml")


def train_tiny(socnav_binary, out, *overrides):
    """The quick preset made tiny (as tests/cli/train_cli_test.cc does): 400 env steps; the path
    of its best checkpoint."""
    subprocess.run([socnav_binary, "train", QUICK_TRAIN, "learner.encoder=vector",
                    "learner.hidden=[32,32]", "learner.batch_size=32", "replay.capacity=4000",
                    "train.num_envs=4", "train.warmup_steps=200", "train.log_interval=200",
                    "checkpoint.interval_steps=400", "validation.interval_steps=400",
                    "validation.episodes=1", "validation.num_envs=2", "episode.max_steps=60",
                    *overrides, "--out", str(out), "--budget-steps", "400"],
                   check=True, capture_output=True)
    return str(out / "checkpoints" / "best.ckpt")


@pytest.fixture(scope="module")
def checkpoint(socnav_binary, tmp_path_factory):
    return train_tiny(socnav_binary, tmp_path_factory.mktemp("train") / "run")


@pytest.fixture(scope="module")
def narrow_checkpoint(socnav_binary, tmp_path_factory):
    """A tiny run with a non-default sensor (a 180-degree field of view)."""
    return train_tiny(socnav_binary, tmp_path_factory.mktemp("train-narrow") / "run",
                      "sensor.fov_deg=180")


def test_policy_acts_on_the_env_batch(checkpoint):
    with socnav.VectorEnv(num_envs=3, threads=1, overrides={"episode.max_steps": 60}) as env:
        obs, _ = env.reset(seed=2)
        policy = socnav.Policy(checkpoint, env=env)
        assert policy.encoder == "vector" and policy.spec[:2] == (100, 26)
        a = policy(obs)
        assert a.dtype == np.float32 and a.shape == (3, 2)
        assert np.all(np.abs(a) <= 1)
        assert np.array_equal(a, policy(obs))  # the mean action is deterministic
        assert np.array_equal(a, socnav.Policy(checkpoint)(obs))
        sampled = policy(obs, sample=True)
        assert sampled.shape == (3, 2) and not np.array_equal(a, sampled)
        # Rows are independent of the batch: one env's observation alone gives its action.
        one = policy({k: v[1:2] for k, v in obs.items()})
        assert np.allclose(one, a[1:2], atol=1e-6)
        for _ in range(70):  # a loop through an autoreset
            obs, r, te, tr, infos = env.step(policy(obs))
            assert env.observation_space.contains(obs)


def test_policy_refuses_another_observation_and_bad_input(checkpoint, tmp_path):
    with socnav.VectorEnv(num_envs=2, threads=1, overrides={"sensor.fov_deg": 180}) as env:
        with pytest.raises(socnav.ConfigError, match="trained on another observation.*fov_deg"):
            socnav.Policy(checkpoint, env=env)
    with socnav.VectorEnv(num_envs=2, threads=1, overrides={"sensor.memory.steps": 4}) as env:
        with pytest.raises(socnav.ConfigError, match="vector_size is 26 in the checkpoint"):
            socnav.Policy(checkpoint, env=env)
    policy = socnav.Policy(checkpoint)
    obs = {"vector": np.zeros((2, 26), np.float32), "local_map": np.zeros((2, 100, 100), np.uint8),
           "ped_map": np.zeros((2, 100, 100), np.uint8)}
    assert policy(obs).shape == (2, 2)
    with pytest.raises(ValueError, match=r"obs\['vector'\] must be float32 of shape \(N, 26\)"):
        policy({**obs, "vector": np.zeros((2, 30), np.float32)})
    with pytest.raises(ValueError, match=r"obs\['ped_map'\].*\(2, 100, 100\)"):
        policy({**obs, "ped_map": np.zeros((3, 100, 100), np.uint8)})
    with pytest.raises(ValueError, match="no 'local_map'"):
        policy({"vector": obs["vector"], "ped_map": obs["ped_map"]})
    with pytest.raises(FileNotFoundError, match="no such file"):
        socnav.Policy(tmp_path / "missing.ckpt")
    junk = tmp_path / "junk.ckpt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(socnav.InputError):
        socnav.Policy(junk)


# The narrow checkpoint's sensor differs from the defaults: both ways apply its settings.
@pytest.mark.parametrize("trained", ["checkpoint", "narrow_checkpoint"])
def test_evaluate_sac_equals_socnav_eval(trained, request, socnav_binary, tmp_path):
    local = "sac:" + request.getfixturevalue(trained)
    subprocess.run([socnav_binary, "eval", QUICK_EVAL, "episode.max_steps=60", "--episodes", "1",
                    "--local", local, "--global", "none", "--quiet", "--out",
                    str(tmp_path / "cli")], check=True, capture_output=True)
    cli = json.load(open(tmp_path / "cli" / "summary.json"))
    mine = socnav.evaluate(QUICK_EVAL, local=local, global_="none", eval__episodes=1,
                           **{"episode.max_steps": 60})
    assert mine == cli
    assert mine["pooled"]["episodes"] == 8


def test_policy_is_loaded_lazily():
    code = ("import sys, socnav; print('socnav._learner' in sys.modules); "
            "socnav.learner_module(); print('socnav._learner' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "True"]


def test_env_takes_the_policys_sensor_settings(narrow_checkpoint):
    with socnav.VectorEnv(num_envs=2, threads=1) as plain:
        with pytest.raises(socnav.ConfigError, match="fov_deg"):
            socnav.Policy(narrow_checkpoint, env=plain)
    policy = socnav.Policy(narrow_checkpoint)
    for given in (policy, narrow_checkpoint):
        with socnav.VectorEnv(num_envs=2, threads=1, policy=given) as env:
            assert "fov_deg: 180" in env._env.sensor_yaml
            policy.check(env)
            obs, _ = env.reset(seed=1)
            assert policy(obs).shape == (2, 2)
    # An override that agrees is fine; one that contradicts is refused, naming the key.
    with socnav.VectorEnv(num_envs=1, threads=1, policy=policy, overrides={"sensor.fov_deg": 180}):
        pass
    with pytest.raises(socnav.ConfigError, match="sensor.fov_deg is 90 here but 180 in the policy"):
        socnav.VectorEnv(num_envs=1, threads=1, policy=policy, overrides={"sensor.fov_deg": 90})
