"""experiments/table1/table.py: the intervals over seeds and the comparisons of its ordering
section, on made-up evaluation folders."""
import importlib.util
import json
import math
import os
import subprocess
import sys

import pytest

SCRIPT = os.path.join(os.path.dirname(__file__), "..", "..", "experiments", "table1", "table.py")
spec = importlib.util.spec_from_file_location("table1", SCRIPT)
table = importlib.util.module_from_spec(spec)
spec.loader.exec_module(table)


def test_paired_difference_is_the_interval_of_the_seed_differences():
    d, h = table.difference({0: 1.0, 1: 3.0, 2: 5.0}, {0: 0.0, 1: 1.0, 2: 2.0}, paired=True)
    assert d == pytest.approx(2.0)
    assert h == pytest.approx(4.303 * 1.0 / math.sqrt(3))  # sd of [1, 2, 3] is 1
    assert table.difference({0: 1.0}, {0: 0.0}, paired=True) is None


def test_welch_difference_against_a_deterministic_row():
    # One value (a classical planner) adds no variance: the interval is the learned row's own,
    # with its n - 1 degrees of freedom.
    d, h = table.difference({0: 70.0, 1: 72.0, 2: 74.0}, {None: 60.0}, paired=False)
    assert d == pytest.approx(12.0)
    assert h == pytest.approx(4.303 * 2.0 / math.sqrt(3))
    # Two rows of three seeds with equal spread: Welch's df is 4.
    d, h = table.difference({0: 1.0, 1: 2.0, 2: 3.0}, {0: 2.0, 1: 3.0, 2: 4.0}, paired=False)
    assert d == pytest.approx(-1.0)
    assert h == pytest.approx(2.776 * math.sqrt(2 / 3))
    assert table.difference({0: 1.0}, {0: 2.0}, paired=False) is None


def summary(sr, psv, co):
    return {"pooled": {"sr": sr, "ts": 200.0, "psv": psv, "co": co, "to": 100 - sr - co,
                       "episodes": 8},
            "by_mode": {"coop": {"sr": sr + 5}, "uncoop": {"sr": sr - 5}},
            "local": "sac:x", "global": "none"}


def test_the_table_marks_the_differences_the_seeds_resolve(tmp_path):
    ev = tmp_path / "eval"
    # RRL far above the RL baseline in SR on every seed; equal in PSV up to noise.
    figures = {"rrl": [(80, 1.0, 10), (82, 2.0, 9), (81, 1.5, 11)],
               "rl-baseline": [(60, 1.4, 30), (62, 1.6, 29), (61, 1.5, 31)]}
    for row, per_seed in figures.items():
        for s, f in enumerate(per_seed):
            (ev / f"{row}-s{s}").mkdir(parents=True)
            (ev / f"{row}-s{s}" / "summary.json").write_text(json.dumps(summary(*f)))
    out = tmp_path / "results"
    subprocess.run([sys.executable, SCRIPT, str(ev), "--seeds", "3", "--out", str(out)],
                   check=True, capture_output=True)
    md = (out / "table1.md").read_text()
    line = next(x for x in md.splitlines() if x.startswith("| RRL > RL baseline"))
    sr, psv, co = line.split("|")[3:6]
    assert sr.strip().startswith("+20.00 ±") and sr.strip().endswith("*")
    assert not psv.strip().endswith("*") and co.strip().endswith("*")
    rec = json.loads((out / "table1.json").read_text())["differences"]
    assert [r["first"] for r in rec] == ["rrl"] and rec[0]["paired"] is False
    assert rec[0]["sr"]["diff"] == pytest.approx(20.0)


def test_a_run_record_keeps_its_wall_time_when_the_run_folder_is_gone(tmp_path):
    run = tmp_path / "train" / "rrl-s1"
    run.mkdir(parents=True)
    # Two sessions: wall_s restarts at the resume, so the total is 100 + 50.
    run.joinpath("metrics.jsonl").write_text("".join(
        json.dumps({"wall_s": w, "env_steps": n}) + "\n"
        for w, n in ((60, 1000), (100, 2000), (20, 2500), (50, 3000))))
    rec = subprocess.run([sys.executable, SCRIPT, "--record", str(run)], check=True,
                         capture_output=True, text=True)
    assert json.loads(rec.stdout) == {"wall_s": 150.0, "env_steps": 3000}
    out = tmp_path / "results"
    (out / "runs" / "rrl-s1").mkdir(parents=True)
    (out / "runs" / "rrl-s1" / "train.json").write_text(rec.stdout)
    ev = tmp_path / "eval" / "rrl-s1"
    ev.mkdir(parents=True)
    (ev / "summary.json").write_text(json.dumps(summary(80, 1.0, 10)))
    subprocess.run([sys.executable, SCRIPT, str(tmp_path / "eval"), "--out", str(out)],
                   check=True, capture_output=True)
    assert json.loads((out / "table1.json").read_text())["train_wall_s"] == {"rrl-s1": 150.0}


def test_the_json_carries_the_social_metrics_of_summaries_that_have_them(tmp_path):
    ev = tmp_path / "eval"
    for s, spl in enumerate((0.8, 0.7, 0.9)):
        d = ev / f"rrl-s{s}"
        d.mkdir(parents=True)
        with_social = summary(80, 1.0, 10)
        with_social["pooled"]["social"] = {"spl": spl, "min_ttc_s": 3.0}
        with_social["map_knowledge"] = "observed"
        with_social["pooled"]["planning"] = {"replans": 2.0, "discovery_replans": 1.0,
                                             "path_ratio": (1.1, 1.2, 1.3)[s]}
        (d / "summary.json").write_text(json.dumps(with_social))
    (ev / "dwa").mkdir()
    (ev / "dwa" / "summary.json").write_text(json.dumps(summary(70, 0.5, 0)))
    out = tmp_path / "results"
    subprocess.run([sys.executable, SCRIPT, str(ev), "--seeds", "3", "--out", str(out)],
                   check=True, capture_output=True)
    rows = json.loads((out / "table1.json").read_text())["rows"]
    assert [r["social"]["spl"] for r in rows["rrl"]["runs"]] == [0.8, 0.7, 0.9]
    assert rows["dwa"]["runs"][0]["social"] is None  # an older summary: none, not zeros
    assert [r["planning"]["path_ratio"] for r in rows["rrl"]["runs"]] == [1.1, 1.2, 1.3]
    assert rows["rrl"]["runs"][0]["map_knowledge"] == "observed"
    assert rows["dwa"]["runs"][0]["planning"] is None
