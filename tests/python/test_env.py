"""socnav.VectorEnv: spaces, shapes, determinism, autoreset, views and bad inputs."""
import subprocess
import sys

import numpy as np
import pytest

import socnav
from conftest import SMALL


def make(n=4, **kw):
    kw.setdefault("overrides", SMALL)
    return socnav.VectorEnv(num_envs=n, threads=1, **kw)


def rollout(env, seed, steps, action_seed=0):
    """Copies of everything the loop sees, for comparing runs."""
    rng = np.random.default_rng(action_seed)
    obs, _ = env.reset(seed=seed)
    out = [{k: v.copy() for k, v in obs.items()}]
    for _ in range(steps):
        a = rng.uniform(-1, 1, (env.num_envs, 2)).astype(np.float32)
        obs, r, te, tr, infos = env.step(a)
        out.append({**{k: v.copy() for k, v in obs.items()}, "r": r.copy(), "te": te.copy(),
                    "tr": tr.copy()})
    return out


def same(a, b):
    return all(np.array_equal(x[k], y[k]) for x, y in zip(a, b) for k in x)


def test_spaces_shapes_dtypes_and_contains():
    with make(3) as env:
        assert env.num_envs == 3
        assert env.metadata["autoreset_mode"] == "same_step"
        s = env.single_observation_space
        assert s["vector"].shape == (26,) and s["vector"].dtype == np.float32
        assert s["local_map"].shape == (100, 100) and s["local_map"].dtype == np.uint8
        assert s["ped_map"].shape == (100, 100)
        assert env.single_action_space.shape == (2,)
        assert env.action_space.shape == (3, 2)
        assert env.observation_space["vector"].shape == (3, 26)
        obs, infos = env.reset(seed=1)
        assert infos == {}
        assert set(obs) == {"vector", "local_map", "ped_map"}
        assert obs["vector"].dtype == np.float32 and obs["vector"].shape == (3, 26)
        assert obs["local_map"].dtype == np.uint8 and obs["local_map"].shape == (3, 100, 100)
        assert env.observation_space.contains(obs)
        for _ in range(60):
            a = env.action_space.sample()
            assert env.action_space.contains(a)
            obs, r, te, tr, infos = env.step(a)
            assert env.observation_space.contains(obs)
            for i in range(3):
                assert env.single_observation_space.contains({k: v[i] for k, v in obs.items()})
        assert r.dtype == np.float32 and r.shape == (3,)
        assert te.dtype == np.bool_ and tr.dtype == np.bool_
        # The maps hold the codes the spaces allow, and the robot sees something.
        assert set(np.unique(obs["local_map"])) <= {0, 1, 2} and (obs["local_map"] == 1).any()
        # A space rejects what is out of it.
        bad = {k: v.copy() for k, v in obs.items()}
        bad["vector"][0, 0] = 3.0
        assert not env.observation_space.contains(bad)
        assert not env.single_action_space.contains(np.array([0.0, 2.0], np.float32))


def test_memory_slots_widen_the_vector():
    with make(2, overrides={**SMALL, "sensor.memory.steps": 5}) as env:
        obs, _ = env.reset(seed=0)
        assert obs["vector"].shape[1] > 26
        assert env.single_observation_space["vector"].shape == (obs["vector"].shape[1],)


def test_same_seed_same_trajectories_other_seed_differs():
    with make() as env:
        a = rollout(env, seed=7, steps=120)
        b = rollout(env, seed=7, steps=120)  # a re-seeding reset starts the schedule over
        c = rollout(env, seed=8, steps=120)
    with socnav.VectorEnv(num_envs=4, threads=2, overrides=SMALL) as other:
        d = rollout(other, seed=7, steps=120)  # another instance, another thread count
    assert same(a, b) and same(a, d)
    assert not np.array_equal(a[0]["vector"], c[0]["vector"])
    assert not same(a, c)
    # seed=None continues the schedule: new episodes.
    with make() as env:
        first, _ = env.reset(seed=7)
        first = first["vector"].copy()
        again, _ = env.reset()
        assert not np.array_equal(first, again["vector"])
    # Gymnasium's expansion of an int seed is accepted, other lists are refused.
    with make() as env:
        obs, _ = env.reset(seed=[7, 8, 9, 10])
        assert np.array_equal(obs["vector"], a[0]["vector"])
        with pytest.raises(ValueError, match="seed list"):
            env.reset(seed=[1, 5, 2, 3])


def test_crowd_models_groups_and_waiting_through_overrides():
    """Issue 30's crowds reach Python as they reach the CLI: each is deterministic for a seed
    and thread count, and each moves the pedestrians differently from the protocol's ORCA."""
    people = {"crowd.model": "mix", "crowd.group_lambda": 1.1, "crowd.talk_share": 0.5,
              "crowd.wait_share": 0.33, "crowd.peds_min": 6, "crowd.peds_max": 8}
    base = {**SMALL, "crowd.peds_min": 6, "crowd.peds_max": 8}
    with make(overrides={**base, **people}) as env:
        a = rollout(env, seed=3, steps=60)
    with socnav.VectorEnv(num_envs=4, threads=2, overrides={**base, **people}) as env:
        b = rollout(env, seed=3, steps=60)
    with make(overrides=base) as env:
        orca = rollout(env, seed=3, steps=60)
    assert same(a, b)
    assert not same(a, orca)
    with pytest.raises(socnav.ConfigError, match="talk_share is for groups"):
        socnav.VectorEnv(num_envs=1, overrides={**SMALL, "crowd.talk_share": 0.5})


def test_autoreset_boundary_against_disabled_autoreset():
    """final_obs is what the step would have returned without the autoreset, and the next
    observation is the reset episode's first (as reset_mask gives it)."""
    n, rng = 4, np.random.default_rng(3)
    same_step = make(n)
    disabled = make(n, autoreset_mode="disabled")
    assert disabled.metadata["autoreset_mode"] == "disabled"
    o1, _ = same_step.reset(seed=11)
    o2, _ = disabled.reset(seed=11)
    ended = 0
    for _ in range(200):
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        o1, r1, te1, tr1, i1 = same_step.step(a)
        o2, r2, te2, tr2, i2 = disabled.step(a)
        assert np.array_equal(r1, r2) and np.array_equal(te1, te2) and np.array_equal(tr1, tr2)
        done = te1 | tr1
        if done.any():
            ended += int(done.sum())
            assert np.array_equal(i1["_final_obs"], done)
            assert np.array_equal(i1["final_info"]["_success"], done)
            for k in o1:
                assert np.array_equal(i1["final_obs"][k][done], o2[k][done]), k
                # The returned observation of an ended env is not its final one ...
            assert not np.array_equal(o1["vector"][done], o2["vector"][done])
            fi = i1["final_info"]
            assert np.array_equal(fi["success"][done] | fi["collision"][done]
                                  | fi["timeout"][done], np.ones(int(done.sum()), bool))
            assert np.array_equal(fi["timeout"][done], tr1[done])
            assert (fi["steps"][done] > 0).all() and (fi["steps"][done] <= 40).all()
            assert all(s in same_step.scene_names for s in fi["scene"][done])
            # ... it is the first of the next episode, as a masked reset starts it.
            o2, _ = disabled.reset(options={"reset_mask": done})
        for k in o1:
            assert np.array_equal(o1[k], o2[k]), k
    assert ended >= 8  # 40-step episodes: every env ended several times
    same_step.close()
    disabled.close()


def test_observations_are_read_only_views_and_copy_gives_copies():
    with make(2) as env:
        obs, _ = env.reset(seed=0)
        before = obs["vector"].copy()
        with pytest.raises(ValueError):
            obs["vector"][0, 0] = 0.5
        env.step(np.zeros((2, 2), np.float32))
        assert not np.array_equal(before, obs["vector"])  # the view shows the new step
    with make(2, copy=True) as env:
        obs, _ = env.reset(seed=0)
        kept = obs["vector"]
        snapshot = kept.copy()
        env.step(np.zeros((2, 2), np.float32))
        assert np.array_equal(kept, snapshot)  # a copy is not overwritten
        kept[0, 0] = 0.0  # and it is writable


def test_views_outlive_close():
    env = make(2)
    obs, _ = env.reset(seed=0)
    before = obs["local_map"].copy()
    assert before.any()  # the robot sees something of the map after a reset
    env.close()
    assert env.closed
    assert np.array_equal(obs["local_map"], before)  # the engine buffer is kept alive
    with pytest.raises(socnav.UsageError, match="closed"):
        env.step(np.zeros((2, 2), np.float32))


def test_float64_actions_and_nan_actions_are_clamped_and_counted():
    with make(2) as env:
        env.reset(seed=5)
        counted = 0
        for _ in range(45):
            obs, r, te, tr, infos = env.step(np.array([[np.nan, 0.0], [0.5, 7.0]]))
            assert np.isfinite(obs["vector"]).all() and np.isfinite(r).all()
            if infos:
                counted += int(infos["final_info"]["clamped_actions"][infos["_final_info"]].sum())
        assert counted > 0


def test_bad_inputs_raise_with_the_cli_message():
    with make(2) as env:
        with pytest.raises(socnav.UsageError, match="reset"):
            env.step(np.zeros((2, 2), np.float32))
        env.reset(seed=0)
        with pytest.raises(ValueError, match=r"shape \(2, 2\), got \(3, 2\)"):
            env.step(np.zeros((3, 2), np.float32))
        with pytest.raises(ValueError, match=r"got \(4,\)"):
            env.step(np.zeros(4, np.float32))
        with pytest.raises(ValueError, match="floating point"):
            env.step(np.zeros((2, 2), np.int64))
        with pytest.raises(ValueError):
            env.step("left")
        with pytest.raises(ValueError, match="reset_mask"):
            env.reset(options={"reset_mask": [True]})
        with pytest.raises(ValueError, match="unknown options"):
            env.reset(options={"bogus": 1})
        env.step(np.zeros((2, 2), np.float32))  # still usable after the errors
    with pytest.raises(socnav.ConfigError, match="crowd.peds_mux.*crowd.peds_max"):
        socnav.VectorEnv(num_envs=2, overrides={"crowd.peds_mux": 3})
    with pytest.raises(ValueError, match="num_envs"):
        socnav.VectorEnv(num_envs=0)
    with pytest.raises(FileNotFoundError, match="no such"):
        socnav.VectorEnv(num_envs=1, maps=["/nonexistent/map.yaml"])
    with pytest.raises(FileNotFoundError, match="no such config file"):
        socnav.VectorEnv("/nonexistent/config.yaml")
    with pytest.raises(socnav.MissingFileError):
        socnav.load_map("NoSuchScene_0", maps_dir="/nonexistent")
    with pytest.raises(ValueError, match="autoreset_mode"):
        socnav.VectorEnv(num_envs=1, autoreset_mode="next_step")


def test_same_message_as_the_cli(socnav_binary, tmp_path):
    r = subprocess.run([socnav_binary, "maps", "info", "proc:1", "crowd.peds_mux=3"],
                       capture_output=True, text=True)
    assert r.returncode == 2
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("socnav: error: ")
    with pytest.raises(socnav.ConfigError) as e:
        socnav.VectorEnv(num_envs=1, overrides={"crowd.peds_mux": 3})
    assert str(e.value) == line[len("socnav: error: "):]


def test_scene_sets_maps_and_configs(tmp_path):
    with socnav.VectorEnv(num_envs=2, threads=1, maps=["proc:3:16"]) as env:
        assert env.scene_names == ["proc:3:16"]
        env.reset(seed=0)
    with socnav.VectorEnv(num_envs=2, threads=1, overrides={"env.scenes": "proc",
                                                            "env.split": "val"}) as env:
        assert env.scene_names and all(s.startswith("proc:") for s in env.scene_names)
    yaml = tmp_path / "world.yaml"
    yaml.write_text("crowd:\n  peds_max: 3\nepisode:\n  max_steps: 30\n")
    with socnav.VectorEnv(str(yaml), num_envs=1, threads=1) as env:
        assert "max_steps: 30" in env.config_yaml
    grid, meta = socnav.load_map("proc:3:16")
    assert grid.dtype == np.uint8 and grid.shape == (meta["height"], meta["width"])
    assert meta["free"] == int((grid == 0).sum()) > 0
    assert meta["free"] + meta["occupied"] + meta["unknown"] == grid.size


def test_import_loads_no_torch():
    code = ("import sys, socnav; env = socnav.VectorEnv(num_envs=1, threads=1); env.reset(); "
            "print('torch' in sys.modules, 'socnav._learner' in sys.modules, "
            "'libtorch' in open('/proc/self/maps').read())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False", "False"]
