#!/usr/bin/env python3
"""The general preset's table (issue 28) from the kept evaluations.

Reads RESULTS/eval/<split>/<row>/summary.json (split: table1, unseen), groups the rows of one
training preset over its seeds (a row named <family>-s<seed>[-ppp]) and writes RESULTS/table.md
and RESULTS/table.json: per planner, Table I's columns on its test split, beside the SR on the
held-out layouts (the unseen generator and each real building) and the paper's row where it has
one. Seeded rows: mean over training seeds +- the half-width of the 95 % t-interval over seeds
(it covers training seeds, not episode sampling: each seed's figure is over the same episodes).
Standard library only.

    python3 experiments/general/table.py experiments/results/general
"""
import json
import math
import os
import re
import statistics
import sys

# Two-sided 95 % t quantiles by degrees of freedom.
T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262,
       10: 2.228, 15: 2.131, 20: 2.086, 30: 2.042}

LABELS = {
    "close-ppp": "general_close+PPP (ours)", "observed-ppp": "general_observed+PPP (ours)",
    "general": "general (ours)", "general-ppp": "general+PPP (ours)",
    "tuned-ppp": "rrl_memory_tuned+PPP (ours)", "memory-ppp": "rrl_memory+PPP (ours)",
    "dwa": "DWA", "dwa-ppp": "DWA+PPP", "straight": "straight (ours)",
    "straight-ppp": "straight+PPP (ours)",
    "ttc-ppp": "general_ttc+PPP (ours)",
    "curve7-ppp": "general on 7 layouts+PPP (ours)", "curve51-ppp": "general on 51 layouts+PPP (ours)",
    "curve2007-ppp": "general on 2,007 layouts+PPP (ours)",
    "ccurve7-ppp": "general_close on 7 layouts+PPP (ours)",
    "ccurve51-ppp": "general_close on 51 layouts+PPP (ours)",
    "ccurve2007-ppp": "general_close on 2,007 layouts+PPP (ours)",
    "ccurveunlimited-ppp": "general_close on unlimited layouts+PPP (ours)",
    "curriculum-ppp": "general_curriculum+PPP (ours)",
}
ORDER = ["close-ppp", "ccurve7-ppp", "ccurve51-ppp", "ccurve2007-ppp", "ccurveunlimited-ppp",
         "curriculum-ppp", "observed-ppp",
         "general-ppp", "general", "ttc-ppp", "curve7-ppp", "curve51-ppp", "curve2007-ppp",
         "tuned-ppp", "memory-ppp", "dwa-ppp", "dwa", "straight-ppp", "straight"]
PAPER = {"dwa": "dwa", "dwa-ppp": "dwa-ppp"}  # rows of table1.json with the paper's values
# Our seeded presets against the deterministic heuristics: the difference per training seed
# (the same episodes), mean ± the 95 % t-interval over seeds.
BASELINES = ("straight-ppp", "dwa-ppp")
DIFF_COLS = (("table1", "sr"), ("table1", "uncoop_sr"), ("unseen", "sr"))


def t95(df):
    keys = sorted(k for k in T95 if k <= df)
    return T95[keys[-1]] if keys else float("nan")


def mean_ci(values):
    if len(values) == 1:
        return values[0], None
    return statistics.mean(values), t95(len(values) - 1) * statistics.stdev(values) / math.sqrt(len(values))


def figures(summary):
    p, m = summary["pooled"], summary.get("by_mode", {})
    out = {k: p[k] for k in ("sr", "ts", "psv", "co", "to")}
    out["coop_sr"] = m.get("coop", {}).get("sr")
    out["uncoop_sr"] = m.get("uncoop", {}).get("sr")
    return out


def family_and_seed(name):
    """A row name <family>-s<seed>[-ppp] as (<family>[-ppp], seed); another name as (name, None)."""
    m = re.fullmatch(r"(.+?)-s(\d+)(-ppp)?", name)
    return ((m.group(1) + (m.group(3) or "")), int(m.group(2))) if m else (name, None)


def summaries(base):
    """(family, seed, summary) of every BASE/<row>/summary.json, in row-name order."""
    for name in sorted(os.listdir(base)) if os.path.isdir(base) else []:
        path = os.path.join(base, name, "summary.json")
        if os.path.exists(path):
            with open(path) as f:
                yield (*family_and_seed(name), json.load(f))


def load(results):
    rows = {}
    for split in ("table1", "unseen"):
        for family, seed, s in summaries(os.path.join(results, "eval", split)):
            entry = rows.setdefault(family, {}).setdefault(seed, {})
            entry[split] = figures(s)
            if split == "unseen":
                entry["unseen_scenes"] = {sc: v["sr"] for sc, v in s["by_scene"].items()}
    return rows


def differences(rows, order):
    out = {}
    for family in order:
        seeds = rows[family]
        runs = {s: v for s, v in seeds.items() if s is not None}
        if len(runs) < 2:
            continue
        for base in BASELINES:
            b = rows.get(base, {}).get(None)
            if not b:
                continue
            d = {}
            for split, k in DIFF_COLS:
                vals = [v[split][k] - b[split][k] for v in runs.values()
                        if split in v and split in b and v[split].get(k) is not None]
                if len(vals) == len(runs):
                    d[f"{split}_{k}"] = mean_ci(vals)
            if d:
                out[(family, base)] = d
    return out


def fmt(v):
    if v is None:
        return "–"
    mean, half = v
    return f"{mean:.2f}" if half is None else f"{mean:.2f} ± {half:.2f}"


def main(results):
    rows = load(results)
    paper, t1rows = {}, {}
    t1 = os.path.join(os.path.dirname(os.path.abspath(results)), "table1", "table1.json")
    if os.path.exists(t1):
        with open(t1) as f:
            t1rows = json.load(f)["rows"]
        paper = {k: t1rows[v]["paper"] for k, v in PAPER.items() if v in t1rows}
    table = {}
    for family in ORDER + sorted(set(rows) - set(ORDER)):
        if family not in rows:
            continue
        seeds = rows[family]
        entry = {"label": LABELS.get(family, family), "seeds": sorted(s for s in seeds if s is not None)}
        for split in ("table1", "unseen"):
            runs = [v[split] for v in seeds.values() if split in v]
            if runs:
                entry[split] = {k: mean_ci([r[k] for r in runs]) for k in runs[0] if runs[0][k] is not None}
        scenes = [v["unseen_scenes"] for v in seeds.values() if "unseen_scenes" in v]
        if scenes:
            halls = [statistics.mean(v for k, v in s.items() if k.startswith("gen:halls"))
                     for s in scenes if any(k.startswith("gen:halls") for k in s)]
            willow = [v for s in scenes for k, v in s.items() if "willow" in k]
            if halls:
                entry["unseen_halls_sr"] = mean_ci(halls)
            if willow:
                entry["unseen_willow_sr"] = mean_ci(willow)
        if family in paper:
            entry["paper"] = paper[family]
        table[family] = entry
    cols = ["coop_sr", "uncoop_sr", "sr", "ts", "psv", "co", "to"]
    lines = [
        "# General preset: Table I's test split and held-out layouts",
        "",
        "Generated by `experiments/general/table.py` from `eval/<split>/<row>/summary.json` "
        "(commands: `experiments/general/eval.sh`). Table I: `configs/eval/table1.yaml` (6 test "
        "houses x 3..10 pedestrians x CoOp/UnCoOp x 50 = 4,800 episodes). Unseen: "
        "`configs/eval/unseen.yaml` (gen:halls:0..9, never trained on, and the Willow Garage office "
        "x 3..10 x both modes x 10 = 1,760 episodes). Seeded rows: mean over training seeds ± the "
        "half-width of the 95 % t-interval over seeds (training seeds only; the episodes are the "
        "same for every row). SR, PSV, CO, TO in %, TS in steps.",
        "",
        "| planner | seeds | CoOp SR | UnCoOp SR | SR | TS | PSV | CO | TO | unseen SR | unseen CoOp | "
        "unseen UnCoOp | halls SR | Willow SR | paper SR | paper PSV |",
        "|" + "---|" * 16,
    ]
    for family, e in table.items():
        t = e.get("table1", {})
        u = e.get("unseen", {})
        p = e.get("paper", {})
        lines.append("| " + " | ".join(
            [e["label"], str(len(e["seeds"])) if e["seeds"] else "–"]
            + [fmt(t.get(c)) for c in cols]
            + [fmt(u.get("sr")), fmt(u.get("coop_sr")), fmt(u.get("uncoop_sr")),
               fmt(e.get("unseen_halls_sr")), fmt(e.get("unseen_willow_sr")),
               str(p.get("sr", "–")), str(p.get("psv", "–"))]) + " |")
    # The paper's own rows (Table I of the paper, through table1.json), for reference.
    for key, r in (t1rows.items() if paper else []):
        pp = r.get("paper")
        if not pp or key in PAPER:
            continue
        lines.append("| " + " | ".join(
            ["paper: " + r["label"], "–"] + [str(pp.get(c, "–")) for c in cols] + ["–"] * 5
            + [str(pp.get("sr", "–")), str(pp.get("psv", "–"))]) + " |")
    diffs = differences(rows, list(table))
    if diffs:
        lines += ["", "Differences from the heuristics, per training seed on the same episodes "
                  "(mean ± 95 % t-interval over seeds; an interval that leaves out 0 resolves it):",
                  "", "| planner | against | Table I SR | Table I UnCoOp SR | unseen SR |",
                  "|---|---|---|---|---|"]
        for (family, base), d in diffs.items():
            table[family].setdefault("minus", {})[base] = d
            lines.append(f"| {table[family]['label']} | {LABELS.get(base, base)} | " +
                         " | ".join(fmt(d.get(f"{sp}_{k}")) for sp, k in DIFF_COLS) + " |")
    lines += ["", "Per training seed:", "",
              "| planner | seed | SR | UnCoOp SR | PSV | unseen SR | halls SR | Willow SR |",
              "|---|---|---|---|---|---|---|---|"]
    for family in table:
        for seed, v in sorted((k, v) for k, v in rows[family].items() if k is not None):
            t, u, sc = v.get("table1", {}), v.get("unseen", {}), v.get("unseen_scenes", {})
            halls = [x for k, x in sc.items() if k.startswith("gen:halls")]
            willow = [x for k, x in sc.items() if "willow" in k]
            cells = [t.get("sr"), t.get("uncoop_sr"), t.get("psv"), u.get("sr"),
                     statistics.mean(halls) if halls else None, willow[0] if willow else None]
            lines.append(f"| {table[family]['label']} | {seed} | " +
                         " | ".join("–" if c is None else f"{c:.2f}" for c in cells) + " |")
    tmp = os.path.join(results, "table.md.tmp")
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, os.path.join(results, "table.md"))
    tmp = os.path.join(results, "table.json.tmp")
    with open(tmp, "w") as f:
        json.dump(table, f, indent=1, sort_keys=True)
        f.write("\n")
    os.replace(tmp, os.path.join(results, "table.json"))
    print("\n".join(lines))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "experiments/results/general")
