#pragma once
// Layout generators beside the floor plans (envs/floorplan.h): structurally different families
// of indoor layouts, each seeded and deterministic, for training planners that generalise.
//
//   gen:<kind>:<seed>[:<size_m>]      one layout (a map spec LoadMap accepts)
//   gen:<kind>:<first>..<last>        in a scene-set split: every seed of the range
//   gen:<kind>:*[:<size_m>]           in a scene-set split: a new layout every episode that
//                                     draws it ("unlimited"; BatchEnv builds it per env slot)
//
// Kinds (size_m is the side of the square map, default 20 m, in [8, 100]):
//   corridors  a tree of L-shaped corridors grown from the centre: each random sample joins its
//              L1-nearest node by a corridor with a random bend (Arena-Rosnav's indoor maps)
//   caves      a cellular automaton on 0.5 m cells (random fill, smoothing passes), as BARN's
//              worlds, scaled to a robot of our size
//   offices    the floor plans of envs/floorplan.h: rooms, doors and corridors, with furniture
//   halls      one or two open halls with scattered furniture (tables, pillars, benches) and
//              partitions with wide openings
//   warehouse  parallel rows of shelving racks with aisles, cross-aisles and pallets
// Every layout is bordered by walls, and its free space is cut down to the largest component
// that stays 4-connected after the 0.25 m inflation (the rest becomes occupied), so any start
// and goal an episode samples are connected. Resolution 0.1 m, origin at the map centre.
#include <cstdint>
#include <string>
#include <vector>

#include "envs/grid.h"

namespace socnav {

struct GeneratorSpec {
  std::string kind;
  uint64_t seed = 0;
  double size_m = 20.0;
};

inline constexpr double kGeneratorMinSizeM = 8.0;
inline constexpr double kGeneratorMaxSizeM = 100.0;

// The generator kinds, in the order above.
const std::vector<std::string>& GeneratorKinds();

// Parses "gen:<kind>:<seed>[:<size_m>]"; InputError naming the spec otherwise.
GeneratorSpec ParseGeneratorSpec(const std::string& spec);

// The layout; grid.name is the spec it came from.
OccupancyGrid GenerateLayout(const GeneratorSpec& spec);

// In a scene-set split: "gen:<kind>:<first>..<last>[:<size_m>]" becomes one spec per seed (at
// most 100000); any other entry (an unlimited one included, checked) is returned as it is.
// InputError for a malformed range.
std::vector<std::string> ExpandGeneratorRange(const std::string& entry);

// "gen:<kind>:*[:<size_m>]": a new layout for every episode that draws the entry.
bool IsUnlimitedGeneratorSpec(const std::string& spec);
// The first seed an unlimited entry draws from: seeds below it stay for named sets (validation
// and held-out layouts name seeds such as 900000), so unlimited training never meets them.
inline constexpr uint64_t kUnlimitedFirstSeed = 1000000;
// The layout an unlimited entry gives the episode keyed (seed, index): "gen:<kind>:<s>[:size]"
// with s in [kUnlimitedFirstSeed, kUnlimitedFirstSeed + 2^40), a function of the key alone.
std::string UnlimitedLayoutSpec(const std::string& unlimited, uint64_t seed, uint64_t index);
// The spec naming `spec`'s layout: "gen:<kind>:<seed>", with ":<size_m>" unless 20 m.
std::string GeneratorSpecName(const GeneratorSpec& spec);

// Keeps only the largest 4-connected component of the free space that survives an inflation of
// `inflation_m`: free cells outside it become occupied. Returns the cells it closed.
int KeepLargestInflatedComponent(OccupancyGrid* grid, double inflation_m);

}  // namespace socnav
