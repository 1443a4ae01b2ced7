// socnav: one executable, subcommands for maps, planning, crowds, rollouts and benchmarks.
#include <algorithm>
#include <cstdio>
#include <iostream>

#include "apps/socnav/commands.h"
#include "core/config.h"
#include "core/error.h"

namespace socnav::cli {

void AddConfigArgs(CLI::App* cmd, ConfigArgs* args) {
  cmd->add_option("--config", args->config_path, "YAML config file (default: built-in defaults)")
      ->check(CLI::ExistingFile);
  cmd->add_option("overrides", args->overrides, "config overrides, key.sub=value");
}

void ParsePoint(const std::string& option, const std::string& text, double* x, double* y) {
  char* end = nullptr;
  *x = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != ',') throw UsageError(option + ": expected X,Y, got '" + text + "'");
  const char* second = end + 1;
  *y = std::strtod(second, &end);
  if (end == second || *end != '\0') throw UsageError(option + ": expected X,Y, got '" + text + "'");
}

}  // namespace socnav::cli

int main(int argc, char** argv) {
  using namespace socnav;
  CLI::App app{"socnav: a batched engine for social-navigation training and evaluation"};
  app.require_subcommand(1);
  cli::Runner run;
  cli::AddMapsCommands(app, &run);
  cli::AddPlanCommand(app, &run);
  cli::AddBenchCommands(app, &run);
  cli::AddCrowdCommand(app, &run);
  cli::AddRolloutCommand(app, &run);
  cli::AddEvalCommand(app, &run);
  cli::AddRenderEpisodeCommand(app, &run);
  // An unknown first word gets a suggestion rather than CLI11's generic message.
  if (argc > 1 && argv[1][0] != '-') {
    std::vector<std::string> names;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) names.push_back(sub->get_name());
    if (std::find(names.begin(), names.end(), argv[1]) == names.end()) {
      const std::string near = NearestKey(argv[1], names);
      std::fprintf(stderr, "socnav: error: unknown command '%s'%s; see socnav --help\n", argv[1],
                   near.empty() ? "" : (" (did you mean '" + near + "'?)").c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  try {
    return run ? run() : 2;
  } catch (const Error& e) {
    std::fprintf(stderr, "socnav: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "socnav: internal error: %s\n", e.what());
    return 1;
  }
}
