#!/usr/bin/python3
"""Steps per second of a Python loop over priorlab.make(ENV) with random actions (resets
included, as a Gymnasium user's loop has them) against `priorlab bench env` on the same scenario,
alternating the two ROUNDS times on the same core and reporting each one's best. Issue 14's target:
the Python loop at >= 80% of the C++ figure.

    PYTHONPATH=build/python tools/bench_python_env.py --priorlab build/bin/priorlab --env left_turn --steps 5000
"""
import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np


def python_loop(env_name, steps, seed):
    import priorlab
    env = priorlab.make(env_name)
    rng = np.random.default_rng(seed)
    dim = env.action_space.shape[0]
    env.reset(seed=seed)
    start = time.perf_counter()
    episodes = 0
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, dim).astype(np.float32))
        if terminated or truncated:
            episodes += 1
            env.reset()
    elapsed = time.perf_counter() - start
    env.close()
    return {"steps_per_s": steps / elapsed, "episodes": episodes}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--priorlab", default="build/bin/priorlab")
    ap.add_argument("--env", default="left_turn")
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:  # one measurement in a fresh process, as the C++ bench gets one
        print(json.dumps(python_loop(args.env, args.steps, args.seed)))
        return
    cxx, py = [], []
    for _ in range(args.rounds):
        out = subprocess.run([args.priorlab, "bench", "env", "--env", args.env, "--steps", str(args.steps),
                              "--seed", str(args.seed), "--json"], check=True, capture_output=True, text=True).stdout
        cxx.append(json.loads(out.strip().splitlines()[-1])["steps_per_s"])
        out = subprocess.run([sys.executable, os.path.abspath(__file__), "--worker", "--env", args.env,
                              "--steps", str(args.steps), "--seed", str(args.seed)],
                             check=True, capture_output=True, text=True).stdout
        py.append(json.loads(out.strip().splitlines()[-1])["steps_per_s"])
    print(json.dumps({"env": args.env, "steps": args.steps, "rounds": args.rounds,
                      "cxx_steps_per_s": cxx, "python_steps_per_s": py,
                      "ratio_of_best": max(py) / max(cxx)}, indent=1))


if __name__ == "__main__":
    main()
