#pragma once
// Scene sets: named lists of maps with split labels, read from YAML:
//
//   name: igibson
//   splits:
//     train: [Merom_0, Beechwood_0, ...]   # any map spec LoadMap accepts
//     val:   [Pomaria_1, Benevolence_1]
//     test:  [Beechwood_1, ...]
//
// An entry is a map spec, a generator range (gen:<kind>:<first>..<last>, one map per seed;
// envs/generators.h), or a weighted group {scenes: <entry or list of entries>, weight: W}. The
// training schedule draws a scene per episode in proportion to its weight: 1 for a plain entry,
// W shared evenly among a group's maps (so `{scenes: gen:caves:0..99, weight: 7}` weighs as
// much as 7 plain maps).
#include <filesystem>
#include <string>
#include <vector>

namespace socnav {

struct SceneSet {
  std::string name;
  std::vector<std::string> train, val, test;
  std::vector<double> train_weights, val_weights, test_weights;  // one per map
  // The maps of one split ("train", "val"/"validation", "test"); ConfigError for another name.
  const std::vector<std::string>& Split(const std::string& split) const;
  const std::vector<double>& SplitWeights(const std::string& split) const;
};

SceneSet LoadSceneSet(const std::filesystem::path& path);

// `spec` is either a YAML file or the name of one in configs/scenes/ ("igibson", "proc").
std::filesystem::path ResolveSceneSetPath(const std::string& spec);

// The scene set "auto" stands for: "igibson" when every map of its `split` is in `maps_dir`,
// else "proc" (generated floor plans). `why`, when given, gets a note saying which and why.
std::string ResolveAutoSceneSet(const std::string& split, const std::filesystem::path& maps_dir,
                                std::string* why = nullptr);

// The one scene argument of every command (`env.scenes`, `--scenes SPEC`): a scene set -- a
// name in configs/scenes/, "auto", or a scene-set YAML (name + splits) -- gives its `split`;
// anything else is one map as LoadMap reads it (an iGibson name or PNG, a ROS map_server YAML,
// proc:<seed>[:<size_m>]), used for every split. Returns the map specs; `note` says which, and
// `weights` gets the schedule's weight of each map (all 1 for one map).
std::vector<std::string> ResolveScenes(const std::string& spec, const std::string& split,
                                       const std::filesystem::path& maps_dir,
                                       std::string* note = nullptr,
                                       std::vector<double>* weights = nullptr);

}  // namespace socnav
