#pragma once
// The `rays` observation encoding (torch-free): what a local planner needs from the ego maps,
// recovered by walking a fan of rays from the robot through them. Per ray, three numbers in
// [0, 1]: the distance to the first cell that is not free (range-normalised, 1 when the ray
// stays free to range), whether that cell is a wall (1) or unknown (0: occluded or unseen), and
// the distance to the first pedestrian cell up to 1.2 m past that point (1 when none). 45 rays
// give 135 features in a few microseconds per observation, against about 7 MFLOP for `cnn`.
#include <cstdint>
#include <vector>

#include "learner/config.h"

namespace socnav {

class RayFeatures {
 public:
  static constexpr int kPerRay = 3;
  RayFeatures(const RaysConfig& config, int map_cells);

  int size() const { return count_ * kPerRay; }
  // Features of `n` observations ([n, cells^2] codes each) into out[n, size()].
  void Compute(const uint8_t* local_maps, const uint8_t* ped_maps, int n, float* out) const;

 private:
  int count_ = 0, cells_ = 0;
  float ped_margin_ = 0;  // range-normalised distance searched for pedestrians past a block
  // Per ray r, the ego cells it crosses in order, [begin_[r], begin_[r + 1]), with the distance
  // along the ray at which each is reached, range-normalised.
  std::vector<int32_t> begin_;
  std::vector<int32_t> cell_;
  std::vector<float> dist_;
};

}  // namespace socnav
