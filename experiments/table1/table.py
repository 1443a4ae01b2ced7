#!/usr/bin/python3
"""Table I from the evaluation folders of experiments/table1/run.sh.

    table.py EVAL_DIR [--seeds N] [--train TRAIN_DIR] --out RESULTS_DIR
    table.py --record RUN_DIR      # a finished run's train.json (wall time, env steps)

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
    # Issue 28's preset (configs/train/general_close.yaml), evaluated by experiments/general/eval.sh;
    # its summaries are copied here (the same command, so the same figures).
    "close-ppp": ("general_close+PPP (ours)", None),
}
# Rows that run.sh does not make (copied in from another experiment): left out when absent,
# not listed as missing.
OPTIONAL = {"close-ppp"}
METRICS = ("coop_sr", "uncoop_sr", "sr", "ts", "psv", "co", "to")
HEADS = ("CoOp SR", "UnCoOp SR", "SR", "TS", "PSV", "CO", "TO")
# Two-sided 97.5 % quantiles of Student's t by degrees of freedom. Between two listed degrees
# the lower one's (wider) value is used, and 1.980 (df 120) beyond: never the normal's 1.96.
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262,
        10: 2.228, 11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131, 16: 2.120, 17: 2.110,
        18: 2.101, 19: 2.093, 20: 2.086, 25: 2.060, 30: 2.042, 40: 2.021, 60: 2.000, 120: 1.980}


# The paper's claims, as differences between rows (first minus second), and the training run
# each learned row evaluates: rows from the same runs are compared seed by seed (paired), others
# as independent samples (Welch).
COMPARISONS = (
    ("rrl-ppp", "rrl-astar", "RRL+PPP ≥ RRL+A*"),
    ("rrl-astar", "rrl", "RRL+A* > RRL"),
    ("rrl", "rl-baseline", "RRL > RL baseline"),
    ("rrl-prime-ppp", "rrl", "replanning's gain for RRL (PPP at evaluation)"),
    ("rrl-prime-astar", "rrl", "replanning's gain for RRL (A* at evaluation)"),
    ("rrl-ppp", "rrl-prime-ppp", "PPP during training (against PPP at evaluation only)"),
    ("rl-baseline-ppp", "rl-baseline", "replanning's gain for the RL baseline"),
    ("memory-ppp", "rrl-prime-ppp", "ours: rrl_memory+PPP against RRL′+PPP"),
    ("rrl-prime-ppp", "rrl-prime-astar", "the paper's global-planner ablation: RRL′+PPP against RRL′+A*"),
)
RUN_OF = {"rrl-ppp": "rrl-ppp", "rrl-astar": "rrl-astar", "rrl": "rrl", "rl-baseline":
          "rl-baseline", "rrl-prime-ppp": "rrl", "rl-baseline-ppp": "rl-baseline",
          "rrl-prime-astar": "rrl", "memory": "memory", "memory-ppp": "memory", "close-ppp": "close"}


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
        # The guidelines' metrics (envs/social_metrics.h), where the summary has them (binaries
        # since issue 32; the committed Table I summaries predate them).
        "social": pooled.get("social"),
        # What the robot knew of the map (global.map_knowledge) and its global planning:
        # replans, discovery replans, path against the full-knowledge path (binaries since
        # issue 31; older summaries: null).
        "map_knowledge": summary.get("map_knowledge"),
        "planning": pooled.get("planning"),
    }


def mean_interval(values):
    """Mean and the half-width of its 95 % interval over seeds (None for one value)."""
    n = len(values)
    m = sum(values) / n
    if n < 2:
        return m, None
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1))
    return m, t975(n - 1) * sd / math.sqrt(n)


def t975(df):
    """The quantile for (possibly fractional, Welch) df: the largest listed df <= df."""
    if df < 1:
        return T975[1]
    return T975[max(k for k in T975 if k <= df)]


def difference(a, b, paired):
    """Mean of a minus mean of b with the half-width of its 95 % interval: over the seeds'
    differences when paired, else Welch's (a classical row, one value, adds no variance).
    a and b map seed (None for a classical row) to a value. None when there is too little."""
    if paired:
        d = [a[s] - b[s] for s in a if s in b]
        if len(d) < 2:
            return None
        return mean_interval(d)
    va, vb = list(a.values()), list(b.values())
    if len(va) + len(vb) < 3 or min(len(va), len(vb)) < 1:
        return None
    ma, mb = sum(va) / len(va), sum(vb) / len(vb)
    var = [(sum((v - m) ** 2 for v in x) / (len(x) - 1)) / len(x) if len(x) > 1 else 0.0
           for x, m in ((va, ma), (vb, mb))]
    se2 = var[0] + var[1]
    if se2 == 0:
        return ma - mb, 0.0
    df = se2 ** 2 / sum(v ** 2 / (len(x) - 1) for v, x in zip(var, (va, vb)) if len(x) > 1)
    return ma - mb, t975(df) * math.sqrt(se2)


def compare(rows):
    """The COMPARISONS on SR, PSV and CO: (markdown lines, json records)."""
    lines = ["| claim | rows | ΔSR | ΔPSV | ΔCO | n |", "|---|---|---|---|---|---|"]
    records = []
    for first, second, claim in COMPARISONS:
        if first not in rows or second not in rows:
            continue
        runs = [{r["seed"]: r for r in rows[x]["runs"]} for x in (first, second)]
        paired = RUN_OF.get(first) is not None and RUN_OF.get(first) == RUN_OF.get(second)
        rec = {"claim": claim, "first": first, "second": second, "paired": paired}
        cells = []
        for m in ("sr", "psv", "co"):
            d = difference(*({s: r[m] for s, r in x.items()} for x in runs), paired)
            rec[m] = None if d is None else {"diff": round(d[0], 4), "half_width":
                                             None if d[1] is None else round(d[1], 4)}
            if d is None or d[1] is None:
                cells.append("–")
            else:  # * where the interval leaves out 0: a difference the seeds resolve
                cells.append(f"{d[0]:+.2f} ± {d[1]:.2f}" + (" *" if abs(d[0]) > d[1] else ""))
        n = "/".join(str(len(x)) for x in runs)
        lines.append(f"| {claim} | {rows[first]['label']} − {rows[second]['label']} | "
                     + " | ".join(cells) + f" | {n}{' paired' if paired else ''} |")
        records.append(rec)
    return lines, records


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


def run_record(run_dir):
    """What a run's record folder keeps of its training: wall time over all its sessions and the
    env steps it reached."""
    last = {}
    path = os.path.join(run_dir, "metrics.jsonl")
    if os.path.isfile(path):
        with open(path) as f:
            for line in f:
                last = json.loads(line)
    w = train_wall_s(run_dir)
    return {"wall_s": None if w is None else round(w, 1), "env_steps": last.get("env_steps")}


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
    ap.add_argument("eval_dir", nargs="?")
    ap.add_argument("--record", help="print a finished run's train.json and exit")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--train", default="", help="the training folder (for the budget line)")
    ap.add_argument("--out")
    a = ap.parse_args()
    if a.record:
        print(json.dumps(run_record(a.record), sort_keys=True))
        return
    if not a.eval_dir or not a.out:
        ap.error("EVAL_DIR and --out are needed")
    if not os.path.isdir(a.eval_dir):
        sys.exit(f"table.py: {a.eval_dir}: no such folder")
    os.makedirs(a.out, exist_ok=True)

    rows, missing = {}, []
    # Ours, then the paper's row in the same seven columns.
    lines = ["| planner | seeds | " + " | ".join(HEADS) + " | " +
             " | ".join("paper " + h for h in HEADS) + " |",
             "|---" * (2 * len(HEADS) + 2) + "|"]
    for row, (label, paper) in PAPER.items():
        found = collect(a.eval_dir, a.seeds, row)
        if not found:
            if row not in OPTIONAL:
                missing.append(row)
            continue
        rows[row] = {"label": label, "paper": dict(zip(METRICS, paper)) if paper else None,
                     "runs": [dict(seed=s, **f) for s, f in found]}
        cells = [cell([f[m] for _, f in found]) for m in METRICS]
        p = ("–",) * len(HEADS) if paper is None else tuple(f"{v:.2f}" for v in paper)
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
    # A run trained in an earlier session whose folder is gone keeps its recorded time (its
    # record folder's train.json).
    records = os.path.join(a.out, "runs")
    for name in sorted(os.listdir(records)) if os.path.isdir(records) else []:
        path = os.path.join(records, name, "train.json")
        if name not in walls and os.path.isfile(path):
            w = json.load(open(path)).get("wall_s")
            if w is not None:
                walls[name] = w
    if walls:
        md += ["", f"Training: {len(walls)} finished runs, {sum(walls.values()) / 3600:.1f} h of "
               "run time in all (summed over the runs, which ran one or two at a time)."]
    diff_lines, diffs = compare(rows)
    if len(diff_lines) > 2:
        md += ["", "## The paper's ordering on our protocol", "",
               "Differences of means (first row minus second; points of SR, PSV, CO) with the "
               "half-width of the 95 % interval over training seeds: paired by seed where both "
               "rows evaluate the same training runs, else Welch's. * marks an interval that "
               "leaves out 0.", ""] + diff_lines
    if missing:
        md += ["", "Not evaluated yet: " + ", ".join(missing) + "."]
    write_atomic(os.path.join(a.out, "table1.md"), "\n".join(md) + "\n")
    write_atomic(os.path.join(a.out, "table1.json"),
                 json.dumps({"rows": rows, "missing": missing, "train_wall_s": walls,
                             "differences": diffs}, indent=1, sort_keys=True) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
