#!/usr/bin/env python3
"""The PyTorch example's curve beside the C++ trainer's, from the files the two runs write:
validation SR against wall-clock minutes and against env steps, one PNG.

  /usr/bin/python3 experiments/python/compare_curves.py runs/sac-torch-30/curve.csv \\
      runs/sac-cpp-30/validation.jsonl --out compare.png
"""
import argparse
import csv
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("python_curve", help="curve.csv of experiments/python/sac_torch.py")
    p.add_argument("cpp_validation", help="validation.jsonl of a socnav train run")
    p.add_argument("--out", required=True)
    a = p.parse_args()
    with open(a.python_curve) as f:
        py = [r for r in csv.DictReader(f) if float(r["minutes"]) > 0]
    cpp, baseline = [], None
    with open(a.cpp_validation) as f:
        for line in f:
            j = json.loads(line)
            if "baseline" in j:
                baseline = (j["baseline"], j["pooled"]["sr"])
            else:
                cpp.append(j)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, x_py, x_cpp, label in (
        (axes[0], [float(r["minutes"]) for r in py], [j["wall_s"] / 60 for j in cpp], "minutes"),
        (axes[1], [int(r["env_steps"]) / 1e6 for r in py], [j["env_steps"] / 1e6 for j in cpp],
         "env steps (M)")):
        ax.plot(x_py, [float(r["sr"]) for r in py], "o-", label="PyTorch SAC on socnav.VectorEnv")
        ax.plot(x_cpp, [j["pooled"]["sr"] for j in cpp], "s-", label="socnav train (C++)")
        if baseline:
            ax.axhline(baseline[1], ls="--", c="gray", label=f"{baseline[0]} ({baseline[1]:.0f} %)")
        ax.set_xlabel(label)
        ax.set_ylabel("validation SR (%)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(a.out, dpi=90)


if __name__ == "__main__":
    main()
