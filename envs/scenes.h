#pragma once
// Scene sets: named lists of maps with split labels, read from YAML:
//
//   name: igibson
//   splits:
//     train: [Merom_0, Beechwood_0, ...]   # any map spec LoadMap accepts
//     val:   [Pomaria_1, Benevolence_1]
//     test:  [Beechwood_1, ...]
#include <filesystem>
#include <string>
#include <vector>

namespace socnav {

struct SceneSet {
  std::string name;
  std::vector<std::string> train, val, test;
  // The maps of one split ("train", "val"/"validation", "test"); ConfigError for another name.
  const std::vector<std::string>& Split(const std::string& split) const;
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
// proc:<seed>[:<size_m>]), used for every split. Returns the map specs; `note` says which.
std::vector<std::string> ResolveScenes(const std::string& spec, const std::string& split,
                                       const std::filesystem::path& maps_dir,
                                       std::string* note = nullptr);

}  // namespace socnav
