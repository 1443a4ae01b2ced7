#include "envs/scenes.h"

#include <yaml-cpp/yaml.h>

#include <cmath>

#include "core/config.h"
#include "core/error.h"
#include "core/files.h"
#include "envs/generators.h"
#include "envs/map_loaders.h"

namespace socnav {

const std::vector<std::string>& SceneSet::Split(const std::string& split) const {
  if (split == "train") return train;
  if (split == "val" || split == "validation") return val;
  if (split == "test") return test;
  throw ConfigError("scene split '" + split + "' is not one of: train, val, test");
}

const std::vector<double>& SceneSet::SplitWeights(const std::string& split) const {
  if (split == "train") return train_weights;
  if (split == "val" || split == "validation") return val_weights;
  if (split == "test") return test_weights;
  throw ConfigError("scene split '" + split + "' is not one of: train, val, test");
}

namespace {

// One entry of a split: a map, a generator range, or a {scenes, weight} group.
void AddEntry(const std::string& p, const std::string& split, const YAML::Node& entry,
              std::vector<std::string>* maps, std::vector<double>* weights) {
  auto add_scalar = [&](const YAML::Node& m, std::vector<std::string>* out) {
    if (!m.IsScalar() || m.Scalar().empty())
      throw InputError(p, "split '" + split + "' has an entry that is not a map name");
    for (auto& name : ExpandGeneratorRange(m.as<std::string>())) out->push_back(name);
  };
  if (!entry.IsMap()) {
    add_scalar(entry, maps);
    weights->resize(maps->size(), 1.0);
    return;
  }
  for (const auto& kv : entry) {
    const std::string k = kv.first.as<std::string>();
    if (k != "scenes" && k != "weight")
      throw InputError(p, "split '" + split + "': unknown key '" + k +
                              "' in a group (a group has 'scenes' and 'weight')");
  }
  if (!entry["scenes"]) throw InputError(p, "split '" + split + "': a group needs 'scenes'");
  double weight = 1.0;
  if (entry["weight"]) {
    try {
      weight = entry["weight"].as<double>();
    } catch (const YAML::Exception&) {
      weight = -1;
    }
    if (!(weight > 0) || !std::isfinite(weight))
      throw InputError(p, "split '" + split + "': a group's weight must be a positive number");
  }
  std::vector<std::string> group;
  if (entry["scenes"].IsSequence())
    for (const auto& m : entry["scenes"]) add_scalar(m, &group);
  else
    add_scalar(entry["scenes"], &group);
  if (group.empty()) throw InputError(p, "split '" + split + "': a group with no scenes");
  for (auto& m : group) {
    maps->push_back(m);
    weights->push_back(weight / double(group.size()));
  }
}

}  // namespace

SceneSet LoadSceneSet(const std::filesystem::path& path) {
  const std::string p = path.string();
  YAML::Node root;
  try {
    root = YAML::Load(ReadFile(path));
  } catch (const YAML::Exception& e) {
    throw InputError(p, "invalid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw InputError(p, "a scene set must be a map with 'name' and 'splits'");
  for (const auto& kv : root) {
    const std::string k = kv.first.as<std::string>();
    if (k != "name" && k != "splits") {
      const std::string near = NearestKey(k, {"name", "splits"});
      throw InputError(
          p, "unknown key '" + k + "'" + (near.empty() ? "" : " (did you mean '" + near + "'?)"));
    }
  }
  if (!root["name"] || !root["name"].IsScalar()) throw InputError(p, "missing field 'name'");
  if (!root["splits"] || !root["splits"].IsMap())
    throw InputError(p, "missing field 'splits' (a map of split -> list of maps)");
  SceneSet set;
  set.name = root["name"].as<std::string>();
  for (const auto& kv : root["splits"]) {
    const std::string split = kv.first.as<std::string>();
    std::vector<std::string>* out = nullptr;
    std::vector<double>* weights = nullptr;
    if (split == "train")
      out = &set.train, weights = &set.train_weights;
    else if (split == "val")
      out = &set.val, weights = &set.val_weights;
    else if (split == "test")
      out = &set.test, weights = &set.test_weights;
    else
      throw InputError(p, "split '" + split + "' is not one of: train, val, test");
    if (!kv.second.IsSequence())
      throw InputError(p, "split '" + split + "' must be a list of maps");
    for (const auto& m : kv.second) AddEntry(p, split, m, out, weights);
  }
  if (set.train.empty() && set.val.empty() && set.test.empty())
    throw InputError(p, "no scenes in any split");
  return set;
}

std::filesystem::path ResolveSceneSetPath(const std::string& spec) {
  const std::filesystem::path as_path = FromCwdOrSource(spec);
  if (std::filesystem::exists(as_path)) return as_path;
  const auto builtin =
      std::filesystem::path(SOCNAV_SOURCE_DIR) / "configs" / "scenes" / (spec + ".yaml");
  if (spec.find('/') == std::string::npos && std::filesystem::exists(builtin)) return builtin;
  throw MissingFileError(spec, "no such scene-set file (nor configs/scenes/" + spec + ".yaml)");
}

std::string ResolveAutoSceneSet(const std::string& split, const std::filesystem::path& maps_dir,
                                std::string* why) {
  const SceneSet igibson = LoadSceneSet(ResolveSceneSetPath("igibson"));
  std::string missing;
  for (const auto& s : igibson.Split(split))
    if (!std::filesystem::exists(maps_dir / (s + ".png"))) missing = s;
  if (why)
    *why = missing.empty() ? "auto: iGibson maps found in " + maps_dir.string()
                           : "auto: no iGibson map " + missing + ".png in " + maps_dir.string() +
                                 "; using generated floor plans";
  return missing.empty() ? "igibson" : "proc";
}

namespace {

// A scene set is a built-in name or a YAML file with `splits`; a ROS map YAML has `image`.
bool IsSceneSet(const std::string& spec) {
  const std::filesystem::path builtin =
      std::filesystem::path(SOCNAV_SOURCE_DIR) / "configs" / "scenes" / (spec + ".yaml");
  if (spec.find('/') == std::string::npos && std::filesystem::exists(builtin)) return true;
  const std::string ext = std::filesystem::path(spec).extension().string();
  if (ext != ".yaml" && ext != ".yml") return false;
  try {
    const YAML::Node root = YAML::Load(ReadFile(FromCwdOrSource(spec)));
    return root.IsMap() && root["splits"].IsDefined();
  } catch (const YAML::Exception&) {
    return false;  // LoadMap gives the message
  }
}

}  // namespace

std::vector<std::string> ResolveScenes(const std::string& spec, const std::string& split,
                                       const std::filesystem::path& maps_dir, std::string* note,
                                       std::vector<double>* weights) {
  std::string set = spec, why;
  if (spec == "auto") set = ResolveAutoSceneSet(split, maps_dir, &why);
  if (!IsSceneSet(set)) {
    if (note) *note = "one map: " + spec;
    if (weights) *weights = {1.0};
    return {spec};
  }
  const SceneSet scene_set = LoadSceneSet(ResolveSceneSetPath(set));
  std::vector<std::string> maps = scene_set.Split(split);
  if (weights) *weights = scene_set.SplitWeights(split);
  if (note)
    *note = set + "/" + split + " (" + std::to_string(maps.size()) + ")" +
            (why.empty() ? "" : " (" + why + ")");
  return maps;
}

}  // namespace socnav
