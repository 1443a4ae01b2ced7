#!/usr/bin/env python3
"""Env steps/s of a Python loop over socnav.VectorEnv (random actions) against `socnav bench env`
with the same settings, in one run: the two alternate `--rounds` times and the medians are
compared (the machine may be shared; alternating spreads the noise over both).

  /usr/bin/python3 experiments/python/bench_env.py [--envs 64] [--threads 2] [--peds 5]
      [--steps 2000] [--rounds 5] [--actions numpy|engine] [--socnav PATH] [--json]

--actions numpy (default): uniform actions drawn by numpy in the loop. --actions engine: the
bench's own random stream (VectorEnv.trivial_actions("random", 1)), so both loops step the same
trajectories and the ratio measures the Python side alone.
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import time

import numpy as np

import socnav

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def scene_set():
    """As `socnav bench env --maps train`: iGibson's training maps when present, else proc."""
    maps = os.environ.get("SOCNAV_MAPS") or os.path.join(ROOT, "..", "shared", "maps", "igibson")
    return "igibson" if os.path.exists(os.path.join(maps, "Rs.png")) else "proc"


def bench_cpp(binary, a):
    out = subprocess.run([binary, "bench", "env", "--envs", str(a.envs), "--threads",
                          str(a.threads), "--peds", str(a.peds), "--steps", str(a.steps),
                          "--json"], capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def bench_python(a):
    overrides = {"env.scenes": scene_set(), "env.split": "train", "crowd.peds_min": a.peds,
                 "crowd.peds_max": a.peds}
    with socnav.VectorEnv(num_envs=a.envs, threads=a.threads, overrides=overrides) as env:
        rng = np.random.default_rng(1)
        actions = np.empty((a.envs, 2), np.float32)
        env.reset(seed=0)
        step = env.step
        warmup = max(10, a.steps // 10)  # as socnav bench env
        engine = a.actions == "engine"

        def act():
            if engine:
                return env.trivial_actions("random", 1)
            rng.random(out=actions, dtype=np.float32)
            actions[:] *= 2
            actions[:] -= 1
            return actions

        for _ in range(warmup):
            step(act())
        episodes = 0
        t0 = time.perf_counter()
        for _ in range(a.steps):
            obs, rewards, terminations, truncations, infos = step(act())
            if infos:
                episodes += int(infos["_final_info"].sum())
        seconds = time.perf_counter() - t0
    return {"env_steps_per_s": a.steps * a.envs / seconds, "seconds": seconds,
            "episodes_finished": episodes, "maps": overrides["env.scenes"]}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--peds", type=int, default=5)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--actions", choices=["numpy", "engine"], default="numpy")
    p.add_argument("--socnav", default=os.environ.get("SOCNAV") or
                   shutil.which("socnav") or os.path.join(ROOT, "build", "apps", "socnav", "socnav"))
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    cpp, py = [], []
    for r in range(a.rounds):
        cpp.append(bench_cpp(a.socnav, a)["env_steps_per_s"])
        py.append(bench_python(a)["env_steps_per_s"])
        print(f"round {r + 1}: C++ {cpp[-1]:.0f}, Python {py[-1]:.0f} env steps/s",
              file=sys.stderr)
    result = {"bench": "python_env", "envs": a.envs, "threads": a.threads, "peds": a.peds,
              "steps": a.steps, "rounds": a.rounds, "actions": a.actions, "maps": scene_set(),
              "cpp_env_steps_per_s": statistics.median(cpp),
              "python_env_steps_per_s": statistics.median(py),
              "ratio": statistics.median(py) / statistics.median(cpp),
              "cpp_all": cpp, "python_all": py}
    if a.json:
        print(json.dumps(result))
    else:
        print(f"python loop {result['python_env_steps_per_s']:.0f} env steps/s, socnav bench env "
              f"{result['cpp_env_steps_per_s']:.0f} (medians of {a.rounds}): ratio "
              f"{result['ratio']:.3f} ({a.envs} envs, {a.threads} threads, {a.peds} peds, "
              f"{result['maps']} maps, {a.actions} actions)")


if __name__ == "__main__":
    main()
