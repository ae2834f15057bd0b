#!/usr/bin/env bash
# A train job with a 1-minute time limit on the real single-node Slurm: signalled signal_grace_s
# before the limit, it checkpoints, requeues itself and resumes from its checkpoint until it
# finishes; its eval (afterok) runs after it. The episodes it wrote are those an uninterrupted
# run writes. Slow (minutes): ctest label slow. Usage: test_slurm_requeue.sh PRIORLAB TEST_PLUGIN_DIR
set -euo pipefail
priorlab=$1
plugins=$2
here=$(cd "$(dirname "$0")" && pwd)
source "$here/cluster_fixture.sh"
# 1,200 steps at 50 ms each: a minute of work, more than one job's 60 s less the 30 s grace.
cat > "$work/m.json" <<JSON
{"name": "requeue", "plugin_paths": ["$plugins/good"], "env": "pendulum",
 "train": {"agent": {"name": "test_agent", "sleep_us": 50000}, "steps": 1200, "checkpoint_every": 200},
 "eval": {"episodes": 1}, "slurm": {"signal_grace_s": 30, "train": {"time": "1"}}}
JSON
"$priorlab" run "$work/m.json" --out "$work/out" --backend slurm | tee "$work/submit.txt"
start=$(date +%s)
for _ in $(seq 1200); do [ -z "$(squeue -h)" ] && break; sleep 0.5; done
[ -z "$(squeue -h)" ] || { echo "jobs still queued after 10 min"; squeue; exit 1; }
echo "all jobs left the queue after $(( $(date +%s) - start )) s"
d=$(ls -d "$work"/out/runs/*/)
cat "$d/log.txt" | grep -E "slurm|resum|checkpoint" | head -20
requeues=$(grep -c "requeued as job" "$d/log.txt" || true)
[ "$requeues" -ge 1 ] || { echo "the train job was never requeued"; cat "$d/log.txt"; exit 1; }
grep -q '"status": "complete"' "$d/provenance.json" || { cat "$d/provenance.json" "$d/log.txt"; exit 1; }
[ -f "$d/eval.json" ] || { echo "no eval after the requeued train"; exit 1; }
# Six 200-step episodes, each once, in order: nothing lost or doubled across the requeues.
[ "$(tail -n +2 "$d/metrics.csv" | cut -d, -f1 | tr '\n' ' ')" = "200 400 600 800 1000 1200 " ] || { cat "$d/metrics.csv"; exit 1; }
"$priorlab" status "$work/out" | grep -q "stages: 2 done"
echo "slurm requeue: $requeues requeue(s), complete"
