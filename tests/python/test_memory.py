"""A million env steps through the Python loop with flat resident memory."""
import numpy as np

import socnav


def rss_kib():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS")


def test_a_million_steps_with_flat_resident_memory():
    n = 32
    total = 1_000_000
    # A cheap world (one pedestrian, a short-range sensor with few rays, small ego maps) keeps
    # the million steps quick; the Python side (views, infos, autoresets) is the same.
    # Episodes of the default length: resets (A* for the robot and the crowd) dominate short ones.
    overrides = {"crowd.peds_min": 1, "crowd.peds_max": 1, "sensor.map_cells": 16,
                 "sensor.num_rays": 4, "sensor.range_m": 0.8}
    with socnav.VectorEnv(num_envs=n, threads=2, overrides=overrides) as env:
        env.reset(seed=0)
        actions = np.zeros((n, 2), np.float32)
        rng = np.random.default_rng(0)
        batches = total // n
        samples = []
        ended = 0
        for t in range(batches):
            if t % 64 == 0:
                rng.random(out=actions, dtype=np.float32)
                actions -= 0.5
            obs, r, te, tr, infos = env.step(actions)
            if infos:
                ended += int(infos["_final_info"].sum())
                _ = infos["final_info"]["scene"][infos["_final_info"]]
            if t % (batches // 10) == 0:
                samples.append(rss_kib())
        assert env.batch_steps * n >= total - n
    assert ended > 1000  # the autoreset path ran often
    # After the first tenth (allocator warm-up), resident memory grows by less than 2 MiB.
    growth = max(samples[2:]) - samples[1]
    assert growth < 2048, samples
