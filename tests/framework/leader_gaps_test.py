#!/usr/bin/env python3
"""tools/leader_gaps against hand-computed values: a scene trace written here (the columns of
`priorlab demos evaluate --scene-trace`), whose steps behind a leader are counted by hand against
the scripted drivers' following speed, and whose collision is reported one second before it.

  leader_gaps_test.py TOOLS_LEADER_GAPS
"""
import os
import subprocess
import sys
import tempfile

tool = sys.argv[1]
header = ("episode,flow,step,time_s,s_m,place,speed_mps,target_speed_mps,leader_gap_m,leader_speed_mps,"
          "closing_mps,ttc_s,outcome\n")
rows = []
# Episode 0, on the ring, 12 steps behind a leader 10 m ahead at 3 m/s: the following speed is
# min(sqrt(3^2 + 2 * 3 * (10 - 4)), 3 + (10 - 4) / 1) = sqrt(45) = 6.708 m/s. Commands 9.0 on 3 steps
# (above it by 2.29 > 2) and 8.5 on 9 (by 1.79, not counted); 4 of the steps at time to collision 1.5 s.
for i in range(12):
    command = 9.0 if i < 3 else 8.5
    ttc = 1.5 if i < 4 else 3.0
    rows.append(f"0,0,{i + 1},{i / 10:.3f},100.0,ring,6.000,{command},10.000,3.000,3.000,{ttc},running")
# A step with no leader (never counted), a step behind one while standing (not moving: not counted),
# and the collision: the row 1 s before it (10 rows back) is the fourth of the twelve above.
rows.append("0,0,13,1.200,101.0,ring,6.000,9.000,,,,,running")
rows.append("0,0,14,1.300,101.5,ring,0.500,0.000,5.000,0.000,0.500,10.0,collision")
# Episode 1 past the exit, 2 steps behind a leader 6 m ahead at 1 m/s: following speed
# min(sqrt(1 + 12), 1 + 2) = 3 m/s; commands 6 (counted) and 4 (not); success.
rows.append("1,3,1,0.000,300.0,after,4.000,6.000,6.000,1.000,3.000,2.0,running")
rows.append("1,3,2,0.100,300.4,after,4.000,4.000,6.000,1.000,3.000,2.0,success")
with tempfile.TemporaryDirectory() as d:
    path = os.path.join(d, "trace.csv")
    with open(path, "w") as f:
        f.write(header + "\n".join(rows) + "\n")
    out = subprocess.run([tool, path], capture_output=True, text=True, check=True).stdout
failures = []
want = [
    "2 episodes, 1 success, 1 collision",
    "ring   steps with a leader within 15 m:    12; command above the drivers' following speed by > 2 m/s:  25.0%; "
    "TTC < 2 s:  33.3%; mean command 8.62 m/s, mean following speed 6.71",
    "after  steps with a leader within 15 m:     2; command above the drivers' following speed by > 2 m/s:  50.0%; "
    "TTC < 2 s:   0.0%; mean command 5.00 m/s, mean following speed 3.00",
    "collision, episode 0 at 1.3 s (ring): 1 s before, gap 10.0 m, speed 6.0, command 8.5, leader 3.0 m/s; "
    "least TTC over that second 1.50 s",
]
for w in want:
    if w not in out:
        failures.append(f"missing: {w!r}")
if "entry" in out:
    failures.append("a place with no leader steps is reported")
if failures:
    print(out)
    sys.exit("\n".join(failures))
print("leader_gaps: ok")
