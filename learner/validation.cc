// Validation of a training run (learner/validation.h): the `socnav eval` code path on the val
// split.
#include "learner/validation.h"

#include "core/error.h"
#include "engine/eval.h"
#include "learner/sac_planner.h"

namespace socnav {
namespace fs = std::filesystem;

nlohmann::json ValidateCheckpoint(const TrainConfig& config, const fs::path& checkpoint,
                                  const fs::path& out_dir) {
  return ValidateLocalPlanner(config, "sac:" + checkpoint.string(), out_dir);
}

nlohmann::json ValidateLocalPlanner(const TrainConfig& config, const std::string& local,
                                    const fs::path& out_dir) {
  RegisterSacLocalPolicy();
  EvalRunConfig ev;
  static_cast<WorldConfig&>(ev) = static_cast<const WorldConfig&>(config);
  ev.eval.scene_set = config.env.scenes;
  ev.eval.split = "val";
  ev.eval.peds = config.validation.peds;
  ev.eval.modes = config.validation.modes;
  ev.eval.episodes = config.validation.episodes;
  ev.eval.seed = config.validation.seed;
  ev.eval.local = local;
  ev.eval.num_envs = config.validation.num_envs;
  ev.eval.threads = config.env.threads;
  ev.global = config.global;  // ResolveEvalConfig switches it to eval mode
  ev.dwa = config.dwa;
  EvalOptions options;
  options.out_dir = out_dir;
  options.force = true;
  options.progress = false;
  const EvalResult r = RunEval(ev, options);
  if (!r.complete) throw Error("validation stopped before its end");
  return r.summary;
}

}  // namespace socnav
