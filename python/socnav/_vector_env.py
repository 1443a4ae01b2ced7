"""socnav.VectorEnv: the C++ BatchEnv with Gymnasium's vector-env interface (duck-typed)."""
import numpy as np

from . import _core
from ._config import override_list
from ._spaces import Box, Dict, batch_space


class VectorEnv:
    """`num_envs` socnav environments stepped together in C++ (OpenMP over `threads` cores).

    config:    a world, train or eval config file (None: the defaults, generated floor plans);
    overrides: {"crowd.peds_max": 8, ...} applied to it as `socnav ... key=value` would;
    maps:      optional list of map specs (proc:<seed>, an iGibson name, a ROS map .yaml, ...)
               used instead of the config's scene set (env.scenes / env.split);
    copy:      False (default): observations, rewards, flags and infos arrays are read-only
               views onto buffers the next step() or reset() overwrites; True: copies.
    autoreset_mode: "same_step" (default, the engine's) or "disabled";
    policy:    a socnav.Policy (or a checkpoint path) whose recorded sensor.* settings the env
               takes, as `socnav eval --local sac:` does: no need to repeat them; an override
               or config value that contradicts them is refused (socnav.ConfigError).

    Same-step autoreset (metadata["autoreset_mode"] == "same_step", Gymnasium 1.1's name): an env
    that ends in step() is reset within that step, so the returned observation is the new
    episode's first; the last observation of the ended one is in infos["final_obs"] (a dict of
    arrays over the batch, valid where infos["_final_obs"]) and its episode record in
    infos["final_info"] (arrays over the batch: success, collision, timeout, steps, psv_steps,
    path_length_m, min_ped_dist_m, scene, ... each with its "_<key>" mask). With "disabled" an
    env that ended keeps its last observation and is not stepped (reward 0, flags false) until
    reset(options={"reset_mask": mask}) starts its next episode.
    """

    render_mode = None

    def __init__(self, config=None, num_envs=64, threads=0, overrides=None, maps=None,
                 copy=False, autoreset_mode="same_step", policy=None):
        if autoreset_mode not in ("same_step", "disabled"):
            raise ValueError(f"autoreset_mode: {autoreset_mode!r} is not one of: same_step, "
                             "disabled (the engine has no next-step autoreset)")
        self.metadata = {"autoreset_mode": autoreset_mode, "render_modes": []}
        sensor, name = "", ""
        if policy is not None:
            from ._policy import Policy
            if not isinstance(policy, Policy):
                policy = Policy(policy)
            sensor, name = policy.spec[2], policy.name
        self._env = _core.BatchEnv(
            "" if config is None else str(config), override_list(overrides), int(num_envs),
            int(threads), [str(m) for m in (maps or [])], bool(copy),
            autoreset_mode == "same_step", sensor, name)
        self.num_envs = self._env.num_envs
        self.copy = bool(copy)
        v, c = self._env.vector_size, self._env.map_cells
        self.single_observation_space = Dict({
            "vector": Box(-1.0, 1.0, (v,), np.float32),
            "local_map": Box(0, 2, (c, c), np.uint8),
            "ped_map": Box(0, 1, (c, c), np.uint8),
        })
        self.single_action_space = Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.step = self._env.step  # no Python frame between the caller and C++

    def reset(self, seed=None, options=None):
        """Starts an episode in every env. `seed`: an int re-seeds the episode schedule (episodes
        are keyed by (seed, env slot, episode number), so the same seed gives the same
        episodes); a list must be Gymnasium's expansion of an int, [s, s+1, ..., s+N-1];
        None continues the schedule. options={"reset_mask": bool[N]} resets only those envs."""
        mask = None
        if options:
            unknown = set(options) - {"reset_mask"}
            if unknown:
                raise ValueError(f"reset: unknown options {sorted(unknown)} (known: reset_mask)")
            mask = np.asarray(options["reset_mask"], dtype=bool)
        if seed is not None and not isinstance(seed, (int, np.integer)):
            seeds = [int(s) for s in seed]
            if len(seeds) != self.num_envs or seeds != list(range(seeds[0],
                                                                  seeds[0] + self.num_envs)):
                raise ValueError(
                    "reset: the engine keys episodes by (seed, env slot, episode), so a seed list "
                    f"must be [s, s+1, ..., s+{self.num_envs - 1}] (Gymnasium's expansion of an "
                    "int seed s); pass an int")
            seed = seeds[0]
        if seed is not None and int(seed) < 0:
            raise ValueError(f"reset: seed must be non-negative, got {seed}")
        return self._env.reset(None if seed is None else int(seed), mask)

    def step(self, actions):  # replaced per instance by the C++ method (see __init__)
        """(obs, rewards float32[N], terminations bool[N], truncations bool[N], infos)."""
        return self._env.step(actions)

    def trivial_actions(self, policy="straight", seed=0):
        """The actions socnav's trivial policies ("straight", "random") take now, float32[N, 2]."""
        return self._env.trivial_actions(policy, seed)

    def belief(self, env):
        """With global.map_knowledge observed, what env's robot has seen of its map this episode:
        uint8[height, width] in the map's cells (row = cell y), 0 unknown, 1 seen free, 2 seen
        occupied. None with full knowledge."""
        return self._env.belief(env)

    def close(self, **kwargs):
        self._env.close()

    @property
    def closed(self):
        return self._env.closed

    @property
    def scene_names(self):
        return list(self._env.scene_names)

    @property
    def obs_spec(self):
        """(map_cells, vector_size, sensor settings YAML): what socnav.Policy checks."""
        return (self._env.map_cells, self._env.vector_size, self._env.sensor_yaml)

    @property
    def config_yaml(self):
        """The fully resolved world config of the env, as YAML."""
        return self._env.config_yaml

    @property
    def seed_value(self):
        return self._env.seed

    @property
    def batch_steps(self):
        """step() calls over the env's life (each steps every env once)."""
        return self._env.batch_steps

    @property
    def unwrapped(self):
        return self

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __repr__(self):
        return f"socnav.VectorEnv(num_envs={self.num_envs}, scenes={len(self.scene_names)})"
