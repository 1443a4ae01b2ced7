#pragma once
// Map loaders. `LoadMap(spec, maps_dir)` picks the loader from the argument:
//   proc:<seed>[:<size_m>]      a generated floor plan (envs/floorplan.h), the built-in default
//   gen:<kind>:<seed>[:<size_m>] a generated layout of another family (envs/generators.h)
//   path/to/map.yaml            a ROS map_server map (its image: PGM P2/P5 or PNG)
//   path/to/Scene.png           an iGibson traversability PNG (0.1 m/px, > 127 free, centred)
//   Scene                       an iGibson scene name, looked up as <maps_dir>/<Scene>.png
// Errors (missing file, corrupt image, bad YAML, no free cell, non-square or huge iGibson image)
// are InputError naming the file and the problem.
#include <filesystem>
#include <string>

#include "envs/grid.h"

namespace socnav {

// The maps folder: $SOCNAV_MAPS when set, else `configured` when non-empty, else
// ../shared/maps/igibson relative to the source tree.
std::filesystem::path ResolveMapsDir(const std::string& configured);

OccupancyGrid LoadMap(const std::string& spec, const std::filesystem::path& maps_dir);

// A relative file path as given when it exists from the working directory, else the same path
// under the source tree when it exists there (the presets name files relative to the repository
// root, and tests run from the build folder), else as given (for the error message).
std::filesystem::path FromCwdOrSource(const std::string& path);

OccupancyGrid LoadIgibsonPng(const std::filesystem::path& png);
OccupancyGrid LoadRosMap(const std::filesystem::path& yaml);

}  // namespace socnav
