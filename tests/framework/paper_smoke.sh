#!/usr/bin/env bash
# Every paper manifest end to end at a tiny budget (slow suite): all stages on the real SUMO
# scenarios, the shared output folder, the ledger, and the results site generated from it with
# every table and figure it can draw. Usage: paper_smoke.sh PRIORLAB SOURCE_DIR
set -euo pipefail
priorlab=$1
src=$2
work=$(mktemp -d /tmp/priorlab-paper-smoke.XXXXXX)
trap 'rm -rf "$work"' EXIT
# 20 demonstrations: Table 5 fits priors on the first 10 and 20.
tiny=(--set train.steps=300 --set train.checkpoint_every=300 --set demos.count=20 --set prior.epochs=1
      --set eval.episodes=2 --set 'sweep.grid.seed=[0,1]' --ledger none -q)
for m in "$src"/experiments/paper/main_*.json "$src"/experiments/paper/table4_*.json "$src"/experiments/paper/table5_*.json; do
  echo "== $(basename "$m")"
  "$priorlab" run "$m" --out "$work/out" "${tiny[@]}"
done
# SAC and PPO ran once for both left turns: 2 seeds each, not 4.
[ "$(ls -d "$work"/out/runs/*method=sac,* | wc -l)" -eq 4 ] || { ls "$work/out/runs"; echo "expected 4 SAC runs (2 tasks x 2 seeds)"; exit 1; }
"$priorlab" ledger add "$work/out" "$work/ledger"
"$priorlab" report "$work/ledger" --site "$work/site"
readme="$work/site/README.md"
for heading in "Table 2" "Table 3" "Table 4" "Table 5" "Fig. 4" "Fig. 5" "Fig. 6" "Fig. 7" "Sample efficiency" "Probability of improvement" "Training diagnostics"; do
  grep -q "$heading" "$readme" || { echo "no '$heading' in $readme"; cat "$readme"; exit 1; }
done
# SAC is reported in both left-turn columns.
grep "^| SAC |" "$readme" | head -1 | grep -vq "not run.*not run" || { grep "^| SAC |" "$readme"; exit 1; }
# (No diagnostics figure: at this budget the actor-critic is still in its warm-up.)
for f in fig4_learning_curves fig6_prior_uncertainty fig7_demo_count fig5a_dynamics; do
  [ -s "$work/site/figures/$f.png" ] || { echo "missing figure $f.png"; ls "$work/site/figures"; exit 1; }
done
# The ledger stands in for the run folders on a fresh machine: planning every manifest there
# finds every stage recorded.
for m in "$src"/experiments/paper/main_*.json; do
  "$priorlab" plan "$m" --out "$work/fresh" --ledger "$work/ledger" --json "${tiny[@]:0:12}" \
    | python3 -c 'import json,sys; s=[x["state"] for x in json.load(sys.stdin)["stages"]]; assert set(s)=={"recorded"}, s'
done
echo "paper smoke: ok"
