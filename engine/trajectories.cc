#include "engine/trajectories.h"

namespace socnav {

void RecordState(const BatchEnv& env, int e, EpisodeTrajectory& t) {
  const RobotState& r = env.robot(e);
  t.robot.insert(t.robot.end(), {float(r.x), float(r.y), float(r.yaw), float(r.v), float(r.omega)});
  const CrowdState& c = env.crowd();
  const uint64_t visible = env.visible_mask(e);
  for (int i = 1; i <= t.num_peds; ++i) {
    const int k = c.Slot(e, i);
    t.peds_xy.push_back(c.px[k]);
    t.peds_xy.push_back(c.py[k]);
    t.peds_active.push_back(c.active[k]);
    t.peds_visible.push_back(uint8_t((visible >> (i - 1)) & 1));
  }
}

void RecordWaypoints(const BatchEnv& env, int e, EpisodeTrajectory& t) {
  const int n = env.num_waypoints(e);
  const Waypoint* w = env.waypoints(e);
  bool tail = n <= int(t.last_set.size()) && !t.last_set.empty();
  const size_t off = t.last_set.size() - size_t(std::min<int>(n, int(t.last_set.size())));
  for (int i = 0; tail && i < n; ++i)
    tail = w[i].x == t.last_set[off + i].x && w[i].y == t.last_set[off + i].y;
  if (tail) return;
  t.last_set.assign(w, w + n);
  const float step = float(env.episode_steps(e));
  for (int i = 0; i < n; ++i)
    t.waypoints.insert(t.waypoints.end(), {step, float(w[i].x), float(w[i].y)});
}

TrajectoryWriter::TrajectoryWriter(h5::File file) : file_(std::move(file)) {
  episodes_ = std::make_unique<h5::Group>(file_.Has("episodes") ? file_.OpenGroup("episodes")
                                                                : file_.CreateGroup("episodes"));
  thread_ = std::thread([this] { Loop(); });
}

void TrajectoryWriter::Push(std::unique_ptr<EpisodeTrajectory> t) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    queue_.push_back(std::move(t));
  }
  cv_.notify_one();
}

void TrajectoryWriter::Finish() {
  if (thread_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      closing_ = true;
    }
    cv_.notify_one();
    thread_.join();
    episodes_.reset();
    file_.Close();
  }
  if (error_) {
    auto e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
}

void TrajectoryWriter::Loop() {
  for (;;) {
    std::unique_ptr<EpisodeTrajectory> t;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return closing_ || !queue_.empty(); });
      if (queue_.empty()) return;
      t = std::move(queue_.front());
      queue_.pop_front();
    }
    if (error_) continue;  // keep draining so the step loop never blocks on us
    try {
      Write(*t);
    } catch (...) {
      error_ = std::current_exception();
    }
  }
}

void TrajectoryWriter::Write(const EpisodeTrajectory& t) {
  const std::string name = std::to_string(t.ordinal);
  if (episodes_->Has(name)) episodes_->Remove(name);  // a half-written group of a killed run
  h5::Group g = episodes_->CreateGroup(name);
  const size_t rows = size_t(t.rows()), peds = size_t(t.num_peds);
  g.Write<float>("robot", t.robot, {rows, 5});
  g.Write<float>("peds_xy", t.peds_xy, {rows, peds, 2});
  g.Write<uint8_t>("peds_active", t.peds_active, {rows, peds});
  g.Write<uint8_t>("peds_visible", t.peds_visible, {rows, peds});
  g.Write<uint8_t>("peds_model", t.peds_model, {peds});
  g.Write<uint8_t>("peds_group", t.peds_group, {peds});
  g.Write<float>("waypoints", t.waypoints, {t.waypoints.size() / 3, 3});
  for (const auto& [key, v] : t.attrs.items()) {
    if (v.is_boolean())
      g.SetAttr(key, int64_t(v.get<bool>()));
    else if (v.is_number_integer())
      g.SetAttr(key, v.get<int64_t>());
    else if (v.is_number_float())
      g.SetAttr(key, v.get<double>());
    else if (v.is_string())
      g.SetAttr(key, v.get<std::string>());
  }
  g.SetAttr("goal_x", t.goal_x);
  g.SetAttr("goal_y", t.goal_y);
  // Written last: a group without it was cut short and is redone on resume.
  g.SetAttr("complete", int64_t(1));
  file_.Flush();
}

std::set<int> CompleteTrajectories(const h5::File& file) {
  std::set<int> done;
  if (!file.Has("episodes")) return done;
  const h5::Group g = file.OpenGroup("episodes");
  for (const std::string& name : g.Children()) {
    if (!g.OpenGroup(name).HasAttr("complete")) continue;
    try {
      done.insert(std::stoi(name));
    } catch (const std::exception&) {
    }
  }
  return done;
}

}  // namespace socnav
