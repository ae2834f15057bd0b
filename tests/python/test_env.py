"""priorlab.make from Python: the Gymnasium API contract (spaces, dtypes, seeding, terminated vs
truncated, info), observations byte for byte those of the C++ environment (env_trace, the same
episode driven by the host's episode driver), errors, and the subprocess vector env. Run by ctest
with PYTHONPATH=build/python (tests/python/CMakeLists.txt)."""
import hashlib
import os
import subprocess
import unittest

import numpy as np

import priorlab

ENV_TRACE = os.environ.get("PRIORLAB_ENV_TRACE")
PLUGINS = priorlab.plugin_folders()[0] if priorlab.plugin_folders() else None
HAVE_SUMO = any(c["name"] == "left_turn" for c in priorlab.components("environment"))


def sha(a):
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


def cxx_trace(name, config, seed, split, flow, steps, action):
    cmd = [ENV_TRACE, PLUGINS, name, __import__("json").dumps(config), str(seed), split, str(flow), str(steps)]
    cmd += [repr(float(a)) for a in action]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.split("\n")
    return [line.split() for line in out if line]


def py_trace(env, seed, split, flow, steps, action):
    obs, _ = env.reset(seed=seed, options={"split": split, "flow": flow})
    lines = [["reset", sha(obs)]]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(np.asarray(action, np.float32))
        lines.append(["step", sha(obs), "%.17g" % reward, str(int(terminated)), str(int(truncated)), info["outcome"]])
        if terminated or truncated:
            break
    return lines


class PendulumApi(unittest.TestCase):
    """The contract on the classic-control plugin (float observations, a time cap)."""

    def setUp(self):
        self.env = priorlab.make("pendulum")

    def tearDown(self):
        self.env.close()

    def test_spaces(self):
        env = self.env
        self.assertEqual(env.observation_space.shape, (3,))
        self.assertEqual(env.observation_space.dtype, np.float32)
        self.assertEqual(env.action_space.shape, (1,))
        self.assertEqual(env.action_space.dtype, np.float32)
        np.testing.assert_array_equal(env.action_space.low, [-1.0])
        np.testing.assert_array_equal(env.action_space.high, [1.0])
        obs, info = env.reset(seed=3)
        self.assertIsInstance(obs, np.ndarray)
        self.assertEqual(obs.dtype, np.float32)
        self.assertEqual(obs.shape, env.observation_space.shape)
        self.assertTrue(env.observation_space.contains(obs))
        self.assertTrue(env.action_space.contains(env.action_space.sample()))
        self.assertEqual(info["seed"], 3)
        self.assertEqual(env.priorlab_spec["config"]["max_episode_steps"], 200)

    def test_time_cap_is_a_truncation(self):
        self.env.reset(seed=0)
        steps, terminated, truncated = 0, False, False
        while not (terminated or truncated):
            _, reward, terminated, truncated, info = self.env.step([0.0])
            self.assertIsInstance(reward, float)
            steps += 1
        self.assertEqual(steps, 200)
        self.assertTrue(truncated)
        self.assertFalse(terminated)
        self.assertEqual(info["outcome"], "timeout")
        self.assertFalse(info["is_success"])
        # No step after the end (the wrapper's rule for every plugin) nor before a reset.
        with self.assertRaisesRegex(RuntimeError, "call reset"):
            self.env.step([0.0])
        with self.assertRaisesRegex(RuntimeError, "call reset"):
            priorlab.make("pendulum").step([0.0])

    def test_same_seed_same_episode_other_seed_other(self):
        def episode(seed):
            obs, _ = self.env.reset(seed=seed)
            seen = [obs]
            for i in range(20):
                seen.append(self.env.step([np.sin(0.3 * i)])[0])
            return np.stack(seen)
        a, b, c = episode(5), episode(5), episode(6)
        np.testing.assert_array_equal(a, b)
        self.assertFalse(np.array_equal(a, c))
        # Unseeded resets continue from the seeded one, reproducibly.
        self.env.reset(seed=9)
        first = [self.env.reset()[1]["seed"] for _ in range(3)]
        self.env.reset(seed=9)
        self.assertEqual(first, [self.env.reset()[1]["seed"] for _ in range(3)])
        self.assertEqual(len(set(first)), 3)

    def test_observations_stay_valid_after_the_next_step(self):
        obs0, _ = self.env.reset(seed=1)
        kept = obs0.copy()
        obs1 = self.env.step([1.0])[0]
        self.env.step([1.0])
        np.testing.assert_array_equal(obs0, kept)
        self.assertFalse(np.shares_memory(obs0, obs1))
        self.assertTrue(obs0.flags.owndata or obs0.base is not None)

    def test_bytes_match_the_cxx_environment(self):
        if not ENV_TRACE:
            self.skipTest("PRIORLAB_ENV_TRACE not set")
        for seed in (0, 7):
            want = cxx_trace("pendulum", {}, seed, "train", -1, 50, [0.4])
            got = py_trace(self.env, seed, "train", -1, 50, [0.4])
            self.assertEqual(got, want)

    def test_bad_config_and_bad_input(self):
        with self.assertRaisesRegex(ValueError, "max_episode_steps"):
            priorlab.make("pendulum", {"max_episode_steps": -3})
        with self.assertRaisesRegex(ValueError, "no environment named 'nope'"):
            priorlab.make("nope")
        self.env.reset(seed=0)
        with self.assertRaisesRegex(ValueError, "expected 1 values, got 2"):
            self.env.step([0.0, 1.0])
        with self.assertRaisesRegex(ValueError, "unknown colour"):
            self.env.reset(seed=0, options={"colour": 1})

    def test_components_are_the_hosts(self):
        names = {(c["kind"], c["name"]) for c in priorlab.components()}
        self.assertIn(("environment", "pendulum"), names)
        self.assertIn(("agent", "random"), names)


@unittest.skipUnless(HAVE_SUMO, "needs the SUMO plugin")
class LeftTurnApi(unittest.TestCase):
    """The contract on a driving scenario: images, terminations, dynamics, the top view."""

    @classmethod
    def setUpClass(cls):
        cls.env = priorlab.make("left_turn")

    @classmethod
    def tearDownClass(cls):
        cls.env.close()

    def test_spaces_and_info(self):
        env = self.env
        self.assertEqual(env.observation_space.shape, (80, 80, 9))
        self.assertEqual(env.observation_space.dtype, np.uint8)
        self.assertEqual(env.action_space.shape, (2,))
        self.assertEqual(env.priorlab_spec["action_names"], ["target_speed_mps", "lane_change"])
        self.assertEqual(env.metadata["render_fps"], 10)
        obs, info = env.reset(seed=2, options={"split": "test", "flow": 4})
        self.assertEqual(obs.dtype, np.uint8)
        self.assertEqual(obs.shape, (80, 80, 9))
        self.assertEqual(info, {"seed": 2, "split": "test", "flow": 4})
        obs, reward, terminated, truncated, info = env.step(np.zeros(2, np.float32))
        self.assertEqual(set(info), {"outcome", "is_success", "dynamics"})
        self.assertEqual(set(info["dynamics"]), {"speed", "accel", "jerk", "yaw_rate", "curvature"})
        frame = env.render()
        self.assertEqual(frame.shape, (480, 640, 3))
        self.assertEqual(frame.dtype, np.uint8)
        self.assertGreater(frame.std(), 1.0)
        scene = env.scene()
        self.assertEqual(scene["ego"]["road"], "SC")
        # The task's part: the ego's path as x, y pairs starting at SC's lane 1, its stop line.
        self.assertEqual(scene["lists"]["ego_path"][:2], [1.6, -64.63])
        self.assertEqual(scene["facts"]["yield_line_s"], 54.23)
        self.assertEqual(scene["names"]["ego_route"], ["SC", "CW"])
        with self.assertRaisesRegex(ValueError, "flow 50 out of range: the test split has 50 flows"):
            env.reset(seed=0, options={"split": "test", "flow": 50})

    def test_driving_into_traffic_terminates(self):
        # As the C++ test does: wait at the start until an eastbound car is 40-50 m from the
        # crossing, then full speed into its path: a collision within a few seeds, a termination
        # with reward -1, not a truncation. (Full speed from the start gets through.)
        ends = []
        for seed in range(8):
            self.env.reset(seed=seed)
            terminated = truncated = go = False
            while not (terminated or truncated):
                go = go or any(v["road"] == "WC" and -50 < v["x"] < -40 and v["speed"] > 8
                               for v in self.env.scene()["others"])
                _, reward, terminated, truncated, info = self.env.step([1.0 if go else -1.0, 0.0])
            ends.append((info["outcome"], terminated, truncated, reward))
        collisions = [e for e in ends if e[0] == "collision"]
        self.assertTrue(collisions, ends)
        for outcome, terminated, truncated, reward in collisions:
            self.assertTrue(terminated)
            self.assertFalse(truncated)
            self.assertEqual(reward, -1.0)

    def test_bytes_match_the_cxx_environment(self):
        if not ENV_TRACE:
            self.skipTest("PRIORLAB_ENV_TRACE not set")
        want = cxx_trace("left_turn", {}, 11, "test", 3, 60, [0.2, 0.0])
        got = py_trace(self.env, 11, "test", 3, 60, [0.2, 0.0])
        self.assertEqual(len(got), 61)
        self.assertEqual(got, want)


@unittest.skipUnless(HAVE_SUMO, "needs the SUMO plugin")
class VectorEnv(unittest.TestCase):
    def test_one_environment_per_subprocess(self):
        with priorlab.vector.SubprocVectorEnv("left_turn", {}, num_envs=2) as envs:
            obs, infos = envs.reset(seed=5)
            self.assertEqual(obs.shape, (2, 80, 80, 9))
            self.assertEqual([i["seed"] for i in infos], [5, 6])
            # Each worker's episode is the one a lone environment gives with its seed.
            single = priorlab.make("left_turn")
            for i, seed in enumerate((5, 6)):
                np.testing.assert_array_equal(obs[i], single.reset(seed=seed)[0])
            ends = 0
            for _ in range(120):
                obs, rewards, terminated, truncated, infos = envs.step(np.ones((2, 2), np.float32))
                for i in range(2):
                    if terminated[i] or truncated[i]:
                        ends += 1
                        self.assertIn("final_observation", infos[i])
                        self.assertIn(infos[i]["final_info"]["outcome"], ("success", "collision", "off_road", "timeout"))
            self.assertGreater(ends, 0)
            single.close()


if __name__ == "__main__":
    unittest.main()
