// priorlab demos inspect|collect|evaluate: demonstration files and the demonstrators.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include "cli/cli.h"
#include "priorlab/demo_file.h"
#include "priorlab/demonstrator.h"
#include "stages/demos.h"
#include "stages/scene_trace.h"
#include "stages/stage.h"

namespace priorlab::cli {

// Long only as a list: the subcommands' options and help text, then callbacks that hand them to
// stages/demos.h.
void add_demos_command(CLI::App& app, Host& host) {
  auto* demos = app.add_subcommand("demos", "Demonstration files");
  demos->require_subcommand(1);
  struct Options {
    std::string file, env_name, env_config, demonstrator, demonstrator_config, split = "train", scene_trace;
    CollectOptions collect;
    int episodes = 0;
    bool json = false;
  };
  auto o = std::make_shared<Options>();

  auto* inspect =
      demos->add_subcommand("inspect", "Counts, lengths and action histograms of a demonstration file");
  inspect->add_option("file", o->file, "HDF5 file")->required();
  inspect->add_flag("--json", o->json, "JSON output");
  inspect->callback([o] {
    json summary = inspect_demos(o->file);
    if (o->json)
      std::cout << summary.dump(2) << "\n";
    else
      std::cout << format_demo_summary(summary);
  });

  auto* collect = demos->add_subcommand(
      "collect",
      "Drive a demonstrator and keep its successful episodes in an HDF5 file (resumes a partial file)");
  collect->add_option("--env", o->env_name, "Environment name")->required();
  collect->add_option("--config", o->env_config, "Environment config as JSON");
  collect->add_option("--demonstrator", o->demonstrator, "Demonstrator name")->required();
  collect->add_option("--demonstrator-config", o->demonstrator_config, "Demonstrator config as JSON");
  collect->add_option("--count", o->collect.count, "Successful episodes to keep")->check(CLI::PositiveNumber);
  collect->add_option("--max-attempts", o->collect.max_attempts, "Give up after this many episodes")
      ->check(CLI::PositiveNumber);
  collect->add_option("--seed", o->collect.seed, "Seed of the episodes");
  collect->add_option("--split", o->split, "train or test flows")->check(CLI::IsMember({"train", "test"}));
  collect->add_option("--out", o->file, "HDF5 file to write")->required();
  collect->add_flag("--keep-all", o->collect.keep_all,
                    "Keep every finished episode, not only successful ones");
  collect->add_option(
      "--scene-trace", o->scene_trace,
      "Also write FILE, a CSV of every kept episode's steps, labelled with its index in the file "
      "(as demos evaluate --scene-trace)");

  auto* evaluate = demos->add_subcommand(
      "evaluate", "Success rate and duration of a demonstrator on every flow of a split");
  evaluate->add_option("--env", o->env_name, "Environment name")->required();
  evaluate->add_option("--config", o->env_config, "Environment config as JSON");
  evaluate->add_option("--demonstrator", o->demonstrator, "Demonstrator name")->required();
  evaluate->add_option("--demonstrator-config", o->demonstrator_config, "Demonstrator config as JSON");
  evaluate->add_option("--split", o->split, "train or test flows")->check(CLI::IsMember({"train", "test"}));
  evaluate->add_option("--episodes", o->episodes, "Episodes (default: one per flow of the split)");
  evaluate->add_option("--seed", o->collect.seed, "Seed of the episodes");
  evaluate->add_flag("--json", o->json, "JSON output with every episode");
  evaluate->add_option("--scene-trace", o->scene_trace,
                       "Also write FILE, a CSV of every step: the ego's place, speed and command, and the "
                       "vehicle ahead of it on its path (gap, speed, time to collision)");

  // Both drive the demonstrator in the environment, as the demos stage does.
  auto drive = [o, &host](bool collecting) {
    PluginRegistry& registry = host.plugins();
    install_stop_handlers(/*on_own_thread=*/true);
    StageLog log;
    Context ctx;
    ctx.seed = mix_seed(o->collect.seed, seeds::demos);
    ctx.log = &log;
    auto env = registry.create_as<Environment>(ComponentKind::environment,
                                               block_from(o->env_name, o->env_config, "--config"), ctx);
    ctx.env_spec = &env->spec();
    auto demonstrator = registry.create_as<Demonstrator>(
        ComponentKind::demonstrator,
        block_from(o->demonstrator, o->demonstrator_config, "--demonstrator-config"), ctx);
    Split split = o->split == "test" ? Split::test : Split::train;
    if (collecting) {
      o->collect.split = split;
      std::optional<SceneTrace> trace;
      if (!o->scene_trace.empty()) trace.emplace(o->scene_trace);
      json r = collect_demonstrations(*env, *demonstrator, o->demonstrator, o->file, o->collect, &log,
                                      nullptr, trace ? &*trace : nullptr);
      std::printf("%s: %d demonstration(s) kept of %ld attempt(s)\n", o->file.c_str(),
                  r["episodes"].get<int>(), r["attempts"].get<long>());
      if (stop_level() > 0)
        host.exit_code = kStageInterrupted;
      else
        host.exit_code = r["episodes"].get<int>() >= o->collect.count ? 0 : 1;
      return;
    }
    std::optional<SceneTrace> trace;
    if (!o->scene_trace.empty()) trace.emplace(o->scene_trace);
    json r = evaluate_demonstrator(*env, *demonstrator, split, o->episodes, o->collect.seed,
                                   trace ? &*trace : nullptr);
    if (o->json) {
      std::cout << r.dump(2) << "\n";
      return;
    }
    const json& a = r["aggregate"];
    auto round2 = [](double v) { return format_number(std::round(v * 100) / 100); };
    const std::string duration =
        a["duration_mean_s"].is_null()
            ? "-"
            : round2(a["duration_mean_s"].get<double>()) + " +- " + round2(a["duration_sd_s"].get<double>());
    std::printf("%s on %s (%s flows): success %d/%d = %.1f%%, duration %s s, outcomes %s\n",
                o->demonstrator.c_str(), o->env_name.c_str(), o->split.c_str(), a["successes"].get<int>(),
                a["episodes"].get<int>(), 100.0 * a["success_rate"].get<double>(), duration.c_str(),
                a["outcomes"].dump().c_str());
  };
  collect->callback([drive] { drive(true); });
  evaluate->callback([drive] { drive(false); });
}

}  // namespace priorlab::cli
