#pragma once
// The crowd curriculum of training (train.curriculum; off in every protocol preset): adaptive
// difficulty after NavRep's training env, which adds a pedestrian after each success and takes
// one away after each failure. Here a level in [start_peds, crowd.peds_max] rises by `up` with
// each successful training episode and falls by `down` with each failed one; new episodes draw
// their pedestrian count from [crowd.peds_min, floor(level)]. The level settles where the
// training success rate is down / (up + down) (75 % with the defaults).
#include <vector>

#include "core/config.h"
#include "envs/batch_env.h"

namespace socnav {

struct CurriculumConfig {
  bool enabled = false;
  int start_peds = 1;  // the crowd's maximum at the start (clamped to crowd.peds_min..peds_max)
  double up = 0.1;     // level change per successful episode
  double down = 0.3;   // per failed episode
  template <class V>
  void Visit(V& v) {
    v.Field("enabled", enabled);
    v.Field("start_peds", start_peds, Range{0, 62});
    v.Field("up", up, Range{0.0, 62.0});
    v.Field("down", down, Range{0.0, 62.0});
  }
};

class Curriculum {
 public:
  Curriculum(const CurriculumConfig& config, int peds_min, int peds_max);
  // The episodes that ended in a step move the level.
  void Observe(const std::vector<EpisodeRecord>& finished);
  // The crowd's maximum for new episodes.
  int peds_max() const;
  double level() const { return level_; }
  void set_level(double level);  // clamped (a resumed run's saved level)

 private:
  CurriculumConfig config_;
  int lo_, hi_;
  double level_;
};

}  // namespace socnav
