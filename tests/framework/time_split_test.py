#!/usr/bin/env python3
"""tools/time_split against hand-computed values: a run folder of three test episodes whose speeds
are written here (standing steps counted by hand), and the pairing with the real demonstrator in
SUMO on the same two flows, whose mean duration demonstrators_eval reports on its own.

  time_split_test.py TOOLS_TIME_SPLIT BUILD_DIR
"""
import gzip
import json
import os
import subprocess
import sys
import tempfile

tool, build = sys.argv[1], sys.argv[2]
failures = []


def check(what, got, want, tol=1e-9):
    if got is None or abs(got - want) > tol:
        failures.append(f"{what}: {got} != {want}")


def run(*args):
    p = subprocess.run([tool, *args, "--json"], capture_output=True, text=True)
    if p.returncode != 0:
        print(p.stderr, file=sys.stderr)
        sys.exit(f"time_split {' '.join(args)}: exit {p.returncode}")
    return json.loads(p.stdout)


with tempfile.TemporaryDirectory() as tmp:
    # A run folder: every episode's dynamics in eval.json. Step 0.1 s. Episode 0: 10 steps, 3 of
    # them below 0.1 m/s (0.0, 0.05, 0.09; 0.1 itself is moving). Episode 1: 6 steps, 1 standing.
    # Episode 2 failed: not counted.
    run_dir = os.path.join(tmp, "run")
    os.makedirs(run_dir)
    episodes = [
        {"index": 0, "flow": 0, "success": True, "duration_s": 1.0,
         "dynamics": {"speed": [1, 2, 0.0, 0.05, 0.09, 0.1, 3, 3, 3, 3]}},
        {"index": 1, "flow": 1, "success": True, "duration_s": 0.6,
         "dynamics": {"speed": [0.0, 1, 1, 1, 1, 1]}},
        {"index": 2, "flow": 2, "success": False, "duration_s": 4.0,
         "dynamics": {"speed": [0.0] * 40}},
    ]
    with open(os.path.join(run_dir, "eval.json"), "w") as f:
        json.dump({"step_seconds": 0.1, "episodes": episodes}, f)
    with open(os.path.join(run_dir, "config.json"), "w") as f:
        json.dump({"task": "left_turn_conservative", "method": "value_penalty", "seed": 7}, f)
    r = run(run_dir)["runs"][0]
    check("successes", r["successes"], 2)
    check("duration mean", r["duration_s"][0], 0.8)
    check("duration sample sd", r["duration_s"][1], 0.28284271247461906)  # sqrt(0.08 / 1)
    check("standing mean", r["standing_s"][0], 0.2)  # (0.3 + 0.1) / 2
    check("moving", r["moving_s"], 0.6)

    # The ledger's form: eval.json without dynamics, dynamics.csv.gz beside it; the same numbers.
    ledger_dir = os.path.join(tmp, "record")
    os.makedirs(ledger_dir)
    with open(os.path.join(ledger_dir, "eval.json"), "w") as f:
        json.dump({"step_seconds": 0.1, "episodes": [{k: v for k, v in e.items() if k != "dynamics"}
                                                     for e in episodes]}, f)
    with open(os.path.join(ledger_dir, "config.json"), "w") as f:
        json.dump({"task": "left_turn_conservative", "method": "value_penalty", "seed": 7}, f)
    with gzip.open(os.path.join(ledger_dir, "dynamics.csv.gz"), "wt") as f:
        f.write("episode,flow,step,speed\n")
        for e in episodes:
            for i, v in enumerate(e["dynamics"]["speed"]):
                f.write(f"{e['index']},{e['flow']},{i + 1},{v}\n")
    r2 = run(ledger_dir)["runs"][0]
    check("ledger standing mean", r2["standing_s"][0], 0.2)
    check("ledger duration mean", r2["duration_s"][0], 0.8)

    # A ledger record whose successful episodes lack dynamics is reported, not counted.
    os.remove(os.path.join(ledger_dir, "dynamics.csv.gz"))
    check("episodes without dynamics", run(ledger_dir)["runs"][0]["successes_without_dynamics"], 2)

    # Against the conservative demonstrator on the test flows 0, 1, 2 (flow 2 is only the failed
    # episode's): its mean duration over flows 0-1 is what demonstrators_eval says on its own.
    out = run(run_dir, "--demonstrator", "left_turn_conservative", "--env", "left_turn", "--build", build)
    exe = os.path.join(build, "plugins", "demonstrators", "demonstrators_eval")
    own = json.loads(subprocess.run([exe, "left_turn", "left_turn_conservative", "--split", "test",
                                     "--flows", "2", "--json"], check=True, capture_output=True,
                                    text=True).stdout)
    c = out["runs"][0]["against_demonstrator"]
    check("paired flows", c["flows"], 2)
    check("duration against the demonstrator", c["duration_s_more"], 0.8 - own["duration_mean_s"], 1e-6)
    check("demonstrator flows driven", out["demonstrator"]["flows"], 3)
    if c["flows_faster"] != 2:  # 1.0 s and 0.6 s against left turns of about 20 s
        failures.append(f"flows faster: {c['flows_faster']} != 2")

if failures:
    print("\n".join(failures))
    sys.exit(1)
print("time_split: standing, moving and the demonstrator's pairing as computed by hand")
