"""socnav.evaluate (no torch) against `socnav eval`, and its bad inputs."""
import json
import os
import subprocess

import pytest

import socnav

QUICK_EVAL = os.path.join(os.path.dirname(__file__), "..", "..", "configs", "eval", "quick.yaml")


def test_evaluate_dwa_equals_socnav_eval(socnav_binary, tmp_path):
    subprocess.run([socnav_binary, "eval", QUICK_EVAL, "episode.max_steps=80", "eval.peds=[3]",
                    "--episodes", "1", "--local", "dwa", "--global", "astar", "--quiet", "--out",
                    str(tmp_path / "cli")], check=True, capture_output=True)
    cli = json.load(open(tmp_path / "cli" / "summary.json"))
    mine = socnav.evaluate(QUICK_EVAL, local="dwa", global_="astar", out=tmp_path / "py",
                           overrides={"episode.max_steps": 80, "eval.peds": [3],
                                      "eval.episodes": 1})
    assert mine == cli
    assert mine["pooled"]["episodes"] == 4 and mine["local"] == "dwa"
    assert (tmp_path / "py" / "episodes.csv").exists()


def test_evaluate_bad_inputs():
    with pytest.raises(socnav.ConfigError, match="eval.episods"):
        socnav.evaluate(QUICK_EVAL, local="straight", **{"eval.episods": 1})
    with pytest.raises(socnav.UsageError, match="local planner 'wobble'"):
        socnav.evaluate(QUICK_EVAL, local="wobble", global_="none", eval__episodes=1)
    with pytest.raises(FileNotFoundError):
        socnav.evaluate("/nonexistent/eval.yaml")


def test_evaluate_keeps_the_config_files_planners_as_the_cli_does(socnav_binary, tmp_path):
    # quick.yaml names straight and no global planner; neither call names one.
    subprocess.run([socnav_binary, "eval", QUICK_EVAL, "episode.max_steps=60", "eval.peds=[3]",
                    "--episodes", "1", "--quiet", "--out", str(tmp_path / "cli")], check=True,
                   capture_output=True)
    cli = json.load(open(tmp_path / "cli" / "summary.json"))
    mine = socnav.evaluate(QUICK_EVAL, out=tmp_path / "py", episode__max_steps=60,
                           eval__peds=[3], eval__episodes=1)
    assert (mine["local"], mine["global"]) == ("straight", "none")
    assert mine == cli
