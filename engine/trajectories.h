#pragma once
// Trajectories of evaluation episodes (trajectories.h5, format socnav-trajectories/1): the step
// loop copies each slot's state into a buffer; one writer thread owns the HDF5 file and writes
// each finished episode as a group, marked complete last so that a resume redoes a torn one.
#include <condition_variable>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>
#include <vector>

#include "engine/hdf5.h"
#include "envs/batch_env.h"

namespace socnav {

// One episode as the step loop collects it.
struct EpisodeTrajectory {
  int ordinal = 0;
  int num_peds = 0;
  std::vector<float> robot;           // [T+1, 5] x, y, yaw, v, omega; row 0 is the start
  std::vector<float> peds_xy;         // [T+1, P, 2]
  std::vector<uint8_t> peds_active;   // [T+1, P]
  std::vector<uint8_t> peds_visible;  // [T+1, P] 1: the robot's sensor saw it
  std::vector<uint8_t> peds_model;    // [P] 0: ORCA, 1: the social force model (crowd.model)
  std::vector<uint8_t> peds_group;    // [P] 0: alone; else its group's leader, 1-based (1..P)
  std::vector<float> waypoints;       // [R, 3] step, x, y: each set in force from that step on
  std::vector<Waypoint> last_set;     // the last recorded set (for change detection)
  double goal_x = 0, goal_y = 0;
  nlohmann::json attrs;  // record fields and episode identity
  int rows() const { return int(robot.size() / 5); }
};

// Appends env slot e's robot and pedestrian state as the trajectory's next row.
void RecordState(const BatchEnv& env, int e, EpisodeTrajectory& t);
// A new waypoint set is recorded when the remaining waypoints are not the tail of the last
// recorded set: reaching waypoints adds nothing, a replan does.
void RecordWaypoints(const BatchEnv& env, int e, EpisodeTrajectory& t);

// Writes finished episodes into an open trajectories file on a thread of its own.
class TrajectoryWriter {
 public:
  explicit TrajectoryWriter(h5::File file);
  ~TrajectoryWriter() { Finish(); }
  void Push(std::unique_ptr<EpisodeTrajectory> t);
  // Writes what is queued, stops the thread and closes the file; rethrows a write error.
  void Finish();

 private:
  void Loop();
  void Write(const EpisodeTrajectory& t);

  h5::File file_;
  std::unique_ptr<h5::Group> episodes_;
  std::thread thread_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::unique_ptr<EpisodeTrajectory>> queue_;
  bool closing_ = false;
  std::exception_ptr error_;
};

// The episodes of a trajectories file that were written completely.
std::set<int> CompleteTrajectories(const h5::File& file);

}  // namespace socnav
