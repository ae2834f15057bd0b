#!/usr/bin/env python3
"""tools/run_summary against hand-computed values: a run folder written here, with a test of four
episodes (3 successes, 1 collision), a best-return policy, and seven training episodes on both
sides of a 20,000-step bin's edge.

  run_summary_test.py TOOLS_RUN_SUMMARY
"""
import json
import os
import subprocess
import sys
import tempfile

tool = sys.argv[1]
with tempfile.TemporaryDirectory() as tmp:
    run = os.path.join(tmp, "method=x,seed=0-0123456789abcdef")
    os.makedirs(os.path.join(run, "best"))
    eval_json = {"key": "0123456789abcdef", "policy": "best", "policy_step": 25000,
                 "aggregate": {"episodes": 4, "successes": 3, "outcomes": {"success": 3, "collision": 1},
                               "duration_mean_s": 20.0, "duration_sd_s": 1.0}}
    with open(os.path.join(run, "eval.json"), "w") as f:
        json.dump(eval_json, f)
    with open(os.path.join(run, "best", "best.json"), "w") as f:
        json.dump({"step": 25000, "episode": 5, "score": 1.0, "window": 20}, f)
    # Steps 100, 19999 and 20000 end in the first bin (1 of 3 succeed); 20001, 30000, 39000 and
    # 40000 in the second (3 of 4).
    rows = [(100, 0), (19999, 1), (20000, 0), (20001, 1), (30000, 1), (39000, 0), (40000, 1)]
    with open(os.path.join(run, "metrics.csv"), "w") as f:
        f.write("step,episode,return,success,length,rolling_success_rate,outcome\n")
        for i, (step, ok) in enumerate(rows):
            f.write(f"{step},{i + 1},{1 if ok else -1},{ok},10,0,{'success' if ok else 'collision'}\n")
    p = subprocess.run([sys.executable, tool, run, "--json"], capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"run_summary: exit {p.returncode}: {p.stderr}")
    s = json.loads(p.stdout)
    # Wilson 95% for 3 of 4: centre (0.75 + 1.92/8) / (1 + 3.84/4) = 0.505, half 0.394 -> [30, 95] %.
    expected = {"successes": 3, "episodes": 4, "wilson_percent": [30, 95], "best_step": 25000,
                "duration_mean_s": 20.0, "training_success_per_bin": [0.33, 0.75],
                "outcomes": {"success": 3, "collision": 1}, "key": "0123456789abcdef"}
    for k, v in expected.items():
        if s.get(k) != v:
            sys.exit(f"run_summary: {k} is {s.get(k)!r}, expected {v!r}")
    # Bad input: a folder without eval.json names the file and exits 2.
    empty = os.path.join(tmp, "empty")
    os.makedirs(empty)
    p = subprocess.run([sys.executable, tool, empty], capture_output=True, text=True)
    if p.returncode != 2 or "eval.json" not in p.stderr:
        sys.exit(f"run_summary on an empty folder: exit {p.returncode}, stderr {p.stderr!r}")
print("run_summary: outcome, Wilson interval and training bins as computed by hand")
