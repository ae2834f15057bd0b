#!/usr/bin/env bash
# The golden runs: manifest.json (every agent kind, a few hundred steps on the left turn) run
# afresh and compared byte for byte with what is committed in expected/METHOD/ — metrics.csv,
# eval.json and updates.csv less its two timing columns (seconds, steps_per_s). A refactor that
# changes what priorlab computes shows here; a deliberate change regenerates the files with
#   golden.sh PRIORLAB SOURCE_DIR --update
# and names the change in its commit. The numbers are those of one CPU model (expected/cpu.txt;
# another model's floating point may differ in the last bit): on another the comparison is
# skipped, and every run is still rendered through `priorlab env render --policy agent:RUN`,
# which must assemble each agent kind with its prior and demonstrations; then the runs go through
# `ledger add` and `report --site`.
set -euo pipefail
priorlab=$1
src=$2
update=${3:-}
here="$src/tests/framework/golden"
work=$(mktemp -d /tmp/priorlab-golden.XXXXXX)
trap 'rm -rf "$work"' EXIT
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
"$priorlab" run "$here/manifest.json" --out "$work/out" --ledger none --jobs 1 --cores 1 -q
cpu=$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')
same_cpu=1
[ "$cpu" = "$(cat "$here/expected/cpu.txt" 2>/dev/null)" ] || same_cpu=0
failed=0
for run in "$work"/out/runs/*/; do
  method=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["method"])' "$run/config.json")
  expected="$here/expected/$method"
  cut -d, -f1,2,5- "$run/updates.csv" > "$work/updates.$method.csv"
  if [ "$update" = "--update" ]; then
    mkdir -p "$expected"
    cp "$run/metrics.csv" "$run/eval.json" "$expected/"
    cp "$work/updates.$method.csv" "$expected/updates.csv"
  elif [ "$same_cpu" = 1 ]; then
    for f in metrics.csv eval.json; do
      cmp -s "$run/$f" "$expected/$f" || { echo "golden: $method/$f differs from $expected/$f"; diff "$run/$f" "$expected/$f" | head -5; failed=1; }
    done
    cmp -s "$work/updates.$method.csv" "$expected/updates.csv" ||
      { echo "golden: $method/updates.csv differs from $expected/updates.csv"; failed=1; }
  fi
  # The render of every agent kind: the run's own environment config, a few steps.
  env_name=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["env"]["name"])' "$run/config.json")
  env_config=$(python3 -c 'import json,sys; e=json.load(open(sys.argv[1]))["env"]; e.pop("name"); print(json.dumps(e))' "$run/config.json")
  "$priorlab" env render --env "$env_name" --config "$env_config" --policy "agent:$run" --out "$work/render/$method" \
    --steps 3 --split test --flow 0 2>"$work/render.$method.log" ||
    { echo "golden: render of the $method run failed:"; cat "$work/render.$method.log"; failed=1; }
  [ "$failed" = 1 ] || [ -s "$work/render/$method/frame_0003.png" ] ||
    { echo "golden: render of the $method run wrote no frame_0003.png"; ls "$work/render/$method"; failed=1; }
done
# The runs through the command line's ledger and results site, as the paper's are reported.
"$priorlab" ledger add "$work/out" "$work/ledger" > "$work/ledger.log" ||
  { echo "golden: ledger add failed:"; cat "$work/ledger.log"; failed=1; }
"$priorlab" report "$work/ledger" --site "$work/site" > "$work/report.log" 2>&1 ||
  { echo "golden: report --site failed:"; cat "$work/report.log"; failed=1; }
# Table 2's value-penalty cell for the left turn (aggressive) holds this run, not "not run".
grep -m1 "^| Ours (value penalty) |" "$work/site/README.md" 2>/dev/null | grep -vq "^| Ours (value penalty) | not run" &&
  [ -s "$work/site/results.json" ] ||
  { echo "golden: the results site does not show the value-penalty run"; head -40 "$work/site/README.md" 2>/dev/null; failed=1; }
if [ "$update" = "--update" ]; then
  echo "$cpu" > "$here/expected/cpu.txt"
  echo "golden: expected/ regenerated on $cpu"
  exit 0
fi
[ "$failed" = 0 ] || exit 1
if [ "$same_cpu" = 0 ]; then
  echo "golden: renders ok; comparison skipped: this CPU ($cpu) is not the one expected/ was made on"
  exit 77
fi
echo "golden: $(ls -d "$work"/out/runs/*/ | wc -l) runs byte-identical to expected/, every agent kind rendered"
