"""experiments/analysis/paired.py: the sign test, and one side pooled over several files."""
import csv
import importlib.util
import math
import os
import subprocess
import sys

import pytest

SCRIPT = os.path.join(os.path.dirname(__file__), "..", "..", "experiments", "analysis", "paired.py")
spec = importlib.util.spec_from_file_location("paired", SCRIPT)
paired = importlib.util.module_from_spec(spec)
spec.loader.exec_module(paired)

FIELDS = ["episode", "mode", "scene", "seed", "index", "peds", "success"]


def write(path, seed, successes):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, FIELDS)
        w.writeheader()
        for i, s in enumerate(successes):
            w.writerow({"episode": i, "mode": "coop", "scene": "Pomaria_1", "seed": seed,
                        "index": 1000 + i, "peds": 3, "success": int(s)})
    return str(path)


def run(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True)


def test_sign_test_p_is_the_exact_binomial_tail():
    assert paired.sign_test_p(0, 0) == 1.0
    assert paired.sign_test_p(5, 0) == pytest.approx(2 / 32)
    assert paired.sign_test_p(3, 3) == 1.0
    assert paired.sign_test_p(10, 2) == pytest.approx(2 * sum(math.comb(12, i) for i in range(3)) / 2**12)


def test_sides_pooled_over_comma_separated_files(tmp_path):
    # Set 1000: A wins 4 episodes B loses; set 2000: A wins 2 more and loses 1.
    a1 = write(tmp_path / "a1.csv", 1000, [1, 1, 1, 1, 1, 0])
    b1 = write(tmp_path / "b1.csv", 1000, [0, 0, 0, 0, 1, 0])
    a2 = write(tmp_path / "a2.csv", 2000, [1, 1, 0, 1])
    b2 = write(tmp_path / "b2.csv", 2000, [0, 0, 1, 1])
    r = run(f"{a1},{a2}", f"{b1},{b2}")
    assert r.returncode == 0, r.stderr
    assert "episodes 10" in r.stdout
    assert "A only 6   B only 1" in r.stdout
    assert f"sign test p {paired.sign_test_p(6, 1):.3g}" in r.stdout
    assert "seed 1000: episodes 6" in r.stdout and "A only 4   B only 0" in r.stdout
    assert "seed 2000: episodes 4" in r.stdout and "A only 2   B only 1" in r.stdout


def test_one_episode_twice_on_one_side_is_refused(tmp_path):
    a = write(tmp_path / "a.csv", 1000, [1, 0])
    b = write(tmp_path / "b.csv", 1000, [1, 1])
    r = run(f"{a},{a}", b)
    assert r.returncode != 0
    assert "in two of this side's files" in r.stderr
