#!/usr/bin/env bash
# `priorlab run --backend slurm` against a real single-node Slurm: one job per stage after the
# jobs of its inputs, so a failed run's train cancels its own eval and nothing else; the
# manifest's slurm block, per-kind settings and --sbatch reach the jobs; `priorlab status` shows
# each run's stages; a rerun finds everything cached. Needs root and Debian's slurm-wlm and munge
# (tools/bootstrap); exits 77 (skipped) without them.
# Usage: test_slurm_backend.sh PRIORLAB TEST_PLUGIN_DIR
set -euo pipefail
priorlab=$1
plugins=$2
here=$(cd "$(dirname "$0")" && pwd)
source "$here/cluster_fixture.sh"
cat > "$work/m.json" <<JSON
{"name": "slurm", "plugin_paths": ["$plugins/good"], "env": "pendulum",
 "train": {"agent": {"name": "test_agent"}, "steps": 600}, "eval": {"episodes": 2},
 "slurm": {"partition": "debug", "time": "00:20:00", "train": {"time": "00:10:00"}},
 "sweep": {"list": [{"train.agent.fail_at_step": 300}, {"seed": 1}, {"seed": 2}]}}
JSON
"$priorlab" run "$work/m.json" --out "$work/out" --backend slurm --sbatch=--comment=priorlab-test | tee "$work/submit.txt"
[ "$(grep -c '^submitted train' "$work/submit.txt")" -eq 3 ] || { echo "expected 3 train jobs"; exit 1; }
[ "$(grep -c '^submitted eval' "$work/submit.txt")" -eq 3 ] || { echo "expected 3 eval jobs"; exit 1; }
# Each eval waits for its own run's train job only.
grep '^submitted eval' "$work/submit.txt" | grep -q 'after:[0-9]*$' || { echo "eval without its train dependency"; exit 1; }
# The settings reached the jobs: the train jobs' own time limit, the partition, --sbatch.
train_job=$(grep '^submitted train' "$work/submit.txt" | head -1 | sed 's/.*job \([0-9]*\).*/\1/')
eval_job=$(grep '^submitted eval' "$work/submit.txt" | head -1 | sed 's/.*job \([0-9]*\).*/\1/')
scontrol show job "$train_job" | tee "$work/train_job.txt" | grep -q "TimeLimit=00:10:00" || { cat "$work/train_job.txt"; exit 1; }
grep -q "Partition=debug" "$work/train_job.txt"
grep -q "Comment=priorlab-test" "$work/train_job.txt"
grep -q "Requeue=1" "$work/train_job.txt" || { echo "train jobs must be requeueable"; exit 1; }
scontrol show job "$eval_job" | grep -q "TimeLimit=00:20:00"
"$priorlab" status "$work/out" | tee "$work/status0.txt" | grep -Eq "(queued|running|done)"
for _ in $(seq 900); do [ -z "$(squeue -h)" ] && break; sleep 0.2; done
[ -z "$(squeue -h)" ] || { echo "jobs still queued"; squeue; exit 1; }
complete=0 failed=0
for d in "$work"/out/runs/*/; do
  if grep -q '"status": "complete"' "$d/provenance.json"; then
    complete=$((complete + 1))
    [ -f "$d/eval.json" ] && [ -f "$d/metrics.csv" ] || { echo "missing outputs in $d"; exit 1; }
    [ "$(wc -l < "$d/metrics.csv")" -eq 4 ] || { echo "expected 3 episodes in $d/metrics.csv"; exit 1; }
  else
    failed=$((failed + 1))
    grep -q "failed at step 300" "$d/provenance.json" || { cat "$d/provenance.json" "$d/log.txt"; exit 1; }
    [ ! -f "$d/eval.json" ] || { echo "the failed run was evaluated"; exit 1; }
  fi
done
[ "$complete" -eq 2 ] && [ "$failed" -eq 1 ] || { echo "expected 2 complete and 1 failed, got $complete and $failed"; exit 1; }
"$priorlab" status "$work/out" | tee "$work/status.txt"
grep -q "train failed.*: .*failed at step 300" "$work/status.txt"
grep -q "eval failed.*never ran" "$work/status.txt"
grep -q "stages: 4 done, 2 failed" "$work/status.txt"
"$priorlab" status "$work/out" --json | python3 -c 'import json,sys; d=json.load(sys.stdin); assert len(d["runs"]) == 3'
# Rerun: the finished runs are cached; the failed one is submitted again (and fails again).
"$priorlab" run "$work/m.json" --out "$work/out" --backend slurm | tee "$work/resubmit.txt"
grep -q "submitted 2 job(s)" "$work/resubmit.txt"
for _ in $(seq 600); do [ -z "$(squeue -h)" ] && break; sleep 0.2; done
echo "slurm backend: per-run dependencies, settings, status, rerun"
