"""Shared by the socnav Python tests: the binaries under test (CTest sets SOCNAV and
SOCNAV_PY_REPLAY; PYTHONPATH points at the build's python/ folder) and small env settings."""
import os
import shutil

import pytest

# Short episodes and a small crowd: autoresets within a few dozen steps, fast steps.
SMALL = {"episode.max_steps": 40, "crowd.peds_min": 2, "crowd.peds_max": 4}


def binary(var, name):
    path = os.environ.get(var) or shutil.which(name)
    if not path:
        pytest.skip(f"{var} is not set and {name} is not on PATH")
    return path


@pytest.fixture(scope="session")
def socnav_binary():
    return binary("SOCNAV", "socnav")


@pytest.fixture(scope="session")
def replay_binary():
    return binary("SOCNAV_PY_REPLAY", "socnav_py_replay")


def final_record(final_info, env):
    """Env `env`'s entries of infos["final_info"] as plain Python values (an episode record)."""
    return {k: getattr(v[env], "item", lambda: v[env])() for k, v in final_info.items()
            if not k.startswith("_")}
