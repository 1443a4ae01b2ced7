#include "learner/train_config.h"

#include <algorithm>
#include <filesystem>
#include <thread>

#include "core/error.h"
#include "envs/map_loaders.h"
#include "envs/scenes.h"

namespace socnav {
namespace fs = std::filesystem;

TrainConfig ResolveTrainConfig(const TrainConfig& input, const std::string& config_path) {
  TrainConfig c = input;
  if (c.train.name.empty())
    c.train.name = config_path.empty() ? "train" : fs::path(config_path).stem().string();
  // Plans apply as soon as they are ready and collection never waits; the synchronous mode
  // uses the fixed latency of evaluation instead, so that the run is reproducible.
  c.global.mode = c.train.synchronous ? "eval" : "train";
  c.env.split = "train";
  if (c.env.scenes == "auto")
    c.env.scenes = ResolveAutoSceneSet("train", ResolveMapsDir(c.maps.dir));
  // One thread budget (train.threads), shared by need: collection and the learner each get all
  // of it unless set explicitly. Each side sleeps while it waits for the other (the learner's
  // shard threads on a condition variable, the env threads after their parallel region), so
  // a learner-bound run (updates_per_step high) gives the learner every core and a
  // collection-bound one gives collection every core.
  int budget =
      c.train.threads > 0 ? c.train.threads : std::max(1, int(std::thread::hardware_concurrency()));
  // A data-parallel rank takes its share of the node's budget.
  const int local_ranks = DistEnvFromEnvironment().local_world_size;
  if (local_ranks > 1) budget = std::max(1, budget / local_ranks);
  if (c.learner.torch_threads == 0) c.learner.torch_threads = budget;
  if (c.env.threads == 0) c.env.threads = budget;
  const int used = std::max(c.env.threads, c.learner.torch_threads);
  if (c.train.threads > 0 && local_ranks == 1 && used > c.train.threads)
    throw ConfigError("config: env.threads (" + std::to_string(c.env.threads) +
                      ") and learner.torch_threads (" + std::to_string(c.learner.torch_threads) +
                      ") need " + std::to_string(used) + " threads, more than train.threads (" +
                      std::to_string(c.train.threads) + ")");
  CheckWorldConfig(c);
  if (c.train.collect.mean_action_fraction + c.train.collect.straight_fraction > 1.0)
    throw ConfigError(
        "config: train.collect.mean_action_fraction + train.collect.straight_fraction is above 1");
  ParseTakeoverMode(c.train.collect.teacher.mode, "train.collect.teacher.mode");
  const bool takeover_demos =
      c.train.collect.teacher.stall_steps > 0 && c.train.collect.mean_action_fraction > 0;
  const bool straight_demos =
      c.train.collect.demos == "teachers" && c.train.collect.straight_fraction > 0;
  if (c.learner.bc.weight > 0 && !takeover_demos && !straight_demos)
    throw ConfigError(
        "config: learner.bc.weight needs demonstrations: train.collect.teacher.stall_steps with "
        "train.collect.mean_action_fraction, or train.collect.demos=teachers with "
        "train.collect.straight_fraction");
  // Values configured once, elsewhere: the rays encoder sees what the sensor sees, and the
  // replay's "near a pedestrian" is the reward's avoidance radius.
  c.learner.rays.fov_deg = c.sensor.fov_deg;
  c.learner.rays.range_m = c.sensor.range_m;
  c.learner.rays.cell_m = c.sensor.map_resolution_m;
  c.replay.near_ped_m = c.reward.ped_avoidance_radius_m;
  if (c.validation.peds.empty()) throw ConfigError("config: validation.peds is empty");
  if (c.validation.modes.empty()) throw ConfigError("config: validation.modes is empty");
  return c;
}

namespace {

bool Operational(const std::string& key) {
  static const char* const kPrefixes[] = {
      "train.name",     "train.threads",         "train.budget_",      "train.log_interval",
      "checkpoint.",    "validation.num_envs",   "validation.threads", "dist.",
      "maps.",          "env.threads",           "env.seed",           "learner.seed",
      "learner.device", "learner.torch_threads", "replay.seed",        "replay.final_capacity",
      "global.threads", "global.queue_capacity"};
  for (const char* p : kPrefixes)
    if (key.rfind(p, 0) == 0) return true;
  return false;
}

}  // namespace

std::vector<std::string> ProtocolDifferences(const TrainConfig& config) {
  const auto ours = FlattenYaml(ConfigToYaml(config));
  const auto protocol = FlattenYaml(ConfigToYaml(TrainConfig{}));
  std::vector<std::string> out;
  for (const auto& [key, value] : ours) {
    if (Operational(key)) continue;
    const auto it = protocol.find(key);
    const std::string theirs = it == protocol.end() ? "(none)" : it->second;
    if (theirs != value) out.push_back(key + ": " + value + " (protocol: " + theirs + ")");
  }
  return out;
}

std::string RunConfigYaml(const TrainConfig& config) {
  const std::vector<std::string> diff = ProtocolDifferences(config);
  std::string text = "# The resolved config of this run. ";
  if (diff.empty()) {
    text += "It keeps the protocol's values.\n";
  } else {
    text += "Where it differs from the protocol's values (operational keys left out):\n";
    for (const std::string& line : diff) text += "#   " + line + "\n";
  }
  return text + ConfigToYaml(config);
}

}  // namespace socnav
