#!/usr/bin/python3
"""Table I from the evaluation folders of experiments/table1/run.sh.

    table.py EVAL_DIR [--seeds N] [--train TRAIN_DIR] --out RESULTS_DIR

EVAL_DIR holds one `socnav eval` folder per row and seed (<row>-s<k>/summary.json; classical
planners once, <row>/summary.json). Writes RESULTS_DIR/table1.md (for every row the mean over
seeds with a 95 % interval over seeds, t-distribution, and the paper's figure beside it) and
RESULTS_DIR/table1.json (every per-seed figure). Rows not evaluated yet are listed as missing.
"""
import argparse
import json
import math
import os
import sys
import tempfile

# Row id, label, the paper's row (Table I of the paper: CoOp, UnCoOp, SR, TS, PSV, CO, TO), or
# None for rows that go beyond the paper.
PAPER = {
    "rrl-ppp": ("RRL+PPP", (92.01, 65.70, 78.86, 209.67, 2.05, 16.69, 4.46)),
    "rrl-astar": ("RRL+A*", (93.79, 63.75, 78.77, 203.06, 2.45, 18.04, 3.19)),
    "rrl": ("RRL", (86.05, 54.80, 70.43, 192.49, 3.69, 25.11, 4.48)),
    "rl-baseline": ("RL baseline", (66.70, 43.29, 55.00, 190.26, 3.75, 44.66, 0.33)),
    "dwa": ("DWA", (81.65, 49.13, 70.39, 229.62, 2.83, 23.43, 6.17)),
    "rrl-prime-ppp": ("RRL′+PPP", (90.92, 64.30, 77.61, 209.51, 2.11, 17.30, 5.11)),
    "rl-baseline-ppp": ("RL baseline+PPP", (66.96, 44.16, 55.56, 190.26, 3.76, 44.09, 0.36)),
    "dwa-ppp": ("DWA+PPP", (81.65, 49.13, 70.39, 229.62, 2.83, 23.43, 6.17)),
    "rrl-prime-astar": ("RRL′+A*", (91.33, 60.75, 76.04, 199.33, 2.60, 19.25, 4.71)),
    "straight": ("straight (ours)", None),
    "straight-ppp": ("straight+PPP (ours)", None),
    "dwa-astar": ("DWA+A* (ours)", None),
    "memory": ("rrl_memory (ours)", None),
    "memory-ppp": ("rrl_memory+PPP (ours)", None),
}
METRICS = ("coop_sr", "uncoop_sr", "sr", "ts", "psv", "co", "to")
HEADS = ("CoOp SR", "UnCoOp SR", "SR", "TS", "PSV", "CO", "TO")
# Two-sided 97.5 % quantiles of Student's t by degrees of freedom.
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262}


ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def in_root(local):
    """sac:<path> with a path under the repository root written relative to it."""
    prefix = "sac:" + ROOT + os.sep
    return "sac:" + local[len(prefix):] if local.startswith(prefix) else local


def figures(summary):
    pooled, mode = summary["pooled"], summary["by_mode"]
    return {
        "coop_sr": mode["coop"]["sr"] if "coop" in mode else None,
        "uncoop_sr": mode["uncoop"]["sr"] if "uncoop" in mode else None,
        "sr": pooled["sr"], "ts": pooled["ts"], "psv": pooled["psv"], "co": pooled["co"],
        "to": pooled["to"], "episodes": pooled["episodes"],
        "local": in_root(summary["local"]), "global": summary["global"],
    }


def mean_interval(values):
    """Mean and the half-width of its 95 % interval over seeds (None for one value)."""
    n = len(values)
    m = sum(values) / n
    if n < 2:
        return m, None
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1))
    return m, T975.get(n - 1, 1.96) * sd / math.sqrt(n)


def collect(eval_dir, seeds, row):
    """Per-seed figures of a row: [(seed or None, figures)]."""
    found = []
    for s in range(seeds):
        path = os.path.join(eval_dir, f"{row}-s{s}", "summary.json")
        if os.path.isfile(path):
            found.append((s, figures(json.load(open(path)))))
    single = os.path.join(eval_dir, row, "summary.json")
    if not found and os.path.isfile(single):
        found.append((None, figures(json.load(open(single)))))
    return found


def train_wall_s(run_dir):
    """Wall-clock seconds of a training run over all its sessions (wall_s restarts on resume)."""
    total, last = 0.0, 0.0
    path = os.path.join(run_dir, "metrics.jsonl")
    if not os.path.isfile(path):
        return None
    for line in open(path):
        w = json.loads(line).get("wall_s", 0.0)
        if w < last:
            total += last
        last = w
    return total + last


def cell(values, digits=2):
    if any(v is None for v in values):
        return "–"
    m, h = mean_interval(values)
    return f"{m:.{digits}f}" if h is None else f"{m:.{digits}f} ± {h:.{digits}f}"


def write_atomic(path, text):
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path), prefix=".tmp-")
    os.chmod(tmp, 0o644)  # mkstemp makes it private
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("eval_dir")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--train", default="", help="the training folder (for the budget line)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    if not os.path.isdir(a.eval_dir):
        sys.exit(f"table.py: {a.eval_dir}: no such folder")
    os.makedirs(a.out, exist_ok=True)

    rows, missing = {}, []
    lines = ["| planner | seeds | " + " | ".join(HEADS) + " | paper SR | paper PSV | paper CO |",
             "|---" * (len(HEADS) + 5) + "|"]
    for row, (label, paper) in PAPER.items():
        found = collect(a.eval_dir, a.seeds, row)
        if not found:
            missing.append(row)
            continue
        rows[row] = {"label": label, "paper": dict(zip(METRICS, paper)) if paper else None,
                     "runs": [dict(seed=s, **f) for s, f in found]}
        cells = [cell([f[m] for _, f in found]) for m in METRICS]
        p = ("–", "–", "–") if paper is None else (f"{paper[2]:.2f}", f"{paper[4]:.2f}",
                                                   f"{paper[5]:.2f}")
        n = "–" if found[0][0] is None else str(len(found))
        lines.append(f"| {label} | {n} | " + " | ".join(cells) + " | " + " | ".join(p) + " |")

    md = ["# Table I, regenerated (experiments/table1/run.sh)", "",
          "Test split of configs/eval/table1.yaml: 6 scenes x 3..10 pedestrians x CoOp/UnCoOp, "
          "episodes per cell as run. Learned rows: mean over training seeds ± the half-width of "
          "the 95 % interval over seeds (t-distribution); classical planners are deterministic "
          "and run once. SR, PSV, CO, TO in %, TS in steps (successful episodes).", ""]
    md += lines
    walls = {}
    if a.train and os.path.isdir(a.train):
        for name in sorted(os.listdir(a.train)):
            w = train_wall_s(os.path.join(a.train, name))
            if w is not None and os.path.isfile(os.path.join(a.train, name, "done")):
                walls[name] = round(w, 1)
    if walls:
        md += ["", f"Training: {len(walls)} finished runs, {sum(walls.values()) / 3600:.1f} h of "
               "run time in all (summed over the runs; two ran at a time)."]
    if missing:
        md += ["", "Not evaluated yet: " + ", ".join(missing) + "."]
    write_atomic(os.path.join(a.out, "table1.md"), "\n".join(md) + "\n")
    write_atomic(os.path.join(a.out, "table1.json"),
                 json.dumps({"rows": rows, "missing": missing, "train_wall_s": walls}, indent=1, sort_keys=True) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
