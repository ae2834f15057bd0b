// priorlab bench env|update|prior: throughput figures for docs and benchmarks.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "bench/bench.h"
#include "cli/cli.h"
#include "core/kernels.h"

namespace priorlab::cli {

// Long only as a list: each subcommand's options and help text, then its callback, which hands
// the parsed options to bench.h.
void add_bench_command(CLI::App& app, Host& host) {
  auto* bench = app.add_subcommand("bench", "Throughput figures");
  bench->require_subcommand(1);
  struct Options {
    std::string env_name, env_config, agent_name, agent_config, regulariser, prior_name, prior_config;
    long steps = 20000, max_warmup = 100000;
    int updates = 20, threads = 1;
    long length = 150, frames = 6600;
    std::string demos, kernels, encoder_backend, byte_patches;
    std::uint64_t seed = 0;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  // The compute settings a manifest's runs take (docs/portability.md); unset, the environment's
  // PRIORLAB_ENCODER_BACKEND and PRIORLAB_BYTE_PATCHES (torch_common reads them) and kernel caps
  // stand. Applied before the torch plugins load; the figures say what ran under "kernel_path".
  auto compute_options = [o](CLI::App* cmd) {
    cmd->add_option("--kernels", o->kernels,
                    "native or portable (the AVX2 kernels every machine has), as a manifest's kernels")
        ->check(CLI::IsMember({"native", "portable"}));
    cmd->add_option("--encoder-backend", o->encoder_backend,
                    "onednn or torch, as a manifest's encoder_backend")
        ->check(CLI::IsMember({"onednn", "torch"}));
    cmd->add_option("--byte-patches", o->byte_patches, "vectorised or scalar, as a manifest's byte_patches")
        ->check(CLI::IsMember({"vectorised", "scalar"}));
  };
  auto apply_compute = [o] {
    if (o->kernels.empty() && o->encoder_backend.empty() && o->byte_patches.empty()) return;
    ComputeSettings s;
    if (!o->kernels.empty()) s.kernels = o->kernels;
    const char* backend = std::getenv("PRIORLAB_ENCODER_BACKEND");
    const char* patches = std::getenv("PRIORLAB_BYTE_PATCHES");
    s.encoder_backend = !o->encoder_backend.empty() ? o->encoder_backend
                        : backend && *backend       ? backend
                                                    : s.encoder_backend;
    s.byte_patches = !o->byte_patches.empty() ? o->byte_patches
                     : patches && *patches    ? patches
                                              : s.byte_patches;
    apply_compute_settings(s);
  };
  auto* env =
      bench->add_subcommand("env", "Environment steps per second with random actions, observations built");
  env->add_option("--env", o->env_name, "Environment name")->required();
  env->add_option("--config", o->env_config, "Environment config as JSON");
  env->add_option("--steps", o->steps, "Steps to time")->check(CLI::PositiveNumber);
  env->add_option("--seed", o->seed, "Seed");
  env->add_flag("--json", o->json, "JSON output");
  env->callback([o, &host] {
    print_fields(
        bench_env(host.plugins(), block_from(o->env_name, o->env_config, "--config"), o->steps, o->seed),
        o->json);
  });

  auto* update = bench->add_subcommand("update", "Milliseconds per gradient update of an agent");
  update->add_option("--agent", o->agent_name, "Agent name")->required();
  update->add_option("--agent-config", o->agent_config, "Agent config as JSON");
  update->add_option("--regulariser", o->regulariser, "Regulariser name (sets the agent's regulariser)");
  update->add_option("--prior", o->prior_name,
                     "Prior name: a prior of this kind, fitted on two short episodes of random driving, is "
                     "given to the agent");
  update->add_option("--prior-config", o->prior_config,
                     "Prior config as JSON (as a manifest's prior block, less the name)");
  update->add_option("--env", o->env_name,
                     "Environment whose observations fill the agent (default left_turn, else pendulum)");
  update->add_option("--config", o->env_config, "Environment config as JSON");
  update->add_option("--updates", o->updates, "Updates to time")->check(CLI::PositiveNumber);
  update->add_option("--threads", o->threads, "Torch threads")->check(CLI::PositiveNumber);
  update->add_option("--max-warmup", o->max_warmup,
                     "Give up when no update came after this many transitions");
  update->add_option("--seed", o->seed, "Seed");
  update->add_flag("--json", o->json, "JSON output");
  compute_options(update);
  update->footer(
      "The torch plugins' image encoder runs on oneDNN unless --encoder-backend torch (or "
      "PRIORLAB_ENCODER_BACKEND=torch, torch_common's variable) is given, and its first layer's patches from "
      "bytes take AVX-512 kernels where the CPU has them unless --byte-patches scalar (the same bits); "
      "--kernels portable caps oneDNN, ATen and OpenBLAS to their AVX2 kernels. The figures give the kernels "
      "that ran under \"kernel_path\" and the kernel and allocator variables (PRIORLAB_*, OMP_*, OPENBLAS_*, "
      "MALLOC_*, DNNL_*, ATEN_*, ...) the process had under \"environment\". The floor (torch agents): every "
      "matmul the image encoders ran in the timed updates, by shape, each timed alone (hot, on these "
      "threads) by "
      "the best of the primitive as the update runs it, a plain row-major oneDNN matmul and OpenBLAS; its "
      "sum per "
      "update is floor_ms, and ratio_to_floor is update_ms over it (docs/agents.md, \"The floor\").");
  update->callback([o, &host, apply_compute] {
    apply_compute();
    PluginRegistry& registry = host.plugins();
    json agent = block_from(o->agent_name, o->agent_config, "--agent-config");
    if (!o->regulariser.empty()) agent["regulariser"] = o->regulariser;
    std::string env_name = o->env_name;
    if (env_name.empty())
      env_name = registry.find(ComponentKind::environment, "left_turn") ? "left_turn" : "pendulum";
    json prior =
        o->prior_name.empty() ? json(nullptr) : block_from(o->prior_name, o->prior_config, "--prior-config");
    json figures = bench_update(registry, block_from(env_name, o->env_config, "--config"), agent, prior,
                                o->updates, o->seed, o->threads, o->max_warmup);
    if (o->json || !figures.contains("floor")) {
      print_fields(figures, o->json);
      return;
    }
    // Text: the figures, then the floor's matmuls one per line.
    json floor = figures["floor"];
    figures.erase("floor");
    print_fields(figures, false);
    std::printf("floor: %.2f ms (%.3f GFLOP at %.0f GFLOP/s), the matmuls inside the update %.2f ms\n",
                floor["floor_ms"].get<double>(), floor["gflop_per_update"].get<double>(),
                floor["best_gflops"].get<double>(), floor["matmul_ms_in_update"].get<double>());
    std::printf("  %-9s %-16s %6s %6s %6s %-8s %6s %9s %9s  %s\n", "library", "pass", "m", "k", "n", "layout",
                "calls", "in update", "alone", "best by");
    for (const auto& m : floor["shapes"]) {
      double alone = 1e30;
      for (const auto& [name, ms] : m["ms_per_call_alone"].items()) alone = std::min(alone, ms.get<double>());
      std::printf("  %-9s %-16s %6lld %6lld %6lld %-8s %6.2f %7.3fms %7.3fms  %s\n",
                  m["library"].get<std::string>().c_str(), m["pass"].get<std::string>().c_str(),
                  static_cast<long long>(m["m"].get<std::int64_t>()),
                  static_cast<long long>(m["k"].get<std::int64_t>()),
                  static_cast<long long>(m["n"].get<std::int64_t>()), m["layout"].get<std::string>().c_str(),
                  m["per_update"].get<double>(), m["ms_per_call_in_update"].get<double>(), alone,
                  m["best"].get<std::string>().c_str());
    }
  });

  auto* prior = bench->add_subcommand("prior", "Seconds per epoch and member of a prior's fit");
  prior->add_option("--prior", o->prior_name, "Prior name (default ensemble)");
  prior->add_option("--prior-config", o->prior_config,
                    "Prior config as JSON (as a manifest's prior block, less the name), over the prior's own "
                    "quick-fit settings (its schema's x-priorlab-bench)");
  prior->add_option("--demos", o->demos, "Demonstration file to fit on (default: random driving in --env)")
      ->check(CLI::ExistingFile);
  prior
      ->add_option("--frames", o->frames,
                   "Frames of random driving to fit on (default 6600, about the paper's 40 "
                   "demonstrations; 10% of the episodes are held out)")
      ->check(CLI::PositiveNumber);
  prior->add_option("--length", o->length, "Steps per episode of random driving, at most (default 150)")
      ->check(CLI::PositiveNumber);
  prior->add_option("--env", o->env_name,
                    "Environment of the demonstrations (default left_turn, else pendulum)");
  prior->add_option("--config", o->env_config, "Environment config as JSON");
  prior->add_option("--threads", o->threads, "Torch threads")->check(CLI::PositiveNumber);
  prior->add_option("--seed", o->seed, "Seed");
  prior->add_flag("--json", o->json, "JSON output");
  compute_options(prior);
  prior->footer(
      "The figure is the fit's wall time over the units of work the prior reports (member_epochs in its "
      "fit report), as the prior stage would spend it: "
      "loading the file, the epochs and each epoch's held-out NLL. The frames' content does not change "
      "what a fit costs, so random driving stands in for demonstrations unless --demos is given.");
  prior->callback([o, &host, apply_compute] {
    apply_compute();
    PluginRegistry& registry = host.plugins();
    std::string env_name = o->env_name;
    if (env_name.empty())
      env_name = registry.find(ComponentKind::environment, "left_turn") ? "left_turn" : "pendulum";
    json block =
        block_from(o->prior_name.empty() ? "ensemble" : o->prior_name, o->prior_config, "--prior-config");
    print_fields(bench_prior(registry, block_from(env_name, o->env_config, "--config"), block, o->demos,
                             o->frames, o->length, o->seed, o->threads),
                 o->json);
  });
}

}  // namespace priorlab::cli
