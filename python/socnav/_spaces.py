"""Observation and action spaces: gymnasium's Box and Dict when gymnasium is importable, else
small stand-ins with the same attributes (shape, dtype, low, high, contains, sample, seed)."""
import numpy as np

try:  # pragma: no cover - Debian has no gymnasium
    from gymnasium.spaces import Box, Dict  # noqa: F401
    GYMNASIUM = True
except ImportError:
    GYMNASIUM = False

    class Box:
        """A box [low, high] of the given shape and dtype (gymnasium.spaces.Box's interface)."""

        def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
            self.dtype = np.dtype(dtype)
            if shape is None:
                shape = np.shape(low)
            self.shape = tuple(int(s) for s in shape)
            self.low = np.full(self.shape, low, dtype=self.dtype)
            self.high = np.full(self.shape, high, dtype=self.dtype)
            self._rng = np.random.default_rng(seed)

        def seed(self, seed=None):
            self._rng = np.random.default_rng(seed)
            return [seed]

        def sample(self):
            if self.dtype.kind == "f":
                low = np.maximum(self.low.astype(np.float64), -1e30)
                high = np.minimum(self.high.astype(np.float64), 1e30)
                return self._rng.uniform(low, high).astype(self.dtype)
            return self._rng.integers(self.low, self.high, endpoint=True, dtype=self.dtype)

        def contains(self, x):
            if not isinstance(x, np.ndarray):
                try:
                    x = np.asarray(x, dtype=self.dtype)
                except (ValueError, TypeError):
                    return False
            return bool(
                np.can_cast(x.dtype, self.dtype)
                and x.shape == self.shape
                and np.all(x >= self.low)
                and np.all(x <= self.high)
            )

        def __contains__(self, x):
            return self.contains(x)

        def __repr__(self):
            lo, hi = self.low.flat[0], self.high.flat[0]
            return f"Box({lo}, {hi}, {self.shape}, {self.dtype})"

    class Dict:
        """A dict of named spaces (gymnasium.spaces.Dict's interface)."""

        def __init__(self, spaces, seed=None):
            self.spaces = dict(spaces)
            self.shape, self.dtype = None, None
            if seed is not None:
                self.seed(seed)

        def seed(self, seed=None):
            seeds = np.random.SeedSequence(seed).spawn(len(self.spaces))
            for space, s in zip(self.spaces.values(), seeds):
                space.seed(int(s.generate_state(1)[0]))
            return [seed]

        def sample(self):
            return {k: s.sample() for k, s in self.spaces.items()}

        def contains(self, x):
            return (isinstance(x, dict) and x.keys() == self.spaces.keys()
                    and all(s.contains(x[k]) for k, s in self.spaces.items()))

        def __contains__(self, x):
            return self.contains(x)

        def __getitem__(self, key):
            return self.spaces[key]

        def keys(self):
            return self.spaces.keys()

        def items(self):
            return self.spaces.items()

        def __repr__(self):
            return "Dict(" + ", ".join(f"{k!r}: {s}" for k, s in self.spaces.items()) + ")"


def batch_space(space, n):
    """The space of n stacked samples of `space` (gymnasium.vector.utils.batch_space)."""
    if isinstance(space, Dict):
        return Dict({k: batch_space(s, n) for k, s in space.spaces.items()})
    return Box(np.broadcast_to(space.low, (n,) + space.shape),
               np.broadcast_to(space.high, (n,) + space.shape), (n,) + space.shape, space.dtype)
