"""Gymnasium ids (priorlab/registration.py). Debian does not ship gymnasium, so a stand-in package
with the parts of gymnasium's API that priorlab and a user's `gymnasium.make` touch (Env,
spaces.Box, register, registry, make with a "module:function" entry point, make's keyword
arguments passed on to it, render_mode) is written to a temporary folder and put first on the
path of a child interpreter. Where the real gymnasium is importable, the child uses it instead."""
import os
import subprocess
import sys
import tempfile
import textwrap
import unittest

from priorlab.registration import env_id

STAND_IN = {
    "gymnasium/__init__.py": '''
        import importlib
        from . import spaces
        registry = {}

        class Env:
            metadata = {"render_modes": []}
            def close(self):
                pass

        class EnvSpec:
            def __init__(self, id, entry_point, kwargs):
                self.id, self.entry_point, self.kwargs = id, entry_point, dict(kwargs or {})

        def register(id, entry_point=None, kwargs=None, **ignored):
            registry[id] = EnvSpec(id, entry_point, kwargs)

        def make(id, **kwargs):
            spec = registry[id]  # gymnasium raises its own error for an unknown id
            module, name = spec.entry_point.split(":")
            creator = getattr(importlib.import_module(module), name)
            return creator(**dict(spec.kwargs, **kwargs))
    ''',
    "gymnasium/spaces.py": '''
        import numpy as np
        class Box:
            def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
                self.dtype = np.dtype(dtype)
                self.shape = tuple(shape)
                self.low = np.full(self.shape, low, dtype=self.dtype)
                self.high = np.full(self.shape, high, dtype=self.dtype)
            def sample(self):
                return np.random.default_rng(0).uniform(-1, 1, self.shape).astype(self.dtype)
    ''',
}

CHILD = '''
import numpy as np
import gymnasium
import priorlab
ids = [i for i in gymnasium.registry if i.startswith("priorlab/")]
assert "priorlab/pendulum-v1" in ids, ids
assert set(priorlab.register_envs()) == set(ids), ids  # again: nothing new, nothing lost
env = gymnasium.make("priorlab/pendulum-v1")
assert isinstance(env, gymnasium.Env), type(env)
assert isinstance(env, priorlab.Env)
assert isinstance(env.action_space, gymnasium.spaces.Box)
obs, info = env.reset(seed=4)
same = priorlab.make("pendulum").reset(seed=4)[0]
assert np.array_equal(obs, same), (obs, same)
# make's keyword arguments reach the plugin's config: a 5-step time cap truncates at step 5.
short = gymnasium.make("priorlab/pendulum-v1", config={"max_episode_steps": 5})
short.reset(seed=0)
steps = 0
while True:
    steps += 1
    _, _, terminated, truncated, _ = short.step(np.zeros(1, np.float32))
    if terminated or truncated:
        break
assert steps == 5 and truncated and not terminated, (steps, truncated, terminated)
try:
    gymnasium.make("priorlab/pendulum-v1", render_mode="human")
    raise SystemExit("render_mode human was accepted")
except ValueError as e:
    assert "rgb_array" in str(e), e
other = priorlab.register_envs(namespace="mine")
assert "mine/pendulum-v1" in other and "mine/pendulum-v1" in gymnasium.registry, other
print("ok", " ".join(sorted(ids)))
'''


class GymnasiumIds(unittest.TestCase):
    def test_id_follows_the_plugins_name_and_its_librarys_major_version(self):
        self.assertEqual(env_id("left_turn", "0.1.0"), "priorlab/left_turn-v0")
        self.assertEqual(env_id("pendulum", "1.0.0"), "priorlab/pendulum-v1")
        self.assertEqual(env_id("line_world", "2.3.1", namespace="acme"), "acme/line_world-v2")
        with self.assertRaises(ValueError):
            env_id("left turn", "0.1.0")
        with self.assertRaises(ValueError):
            env_id("left_turn", "dev")

    def test_import_registers_every_environment_and_gymnasium_make_builds_it(self):
        with tempfile.TemporaryDirectory() as folder:
            try:
                import gymnasium  # noqa: F401  (the real one: no stand-in)
                path = []
            except ImportError:
                for name, text in STAND_IN.items():
                    os.makedirs(os.path.join(folder, os.path.dirname(name)), exist_ok=True)
                    with open(os.path.join(folder, name), "w") as f:
                        f.write(textwrap.dedent(text))
                path = [folder]
            env = dict(os.environ)
            env["PYTHONPATH"] = os.pathsep.join(path + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
            out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True)
            self.assertEqual(out.returncode, 0, out.stdout + out.stderr)
            self.assertIn("priorlab/pendulum-v1", out.stdout)
            self.assertIn("priorlab/left_turn-v0", out.stdout)


if __name__ == "__main__":
    unittest.main()
