#include "envs/observation.h"

#include <yaml-cpp/yaml.h>

#include <map>

namespace socnav {

ObsSpec ObsSpecOf(const BatchEnv& env) {
  return {env.map_cells(), env.vector_size(), ConfigToYaml(env.config().sensor)};
}

std::map<std::string, std::string> FlatSensor(const std::string& sensor_yaml) {
  return FlattenYaml(sensor_yaml);
}

std::string ObservationMismatch(const ObsSpec& checkpoint, const ObsSpec& here) {
  std::string diff;
  auto add = [&](const std::string& key, const std::string& theirs, const std::string& ours) {
    if (theirs != ours)
      diff += (diff.empty() ? "" : "; ") + key + " is " + theirs + " in the checkpoint, " + ours +
              " here";
  };
  add("map_cells", std::to_string(checkpoint.map_cells), std::to_string(here.map_cells));
  add("vector_size", std::to_string(checkpoint.vector_size), std::to_string(here.vector_size));
  if (checkpoint.sensor.empty() || here.sensor.empty()) return diff;
  const auto theirs = FlatSensor(checkpoint.sensor);
  for (const auto& [key, value] : FlatSensor(here.sensor)) {
    const auto it = theirs.find(key);
    if (it != theirs.end()) add("sensor." + key, it->second, value);
  }
  return diff;
}

ObsView CurrentObs(const BatchEnv& env) {
  return {env.local_maps(), env.ped_maps(), env.vector_obs()};
}

ObsView FinalObs(const BatchEnv& env) {
  return {env.final_local_maps(), env.final_ped_maps(), env.final_vector_obs()};
}

}  // namespace socnav
