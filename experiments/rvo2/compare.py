#!/usr/bin/python3
"""compare.py NAME RVO2.csv RVO2_PERTURBED.csv SOCNAV.csv [TOL]

Prints one line for a scenario: the chaos horizon (first step where RVO2 and RVO2 with perturbed
starts differ by more than TOL in some agent's position; every step when never), the largest
socnav-vs-RVO2 position difference over the steps before that horizon, the first step where the
two differ at all, and the largest difference over the whole run. Exit status 1 when the
difference inside the horizon exceeds TOL. Standard library only.
"""
import csv
import math
import sys


def load(path):
    """{step: {agent: (x, y)}} from a `step,agent,x,y,vx,vy` CSV."""
    out = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            out.setdefault(int(row["step"]), {})[int(row["agent"])] = (float(row["x"]), float(row["y"]))
    return out


def worst(a, b):
    """(largest position distance, its agent) between two {agent: (x, y)} of one step."""
    if a.keys() != b.keys():
        return math.inf, -1
    return max(((math.hypot(a[k][0] - b[k][0], a[k][1] - b[k][1]), k) for k in a), default=(0.0, -1))


def main():
    name, rvo, rvo_p, ours = sys.argv[1:5]
    tol = float(sys.argv[5]) if len(sys.argv) > 5 else 1e-3
    r, rp, s = load(rvo), load(rvo_p), load(ours)
    steps = sorted(r)
    if sorted(s) != steps or sorted(rp) != steps:
        print(f"{name}: the three runs have different steps", file=sys.stderr)
        return 1
    horizon = next((t for t in steps if worst(r[t], rp[t])[0] > tol), None)
    dev, dev_step, dev_agent = 0.0, 0, -1
    first_diff, first_bad, all_max = None, None, 0.0
    for t in steps:
        d, k = worst(r[t], s[t])
        all_max = max(all_max, d)
        if d > 0 and first_diff is None:
            first_diff = t
        if horizon is None or t < horizon:
            if d > dev:
                dev, dev_step, dev_agent = d, t, k
            if d > tol and first_bad is None:
                first_bad = (t, k)
    hz = f"{horizon}" if horizon is not None else f"none(>{steps[-1]})"
    fd = f"{first_diff}" if first_diff is not None else "never"
    ok = dev <= tol
    print(f"{name:<12} agents={len(r[steps[0]]):<4} steps={len(steps):<5} chaos_horizon={hz:<11} "
          f"max_dev_in_horizon={dev:.3g}m{'' if dev == 0 else f' (step {dev_step}, agent {dev_agent})'} "
          f"first_diff_step={fd} max_dev_all_steps={all_max:.3g}m  {'OK' if ok else 'FAIL'}")
    if first_bad:
        print(f"{'':<12} first step beyond {tol:g} m inside the horizon: step {first_bad[0]}, agent {first_bad[1]}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
