#include "learner/curriculum.h"

#include <algorithm>
#include <cmath>

namespace socnav {

Curriculum::Curriculum(const CurriculumConfig& config, int peds_min, int peds_max)
    : config_(config), lo_(peds_min), hi_(std::max(peds_min, peds_max)) {
  set_level(config.start_peds);
}

void Curriculum::Observe(const std::vector<EpisodeRecord>& finished) {
  for (const EpisodeRecord& r : finished)
    set_level(level_ + (r.success ? config_.up : -config_.down));
}

int Curriculum::peds_max() const { return std::clamp(int(std::floor(level_)), lo_, hi_); }

void Curriculum::set_level(double level) { level_ = std::clamp(level, double(lo_), double(hi_)); }

}  // namespace socnav
