#!/usr/bin/python3
"""What not knowing the layout costs (issue 31): every planner of experiments/unknown/eval.sh on
Table I's test split with the map known (RESULTS/eval/full/<row>) and with only what the robot
has seen (RESULTS/eval/observed/<row>), and for some rows also observed with a blurred prior
(global.observed_prior blurred: RESULTS/eval/blurred/<row>). Rows of one preset are pooled over their seeds: mean ±
the half-width of the 95 % t-interval over seeds, the observed - full difference paired by seed.
Writes RESULTS/table.md and RESULTS/table.json. Standard library only.

    /usr/bin/python3 experiments/unknown/table.py experiments/results/unknown
"""
import json
import math
import os
import re
import statistics
import sys

T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776}
LABELS = {"straight-astar": "straight+A*", "straight-ppp": "straight+PPP", "dwa-astar": "DWA+A*",
          "dwa-ppp": "DWA+PPP", "rrl-ppp-ppp": "RRL+PPP (Table I's)",
          "rrl-astar-astar": "RRL+A* (Table I's)", "memory-ppp": "rrl_memory+PPP (Table I's)",
          "rrl": "RRL (Table I's)", "rl-baseline": "RL baseline (Table I's)",
          "tuned-ppp": "rrl_memory_tuned+PPP (the sweep's)",
          "general-ppp": "general+PPP (ours)", "observed-ppp": "general_observed+PPP (ours)"}
KEYS = ("sr", "ts", "co", "to", "path_ratio", "discovery_replans")


def figures(path):
    with open(os.path.join(path, "summary.json")) as f:
        s = json.load(f)
    p = s["pooled"]
    plan = p.get("planning") or {}
    return {"sr": p["sr"], "ts": p["ts"], "co": p["co"], "to": p["to"],
            "path_ratio": plan.get("path_ratio"), "discovery_replans": plan.get("discovery_replans")}


def interval(values):
    values = [v for v in values if v is not None]
    if not values:
        return None, None
    if len(values) < 2:
        return values[0], None
    half = T975[len(values) - 1] * statistics.stdev(values) / math.sqrt(len(values))
    return statistics.mean(values), half


def cell(pair, digits=2):
    m, h = pair
    if m is None:
        return "–"
    return f"{m:.{digits}f}" + ("" if h is None else f" ± {h:.{digits}f}")


def main(results):
    groups = {}
    full_dir = os.path.join(results, "eval", "full")
    for row in sorted(os.listdir(full_dir)):
        observed = os.path.join(results, "eval", "observed", row)
        if not os.path.exists(os.path.join(observed, "summary.json")):
            continue
        m = re.fullmatch(r"(.+?)-s(\d+)(-[a-z]+)?", row)
        family = (m.group(1) + (m.group(3) or "")) if m else row
        seed = int(m.group(2)) if m else None
        entry = {"full": figures(os.path.join(full_dir, row)), "observed": figures(observed)}
        blurred = os.path.join(results, "eval", "blurred", row)
        if os.path.exists(os.path.join(blurred, "summary.json")):
            entry["blurred"] = figures(blurred)
        groups.setdefault(family, {})[seed] = entry
    table = {}
    for family in list(LABELS) + sorted(set(groups) - set(LABELS)):
        if family not in groups:
            continue
        seeds = groups[family]
        e = {"label": LABELS.get(family, family),
             "seeds": sorted(s for s in seeds if s is not None)}
        for k in KEYS:
            for knowledge in ("full", "observed"):
                e[f"{knowledge}_{k}"] = interval([v[knowledge][k] for v in seeds.values()])
        e["diff_sr"] = interval([v["observed"]["sr"] - v["full"]["sr"] for v in seeds.values()])
        if all("blurred" in v for v in seeds.values()):
            for k in KEYS:
                e[f"blurred_{k}"] = interval([v["blurred"][k] for v in seeds.values()])
            e["prior_diff_sr"] = interval(
                [v["blurred"]["sr"] - v["observed"]["sr"] for v in seeds.values()])
        table[family] = e
    lines = [
        "# What not knowing the layout costs: Table I's test split, map known vs. observed",
        "",
        "Table I's 4,800 episodes (6 test houses, 3-10 pedestrians, both modes, 50 a cell) with",
        "`global.map_knowledge: full` (the protocol) and `observed` (the planners see only what",
        "the robot's rays have shown it). Path: driven length over the full-knowledge shortest",
        "path, successes only. Disc.: replans per episode caused by a newly seen wall. Rows of a",
        "preset: mean ± 95 % t-interval over seeds; Δ SR paired by seed.",
        "Written by `experiments/unknown/table.py` from `experiments/unknown/eval.sh`.",
        "",
        "| planner | seeds | SR full | SR observed | Δ SR | TS full | TS obs. | CO full | CO obs."
        " | TO full | TO obs. | path full | path obs. | disc. |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for family, e in table.items():
        seeds = ",".join(str(s) for s in e["seeds"]) or "–"
        lines.append(
            f"| {e['label']} | {seeds} | {cell(e['full_sr'])} | {cell(e['observed_sr'])} | "
            f"{cell(e['diff_sr'])} | {cell(e['full_ts'], 1)} | {cell(e['observed_ts'], 1)} | "
            f"{cell(e['full_co'])} | {cell(e['observed_co'])} | {cell(e['full_to'])} | "
            f"{cell(e['observed_to'])} | {cell(e['full_path_ratio'], 3)} | "
            f"{cell(e['observed_path_ratio'], 3)} | {cell(e['observed_discovery_replans'])} |")
    prior = [(f, e) for f, e in table.items() if "blurred_sr" in e]
    if prior:
        lines += [
            "", "## With a blurred prior", "",
            "`global.observed_prior: blurred` (`prior_block_m` 0.5, `prior_cost` 20): before its",
            "first ray the robot knows the map at 0.5 m, as a coarse floor plan; an unseen cell",
            "costs 20 more times the share of non-free cells in its block. Δ SR: blurred − observed,",
            "paired by seed.", "",
            "| planner | seeds | SR full | SR observed | SR blurred | Δ SR | TO observed | TO blurred"
            " | path observed | path blurred | disc. observed | disc. blurred |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for family, e in prior:
            seeds = ",".join(str(s) for s in e["seeds"]) or "–"
            lines.append(
                f"| {e['label']} | {seeds} | {cell(e['full_sr'])} | {cell(e['observed_sr'])} | "
                f"{cell(e['blurred_sr'])} | {cell(e['prior_diff_sr'])} | {cell(e['observed_to'])} | "
                f"{cell(e['blurred_to'])} | {cell(e['observed_path_ratio'], 3)} | "
                f"{cell(e['blurred_path_ratio'], 3)} | {cell(e['observed_discovery_replans'])} | "
                f"{cell(e['blurred_discovery_replans'])} |")
    # Each file whole or not at all: written beside, then renamed.
    outputs = {"table.md": "\n".join(lines) + "\n",
               "table.json": json.dumps(table, indent=1, sort_keys=True) + "\n"}
    for name, text in outputs.items():
        path = os.path.join(results, name)
        with open(path + ".tmp", "w") as f:
            f.write(text)
        os.replace(path + ".tmp", path)
    print("\n".join(lines))

if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: table.py RESULTS")
    main(sys.argv[1])
