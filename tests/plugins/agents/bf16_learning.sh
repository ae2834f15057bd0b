#!/usr/bin/env bash
# fp32 against bf16 encoder matmuls, learning (slow suite; about 20 minutes on 2 cores):
# experiments/learning/bf16_left_turn.json runs the paper's method on the left turn in the
# reference traffic with both precisions (the agent's and the prior's encoders), three seeds
# each, paired by seed (same demonstrations, same warm-up transitions: the runs part at the
# first update). Tolerances (the agent's fixed before the first run; the prior's revised, below):
#   - both precisions learn: the success rate over training episodes ending after step 3,500
#     is at least 0.15 above the warm-up's (episodes ending by step 1,000), averaged over seeds;
#   - their late success rates differ by at most 0.20 (mean over seeds), their test success
#     rates (10 test flows) by at most 0.30;
#   - the prior's five members (paired by their seeds) end their fit alike: the bf16 members'
#     mean final training NLL, and held-out NLL, within max(0.10, the fp32 members' standard
#     deviation) of the fp32 members' mean, and the bf16 curves fall at least half as far.
#     The prior is fitted for 40 epochs: at 5 and at 10 epochs the fits had not converged and
#     a member's final NLL mostly told when it left its plateau (docs/agents.md, "bf16, opt-in",
#     gives both earlier versions of this check and how they failed).
# Usage: bf16_learning.sh PRIORLAB SOURCE_DIR [OUT [RUN-OPTIONS...]]  (exit 77 without AVX512_BF16;
# OUT keeps the runs, resumed when run again; RUN-OPTIONS go to `priorlab run`, e.g. --set ...)
set -euo pipefail
priorlab=$1
src=$2
if ! grep -qw avx512_bf16 /proc/cpuinfo; then echo "no AVX512_BF16 on this CPU: skipped"; exit 77; fi
work=${3:-}
shift $(( $# < 3 ? $# : 3 ))
if [ -z "$work" ]; then
  work=$(mktemp -d /tmp/priorlab-bf16.XXXXXX)
  trap 'rm -rf "$work"' EXIT
fi
jobs=${PRIORLAB_TEST_JOBS:-2}
"$priorlab" run "$src/experiments/learning/bf16_left_turn.json" --out "$work/out" --jobs "$jobs" --ledger none -q "$@"
python3 - "$work/out" <<'PY'
import csv, json, os, sys
out = sys.argv[1]
plan = json.load(open(os.path.join(out, "plan.json")))  # this manifest's runs and stages (OUT may hold others)
runs = {}
for run in plan["runs"]:
    d = run["dir"]
    precision = run["overrides"]["train.agent.encoder_precision"]
    seed = run["overrides"]["seed"]
    rows = list(csv.DictReader(open(os.path.join(d, "metrics.csv"))))
    warm = [int(r["success"]) for r in rows if int(r["step"]) <= 1000]
    late = [int(r["success"]) for r in rows if int(r["step"]) > 3500]
    test = json.load(open(os.path.join(d, "eval.json")))["aggregate"]["success_rate"]
    rate = lambda xs: sum(xs) / len(xs) if xs else float("nan")  # noqa: E731
    runs[(precision, seed)] = (rate(warm), rate(late), test, len(late))
seeds = sorted({s for _, s in runs})
assert len(runs) == 6 and len(seeds) == 3, runs
fail = []
def mean(xs): return sum(xs) / len(xs)
summary = {}
for p in ("fp32", "bf16"):
    warm = mean([runs[(p, s)][0] for s in seeds]); late = mean([runs[(p, s)][1] for s in seeds])
    test = mean([runs[(p, s)][2] for s in seeds])
    summary[p] = (warm, late, test)
    print(f"{p}: warm-up success {warm:.2f}, late training success {late:.2f}, test success {test:.2f}; per seed "
          + ", ".join(f"seed {s}: {runs[(p, s)][1]:.2f} late ({runs[(p, s)][3]} episodes), {runs[(p, s)][2]:.2f} test" for s in seeds))
    if not late >= warm + 0.15: fail.append(f"{p} did not learn: late success {late:.2f} against warm-up {warm:.2f}")
if not abs(summary["bf16"][1] - summary["fp32"][1]) <= 0.20: fail.append("late training success differs by more than 0.20")
if abs(summary["bf16"][2] - summary["fp32"][2]) > 0.30: fail.append("test success differs by more than 0.30")
# The priors: one per precision, shared by the seeds; members paired by their seeds.
curves = {}
for stage in plan["stages"]:
    if stage["kind"] != "prior":
        continue
    d = stage["dir"]
    precision = plan["runs"][stage["runs"][0]]["overrides"]["prior.encoder_precision"]
    for r in csv.DictReader(open(os.path.join(d, "prior_metrics.csv"))):
        curves.setdefault(precision, {}).setdefault(int(r["member"]), []).append(
            (float(r["train_nll"]), float(r["heldout_nll"]) if r["heldout_nll"] else None))
assert set(curves) == {"fp32", "bf16"}, curves.keys()
import statistics
def finals(p, i): return [curves[p][m][-1][i] for m in sorted(curves[p])]
assert sorted(curves["fp32"]) == sorted(curves["bf16"]) and len(curves["fp32"]) >= 2
for m in sorted(curves["fp32"]):
    a, b = curves["fp32"][m], curves["bf16"][m]
    shown = sorted({0, len(a) - 1} | set(range(len(a) // 8 - 1, len(a), max(1, len(a) // 8))))  # about 8 epochs
    print(f"prior member {m}: train NLL at epochs {[e + 1 for e in shown]}: fp32 " + " ".join(f"{a[e][0]:.3f}" for e in shown)
          + " | bf16 " + " ".join(f"{b[e][0]:.3f}" for e in shown)
          + f"; held-out {a[-1][1]} | {b[-1][1]}")
for i, what in ((0, "training"), (1, "held-out")):
    if None in finals("fp32", i) + finals("bf16", i): continue
    f32, b16 = finals("fp32", i), finals("bf16", i)
    bound = max(0.10, statistics.stdev(f32))
    diff = statistics.mean(b16) - statistics.mean(f32)
    print(f"prior final {what} NLL: fp32 {statistics.mean(f32):.3f} (sd {statistics.stdev(f32):.3f}), bf16 {statistics.mean(b16):.3f} "
          f"(sd {statistics.stdev(b16):.3f}): difference {diff:+.3f}, allowed {bound:.3f}")
    if abs(diff) > bound: fail.append(f"prior: mean final {what} NLL differs by {diff:+.3f}, more than {bound:.3f}")
fall = lambda p: statistics.mean(curves[p][m][0][0] - curves[p][m][-1][0] for m in curves[p])  # noqa: E731
if not fall("bf16") >= 0.5 * fall("fp32"): fail.append("prior: the bf16 fits fell less than half as far as the fp32 fits")
if fail:
    print("bf16 learning: FAILED\n  " + "\n  ".join(fail)); sys.exit(1)
print("bf16 learning: ok")
PY
