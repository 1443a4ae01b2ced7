// `socnav report <eval-dir|run-dir>… --out report.html`: one self-contained page of where and
// why planners failed (engine/report.h).
#include <chrono>
#include <cstdio>

#include "apps/socnav/commands.h"
#include "core/files.h"
#include "engine/report.h"

namespace socnav::cli {
namespace {

struct ReportArgs {
  std::vector<std::string> dirs;
  std::string out = "report.html";
  ReportOptions options;
};

int RunReport(ReportArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  for (const auto& d : args.dirs) args.options.dirs.emplace_back(d);
  const std::string html = BuildReport(args.options);
  WriteFileAtomic(args.out, html);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("report: %s (%.1f MB, %zu folders, %.1f s)\n", args.out.c_str(),
              double(html.size()) / 1e6, args.dirs.size(), s);
  return 0;
}

}  // namespace

void AddReportCommand(CLI::App& root, Runner* run) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = root.add_subcommand(
      "report", "an HTML report of eval folders (side by side) and training runs");
  cmd->add_option("dirs", args->dirs, "eval folders (socnav eval --out) and training run folders")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", args->out, "the page to write (default report.html)");
  cmd->add_option("--examples", args->options.examples_per_kind,
                  "animated episodes per failure kind and planner (default 2)")
      ->check(CLI::Range(0, 50));
  cmd->add_option("--every", args->options.every, "animate every N-th step (default 2)")
      ->check(CLI::Range(1, 100));
  cmd->add_option("--px", args->options.px_per_cell, "animation pixels per map cell (default 2)")
      ->check(CLI::Range(1, 16));
  cmd->add_option("--maps", args->options.maps_dir,
                  "iGibson maps folder (default: the one each run used)");
  cmd->callback([args, run] { *run = [args] { return RunReport(*args); }; });
}

}  // namespace socnav::cli
