// `socnav checkpoint info` (learner/checkpoint_info.h): what a checkpoint holds, read through
// the learner's and the policy's own loading.
#include "learner/checkpoint_info.h"

#include "core/error.h"
#include "core/files.h"
#include "learner/checkpoint_format.h"
#include "learner/sac.h"

namespace socnav {

nlohmann::json CheckpointInfo(const std::filesystem::path& path) {
  const std::string data = ReadFile(path);
  const ParsedCheckpoint p = ParseCheckpoint(data, path.string());
  const std::string kind = p.header["kind"].as<std::string>("");
  if (kind != kLearnerKind && kind != kPolicyKind)
    throw InputError(path.string(), "unknown checkpoint kind '" + kind + "'");
  nlohmann::json j;
  j["file"] = path.string();
  j["bytes"] = data.size();
  j["kind"] = kind;
  j["format"] = kCkptVersion;
  j["encoder"] = p.config.encoder;
  j["map_cells"] = p.spec.map_cells;
  j["vector_size"] = p.spec.vector_size;
  j["hidden"] = p.config.hidden;
  j["architecture_digest"] = DigestHex(EmitFlow(ArchitectureNode(p.config, p.spec)));
  j["config_digest"] = DigestHex(EmitFlow(p.header["config"]));
  nlohmann::json counters = nlohmann::json::object();
  for (const auto& kv : p.header["counters"])
    counters[kv.first.as<std::string>()] = kv.second.as<int64_t>();
  j["counters"] = counters;
  j["env_steps"] = counters.value("env_steps", int64_t(0));
  j["updates"] = p.header["updates"].as<int64_t>(0);
  j["world_size"] = counters.value("world_size", int64_t(1));
  const std::unique_ptr<SacPolicy> policy = SacPolicy::FromCheckpoint(path, "cpu");
  j["policy_sha256"] = policy->ParamsSha256();
  nlohmann::json sizes;
  sizes["policy"] = policy->num_parameters();  // encoder and actor
  if (kind == kPolicyKind) {
    j["params_sha256"] = j["policy_sha256"];
  } else {
    SacConfig c = p.config;
    c.device = "cpu";
    SacLearner learner(c, p.spec);
    learner.LoadFromString(data, path.string());
    j["params_sha256"] = learner.ParamsSha256();
    sizes["learner"] = learner.num_parameters();  // encoder, actor and critics (no targets)
  }
  j["parameters"] = sizes;
  return j;
}

}  // namespace socnav
