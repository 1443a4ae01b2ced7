"""experiments/unknown/table.py: full and observed side by side, seeds pooled with the
difference paired by seed, rows without both knowledge modes left out, both files written."""
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "experiments", "unknown", "table.py")


def write(base, knowledge, row, sr, path_ratio, discovery):
    d = os.path.join(base, "eval", knowledge, row)
    os.makedirs(d)
    s = {"map_knowledge": knowledge,
         "pooled": {"sr": sr, "ts": 200.0, "co": 100 - sr, "to": 0.0,
                    "planning": {"replans": 3.0, "discovery_replans": discovery,
                                 "path_ratio": path_ratio}}}
    with open(os.path.join(d, "summary.json"), "w") as f:
        json.dump(s, f)


def test_paired_difference_over_seeds(tmp_path):
    base = str(tmp_path / "unknown")
    # Seed 1 loses 4 points, seeds 0 and 2 lose 2: a paired mean of -8/3.
    for seed, full, observed in ((0, 80.0, 78.0), (1, 90.0, 86.0), (2, 70.0, 68.0)):
        write(base, "full", f"general-s{seed}-ppp", full, 1.0, 0.0)
        write(base, "observed", f"general-s{seed}-ppp", observed, 1.2, 5.0)
    write(base, "full", "dwa-ppp", 70.0, 1.05, 0.0)
    write(base, "observed", "dwa-ppp", 60.0, 1.3, 4.0)
    write(base, "full", "straight-ppp", 86.0, 1.0, 0.0)  # no observed run yet: left out
    subprocess.run([sys.executable, SCRIPT, base], check=True, capture_output=True)
    table = json.load(open(os.path.join(base, "table.json")))
    assert set(table) == {"general-ppp", "dwa-ppp"}
    g = table["general-ppp"]
    assert g["seeds"] == [0, 1, 2]
    assert abs(g["diff_sr"][0] + 8 / 3) < 1e-9 and g["diff_sr"][1] > 0
    assert abs(g["full_sr"][0] - 80.0) < 1e-9
    assert g["observed_path_ratio"][0] == 1.2 and g["observed_discovery_replans"][0] == 5.0
    assert table["dwa-ppp"]["diff_sr"] == [-10.0, None]
    md = open(os.path.join(base, "table.md")).read()
    assert "| DWA+PPP | – | 70.00 | 60.00 | -10.00 |" in md
    assert not any(n.endswith(".tmp") for n in os.listdir(base))


def test_blurred_prior_rows_where_every_seed_has_one(tmp_path):
    base = str(tmp_path / "unknown")
    for seed, observed, blurred in ((0, 78.0, 81.0), (1, 86.0, 88.0)):
        write(base, "full", f"observed-s{seed}-ppp", 90.0, 1.0, 0.0)
        write(base, "observed", f"observed-s{seed}-ppp", observed, 1.2, 5.0)
        write(base, "blurred", f"observed-s{seed}-ppp", blurred, 1.1, 2.0)
    write(base, "full", "dwa-ppp", 70.0, 1.05, 0.0)
    write(base, "observed", "dwa-ppp", 60.0, 1.3, 4.0)
    subprocess.run([sys.executable, SCRIPT, base], check=True, capture_output=True)
    table = json.load(open(os.path.join(base, "table.json")))
    o = table["observed-ppp"]
    assert abs(o["prior_diff_sr"][0] - 2.5) < 1e-9 and o["blurred_path_ratio"][0] == 1.1
    assert "blurred_sr" not in table["dwa-ppp"]
    md = open(os.path.join(base, "table.md")).read()
    assert "## With a blurred prior" in md
    assert "| general_observed+PPP (ours) | 0,1 | 90.00 ± 0.00 | 82.00 ± 50.82 | 84.50 ± 44.47 |" in md
