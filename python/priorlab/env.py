"""priorlab.Env: an environment plugin behind the Gymnasium API (a gymnasium.Env when gymnasium
is importable, the same methods and attributes when it is not)."""
import json

import numpy as np

from . import _priorlab
from .spaces import Box, HAVE_GYMNASIUM

if HAVE_GYMNASIUM:  # pragma: no cover - depends on the machine
    import gymnasium
    _Base = gymnasium.Env
else:  # pragma: no cover
    _Base = object


class Env(_Base):
    """One environment of a plugin.

    - ``reset(seed=None, options=None)`` -> ``(obs, info)``. ``seed`` is the episode's seed as the
      host passes it (``reset(seed=s)`` is the C++ environment's reset with seed s, byte for byte);
      later resets without a seed draw theirs from a generator seeded with it, as Gymnasium's
      ``np_random`` does. ``options``: ``split`` ("train" or "test": the training or the test
      flows) and ``flow`` (an index within the split; default: chosen from the seed).
    - ``step(action)`` -> ``(obs, reward, terminated, truncated, info)``: ``action`` in the agents'
      [-1, 1]^n (``action_space``); ``terminated`` a true end (success, collision, off road),
      ``truncated`` the time cap. ``info``: ``outcome`` ("running", "success", "collision",
      "off_road", "timeout"), ``is_success``, ``dynamics`` (speed, accel, jerk, yaw_rate, curvature)
      where the task has them.
    - Observations are new numpy arrays the environment wrote directly (one copy, never a view
      into a buffer the next step overwrites).
    - ``render()`` the top view (H x W x 3 uint8; None for a task without one); ``scene()`` the
      privileged scene a demonstrator sees; ``priorlab_spec`` the plugin's spec and resolved config.
    - ``step`` before the first reset or after an episode's end is a RuntimeError.
    """

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, name, config=None, render_size=(640, 480)):
        from . import _ensure_plugins
        _ensure_plugins()
        self._native = _priorlab.NativeEnv(name, json.dumps(config or {}))
        spec = self._native.spec()
        spec["config"] = json.loads(spec["config"])
        self.priorlab_spec = spec
        self.render_mode = "rgb_array"
        self.render_size = tuple(render_size)
        shape = tuple(spec["obs_shape"])
        if spec["obs_dtype"] == "uint8":
            self.observation_space = Box(0, 255, shape=shape, dtype=np.uint8)
        else:
            self.observation_space = Box(-np.inf, np.inf, shape=shape, dtype=np.float32)
        self.action_space = Box(-1.0, 1.0, shape=(spec["action_dim"],), dtype=np.float32)
        if spec["step_seconds"] > 0:
            self.metadata = dict(self.metadata, render_fps=round(1.0 / spec["step_seconds"]))
        self._seeds = None
        self._done = True

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            episode_seed = int(seed)
            self._seeds = np.random.default_rng(episode_seed)
        else:
            if self._seeds is None:
                self._seeds = np.random.default_rng()
            episode_seed = int(self._seeds.integers(0, 2**63 - 1))
        options = dict(options or {})
        split = options.pop("split", "train")
        flow = int(options.pop("flow", -1))
        if options:
            raise ValueError("reset options: unknown %s (known: split, flow)" % ", ".join(sorted(options)))
        if split not in ("train", "test"):
            raise ValueError("reset options: split '%s' is not train or test" % split)
        flows = self.priorlab_spec[split + "_flows"]
        if flows > 0 and flow >= flows:
            raise ValueError("reset options: flow %d out of range: the %s split has %d flows" % (flow, split, flows))
        obs = self._native.reset(episode_seed, split, flow)
        self._done = False
        info = {"seed": episode_seed, "split": split}
        if flow >= 0:
            info["flow"] = flow
        return obs, info

    def step(self, action):
        # As Gymnasium's OrderEnforcing: every plugin, whatever it would do past an end.
        if self._done:
            raise RuntimeError("step() after the episode ended (or before the first reset): call reset()")
        obs, reward, terminated, truncated, outcome, dynamics = self._native.step(
            np.asarray(action, dtype=np.float32).reshape(-1))
        info = {"outcome": outcome, "is_success": outcome == "success"}
        if dynamics.pop("valid"):
            info["dynamics"] = dynamics
        self._done = terminated or truncated
        return obs, float(reward), bool(terminated), bool(truncated), info

    def render(self):
        width, height = self.render_size
        return self._native.render_top_view(width, height)

    def scene(self):
        return self._native.scene()

    def profile(self):
        return self._native.profile()

    def close(self):
        self._native.close()

    def __repr__(self):
        return "priorlab.Env(%r)" % self.priorlab_spec["name"]
