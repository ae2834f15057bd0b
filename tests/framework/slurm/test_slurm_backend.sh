#!/usr/bin/env bash
# `priorlab run --backend slurm` against a real single-node Slurm: job arrays per stage kind with
# afterok dependencies, run folders as the local runner leaves them, and a rerun that finds
# everything cached. Needs root and Debian's slurm-wlm and munge (tools/bootstrap); exits 77
# (skipped) without them.
set -euo pipefail
priorlab=$1
here=$(cd "$(dirname "$0")" && pwd)
[ "$(id -u)" -eq 0 ] && command -v slurmctld >/dev/null && command -v munged >/dev/null || { echo "needs root, slurm-wlm, munge"; exit 77; }
work=$(mktemp -d /tmp/priorlab-slurm.XXXXXX)
trap '"$here/slurm_cluster.sh" stop "$work/cluster" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
"$here/slurm_cluster.sh" start "$work/cluster"
source "$work/cluster/env"
cat > "$work/m.json" <<JSON
{"name": "slurm", "env": "pendulum", "train": {"agent": "random", "steps": 600},
 "eval": {"episodes": 2}, "sweep": {"grid": {"seed": [0, 1]}}}
JSON
"$priorlab" run "$work/m.json" --out "$work/out" --backend slurm --jobs 2 | tee "$work/submit.txt"
grep -q "submitted train: job" "$work/submit.txt"
grep -q "submitted eval: job" "$work/submit.txt"
for _ in $(seq 600); do [ -z "$(squeue -h)" ] && break; sleep 0.2; done
[ -z "$(squeue -h)" ] || { echo "jobs still queued"; squeue; exit 1; }
n=0
for d in "$work"/out/runs/*/; do
  n=$((n + 1))
  grep -q '"status": "complete"' "$d/provenance.json" || { echo "not complete: $d"; cat "$d/provenance.json" "$d/log.txt"; exit 1; }
  [ -f "$d/eval.json" ] && [ -f "$d/metrics.csv" ] || { echo "missing outputs in $d"; exit 1; }
  [ "$(wc -l < "$d/metrics.csv")" -eq 4 ] || { echo "expected 3 episodes in $d/metrics.csv"; exit 1; }
done
[ "$n" -eq 2 ] || { echo "expected 2 run folders, found $n"; exit 1; }
"$priorlab" run "$work/m.json" --out "$work/out" --backend slurm | grep -q "every stage is cached"
echo "slurm backend: 2 runs complete through job arrays; rerun cached"
