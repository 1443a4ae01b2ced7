#pragma once
// What an env slot needs of its map, and a background builder for the next one.
//
// A scene set's unlimited entries (gen:<kind>:*, envs/generators.h) give every episode that
// draws them a new layout. Building one (generate, inflate twice, trace ORCA's obstacles) costs
// milliseconds, so it is kept off the step: when an episode starts, the env asks the prefetcher
// for the layout its slot's next episode will use, and the prefetcher's thread builds it while
// the episode runs. The layout is a function of its spec alone, so whether it was prefetched or
// built on the spot (Take without a matching request) never changes a result.
#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "envs/episode.h"
#include "envs/obstacles.h"

namespace socnav {

// One map as the env uses it: the robot's planning map, the pedestrians' (crowd.path_inflation_m)
// and ORCA's obstacle set. Shared, so a replan in flight keeps the map it plans on alive after
// the slot has moved on to another.
struct SceneWorld {
  std::string name;  // the map spec (a generated layout's own seed, for an unlimited entry)
  std::shared_ptr<const PlanningMap> map, walk;
  std::shared_ptr<const ObstacleSet> obstacles;
};

class LayoutPrefetcher {
 public:
  using Builder = std::function<SceneWorld(const std::string& spec)>;
  // `slots` request slots; one background thread runs `build`.
  LayoutPrefetcher(int slots, Builder build);
  ~LayoutPrefetcher();

  // Starts building `spec` for `slot`, replacing the slot's earlier request.
  void Request(int slot, const std::string& spec);
  // The world of `spec` for `slot`: the prefetched one when the slot's request was for it
  // (waiting for it if it is still being built), else built here. Rethrows a build's error.
  SceneWorld Take(int slot, const std::string& spec);

  // Over its life: layouts taken ready or waited for, and those built by Take itself.
  int64_t prefetched() const;
  int64_t built_on_take() const;

 private:
  struct Pending {
    std::string spec;
    bool queued = false, building = false, ready = false;
    SceneWorld world;
    std::exception_ptr error;
  };
  void Work();

  Builder build_;
  mutable std::mutex mu_;
  std::condition_variable work_cv_, ready_cv_;
  std::vector<Pending> pending_;
  std::deque<int> queue_;
  bool stop_ = false;
  int64_t prefetched_ = 0, built_on_take_ = 0;
  std::thread worker_;
};

}  // namespace socnav
