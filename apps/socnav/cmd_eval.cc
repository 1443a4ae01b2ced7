// `socnav eval [config.yaml] [key=value ...] [--local L] [--global G] [--episodes N]
// [--peds 3,5,...] [--modes coop,uncoop] [--scenes a,b,...] [--out DIR] [--trajectories]
// [--force]`: the evaluation protocol (engine/eval.h). Flags override the config file.
#include <csignal>
#include <cstdio>

#include "apps/socnav/commands.h"
#include "core/error.h"
#include "engine/eval.h"

namespace socnav::cli {
namespace {

struct EvalArgs {
  std::string config_path;              // --config
  std::vector<std::string> positional;  // [config.yaml] then key=value overrides
  std::string local, global, peds, modes, scenes, out;
  int episodes = -1, envs = -1, threads = -1;
  int64_t stop_after = -1;
  bool trajectories = false, force = false, quiet = false;
};

std::vector<std::string> SplitList(const std::string& option, const std::string& text) {
  std::vector<std::string> items;
  std::string cur;
  for (char c : text + ",") {
    if (c != ',') {
      cur += c;
      continue;
    }
    if (cur.empty()) throw UsageError(option + ": empty item in '" + text + "'");
    items.push_back(cur);
    cur.clear();
  }
  return items;
}

// "3,5,7" or "3..10" (inclusive), or both mixed: "3..5,8".
std::vector<int> ParsePeds(const std::string& text) {
  std::vector<int> peds;
  auto to_int = [&](const std::string& s) {
    size_t used = 0;
    int v = -1;
    try {
      v = std::stoi(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size() || v < 0 || v > 62)
      throw UsageError("--peds: expected counts 0..62 as a list (3,5,7) or range (3..10), got '" +
                       text + "'");
    return v;
  };
  for (const std::string& item : SplitList("--peds", text)) {
    const size_t dots = item.find("..");
    if (dots == std::string::npos) {
      peds.push_back(to_int(item));
      continue;
    }
    const int lo = to_int(item.substr(0, dots)), hi = to_int(item.substr(dots + 2));
    if (lo > hi) throw UsageError("--peds: empty range '" + item + "'");
    for (int p = lo; p <= hi; ++p) peds.push_back(p);
  }
  return peds;
}

std::string SafeName(std::string s) {
  // "sac:runs/x/best.pt" -> "sac-best.pt": a folder name without separators.
  const size_t slash = s.find_last_of('/');
  const size_t colon = s.find(':');
  if (colon != std::string::npos && slash != std::string::npos && slash > colon)
    s = s.substr(0, colon) + "-" + s.substr(slash + 1);
  for (char& c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) c = '-';
  return s;
}

int RunEvalCommand(const EvalArgs& args) {
  std::string config_path = args.config_path;
  std::vector<std::string> overrides;
  SplitConfigArgs("eval", args.positional, &config_path, &overrides);
  if (!config_path.empty() && !std::filesystem::is_regular_file(config_path))
    throw MissingFileError(config_path, "no such config file");
  YAML::Node root = LoadYamlTree(config_path, overrides);
  if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError("config: the top level must be a map of sections");
  RefuseKeysEvalSets(root);
  // Flags win over the file and over key=value overrides.
  if (!args.local.empty()) root["eval"]["local"] = args.local;
  if (!args.global.empty()) root["global"]["planner"] = args.global;
  if (args.episodes >= 0) root["eval"]["episodes"] = args.episodes;
  if (!args.peds.empty()) root["eval"]["peds"] = ParsePeds(args.peds);
  if (!args.modes.empty()) root["eval"]["modes"] = SplitList("--modes", args.modes);
  if (!args.scenes.empty()) root["eval"]["scenes"] = SplitList("--scenes", args.scenes);
  if (args.envs >= 0) root["eval"]["num_envs"] = args.envs;
  if (args.threads >= 0) root["eval"]["threads"] = args.threads;
  if (args.trajectories) root["eval"]["trajectories"] = true;
  ApplyLocalPolicySensor(root);
  const EvalRunConfig config = ConfigFromYaml<EvalRunConfig>(root);

  EvalOptions options;
  options.out_dir = args.out.empty()
                        ? std::filesystem::path("runs") /
                              ("eval-" + SafeName(config.eval.local) + "-" + config.global.planner)
                        : std::filesystem::path(args.out);
  options.force = args.force;
  options.progress = !args.quiet;
  options.stop_after = args.stop_after;
  const StopSignals signals;
  options.stop = signals.flag();
  const EvalResult result = RunEval(config, options);

  if (!result.complete) {
    std::fprintf(
        stderr,
        "eval: %s: %lld of %lld episodes saved in %s; run the same command again to resume\n",
        signals.Describe(), (long long)result.done, (long long)result.total,
        (options.out_dir / "episodes.partial.jsonl").string().c_str());
    return signals.ExitStatus();
  }
  std::fprintf(stderr, "eval: wrote %s/{config.yaml,episodes.csv,summary.json,table.md%s}\n",
               options.out_dir.string().c_str(),
               config.eval.trajectories ? ",trajectories.h5" : "");
  std::printf("%s", result.table_md.c_str());
  return 0;
}

}  // namespace

void AddEvalCommand(CLI::App& root, Runner* run) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = root.add_subcommand(
      "eval", "evaluate a local + global planner on the fixed episode list (Table I layout)");
  cmd->add_option(
      "args", args->positional,
      "[config.yaml] then key.sub=value overrides (e.g. configs/eval/table1.yaml eval.episodes=5)");
  AddConfigFileOption(cmd, &args->config_path);
  cmd->add_option("--local", args->local,
                  "local planner: straight, random, dwa, sac:<checkpoint> (the mean action), "
                  "sac-sample:<checkpoint> (sampled actions), yield:<any of these> (with a "
                  "yielding recovery from stalls)");
  cmd->add_option("--global", args->global, "global planner: none, astar, ppp");
  cmd->add_option("--episodes", args->episodes, "episodes per scene, pedestrian count and mode");
  cmd->add_option("--peds", args->peds, "pedestrian counts: 3,5,7 or 3..10");
  cmd->add_option("--modes", args->modes, "coop, uncoop or coop,uncoop");
  cmd->add_option("--scenes", args->scenes,
                  "maps to evaluate instead of the split (comma-separated)");
  cmd->add_option("--out", args->out, "output folder (default runs/eval-<local>-<global>)");
  cmd->add_option("--envs", args->envs, "env slots run together (results do not depend on it)");
  cmd->add_option("--threads", args->threads, "threads for the env step, 0 = all cores");
  // A repeated option takes its last value, so a command can be extended by appending flags.
  for (const char* o : {"--local", "--global", "--episodes", "--peds", "--modes", "--scenes",
                        "--out", "--envs", "--threads"})
    cmd->get_option(o)->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  cmd->add_flag("--trajectories", args->trajectories, "also write trajectories.h5");
  cmd->add_flag("--force", args->force, "overwrite a finished run or a run of another config");
  cmd->add_flag("--quiet", args->quiet, "no progress on stderr");
  // For tests: stop cleanly after this many episodes, as an interruption would.
  cmd->add_option("--stop-after", args->stop_after)->group("");
  cmd->callback([args, run] { *run = [args] { return RunEvalCommand(*args); }; });
}

}  // namespace socnav::cli
