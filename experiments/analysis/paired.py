#!/usr/bin/python3
"""Two planners on the same episodes: where one succeeds and the other does not.

    python3 experiments/analysis/paired.py runs/val-a/episodes.csv runs/val-b/episodes.csv
    python3 experiments/analysis/paired.py a-1000.csv,a-2000.csv b-1000.csv,b-2000.csv

Both sides come from `socnav eval` runs with the same episode seeds (the same eval configs), so
every episode of one has its twin in the other; a comma-separated list of files is one side
pooled over several evaluations (several validation sets, say); episodes are matched by scene,
mode, pedestrian count, seed and index. Prints the success rate of each, the episodes won by
each (it succeeds, the other does not), and the two-sided exact sign-test p of those wins: the
chance of a split at least this uneven if both planners were equally good. Standard library
only.
"""
import argparse
import csv
import math
import sys

KEY = ("scene", "mode", "peds", "seed", "index")


def read(paths):
    """Success by episode key over the comma-separated files of one side."""
    out = {}
    for path in paths.split(","):
        try:
            with open(path, newline="") as f:
                rows = list(csv.DictReader(f))
        except OSError as e:
            sys.exit(f"paired.py: {path}: {e.strerror}")
        if rows and not all(k in rows[0] for k in KEY + ("success",)):
            sys.exit(f"paired.py: {path}: not a socnav episodes.csv (needs {', '.join(KEY)}, success)")
        for r in rows:
            key = tuple(r[k] for k in KEY)
            if key in out:
                sys.exit(f"paired.py: {path}: episode {key} is in two of this side's files")
            out[key] = r["success"] == "1"
    return out


def sign_test_p(wins, losses):
    """Two-sided exact binomial test of wins against losses at p = 1/2."""
    n = wins + losses
    if n == 0:
        return 1.0
    k = min(wins, losses)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2.0**n
    return min(1.0, 2.0 * tail)


def tally(a, b, keys):
    """Episodes, the SR (%) of each side, and the episodes only A / only B won, over keys."""
    n = len(keys)
    wins = sum(a[k] and not b[k] for k in keys)
    losses = sum(b[k] and not a[k] for k in keys)
    return n, 100.0 * sum(a[k] for k in keys) / n, 100.0 * sum(b[k] for k in keys) / n, wins, losses


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", help="episodes.csv of planner A (or several, comma-separated)")
    ap.add_argument("b", help="episodes.csv of planner B (or several, comma-separated)")
    args = ap.parse_args()
    a, b = read(args.a), read(args.b)
    common = a.keys() & b.keys()
    if not common:
        sys.exit("paired.py: the two runs share no episode (were they run with the same eval config?)")
    if len(common) < max(len(a), len(b)):
        print(f"note: {len(a) - len(common)} episodes of A and {len(b) - len(common)} of B have no twin; "
              "comparing the shared ones only")
    n, sr_a, sr_b, wins, losses = tally(a, b, common)
    both_fail = sum(not a[k] and not b[k] for k in common)
    print(f"episodes {n}")
    print(f"SR  A {sr_a:.2f}   B {sr_b:.2f}")
    print(f"A only {wins}   B only {losses}   both fail {both_fail}")
    print(f"sign test p {sign_test_p(wins, losses):.3g}")
    seed = KEY.index("seed")
    seeds = sorted({k[seed] for k in common}, key=int)
    if len(seeds) > 1:  # several evaluation sets: each one's split, for how consistent it is
        for s in seeds:
            n, sr_a, sr_b, wins, losses = tally(a, b, [k for k in common if k[seed] == s])
            print(f"  seed {s}: episodes {n}   SR A {sr_a:.2f}   B {sr_b:.2f}   A only {wins}   B only {losses}")


if __name__ == "__main__":
    main()
