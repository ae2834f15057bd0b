"""A Box space for when gymnasium is not importable (Debian does not ship it): the same
attributes (low, high, shape, dtype) and methods (sample, contains, seed) as gymnasium.spaces.Box."""
import numpy as np

try:  # pragma: no cover - depends on the machine
    from gymnasium.spaces import Box  # noqa: F401
    HAVE_GYMNASIUM = True
except ImportError:  # pragma: no cover
    HAVE_GYMNASIUM = False

    class Box:
        def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
            self.dtype = np.dtype(dtype)
            shape = tuple(shape) if shape is not None else np.shape(low)
            self.shape = shape
            self.low = np.full(shape, low, dtype=self.dtype) if np.isscalar(low) else np.asarray(low, self.dtype)
            self.high = np.full(shape, high, dtype=self.dtype) if np.isscalar(high) else np.asarray(high, self.dtype)
            self._rng = np.random.default_rng(seed)

        def seed(self, seed=None):
            self._rng = np.random.default_rng(seed)
            return [seed]

        def sample(self):
            if self.dtype.kind in "ui":
                return self._rng.integers(self.low, self.high, size=self.shape, endpoint=True, dtype=self.dtype)
            low = np.where(np.isfinite(self.low), self.low, -1e6)
            high = np.where(np.isfinite(self.high), self.high, 1e6)
            return self._rng.uniform(low, high, size=self.shape).astype(self.dtype)

        def contains(self, x):
            x = np.asarray(x)
            return (x.shape == self.shape and np.can_cast(x.dtype, self.dtype, "same_kind")
                    and bool(np.all(x >= self.low)) and bool(np.all(x <= self.high)))

        __contains__ = contains

        def __repr__(self):
            return "Box(%s, %s, %s, %s)" % (self.low.min(), self.high.max(), self.shape, self.dtype)
