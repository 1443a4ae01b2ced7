"""experiments/general/table.py: seeds grouped into one row, mean and t-interval over seeds,
the held-out columns per building, and both files written."""
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "experiments", "general", "table.py")


def summary(sr, coop, uncoop, scenes=None):
    s = {"pooled": {"sr": sr, "ts": 200.0, "psv": 1.0, "co": 100 - sr, "to": 0.0},
         "by_mode": {"coop": {"sr": coop}, "uncoop": {"sr": uncoop}},
         "by_scene": {k: {"sr": v} for k, v in (scenes or {}).items()}}
    return s


def write(base, split, row, s):
    d = os.path.join(base, "eval", split, row)
    os.makedirs(d)
    with open(os.path.join(d, "summary.json"), "w") as f:
        json.dump(s, f)


def test_seeds_are_one_row_with_their_interval(tmp_path):
    base = str(tmp_path / "general")
    for seed, sr in ((0, 80.0), (1, 84.0), (2, 88.0)):
        write(base, "table1", f"general-s{seed}-ppp", summary(sr, sr + 5, sr - 5))
        write(base, "unseen", f"general-s{seed}-ppp",
              summary(sr, sr, sr, {"gen:halls:0": sr - 2, "gen:halls:1": sr, "willow.yaml": sr + 4}))
    write(base, "table1", "dwa-ppp", summary(70.0, 75.0, 65.0))
    subprocess.run([sys.executable, SCRIPT, base], check=True, capture_output=True)
    with open(os.path.join(base, "table.json")) as f:
        table = json.load(f)
    row = table["general-ppp"]
    assert row["seeds"] == [0, 1, 2]
    mean, half = row["table1"]["sr"]
    assert mean == 84.0
    # stdev 4 over 3 seeds: 4.303 x 4 / sqrt(3)
    assert abs(half - 4.303 * 4 / 3 ** 0.5) < 1e-9
    assert row["table1"]["uncoop_sr"][0] == 79.0
    assert row["unseen_halls_sr"][0] == 83.0
    assert row["unseen_willow_sr"][0] == 88.0
    assert table["dwa-ppp"]["table1"]["sr"] == [70.0, None]
    md = open(os.path.join(base, "table.md")).read()
    assert "| general+PPP (ours) | 3 | 89.00 ± " in md
    assert "| DWA+PPP | – | 75.00 | 65.00 | 70.00 |" in md


def test_differences_from_the_heuristics_per_seed(tmp_path):
    base = str(tmp_path / "general")
    for seed, sr in ((0, 88.0), (1, 90.0), (2, 92.0)):
        write(base, "table1", f"close-s{seed}-ppp", summary(sr, sr + 4, sr - 4))
        write(base, "unseen", f"close-s{seed}-ppp", summary(sr + 5, sr, sr))
    write(base, "table1", "straight-ppp", summary(86.0, 96.0, 76.0))
    write(base, "unseen", "straight-ppp", summary(93.0, 95.0, 91.0))
    write(base, "table1", "dwa-ppp", summary(70.0, 75.0, 65.0))  # no unseen row: left out there
    subprocess.run([sys.executable, SCRIPT, base], check=True, capture_output=True)
    with open(os.path.join(base, "table.json")) as f:
        minus = json.load(f)["close-ppp"]["minus"]
    assert minus["straight-ppp"]["table1_sr"][0] == 4.0
    assert abs(minus["straight-ppp"]["table1_sr"][1] - 4.303 * 2 / 3 ** 0.5) < 1e-9
    assert minus["straight-ppp"]["table1_uncoop_sr"][0] == 10.0
    assert minus["straight-ppp"]["unseen_sr"][0] == 2.0
    assert minus["dwa-ppp"]["table1_sr"][0] == 20.0 and "unseen_sr" not in minus["dwa-ppp"]
    md = open(os.path.join(base, "table.md")).read()
    assert "| general_close+PPP (ours) | straight+PPP (ours) | 4.00 ± 4.97 | 10.00 ± 4.97 |" in md
