"""socnav.Policy: a trained SAC checkpoint (`socnav train`) as a batch policy. The torch part
lives in socnav._learner, imported here on first use only."""
import importlib


def learner_module():
    """socnav._learner (loads libtorch: about a second and 160 MiB, once per process)."""
    return importlib.import_module("socnav._learner")


class Policy:
    """actions = policy(obs): float32[N, 2] in [-1, 1] for a batch of observations (the dict
    VectorEnv returns). The mean action (tanh of the mean), as `sac:` evaluates; sample=True
    draws from the policy instead (noise keyed by `seed`). With `env`, the checkpoint's
    observation settings are checked against the env's as `sac:` does (socnav.ConfigError)."""

    def __init__(self, checkpoint, env=None, sample=False, seed=0, device="", threads=1):
        self._policy = learner_module().Policy(str(checkpoint), bool(sample), int(seed),
                                               str(device), int(threads))
        if env is not None:
            self.check(env)

    def check(self, env):
        """Raises socnav.ConfigError when `env` (a VectorEnv) observes otherwise than the
        checkpoint was trained on (map size, vector size, sensor.* settings)."""
        self._policy.check(*env.obs_spec)

    def __call__(self, obs, sample=None):
        return self._policy.act(obs, sample)

    @property
    def spec(self):
        """(map_cells, vector_size, sensor settings YAML) of the checkpoint."""
        return self._policy.spec

    @property
    def name(self):
        """"sac:<checkpoint>" (or "sac-sample:..."), as `socnav eval --local` names it."""
        return self._policy.name

    @property
    def encoder(self):
        return self._policy.encoder

    def __repr__(self):
        return f"socnav.Policy({self._policy.name!r}, encoder={self.encoder!r})"
