"""The Python loop equals the C++ BatchEnv bit for bit: against a C++ loop fed the same actions
(socnav_py_replay, tests/python/replay_actions.cc) and against `socnav rollout --json`."""
import json
import subprocess

import numpy as np

import socnav
from conftest import SMALL, final_record


def overrides_args(overrides):
    return [f"{k}={v}" for k, v in overrides.items()]


def test_python_loop_equals_the_cpp_loop(replay_binary, tmp_path):
    n, steps, seed = 3, 150, 21
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.2, 1.2, (steps, n, 2)).astype(np.float32)
    actions[10, 1, 0] = np.nan  # clamped and counted on both sides
    actions.tofile(tmp_path / "actions.f32")
    subprocess.run([replay_binary, "", str(n), str(seed), str(tmp_path / "actions.f32"),
                    str(tmp_path / "cpp")] + overrides_args(SMALL), check=True)

    def load(name, dtype, shape):
        return np.fromfile(tmp_path / "cpp" / name, dtype=dtype).reshape(shape)

    with socnav.VectorEnv(num_envs=n, threads=2, overrides=SMALL) as env:
        v, c = env.single_observation_space["vector"].shape[0], 100
        vec = load("vector.f32", np.float32, (steps + 1, n, v))
        local = load("local.u8", np.uint8, (steps + 1, n, c, c))
        ped = load("ped.u8", np.uint8, (steps + 1, n, c, c))
        reward = load("reward.f32", np.float32, (steps, n))
        term = load("terminated.u8", np.uint8, (steps, n)).astype(bool)
        trunc = load("truncated.u8", np.uint8, (steps, n)).astype(bool)
        fvec = load("final_vector.f32", np.float32, (steps, n, v))
        flocal = load("final_local.u8", np.uint8, (steps, n, c, c))
        fped = load("final_ped.u8", np.uint8, (steps, n, c, c))
        records = [json.loads(line) for line in open(tmp_path / "cpp" / "records.jsonl")]

        obs, _ = env.reset(seed=seed)
        bits = lambda a: np.ascontiguousarray(a).view(np.uint32)  # NaN-safe bit equality
        assert np.array_equal(bits(obs["vector"]), bits(vec[0]))
        assert np.array_equal(obs["local_map"], local[0]) and np.array_equal(obs["ped_map"], ped[0])
        seen = []
        for t in range(steps):
            obs, r, te, tr, infos = env.step(actions[t])
            assert np.array_equal(bits(obs["vector"]), bits(vec[t + 1])), t
            assert np.array_equal(obs["local_map"], local[t + 1]), t
            assert np.array_equal(obs["ped_map"], ped[t + 1]), t
            assert np.array_equal(bits(r), bits(reward[t])), t
            assert np.array_equal(te, term[t]) and np.array_equal(tr, trunc[t]), t
            if infos:
                m = infos["_final_obs"]
                assert np.array_equal(m, te | tr)
                fo = infos["final_obs"]
                assert np.array_equal(bits(fo["vector"][m]), bits(fvec[t][m])), t
                assert np.array_equal(fo["local_map"][m], flocal[t][m]), t
                assert np.array_equal(fo["ped_map"][m], fped[t][m]), t
                fi = infos["final_info"]
                for e in np.flatnonzero(m):
                    seen.append(final_record(fi, e))
            else:
                assert not (te | tr).any()
        assert len(records) >= 6
        assert len(seen) == len(records)
        for mine, theirs in zip(seen, records):
            assert mine == theirs  # every column of the C++ record, doubles exactly
        assert sum(r["clamped_actions"] for r in records) >= 1


def test_straight_policy_loop_equals_socnav_rollout(socnav_binary):
    """The Python loop with the straight policy's actions, passed through step(), gives the
    episodes `socnav rollout` prints."""
    n, episodes, seed = 2, 5, 4
    args = [socnav_binary, "rollout", "proc:5:18", "--policy", "straight", "--episodes",
            str(episodes), "--seed", str(seed), "--envs", str(n), "--json",
            "episode.max_steps=300", "crowd.peds_min=3", "crowd.peds_max=3"]
    cli = json.loads(subprocess.run(args, capture_output=True, text=True, check=True).stdout)
    with socnav.VectorEnv(num_envs=n, threads=1, maps=["proc:5:18"],
                          overrides={"episode.max_steps": 300, "crowd.peds_min": 3,
                                     "crowd.peds_max": 3}) as env:
        env.reset(seed=seed)
        got = []
        while len(got) < episodes:
            actions = env.trivial_actions("straight", seed)
            assert actions.dtype == np.float32 and actions.shape == (n, 2)
            obs, r, te, tr, infos = env.step(actions.astype(np.float64))  # converted back
            if infos:
                fi = infos["final_info"]
                for e in np.flatnonzero(infos["_final_info"]):
                    got.append(final_record(fi, e))
    assert got[:episodes] == cli
    assert any(r["success"] for r in cli)
