#!/usr/bin/env bash
# The golden runs: manifest.json (every agent kind, a few hundred steps on the left turn) run
# afresh and compared byte for byte with what is committed in expected/CLASS/METHOD/ —
# metrics.csv, eval.json and updates.csv less its timing columns (wall_s, steps_per_s and the time split).
# A refactor that changes what priorlab computes shows here; a deliberate change regenerates the
# files with
#   golden.sh PRIORLAB SOURCE_DIR --update
# and names the change in its commit.
#
# The last bits follow the kernels oneDNN, ATen and OpenBLAS dispatch to (docs/portability.md), so
# expected/ keeps one folder per kernel class, each with a class.json naming what decides its
# bits ({"onednn": "avx2", "aten": "AVX2", "openblas": ["Zen", "Haswell"]}: a list is any of).
# Two runs, on every machine:
#   native    the machine's own kernels, compared with the class folder that matches the kernel
#             path the runs recorded (provenance.json); a machine of a class with no folder says
#             so and compares only the portable run (--update adds its folder);
#   portable  --set kernels=portable (the AVX2 kernels on one thread), compared with
#             expected/portable/ on every x86-64 CPU with AVX2 and FMA.
# Every run is also rendered through `priorlab env render --policy agent:RUN`, which must assemble
# each agent kind with its prior and demonstrations; then the native runs go through `ledger add`
# and `report --site`.
set -euo pipefail
priorlab=$1
src=$2
update=${3:-}
here="$src/tests/framework/golden"
work=$(mktemp -d /tmp/priorlab-golden.XXXXXX)
trap 'rm -rf "$work"' EXIT
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
failed=0
compared=()

# The kernel path the runs of an output folder recorded (all must agree), as JSON.
kernel_path() {
  python3 - "$1" <<'EOF'
import json, pathlib, sys
paths = set()
for p in sorted(pathlib.Path(sys.argv[1], "runs").glob("*/provenance.json")):
    k = json.load(open(p))["stages"]["train"].get("kernels")
    paths.add(json.dumps({f: k[f] for f in ("onednn", "aten", "openblas")}, sort_keys=True))
if len(paths) != 1:
    sys.exit(f"golden: the runs recorded {len(paths)} kernel paths: {sorted(paths)}")
print(paths.pop())
EOF
}

# The expected/ folder whose class.json matches a kernel path ("" when none does).
class_folder() {
  python3 - "$here/expected" "$1" "$2" <<'EOF'
import json, pathlib, sys
root, path, mode = pathlib.Path(sys.argv[1]), json.loads(sys.argv[2]), sys.argv[3]
for c in sorted(root.glob("*/class.json")):
    want = json.load(open(c))
    if want.get("kernels", "native") != mode:
        continue
    if all(path.get(k) in (v if isinstance(v, list) else [v]) for k, v in want.items() if k in ("onednn", "aten", "openblas")):
        print(c.parent.name)
        break
EOF
}

less_timing() {  # updates.csv less its timing columns (named by its header: they differ run to run)
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) drop[i] = $i ~ /^(wall_s|steps_per_s|update_s|prior_s|observe_s|act_s|env_s|other_s)$/ }
           { row = ""; for (i = 1; i <= NF; i++) if (!drop[i]) row = row (i == 1 ? "" : ",") $i; print row }' "$1"
}

compare() {  # compare OUT FOLDER: every run of OUT against expected/FOLDER/
  local out=$1 folder=$2
  for run in "$out"/runs/*/; do
    local method
    method=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["method"])' "$run/config.json")
    local expected="$here/expected/$folder/$method"
    less_timing "$run/updates.csv" > "$work/updates.$method.csv"
    if [ "$update" = "--update" ]; then
      mkdir -p "$expected"
      cp "$run/metrics.csv" "$run/eval.json" "$expected/"
      cp "$work/updates.$method.csv" "$expected/updates.csv"
      continue
    fi
    for f in metrics.csv eval.json; do
      cmp -s "$run/$f" "$expected/$f" || { echo "golden: $method/$f differs from expected/$folder/$method/$f"; diff "$run/$f" "$expected/$f" | head -5 | cut -c1-300 || true; failed=1; }
    done
    cmp -s "$work/updates.$method.csv" "$expected/updates.csv" ||
      { echo "golden: $method/updates.csv differs from expected/$folder/$method/updates.csv"; failed=1; }
  done
}

render() {  # render OUT: every run a few steps through env render --policy agent:RUN
  local out=$1
  for run in "$out"/runs/*/; do
    local method env_name env_config
    method=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["method"])' "$run/config.json")
    env_name=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["env"]["name"])' "$run/config.json")
    env_config=$(python3 -c 'import json,sys; e=json.load(open(sys.argv[1]))["env"]; e.pop("name"); print(json.dumps(e))' "$run/config.json")
    local to="$work/render/$(basename "$out")/$method"
    "$priorlab" env render --env "$env_name" --config "$env_config" --policy "agent:$run" --out "$to" \
      --steps 3 --split test --flow 0 2>"$work/render.$method.log" ||
      { echo "golden: render of the $method run ($(basename "$out")) failed:"; cat "$work/render.$method.log"; failed=1; continue; }
    [ -s "$to/frame_0003.png" ] ||
      { echo "golden: render of the $method run wrote no frame_0003.png"; ls "$to"; failed=1; }
  done
}

for mode in native portable; do
  out="$work/$mode"
  "$priorlab" run "$here/manifest.json" --out "$out" --ledger none --jobs 1 --cores 1 -q --set "kernels=$mode"
  path=$(kernel_path "$out")
  folder=$(class_folder "$path" "$mode")
  if [ "$update" = "--update" ]; then
    if [ -z "$folder" ]; then
      folder=$([ "$mode" = portable ] && echo portable || python3 -c 'import json,sys; p=json.loads(sys.argv[1]); print(".".join(p[k] for k in ("onednn","aten","openblas")))' "$path")
      mkdir -p "$here/expected/$folder"
      python3 -c 'import json,sys; p=json.loads(sys.argv[1]); p["kernels"]=sys.argv[2]; print(json.dumps(p, indent=2, sort_keys=True))' "$path" "$mode" > "$here/expected/$folder/class.json"
    fi
    compare "$out" "$folder"
    echo "golden: expected/$folder regenerated ($mode kernels: $path)"
  elif [ -n "$folder" ]; then
    compare "$out" "$folder"
    compared+=("$mode ($folder: $path)")
  else
    [ "$mode" = native ] || { echo "golden: no expected/ folder for the portable kernel path $path"; failed=1; }
    echo "golden: no expected/ folder for this machine's native kernel class $path: native comparison skipped (golden.sh PRIORLAB SOURCE --update adds one)"
  fi
  render "$out"
done
[ "$update" = "--update" ] && exit 0

# The runs through the command line's ledger and results site, as the paper's are reported.
"$priorlab" ledger add "$work/native" "$work/ledger" > "$work/ledger.log" ||
  { echo "golden: ledger add failed:"; cat "$work/ledger.log"; failed=1; }
"$priorlab" report "$work/ledger" --site "$work/site" > "$work/report.log" 2>&1 ||
  { echo "golden: report --site failed:"; cat "$work/report.log"; failed=1; }
# Table 2's value-penalty cell for the left turn (aggressive) holds this run, not "not run".
grep -m1 "^| Ours (value penalty) |" "$work/site/README.md" 2>/dev/null | grep -vq "^| Ours (value penalty) | not run" &&
  [ -s "$work/site/results.json" ] ||
  { echo "golden: the results site does not show the value-penalty run"; head -40 "$work/site/README.md" 2>/dev/null; failed=1; }
[ "$failed" = 0 ] || exit 1
echo "golden: $(ls -d "$work"/native/runs/*/ | wc -l) runs a mode byte-identical to expected/ for: ${compared[*]}; every agent kind rendered"
