# The learning check's curves: validation SR against total env steps (all ranks) for the
# 1-rank and 2-rank runs, as a table (stdout) and a PNG.
import json, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
# usage: summarise.py OUT_DIR RUNS_DIR (r1: 1 rank, r2: 2 ranks)
runs = {"1 rank x 2 threads": sys.argv[2] + "/r1", "2 ranks x 1 thread": sys.argv[2] + "/r2"}
out = sys.argv[1]
fig, ax = plt.subplots(figsize=(6, 4))
for name, d in runs.items():
    pts = []
    for line in open(d + "/validation.jsonl"):
        j = json.loads(line)
        if "env_steps" in j:
            pts.append((j["env_steps"], j["pooled"]["sr"], j["updates"], j["wall_s"]))
    print(name)
    for p in pts:
        print("  %9d env steps  SR %5.1f  %6d updates  %5.0f s" % p)
    ax.plot([p[0] / 1e6 for p in pts], [p[1] for p in pts], marker="o", label=name)
ax.axhline(91.0, color="gray", ls="--", label="straight (91.0)")
ax.set_xlabel("env steps, all ranks (M)")
ax.set_ylabel("validation SR (%), 100 episodes")
ax.legend()
ax.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(out + "/curve.png", dpi=100)
