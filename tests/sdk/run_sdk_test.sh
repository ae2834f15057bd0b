#!/usr/bin/env bash
# The SDK as a third party uses it (default test run): install priorlab into a fresh prefix,
# build this folder's plugin project against the install alone, and run a manifest that uses
# both of its components through the installed binary: validate, plan, run, report; then the
# installed Python package with the same plugin.
# Usage: run_sdk_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
src=$2
work=$(mktemp -d /tmp/priorlab-sdk.XXXXXX)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
# The install must not need the source or build tree: hide both from the plugin build's view.
export CCACHE_BASEDIR="$src/tests/sdk" CCACHE_NOHASHDIR=1
cmake -S "$src/tests/sdk" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$work/prefix" \
  > "$work/configure.log" || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/build" > "$work/build.log" || { cat "$work/build.log"; exit 1; }
# Nothing the plugin compiled against may come from the source tree.
if grep -q -- "-I$src/framework" "$work/build/compile_commands.json" 2>/dev/null; then
  echo "the SDK project saw the source tree's headers"; exit 1
fi
# The conformance harness the SDK registers for the plugin: line_world and action_l2 pass it.
(cd "$work/build" && ctest --output-on-failure -R '^sdk_example.Conformance$' > "$work/conformance.log") \
  || { cat "$work/conformance.log"; exit 1; }
grep -q "1 tests passed\|100% tests passed" "$work/conformance.log" || { cat "$work/conformance.log"; exit 1; }
priorlab="$work/prefix/bin/priorlab"
cat > "$work/m.json" <<JSON
{"name": "sdk", "plugin_paths": ["$work/build/plugins"], "env": "line_world",
 "train": {"agent": {"name": "actor_critic", "regulariser": {"name": "action_l2", "weight": 0.01},
                     "warmup_steps": 100}, "steps": 300, "checkpoint_every": 150},
 "eval": {"episodes": 2}, "sweep": {"grid": {"seed": [0, 1]}}}
JSON
cd "$work"
PRIORLAB_PLUGIN_PATH= "$priorlab" plugins | grep -q "^environment  *line_world" && { echo "found the example without plugin_paths"; exit 1; } || true
"$priorlab" validate m.json
"$priorlab" plan m.json --out "$work/out" | grep -q "2 run(s)"
"$priorlab" run m.json --out "$work/out" -q
for d in "$work"/out/runs/*/; do
  grep -q '"status": "complete"' "$d/provenance.json" || { cat "$d/log.txt"; exit 1; }
  grep -q "action_l2" "$d/updates.csv" || { echo "no action_l2 column in $d/updates.csv"; head -2 "$d/updates.csv"; exit 1; }
done
"$priorlab" report "$work/out" --format csv | tee "$work/report.csv"
grep -q "^line_world,action_l2,2," "$work/report.csv"
# The installed binary found its own plugins and the scenario data (nothing from the build).
"$priorlab" plugins | grep -q "^environment  *left_turn"
PREFIX="$work/prefix" "$priorlab" plugins --json | PREFIX="$work/prefix" python3 -c 'import json,sys,os; d=json.load(sys.stdin); f=[c["file"] for c in d["components"] if c["name"]=="left_turn"][0]; assert f.startswith(os.environ["PREFIX"]), f' 
# The installed Python package: ours and the third party's environments through priorlab.make.
if [ -d "$work/prefix/lib/python3/dist-packages/priorlab" ]; then
  # PRIORLAB_PYTHON_PRELOAD: the sanitizer runtime, for a sanitizer build (tools/test --sanitize).
  env ${PRIORLAB_PYTHON_PRELOAD:-} PYTHONPATH="$work/prefix/lib/python3/dist-packages" PRIORLAB_PLUGIN_PATH="$work/build/plugins" PREFIX="$work/prefix" \
    /usr/bin/python3 - <<'PY'
import os
import priorlab
assert priorlab.__file__.startswith(os.environ["PREFIX"]), priorlab.__file__
assert priorlab.plugin_folders()[0].startswith(os.environ["PREFIX"]), priorlab.plugin_folders()
env = priorlab.make("line_world")
obs, info = env.reset(seed=1)
obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
assert obs.shape == env.observation_space.shape, (obs.shape, env.observation_space)
left = priorlab.make("left_turn")
assert left.reset(seed=0)[0].shape == (80, 80, 9)
print("python: ok")
PY
fi
echo "sdk: ok"
