// priorlab report: results tables, training curves and the results site from run folders.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <tuple>

#include "cli/cli.h"
#include "core/docs.h"
#include "reporting/report.h"
#include "reporting/report_site.h"
#include "search/search.h"

namespace priorlab::cli {

// Long only as a list: the options and help text, then a callback that hands them to
// reporting/report.h and reporting/report_site.h.
void add_report_command(CLI::App& app, Host&) {
  auto* cmd = app.add_subcommand(
      "report",
      "Results tables (and training curves) from run folders, with the paper's numbers beside ours");
  struct Options {
    std::vector<std::string> dirs;
    std::string format = "markdown", plots_dir, paper_file, output, curve = "success", site_dir,
                score = "success_rate", layout_file;
    double smooth_steps = 3000;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("dirs", o->dirs, "Run folders or folders holding them")->required();
  cmd->add_option(
         "--format", o->format,
         "markdown, latex, csv, json, or scores: rliable's runs x tasks matrix per method as JSON, and with "
         "--output FILE.json also FILE.csv")
      ->check(CLI::IsMember({"markdown", "latex", "csv", "json", "scores"}));
  cmd->add_option("--score", o->score,
                  "The score of --format scores: success_rate (0..1, the test success) or return_mean")
      ->check(CLI::IsMember({"success_rate", "return_mean"}));
  cmd->add_option("--plots", o->plots_dir,
                  "Write training curves per task (PNG and SVG) into this folder: curves_TASK, and from "
                  "updates.csv kl_TASK (KL to the prior) and multiplier_TASK (lambda or temperature)");
  cmd->add_option("--smooth-steps", o->smooth_steps, "EMA span of the curves in environment steps");
  cmd->add_option("--curve", o->curve, "success (rolling success rate) or return")
      ->check(CLI::IsMember({"success", "return"}));
  cmd->add_option("--paper", o->paper_file, "paper_results.json (default: the shared reference copy)");
  cmd->add_option(
      "--site", o->site_dir,
      "Write the results site into this folder (docs/results): README.md with Tables 2-5 in the "
      "paper's layout, Figs. 4-7, sample efficiency against SAC, probability of improvement, IQM, "
      "diagnostics, the runs' speed and CPU-hours, and results.json");
  cmd->add_option("--layout", o->layout_file,
                  "The results site's layout: its tasks, tables, rows, figures, claims and colours "
                  "(schemas/site_layout.schema.json; default: PRIORLAB_SITE_LAYOUT, else the paper's, "
                  "experiments/paper/site.layout.json, installed as share/priorlab/paper_site.json)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--output,-o", o->output, "Write the table to this file instead of stdout");
  cmd->callback([o] {
    // The layout (the paper's unless --layout) names the tables the paper's numbers come from; it
    // is checked before anything is written, so that a mistake in it is the whole message.
    json layout;
    std::string layout_origin;
    std::tie(layout, layout_origin) = load_site_layout(o->layout_file);
    const SiteLayout site_layout = parse_site_layout(layout, layout_origin);
    auto runs = find_runs(o->dirs);
    // A results site may be drawn before any run is recorded (every cell "not run").
    if (runs.empty() && o->site_dir.empty()) throw UserError("no run folders under " + o->dirs.front());
    if (o->format == "scores") {
      json scores = score_matrices(runs, o->score);
      if (o->output.empty()) {
        std::cout << scores.dump(2) << "\n";
      } else {
        std::filesystem::path json_file = o->output, csv_file = o->output;
        csv_file.replace_extension(".csv");
        if (json_file == csv_file)
          throw UserError("--output " + o->output + ": name the JSON file (scores.json)");
        write_text_file(json_file.string(), scores.dump(2) + "\n");
        write_text_file(csv_file.string(), score_matrices_csv(scores));
        std::fprintf(stderr, "wrote %s and %s\n", json_file.c_str(), csv_file.c_str());
      }
    } else {
      json report = build_report(runs, load_paper_results(o->paper_file), site_layout);
      std::string text = render_report(report, o->format);
      // A folder's adaptive searches (sweep.search): each study's trials, best and importances,
      // from the snapshot its last step wrote (no Optuna needed to read it).
      std::vector<json> studies;
      for (const auto& d : o->dirs)
        for (auto& s : search_snapshots(d)) studies.push_back(std::move(s));
      if (!studies.empty() && o->format == "json") {
        json doc = json::parse(text);
        doc["searches"] = studies;
        text = doc.dump(2) + "\n";
      } else if (o->format == "markdown") {
        std::vector<std::string> figures;
        for (const auto& s : studies) text += "\n" + render_search(s, o->plots_dir, &figures);
        for (const auto& f : figures) std::fprintf(stderr, "wrote %s\n", f.c_str());
      }
      if (o->output.empty())
        std::cout << text;
      else
        write_text_file(o->output, text);
    }
    if (!o->plots_dir.empty())
      for (const auto& f : write_plots(runs, o->plots_dir, o->smooth_steps, o->curve, site_layout.colours))
        std::fprintf(stderr, "wrote %s\n", f.c_str());
    if (o->site_dir.empty()) return;
    SiteOptions site;
    site.layout = layout;
    site.layout_origin = layout_origin;
    site.dir = o->site_dir;
    site.smooth_steps = o->smooth_steps;
    site.command = "priorlab report";
    for (const auto& d : o->dirs) {
      site.command += " " + d;
      site.stage_record_dirs.push_back((std::filesystem::path(d) / "stages").string());
      site.notes_files.push_back((std::filesystem::path(d) / "notes.md").string());
      // tools/probe_priors' probes, one per task, in a fixed order.
      std::error_code ec;
      std::vector<std::string> probes;
      const std::filesystem::path priors = std::filesystem::path(d) / "priors";
      if (std::filesystem::is_directory(priors, ec))
        for (const auto& e : std::filesystem::directory_iterator(priors))
          if (e.path().extension() == ".json") probes.push_back(e.path().string());
      std::sort(probes.begin(), probes.end());
      site.probe_files.insert(site.probe_files.end(), probes.begin(), probes.end());
    }
    site.command += " --site " + o->site_dir;
    site.appendix = results_site_appendix();
    json written = write_results_site(runs, load_paper_results(o->paper_file), site);
    std::fprintf(stderr, "wrote %s/README.md, results.json and %zu figure(s)\n", o->site_dir.c_str(),
                 written["figures"].size());
  });
}

}  // namespace priorlab::cli
