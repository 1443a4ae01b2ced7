"""socnav from Python: the batched C++ environment, its maps, evaluation and trained policies.

    import socnav
    with socnav.VectorEnv(num_envs=64, overrides={"crowd.peds_max": 5}) as env:
        obs, infos = env.reset(seed=0)
        for _ in range(1000):
            actions = env.action_space.sample()
            obs, rewards, terminations, truncations, infos = env.step(actions)

See python/README.md. Importing socnav does not load torch; socnav.Policy does.
"""
import os as _os


def _thread_environment():
    """OpenMP threads that wait must sleep, not spin: a spinning thread on a shared 2-core
    machine slowed a 2-thread env step up to 10x (as `socnav` itself does, apps/socnav/main.cc).
    libgomp reads OMP_WAIT_POLICY once, when it is loaded: by _core below, unless something
    (torch) loaded it before."""
    if "OMP_WAIT_POLICY" in _os.environ:
        return
    try:
        with open("/proc/self/maps") as f:
            loaded = "libgomp" in f.read()
    except OSError:
        loaded = False
    if loaded:
        import warnings
        warnings.warn("socnav: libgomp was loaded before socnav (e.g. by torch) without "
                      "OMP_WAIT_POLICY=passive; env steps with threads > 1 may run far slower on "
                      "a busy machine: import socnav first or export OMP_WAIT_POLICY=passive",
                      stacklevel=3)
    _os.environ["OMP_WAIT_POLICY"] = "passive"


_thread_environment()

from . import _core  # noqa: E402
from ._config import override_list  # noqa: E402
from ._errors import ConfigError, Error, InputError, MissingFileError, UsageError  # noqa: E402
from ._policy import Policy, learner_module  # noqa: E402
from ._spaces import GYMNASIUM, Box, Dict  # noqa: E402
from ._vector_env import VectorEnv  # noqa: E402

__all__ = [
    "VectorEnv", "Policy", "evaluate", "load_map", "Box", "Dict", "Error", "ConfigError",
    "InputError", "MissingFileError", "UsageError",
]


def load_map(spec, maps_dir=None):
    """A map as socnav loads it (proc:<seed>[:<size_m>], an iGibson scene name or .png, a ROS map
    .yaml): (uint8[height, width] cells indexed [cy, cx] with 0 free, 1 occupied, 2 unknown,
    metadata dict: spec, width, height, resolution_m, origin (x, y, yaw of cell (0, 0)'s lower
    left corner), free/occupied/unknown cell counts)."""
    return _core.load_map(str(spec), "" if maps_dir is None else str(maps_dir))


def _config_names_sac(config, items):
    """Whether the run's local planner, from the file or an override, is a sac policy: those need
    the extension that loads torch."""
    if any(i.startswith("eval.local=") and "sac" in i for i in items):
        return True
    if config is None:
        return False
    try:
        with open(config) as f:
            return any(line.strip().startswith("local:") and "sac" in line for line in f)
    except OSError:
        return False  # the engine reports the missing file


def evaluate(config=None, local=None, global_=None, out=None, force=False, overrides=None,
             **kwargs):
    """`socnav eval <config> [--local <local>] [--global <global_>]` in-process; returns
    summary.json's content. As on the command line, local and global_ left at None keep the
    config file's eval.local and global.planner (the built-in defaults without a file). Overrides as keyword arguments ("a__b" for "a.b", or
    **{"eval.episodes": 2}) or as `overrides`. `out`: keep the outputs (episodes.csv, ...) there;
    None evaluates in a temporary folder. sac:/sac-sample: planners load torch."""
    items = override_list(overrides) + override_list(kwargs)
    module = learner_module() if "sac" in str(local) or _config_names_sac(config, items) else _core
    return module.evaluate("" if config is None else str(config),
                           "" if local is None else str(local), "" if global_ is None else str(global_),
                           items, "" if out is None else str(out), bool(force))
