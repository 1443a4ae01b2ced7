#pragma once
// The observation interface of the batched env, as learners and Python read it: the spec a
// network is built for and views onto the BatchEnv's buffers (no copies).
#include <cstdint>
#include <map>
#include <string>
#include <utility>

#include "envs/batch_env.h"

namespace socnav {

// The observation a learner is built for: two map_cells x map_cells uint8 ego maps (0 when the
// observation has no maps) and a float vector (envs/sensor.h). `sensor`: the sensor.* settings
// that made it (YAML, as ConfigToYaml writes them; "" when unknown, as in checkpoints written
// before they were recorded). The sizes fix the networks' shapes; the settings fix what the
// same numbers mean (field of view, scales, the pedestrian memory).
struct ObsSpec {
  ObsSpec(int cells = 100, int vector = 26, std::string sensor_yaml = {})
      : map_cells(cells), vector_size(vector), sensor(std::move(sensor_yaml)) {}
  int map_cells;
  int vector_size;
  std::string sensor;
  int64_t map_bytes() const { return int64_t(map_cells) * map_cells; }
  bool operator==(const ObsSpec&) const = default;
};

// What differs between a checkpoint's observation and an env's, as "map_cells is 100 in the
// checkpoint, 64 here; sensor.fov_deg is ...", or "" when they agree. Sensor settings are
// compared where both sides record them.
std::string ObservationMismatch(const ObsSpec& checkpoint, const ObsSpec& here);

// sensor.* settings (YAML) as dotted keys ("memory.steps") and their values as text.
std::map<std::string, std::string> FlatSensor(const std::string& sensor_yaml);

// N observations, row-major, as in the BatchEnv buffers; maps may be null when spec has none.
struct ObsView {
  const uint8_t* local_maps = nullptr;  // [N, cells * cells] codes 0/1/2
  const uint8_t* ped_maps = nullptr;    // [N, cells * cells] 0/1
  const float* vector_obs = nullptr;    // [N, vector_size]
};

// The spec of an env (its sizes and sensor.* settings), its observations after the last step,
// and the final observations of the envs that ended in it.
ObsSpec ObsSpecOf(const BatchEnv& env);
ObsView CurrentObs(const BatchEnv& env);
ObsView FinalObs(const BatchEnv& env);

}  // namespace socnav
