#!/usr/bin/python3
"""The plain PyTorch reference for the update-speed target (docs/agents.md, issues #5 and #16).

One value-penalty update of the paper's networks at batch 32, written the way the reference code
does it: the ensemble prior (5 policy networks) queried on every batch, separate encoder passes
for Q(s, a) and Q(s, a~), the batch converted from a uint8 replay. One thread, like `priorlab
bench update --threads 1`.

A fair comparison gives the reference the tuning priorlab has, and then some: each configuration
below runs in its own process (the allocator and the kernel dispatch are read at start-up), and
the ratio is taken against the fastest.
  allocator  default glibc, or tuned as priorlab tunes its own (MALLOC_MMAP_THRESHOLD_=268435456
             MALLOC_TRIM_THRESHOLD_=1073741824: the batch's blocks stay on the heap)
  isa        ATen's own choice (AVX2 in Debian's build, where the CPU has avx2 and fma) or
             ATEN_CPU_CAPABILITY=avx512 (needs avx512f, avx512bw, avx512vl and avx512dq)
  blas       OPENBLAS_CORETYPE as the environment has it, or unset (OpenBLAS picks its kernels)
  conv       oneDNN (mkldnn) convolutions or ATen's own (torch.backends.mkldnn.enabled)
  layout     NCHW or channels_last activations
Configurations this CPU cannot run (read from /proc/cpuinfo's flags before the sweep) are skipped,
one line on stderr per axis value; one that fails for another reason is skipped too, with the last
line of its stderr; both are listed under "skipped" in the output, and the run fails only when no
configuration could be measured. Each measured configuration reports the kernels it actually ran
(kernel_path: ATen's CPU capability, OpenBLAS's core, oneDNN convolutions on or off); the fastest
one's is printed as reference_best_kernel_path.
priorlab runs under the fastest configuration's environment variables (it sets its own allocator
options either way). In the same run: the FLOP rate of a large single-precision matmul and the
FLOPs of the (optimised) update counted layer by layer.

--kernels portable: the AVX2 class's kernels on whatever x86 CPU this is, as priorlab's own
`--kernels portable` runs them (DNNL_MAX_CPU_ISA=AVX2, ATEN_CPU_CAPABILITY=avx2,
OPENBLAS_CORETYPE=Haswell): every reference configuration gets the same caps, the isa=avx512 and
blas=unset values are ruled out (both would run AVX-512 kernels), no bf16, and priorlab's bench
runs with --kernels portable. The kernels are an AVX2-only machine's; its clock, caches and
memory are not.

bf16, where the CPU has AVX512_BF16: the reference's best configuration once more under CPU
autocast to bfloat16 (reference_bf16_update_ms), and priorlab with its opt-in
encoder_precision bf16 (priorlab_bf16_update_ms), each against the fp32 reference and against
the bf16 one.

  python3 tools/bench_update_reference.py [--updates 20] [--priorlab build/bin/priorlab] [--quick] [--no-bf16]
      [--kernels native|portable] [--json]
"""
import argparse
import ctypes
import importlib
import itertools
import json
import os
import signal
import subprocess
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402
import torch.nn as nn  # noqa: E402
import torch.nn.functional as F  # noqa: E402

BATCH, ACTIONS = 32, 2


class Encoder(nn.Module):
    def __init__(self):
        super().__init__()
        self.c1 = nn.Conv2d(9, 16, 3, stride=3)
        self.c2 = nn.Conv2d(16, 64, 3, stride=2)
        self.c3 = nn.Conv2d(64, 128, 3, stride=2)
        self.c4 = nn.Conv2d(128, 256, 3, stride=2)

    def forward(self, x):
        x = F.relu(self.c1(x))
        x = F.relu(self.c2(x))
        x = F.relu(self.c3(x))
        x = F.relu(self.c4(x))
        return x.mean(dim=(2, 3))


class Policy(nn.Module):  # plain Gaussian (the expert-prior agents and the prior's members)
    def __init__(self):
        super().__init__()
        self.enc = Encoder()
        self.h1, self.h2 = nn.Linear(256, 128), nn.Linear(128, 32)
        self.mean, self.scale = nn.Linear(32, ACTIONS), nn.Linear(32, ACTIONS)

    def forward(self, x):
        h = F.relu(self.h2(F.relu(self.h1(self.enc(x)))))
        return self.mean(h), F.softplus(self.scale(h))


class QNet(nn.Module):
    def __init__(self):
        super().__init__()
        self.enc = Encoder()
        self.a1 = nn.Linear(ACTIONS, 64)
        self.h1, self.h2, self.out = nn.Linear(256 + 64, 128), nn.Linear(128, 32), nn.Linear(32, 1)

    def forward(self, x, a):
        h = torch.cat([self.enc(x), F.relu(self.a1(a))], 1)
        return self.out(F.relu(self.h2(F.relu(self.h1(h))))).squeeze(1)


class VNet(nn.Module):
    def __init__(self):
        super().__init__()
        self.enc = Encoder()
        self.h1, self.h2, self.out = nn.Linear(256, 128), nn.Linear(128, 32), nn.Linear(32, 1)

    def forward(self, x):
        return self.out(F.relu(self.h2(F.relu(self.h1(self.enc(x)))))).squeeze(1)


def kl(m1, s1, m2, s2):
    return (torch.log(s2 / s1) + (s1 ** 2 + (m1 - m2) ** 2) / (2 * s2 ** 2) - 0.5).sum(-1)


def log_prob(x, m, s):
    return (-0.5 * ((x - m) / s) ** 2 - torch.log(s) - 0.5 * np.log(2 * np.pi)).sum(-1)


def reference_update_ms(updates, channels_last=False):
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    replay_obs = rng.integers(0, 256, size=(1000, 80, 80, 9), dtype=np.uint8)
    replay_next = rng.integers(0, 256, size=(1000, 80, 80, 9), dtype=np.uint8)
    replay_act = rng.uniform(-1, 1, size=(1000, ACTIONS)).astype(np.float32)
    replay_rew = rng.normal(size=1000).astype(np.float32)
    replay_done = (rng.uniform(size=1000) < 0.01).astype(np.float32)
    policy, q1, q2, v, v_targ = Policy(), QNet(), QNet(), VNet(), VNet()
    v_targ.load_state_dict(v.state_dict())
    prior = [Policy() for _ in range(5)]
    fmt = torch.channels_last if channels_last else torch.contiguous_format
    for net in [policy, q1, q2, v, v_targ] + prior:
        net.to(memory_format=fmt)
    opt = lambda m: torch.optim.Adam(m.parameters(), lr=3e-4, betas=(0.5, 0.999))  # noqa: E731
    opt_pi, opt_q1, opt_q2, opt_v = opt(policy), opt(q1), opt(q2), opt(v)
    alpha, gamma, tau = 0.002, 0.99, 0.005

    def update():
        idx = rng.integers(0, 1000, size=BATCH)
        s = (torch.from_numpy(replay_obs[idx]).permute(0, 3, 1, 2).float() / 255.0).contiguous(memory_format=fmt)
        s2 = (torch.from_numpy(replay_next[idx]).permute(0, 3, 1, 2).float() / 255.0).contiguous(memory_format=fmt)
        a = torch.from_numpy(replay_act[idx])
        r = torch.from_numpy(replay_rew[idx])
        d = torch.from_numpy(replay_done[idx])
        with torch.no_grad():  # the prior on every batch, moment-matched
            ms, ss = zip(*[p(s) for p in prior])
            ms = torch.stack(ms)
            ss = torch.stack(ss) + 0.1
            pm = ms.mean(0)
            ps = torch.sqrt((ss ** 2 + ms ** 2).mean(0) - pm ** 2)
            y = r + gamma * (1 - d) * v_targ(s2)
        mean, std = policy(s)
        a_new = mean + std * torch.randn_like(mean)
        k = kl(mean, std, pm, ps)
        q1_data, q2_data = q1(s, a), q2(s, a)
        q1_pi, q2_pi = q1(s, a_new), q2(s, a_new)  # separate encoder passes
        min_q = torch.min(q1_pi, q2_pi)
        v_hat = (min_q - alpha * k).detach()
        loss_q = 0.5 * ((q1_data - y) ** 2).mean() + 0.5 * ((q2_data - y) ** 2).mean()
        loss_v = 0.5 * ((v(s) - v_hat) ** 2).mean()
        loss_pi = (alpha * k - min_q).mean()
        opt_pi.zero_grad()
        loss_pi.backward(inputs=list(policy.parameters()))
        for o in (opt_q1, opt_q2, opt_v):
            o.zero_grad()
        (loss_q + loss_v).backward()
        for o in (opt_pi, opt_q1, opt_q2, opt_v):
            o.step()
        with torch.no_grad():
            for t, p in zip(v_targ.parameters(), v.parameters()):
                t.mul_(1 - tau).add_(p, alpha=tau)

    for _ in range(3):
        update()
    start = time.perf_counter()
    for _ in range(updates):
        update()
    return 1e3 * (time.perf_counter() - start) / updates


def matmul_gflops(n=1024, repeats=20):
    a, b = torch.randn(n, n), torch.randn(n, n)
    for _ in range(3):
        a @ b
    start = time.perf_counter()
    for _ in range(repeats):
        a @ b
    return 2 * n ** 3 * repeats / (time.perf_counter() - start) / 1e9


def update_flops(cropped=True):
    """FLOPs of one optimised update (batch 32): encoder passes on s for pi, Q1, Q2, V and on s'
    for V_target; backward through pi, Q1, Q2, V (weight and input gradients, except the input
    gradient of each first conv); the MLP heads (Q heads at two actions each). cropped: each conv
    computes only the part of its output that the next one reads, as priorlab's encoder does
    (output sides 23, 11, 5, 2 instead of 26, 12, 5, 2; the features are the same)."""
    sides = (23, 11, 5, 2) if cropped else (26, 12, 5, 2)
    convs = [(i, o, s) for (i, o), s in zip([(9, 16), (16, 64), (64, 128), (128, 256)], sides)]  # (in, out, side)
    enc_macs = sum(i * 9 * o * s * s for i, o, s in convs)
    enc_bwd = 2 * enc_macs - convs[0][0] * 9 * convs[0][1] * convs[0][2] ** 2
    pol_head = 256 * 128 + 128 * 32 + 32 * 2 * ACTIONS
    q_head = ACTIONS * 64 + 320 * 128 + 128 * 32 + 32
    v_head = 256 * 128 + 128 * 32 + 32
    fwd = 5 * enc_macs + pol_head + 4 * q_head + 2 * v_head
    bwd = 4 * enc_bwd + 2 * pol_head + 4 * 2 * q_head + 2 * v_head
    return 2 * BATCH * (fwd + bwd)


TUNED_MALLOC = {"MALLOC_MMAP_THRESHOLD_": "268435456", "MALLOC_TRIM_THRESHOLD_": "1073741824"}
AXES = ("allocator", "isa", "blas", "conv", "layout")


def configurations(quick):
    """Every combination of the axes (the untuned one first); --quick: the untuned one and the
    tuned allocator with each other axis at its setting found fastest on this machine."""
    values = {"allocator": ["default", "tuned"], "isa": ["default", "avx512"], "blas": ["as_set", "unset"],
              "conv": ["mkldnn", "aten"], "layout": ["nchw", "channels_last"]}
    all_configs = [dict(zip(AXES, v)) for v in itertools.product(*(values[a] for a in AXES))]
    if not quick:
        return all_configs
    base = dict(zip(AXES, ("default", "default", "as_set", "mkldnn", "nchw")))
    picks = [base, dict(base, allocator="tuned")]
    for axis in AXES[1:]:
        picks.append(dict(base, allocator="tuned", **{axis: values[axis][1]}))
    return picks


# The CPU flags each isa value needs beyond what ATen's own choice falls back to (ATen believes
# ATEN_CPU_CAPABILITY=avx512 without asking the CPU: without these the process dies of SIGILL).
ISA_NEEDS = {"avx512": ("avx512f", "avx512bw", "avx512vl", "avx512dq")}


def cpu_flags():
    """The CPU's feature flags from /proc/cpuinfo, or None where it cannot be read."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        return None
    return None


# --kernels portable: the AVX2 class's kernels, as priorlab's kernels.cpp caps its own.
PORTABLE_CAPS = {"DNNL_MAX_CPU_ISA": "AVX2", "ATEN_CPU_CAPABILITY": "avx2", "OPENBLAS_CORETYPE": "Haswell"}
PORTABLE = False  # set by main() from --kernels


def ruled_out(config):
    """Why --kernels portable does not run this configuration, or None."""
    if not PORTABLE:
        return None
    if config["isa"] == "avx512":
        return "--kernels portable: AVX2 kernels only"
    if config["blas"] == "unset":
        return "--kernels portable: OpenBLAS capped to Haswell (unset picks this CPU's own kernels)"
    return None


def unrunnable_isas():
    """isa value -> why this CPU cannot run it (nothing is ruled out where the flags are unknown)."""
    flags = cpu_flags()
    if flags is None:
        return {}
    out = {}
    for isa, needs in ISA_NEEDS.items():
        missing = [f for f in needs if f not in flags]
        if missing:
            out[isa] = "this CPU has no " + "/".join(missing)
    return out


def environment_of(config):
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    for k in list(TUNED_MALLOC) + ["ATEN_CPU_CAPABILITY"]:
        env.pop(k, None)
    if config["allocator"] == "tuned":
        env.update(TUNED_MALLOC)
    if config["isa"] == "avx512":
        env["ATEN_CPU_CAPABILITY"] = "avx512"
    if config["blas"] == "unset":
        env.pop("OPENBLAS_CORETYPE", None)
    if PORTABLE:
        env.update(PORTABLE_CAPS)
    return env


def aten_capability():
    """The CPU capability ATen's kernels dispatch to in this process."""
    try:
        return importlib.import_module("torch.backends.cpu").get_cpu_capability()  # torch >= 2.0
    except (ImportError, AttributeError):
        pass
    if hasattr(torch._C, "_get_cpu_capability"):
        return torch._C._get_cpu_capability()
    for line in torch.__config__.show().splitlines():  # torch 1.13: the same value, in words
        if "CPU capability usage:" in line:
            return line.split(":", 1)[1].strip()
    return os.environ.get("ATEN_CPU_CAPABILITY", "default")


def openblas_corename():
    """OpenBLAS's kernel core in this process (None where no loaded library is OpenBLAS)."""
    try:
        with open("/proc/self/maps") as f:
            libs = list(dict.fromkeys(line.split()[-1] for line in f if "blas" in line.rsplit("/", 1)[-1]))
    except OSError:
        return None
    for path in sorted(libs, key=lambda p: "openblas" not in p):
        try:
            get = ctypes.CDLL(path).openblas_get_corename
        except (OSError, AttributeError):
            continue
        get.restype = ctypes.c_char_p
        name = get()
        return name.decode() if name else None
    return None


def kernel_path():
    return {"aten": aten_capability(), "openblas": openblas_corename(),
            "mkldnn_conv": torch.backends.mkldnn.enabled and torch.backends.mkldnn.is_available()}


def describe_kernel_path(k):
    return "aten=%s openblas=%s mkldnn_conv=%s" % (k["aten"], k["openblas"], "on" if k["mkldnn_conv"] else "off")


def worker(config, updates):
    """One configuration in this process (the parent set its environment). precision bf16: the
    update under CPU autocast to bfloat16, PyTorch's own way to the bf16 matmuls."""
    torch.set_num_threads(1)
    torch.backends.mkldnn.enabled = config["conv"] == "mkldnn"
    with torch.autocast("cpu", dtype=torch.bfloat16, enabled=config.get("precision") == "bf16"):
        ms = reference_update_ms(updates, channels_last=config["layout"] == "channels_last")
    gflops = matmul_gflops()
    print(json.dumps({"config": config, "update_ms": ms, "matmul_gflops": gflops, "kernel_path": kernel_path()}))


def run_worker(config, updates):
    """The configuration's result, or (None, why it failed: the last line of its stderr)."""
    res = subprocess.run([sys.executable, os.path.abspath(__file__), "--worker", json.dumps(config),
                          "--updates", str(updates)], capture_output=True, text=True, env=environment_of(config))
    lines = res.stderr.strip().splitlines()
    if res.returncode == 0:
        try:
            return json.loads(res.stdout.strip().splitlines()[-1]), None
        except (IndexError, ValueError):
            return None, "no result on stdout" + (": " + lines[-1] if lines else "")
    if res.returncode < 0:
        try:
            why = "killed by " + signal.Signals(-res.returncode).name
        except ValueError:
            why = "killed by signal %d" % -res.returncode
    else:
        why = "exit status %d" % res.returncode
    return None, (lines[-1] + " (" + why + ")") if lines else why


def sweep(configs, updates):
    """The measured configurations and the skipped ones ({"config", "reason"}), saying each skip on stderr."""
    cannot = unrunnable_isas()
    for isa, reason in cannot.items():
        if any(c["isa"] == isa for c in configs):
            print("bench_update_reference: skipping isa=%s: %s" % (isa, reason), file=sys.stderr)
    results, skipped = [], []
    for config in configs:
        if config["isa"] in cannot:
            skipped.append({"config": config, "reason": cannot[config["isa"]]})
            continue
        if ruled_out(config):
            skipped.append({"config": config, "reason": ruled_out(config)})
            continue
        result, reason = run_worker(config, updates)
        if result is None:
            print("bench_update_reference: skipping %s: failed: %s" % (json.dumps(config), reason), file=sys.stderr)
            skipped.append({"config": config, "reason": reason})
        else:
            results.append(result)
    return results, skipped


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--updates", type=int, default=20)
    ap.add_argument("--priorlab", help="path of the priorlab binary: also time our update in this run")
    ap.add_argument("--prior", default="ensemble")
    ap.add_argument("--env", default="left_turn")
    ap.add_argument("--quick", action="store_true", help="one axis at a time from the tuned allocator (7 runs, not 32)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--no-bf16", action="store_true", help="skip the bf16 runs (otherwise made where the CPU has AVX512_BF16)")
    ap.add_argument("--kernels", choices=("native", "portable"), default="native",
                    help="portable: every run on the AVX2 class's kernels (see above)")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args()
    global PORTABLE
    PORTABLE = args.kernels == "portable"
    if args.worker:
        worker(json.loads(args.worker), args.updates)
        return
    out = {"torch": torch.__version__, "threads": 1, "batch": BATCH, "kernels": args.kernels}
    configs = configurations(args.quick)
    results, skipped = sweep(configs, args.updates)
    if not results:
        sys.exit("bench_update_reference: every reference configuration failed or was skipped (last: %s)"
                 % (skipped[-1]["reason"] if skipped else "none to run"))
    out["reference_configurations"] = results
    out["skipped"] = skipped
    untuned_config = configs[0]  # the untuned one, measured unless it failed
    untuned = next((r for r in results if r["config"] == untuned_config), None)
    best = min(results, key=lambda r: r["update_ms"])
    if untuned is not None:
        out["reference_untuned_ms"] = untuned["update_ms"]
    out["reference_update_ms"] = best["update_ms"]  # the fair reference: its best configuration
    out["reference_best_config"] = best["config"]
    out["reference_best_kernel_path"] = best["kernel_path"]
    out["matmul_gflops"] = best["matmul_gflops"]
    out["update_gflop"] = update_flops() / 1e9  # what our update executes
    out["update_gflop_uncropped"] = update_flops(cropped=False) / 1e9
    # bf16 (priorlab's opt-in encoder_precision) only where the CPU has it natively.
    bf16 = not args.no_bf16 and not PORTABLE and "avx512_bf16" in open("/proc/cpuinfo").read().split()
    if bf16:
        bf16_config = dict(best["config"], precision="bf16")
        result, reason = run_worker(bf16_config, args.updates)
        if result is None:
            print("bench_update_reference: skipping %s: failed: %s" % (json.dumps(bf16_config), reason), file=sys.stderr)
            skipped.append({"config": bf16_config, "reason": reason})
        else:
            out["reference_bf16_update_ms"] = result["update_ms"]
    if args.priorlab:
        cmd = [args.priorlab, "bench", "update", "--agent", "actor_critic", "--regulariser", "value_penalty",
               "--prior", args.prior, "--env", args.env, "--updates", str(args.updates), "--kernels", args.kernels,
               "--json"]
        bf16_cmd = cmd + ["--agent-config", '{"encoder_precision": "bf16"}']
        runs = {}
        timed = [("best", best["config"], cmd), ("untuned", untuned_config, cmd)]
        if bf16:
            timed.append(("bf16", best["config"], bf16_cmd))
        for name, config, c in timed:
            res = subprocess.run(c, capture_output=True, text=True, env=environment_of(config))
            if res.returncode != 0:
                sys.exit("priorlab bench failed: " + res.stderr.strip())
            runs[name] = json.loads(res.stdout.strip().splitlines()[-1])
        ours = runs["best"]
        out["priorlab_update_ms"] = ours["update_ms"]
        out["priorlab_update_ms_median"] = ours["update_ms_median"]
        out["priorlab_update_ms_untuned_environment"] = runs["untuned"]["update_ms"]
        out["priorlab_environment"] = ours["environment"]
        out["priorlab_command"] = " ".join(cmd)
        out["ratio_to_reference"] = ours["update_ms"] / out["reference_update_ms"]  # the target: at most 0.25
        if "reference_untuned_ms" in out:
            out["ratio_to_untuned_reference"] = ours["update_ms"] / out["reference_untuned_ms"]
        out["priorlab_gflops"] = out["update_gflop"] / (ours["update_ms"] / 1e3)
        out["fraction_of_matmul_rate"] = out["priorlab_gflops"] / out["matmul_gflops"]
        if bf16:
            out["priorlab_bf16_update_ms"] = runs["bf16"]["update_ms"]
            out["priorlab_bf16_command"] = " ".join(bf16_cmd)
            out["ratio_bf16_to_reference"] = runs["bf16"]["update_ms"] / out["reference_update_ms"]
            if "reference_bf16_update_ms" in out:
                out["ratio_bf16_to_bf16_reference"] = runs["bf16"]["update_ms"] / out["reference_bf16_update_ms"]
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            if k == "reference_configurations":
                for r in v:
                    print("  %-70s %8.1f ms  %s" % (" ".join("%s=%s" % (a, r["config"][a]) for a in AXES), r["update_ms"],
                                                   describe_kernel_path(r["kernel_path"])))
                continue
            if k == "skipped":
                for r in v:
                    print("  %-70s skipped: %s" % (" ".join("%s=%s" % item for item in r["config"].items()), r["reason"]))
                continue
            if k == "reference_best_kernel_path":
                print(f"{k:40s} {describe_kernel_path(v)}")
                continue
            print(f"{k:40s} {v:.3f}" if isinstance(v, float) else f"{k:40s} {v}")


if __name__ == "__main__":
    main()
