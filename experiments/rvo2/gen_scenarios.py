#!/usr/bin/python3
"""Writes the comparison scenarios (socnav crowd JSON) into experiments/rvo2/scenarios/.

Deterministic (fixed seeds); the JSON files are kept in the repo, this script documents and
regenerates them:  /usr/bin/python3 experiments/rvo2/gen_scenarios.py
"""
import json
import math
import os
import random

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "scenarios")

# The paper's (protocol) parameters.
PAPER = dict(time_step=0.1, pref_speed=0.5,
             defaults=dict(neighbor_dist=5, max_neighbors=10, time_horizon=2, time_horizon_obst=2,
                           radius=0.5, max_speed=0.5))
# RVO2's Circle example.
RVO2_CIRCLE = dict(time_step=0.25, pref_speed=2,
                   defaults=dict(neighbor_dist=15, max_neighbors=10, time_horizon=10,
                                 time_horizon_obst=10, radius=1.5, max_speed=2))
# RVO2's Blocks example.
RVO2_BLOCKS = dict(time_step=0.25, pref_speed=2,
                   defaults=dict(neighbor_dist=15, max_neighbors=10, time_horizon=5,
                                 time_horizon_obst=5, radius=2, max_speed=2))


def r6(v):
    return round(v, 6)


def agent(p, g):
    return {"position": [r6(p[0]), r6(p[1])], "goal": [r6(g[0]), r6(g[1])]}


def circle(n, radius, seed, jitter_rad=0.015):
    """Antipodal circle, each start angle jittered by < jitter_rad (0.015 rad < 1 degree)."""
    rng = random.Random(seed)
    out = []
    for i in range(n):
        a = 2 * math.pi * i / n + rng.uniform(-jitter_rad, jitter_rad)
        p = (radius * math.cos(a), radius * math.sin(a))
        out.append(agent(p, (-r6(p[0]), -r6(p[1]))))
    return out


def blocks(params, block_near, block_far, group_start, spacing, per_side, goal):
    """RVO2's Blocks layout: four square blocks, counter-clockwise, and four corner groups of
    per_side x per_side agents, each heading to the opposite corner."""
    a, b = block_near, block_far
    obstacles = [
        [[-a, b], [-b, b], [-b, a], [-a, a]],
        [[a, b], [a, a], [b, a], [b, b]],
        [[a, -b], [b, -b], [b, -a], [a, -a]],
        [[-a, -b], [-a, -a], [-b, -a], [-b, -b]],
    ]
    agents = []
    for i in range(per_side):
        for j in range(per_side):
            x, y = group_start + i * spacing, group_start + j * spacing
            agents.append(agent((x, y), (-goal, -goal)))
            agents.append(agent((-x, y), (goal, -goal)))
            agents.append(agent((x, -y), (-goal, goal)))
            agents.append(agent((-x, -y), (goal, goal)))
    return dict(params, agents=agents, obstacles=obstacles)


def dumps(scen):
    """JSON with one agent / obstacle per line."""
    parts = []
    for key, value in scen.items():
        if isinstance(value, list):
            items = ",\n  ".join(json.dumps(v) for v in value)
            parts.append(f'"{key}": [\n  {items}\n ]')
        else:
            parts.append(f'"{key}": {json.dumps(value)}')
    return "{\n " + ",\n ".join(parts) + "\n}\n"


def main():
    os.makedirs(HERE, exist_ok=True)
    s = {}
    s["circle20"] = dict(PAPER, agents=circle(20, 10.0, seed=20))
    s["headon2"] = dict(PAPER, agents=[agent((-5, 0), (5, 0)), agent((5, 0), (-5, 0))])
    # Four groups of 2 x 2 agents crossing in the middle.
    cross = []
    for gx, gy in [(-8, 0), (8, 0), (0, -8), (0, 8)]:
        for u in (-0.7, 0.7):
            for v in (-0.7, 0.7):
                p = (gx + u, gy + v)
                cross.append(agent(p, (-gx + u, -gy + v)))
    s["cross4"] = dict(PAPER, agents=cross)
    # Blocks at paper scale: blocks from 1.5 to 6 m, 3 m corridors, 3 x 3 agents per corner.
    s["blocks"] = blocks(PAPER, 1.5, 6.0, 8.0, 1.5, 3, 10.0)
    # Agents passing one line segment (two-vertex obstacle, seen from both sides).
    seg = [agent((-6, y), (6, y)) for y in (-3, -1.8, -0.6, 0.6, 1.8, 3)]
    seg += [agent((6, y), (-6, y)) for y in (-2.4, 0.05, 2.4)]
    s["segment"] = dict(PAPER, agents=seg, obstacles=[[[0, -2], [0, 2]]])
    # An L-shaped solid (counter-clockwise); (1, 1) is its non-convex vertex. Agent 0 starts
    # 0.85 m from it inside the corner with a goal behind the L (it presses into the corner),
    # agent 1 slides along the inner wall towards the corner, agent 2 comes into the corner.
    s["lshape"] = dict(PAPER, agents=[agent((1.6, 1.6), (-2, -2)), agent((3.0, 1.7), (1.5, 3.0)),
                                      agent((6, 6), (1.5, 1.5))],
                       obstacles=[[[0, 0], [4, 0], [4, 1], [1, 1], [1, 4], [0, 4]]])
    # RVO2 example parameters.
    s["circle_rvo2"] = dict(RVO2_CIRCLE, agents=circle(64, 60.0, seed=64))
    s["blocks_rvo2"] = blocks(RVO2_BLOCKS, 10, 40, 55, 10, 5, 75)
    for name, scen in s.items():
        with open(os.path.join(HERE, name + ".json"), "w") as f:
            f.write(dumps(scen))
        print(f"{name}: {len(scen['agents'])} agents, {len(scen.get('obstacles', []))} obstacles")


if __name__ == "__main__":
    main()
