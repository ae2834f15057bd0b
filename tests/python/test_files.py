"""priorlab.demos.load and priorlab.runs.load against files the C++ side wrote: a demonstration
file from `priorlab demos collect` and an output folder from `priorlab run` (pendulum, seconds)."""
import csv
import json
import os
import shutil
import subprocess
import tempfile
import unittest

import numpy as np

import priorlab

EXE = os.environ.get("PRIORLAB_EXE")


@unittest.skipUnless(EXE, "PRIORLAB_EXE not set")
class Files(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="priorlab-py-")
        cls.demos = os.path.join(cls.dir, "demos.h5")
        subprocess.run([EXE, "demos", "collect", "--env", "pendulum", "--demonstrator", "pendulum_swing_up",
                        "--count", "3", "--keep-all", "--seed", "4", "--out", cls.demos],
                       check=True, capture_output=True)
        manifest = os.path.join(cls.dir, "m.json")
        with open(manifest, "w") as f:
            json.dump({"name": "py", "env": "pendulum", "train": {"agent": "random", "steps": 600, "checkpoint_every": 300},
                       "eval": {"episodes": 2}, "sweep": {"grid": {"seed": [0, 1]}}}, f)
        cls.out = os.path.join(cls.dir, "out")
        subprocess.run([EXE, "run", manifest, "--out", cls.out], check=True, capture_output=True)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    def test_demos_frame_is_the_file(self):
        frame = priorlab.demos.load(self.demos, obs=True)
        self.assertEqual(frame.attrs["env"], "pendulum")
        self.assertEqual(frame.attrs["demonstrator"], "pendulum_swing_up")
        self.assertEqual(frame.attrs["episodes"], 3)
        self.assertEqual(sorted(frame["episode"].unique()), [0, 1, 2])
        self.assertEqual(list(frame.columns[:7]), ["episode", "step", "flow", "seed", "success", "style", "scenario"])
        action = frame.attrs["action_names"][0] if frame.attrs["action_names"] else "action_0"
        self.assertIn(action, frame.columns)
        # Each pendulum episode runs to its 200-step cap; steps count from 0 within each.
        for _, ep in frame.groupby("episode"):
            self.assertEqual(len(ep), 200)
            self.assertEqual(list(ep["step"]), list(range(200)))
        self.assertEqual(frame["obs"].iloc[0].shape, (3,))
        self.assertEqual(frame["obs"].iloc[0].dtype, np.float32)
        # Each step's pendulum reward as the environment gave it (a cost: never positive, dense),
        # no terminal step (200-step caps are timeouts), and nothing recomputed.
        self.assertTrue((frame["reward"] <= 0).all())
        self.assertGreater(frame["reward"].nunique(), 100)
        self.assertFalse(frame["done"].any())
        self.assertFalse(frame["rewards_recomputed"].any())
        inspect_rewards = json.loads(subprocess.run([EXE, "demos", "inspect", self.demos, "--json"], check=True,
                                                    capture_output=True, text=True).stdout)["rewards"]
        self.assertAlmostEqual(inspect_rewards["return_mean"], frame["reward"].sum() / 3, places=2)
        # What `demos inspect` reports of the same file.
        inspect = json.loads(subprocess.run([EXE, "demos", "inspect", self.demos, "--json"], check=True,
                                            capture_output=True, text=True).stdout)
        self.assertEqual(inspect["episodes"], 3)
        episodes = priorlab.demos.episodes(self.demos)
        self.assertEqual(list(episodes["length"]), [200, 200, 200])
        self.assertEqual(len(set(episodes["seed"])), 3)

    def test_a_foreign_file_is_a_one_line_value_error(self):
        bad = os.path.join(self.dir, "bad.h5")
        with open(bad, "wb") as f:
            f.write(b"not hdf5 at all")
        with self.assertRaisesRegex(ValueError, "bad.h5: not an HDF5 file"):
            priorlab.demos.load(bad)

    def test_runs_frames_are_the_folders(self):
        r = priorlab.runs.load(self.out)
        self.assertEqual(len(r.runs), 2)
        self.assertEqual(sorted(r.runs["seed"]), [0, 1])
        for column in ("run", "env.name", "train.agent.name", "train.steps", "method", "task", "status", "success_rate"):
            self.assertIn(column, r.runs.columns)
        self.assertEqual(set(r.runs["status"]), {"complete"})
        self.assertEqual(set(r.runs["train.agent.name"]), {"random"})
        # metrics: every row of every metrics.csv, with its run's config.
        rows = 0
        for run in r.runs["run"]:
            with open(os.path.join(self.out, "runs", run, "metrics.csv")) as f:
                rows += len(list(csv.DictReader(f)))
        self.assertEqual(len(r.metrics), rows)
        self.assertEqual(list(r.metrics.columns[:8]), ["run", "step", "episode", "return", "success", "length",
                                                       "rolling_success_rate", "outcome"])
        self.assertIn("seed", r.metrics.columns)
        self.assertEqual(r.metrics.groupby("seed")["step"].max().tolist(), [600, 600])
        # eval: the test episodes.
        self.assertEqual(len(r.eval), 4)
        self.assertNotIn("dynamics", r.eval.columns)
        one = r.runs.iloc[0]
        with open(os.path.join(self.out, "runs", one["run"], "eval.json")) as f:
            ev = json.load(f)
        self.assertAlmostEqual(one["return_mean"], ev["aggregate"]["return_mean"])
        # One run's folder alone.
        alone = priorlab.runs.load(os.path.join(self.out, "runs", one["run"]))
        self.assertEqual(len(alone.runs), 1)
        with self.assertRaisesRegex(ValueError, "neither a run folder"):
            priorlab.runs.load(self.dir)


if __name__ == "__main__":
    unittest.main()
