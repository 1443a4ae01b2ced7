#include "envs/batch_env.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <functional>

#include "core/error.h"
#include "envs/generators.h"
#include "envs/map_loaders.h"
#include "envs/scenes.h"

namespace socnav {
namespace {

// Stream purposes under an episode key (see core/rng.h).
constexpr uint64_t kScheduleStream = 0x5c4e;
constexpr uint64_t kCrowdStream = 0xc0d;
constexpr uint64_t kCrowdModelStream = 0x5f3;  // crowd.model mix: which pedestrians use SFM

double Dist(double ax, double ay, double bx, double by) { return std::hypot(ax - bx, ay - by); }

}  // namespace

void CheckWorldConfig(const WorldConfig& config) {
  if (config.crowd.peds_min > config.crowd.peds_max)
    throw ConfigError("config: crowd.peds_min (" + std::to_string(config.crowd.peds_min) +
                      ") is above crowd.peds_max (" + std::to_string(config.crowd.peds_max) + ")");
  if (config.crowd.talk_share > 0 && config.crowd.group_lambda <= 0)
    throw ConfigError(
        "config: crowd.talk_share is for groups, and crowd.group_lambda is 0 (no groups); "
        "set crowd.group_lambda (1.1 is pedsim_simulator's) or use crowd.wait_share");
  const int aside = config.crowd.StepAsideAfterSteps(config.orca.dt);
  if (aside >= config.crowd.stuck_steps)
    throw ConfigError(
        "config: crowd.step_aside_after_s (" + std::to_string(config.crowd.step_aside_after_s) +
        " s) must be shorter than crowd.stuck_steps (" + std::to_string(config.crowd.stuck_steps) +
        " steps), after which a pedestrian gives up its goal instead");
}

BatchEnv::BatchEnv(const WorldConfig& config, int num_envs) : BatchEnv(config, num_envs, {}) {}

BatchEnv::BatchEnv(const WorldConfig& config, int num_envs, const std::vector<std::string>& maps)
    : config_(config),
      num_envs_(num_envs),
      capacity_(std::max(config.crowd.peds_max, config.crowd.peds_min) + 1),
      crowd_(num_envs, capacity_),
      paths_(num_envs, capacity_),
      ped_sfm_(size_t(num_envs) * size_t(capacity_), 0),
      sfm_factors_(SfmPresetFactors(config.sfm.preset)),
      uses_orca_(config.crowd.model != "sfm"),
      uses_sfm_(config.crowd.model != "orca") {
  peds_max_ = config.crowd.peds_max;
  if (num_envs < 1)
    throw ConfigError("BatchEnv: num_envs must be at least 1, got " + std::to_string(num_envs));
  CheckWorldConfig(config);
  if (maps.empty()) {
    std::vector<double> w;
    Init(ResolveScenes(config.env.scenes, config.env.split, ResolveMapsDir(config.maps.dir),
                       nullptr, &w));
    // Weighted scene sets draw scenes in proportion to their weights; equal weights keep the
    // uniform draw (and the episodes it gives).
    if (std::adjacent_find(w.begin(), w.end(), std::not_equal_to<>()) != w.end()) {
      double total = 0;
      for (double x : w) scene_cdf_.push_back(total += x);
    }
  } else {
    Init(maps);
  }
}

BatchEnv::~BatchEnv() = default;

SceneWorld BatchEnv::BuildWorld(const std::string& spec, bool per_episode) const {
  const float reach = OrcaObstacleReach(config_.orca);
  AStarPlanner probe(ParseConnectivity(config_.planner.connectivity));
  OccupancyGrid grid = LoadMap(spec, ResolveMapsDir(config_.maps.dir));
  SceneWorld world;
  world.name = spec;
  world.walk =
      std::make_shared<PlanningMap>(BuildPlanningMap(grid, config_.crowd.path_inflation_m));
  auto map = std::make_shared<PlanningMap>(
      BuildPlanningMap(std::move(grid), config_.maps.inflation_radius_m));
  map->per_episode = per_episode;
  // Fail here, with the map's name, rather than inside the parallel step. (A slot's own layout
  // is checked by its episode's sampling, at reset: ResetEnv.)
  if (!per_episode)
    SampleEpisode(*map, config_.episode, config_.planner, config_.env.seed, 0, &probe);
  auto obstacles = std::make_shared<ObstacleSet>(config_.orca.wall_segments
                                                     ? BuildObstacleSetFromGrid(map->grid, reach)
                                                     : BuildObstacleSet({}, reach));
  if (!config_.orca.wall_segments && config_.orca.revert_into_walls) {
    // Keep the blocked mask for the revert rule even when ORCA sees no segments.
    ObstacleSet with_grid = BuildObstacleSetFromGrid(map->grid, reach);
    obstacles->grid_width = with_grid.grid_width;
    obstacles->grid_height = with_grid.grid_height;
    obstacles->grid_res = with_grid.grid_res;
    obstacles->grid_x0 = with_grid.grid_x0;
    obstacles->grid_y0 = with_grid.grid_y0;
    obstacles->blocked = std::move(with_grid.blocked);
  }
  world.map = std::move(map);
  world.obstacles = std::move(obstacles);
  return world;
}

void BatchEnv::Init(const std::vector<std::string>& maps) {
  if (maps.empty())
    throw ConfigError("BatchEnv: the scene list '" + config_.env.scenes + "' split '" +
                      config_.env.split + "' is empty");
  bool unlimited = false;
  SceneWorld first;  // every slot's world until its first reset
  for (const auto& spec : maps) {
    if (IsUnlimitedGeneratorSpec(spec)) {
      // Its layouts are built per episode; one now checks the entry (kind, size) and sizes
      // ORCA's scratch.
      SceneWorld probe = BuildWorld(UnlimitedLayoutSpec(spec, config_.env.seed, 0), true);
      obstacles_.Add(probe.obstacles);
      if (!first.map) first = std::move(probe);
      scenes_.push_back(SceneWorld{spec, nullptr, nullptr, nullptr});
      unlimited = true;
    } else {
      scenes_.push_back(BuildWorld(spec, false));
      obstacles_.Add(scenes_.back().obstacles);
      if (!first.map || first.map->per_episode) first = scenes_.back();
    }
    scene_names_.push_back(spec);
  }
  if (unlimited) {
    for (int e = 0; e < num_envs_; ++e) obstacles_.Add(nullptr);
    prefetch_ = std::make_unique<LayoutPrefetcher>(
        num_envs_, [this](const std::string& spec) { return BuildWorld(spec, true); });
  }
  sensor_ = std::make_unique<Sensor>(config_.sensor);
  threads_ = config_.env.threads > 0 ? config_.env.threads : omp_get_max_threads();
  threads_ = std::max(1, std::min(threads_, num_envs_));
  workspace_ = std::make_unique<OrcaWorkspace>(obstacles_, crowd_, threads_);
  planners_.assign(threads_, AStarPlanner(ParseConnectivity(config_.planner.connectivity)));
  if (config_.global.observed()) {
    beliefs_.resize(size_t(num_envs_));
    ray_stops_.resize(size_t(num_envs_) * sensor_->num_rays());
    belief_paths_.resize(size_t(threads_));
    belief_costs_.resize(size_t(threads_));
    belief_waypoints_.resize(size_t(threads_));
  }
  robots_.resize(num_envs_);
  slots_.resize(num_envs_);
  for (Slot& slot : slots_) slot.world = first;
  waypoints_.assign(size_t(num_envs_) * kMaxWaypoints, Waypoint{0, 0});
  const size_t cells = size_t(sensor_->map_cells()) * sensor_->map_cells();
  actions_.assign(size_t(num_envs_) * 2, 0.f);
  vector_size_ = config_.sensor.VectorSize();
  vector_obs_.assign(size_t(num_envs_) * vector_size_, 0.f);
  final_vector_obs_.assign(size_t(num_envs_) * vector_size_, 0.f);
  local_maps_.assign(num_envs_ * cells, 0);
  ped_maps_.assign(num_envs_ * cells, 0);
  final_local_maps_.assign(num_envs_ * cells, 0);
  final_ped_maps_.assign(num_envs_ * cells, 0);
  rewards_.assign(num_envs_, 0.f);
  terminated_.assign(num_envs_, 0);
  truncated_.assign(num_envs_, 0);
  info_.assign(num_envs_, 0);
  done_.assign(num_envs_, 0);
  ended_now_.assign(num_envs_, 0);
  final_records_.resize(num_envs_);
  final_nearest_visible_.assign(num_envs_, 1e9f);
  if (config_.sensor.memory.steps > 0)
    memory_.assign(size_t(num_envs_) * (capacity_ - 1), PedMemory{});
  for (int e = 0; e < num_envs_; ++e) crowd_.obstacle_set[e] = -1;
}

EpisodeKey BatchEnv::ScheduledKey(int env) const {
  EpisodeKey key;
  key.seed = config_.env.seed;
  key.index = (uint64_t(env) << 32) | slots_[env].episode;
  Rng rng(key.seed, key.index, kScheduleStream);
  const int scenes = int(scenes_.size());
  if (config_.env.scene_schedule == "slot") {
    key.scene = env % scenes;
  } else if (scene_cdf_.empty()) {
    key.scene = int(rng.Below(uint64_t(scenes)));
  } else {
    const double u = rng.Uniform() * scene_cdf_.back();
    key.scene = int(std::upper_bound(scene_cdf_.begin(), scene_cdf_.end(), u) - scene_cdf_.begin());
    key.scene = std::min(key.scene, scenes - 1);
  }
  key.num_peds = rng.Int(config_.crowd.peds_min, peds_max_);
  const std::string& mode = config_.crowd.mode;
  key.cooperative = mode == "coop" || (mode == "mixed" && rng.Below(2) == 0);
  return key;
}

const PlanningMap& BatchEnv::map(int scene) const {
  if (scene_is_unlimited(scene))
    throw ConfigError("BatchEnv: scene " + scene_names_[size_t(scene)] +
                      " has a new layout every episode; read map_of(env)");
  return *scenes_[size_t(scene)].map;
}

SceneWorld BatchEnv::WorldFor(int env, const EpisodeKey& key) {
  if (!scene_is_unlimited(key.scene)) return scenes_[size_t(key.scene)];
  return prefetch_->Take(env,
                         UnlimitedLayoutSpec(scene_names_[size_t(key.scene)], key.seed, key.index));
}

EpisodeSpec BatchEnv::SampleOn(const EpisodeKey& key, SceneWorld* world,
                               AStarPlanner* planner) const {
  // A generated layout the sampler rejects (no start-goal pair far enough apart) gives way to
  // the next seeds', so training never stops on one unlucky draw.
  constexpr int kAttempts = 8;
  for (int attempt = 1;; ++attempt) {
    try {
      return SampleEpisode(*world->map, config_.episode, config_.planner, key.seed, key.index,
                           planner);
    } catch (const InputError&) {
      if (!world->map->per_episode || attempt == kAttempts) throw;
      GeneratorSpec next = ParseGeneratorSpec(world->name);
      ++next.seed;
      *world = BuildWorld(GeneratorSpecName(next), true);
    }
  }
}

void BatchEnv::PrefetchNext(int env) {
  if (!prefetch_ || !auto_reset_) return;  // evaluation hands out its own keys
  const EpisodeKey next = ScheduledKey(env);
  if (scene_is_unlimited(next.scene))
    prefetch_->Request(
        env, UnlimitedLayoutSpec(scene_names_[size_t(next.scene)], next.seed, next.index));
}

void BatchEnv::set_peds_max(int peds_max) {
  peds_max_ = std::clamp(peds_max, config_.crowd.peds_min, capacity_ - 1);
}

const Waypoint* BatchEnv::waypoints(int env) const {
  return &waypoints_[size_t(env) * kMaxWaypoints + slots_[env].wp_next];
}

void BatchEnv::SetWaypoints(int env, const Waypoint* waypoints, int count, bool discovery) {
  ReplaceWaypoints(env, waypoints, count);
  Slot& s = slots_[env];
  ++s.record.replans;
  s.record.discovery_replans += discovery;
  // Cells seen while the plan was made may already block it.
  if (observed()) {
    const RobotState& r = robots_[env];
    s.path_blocked = PathBlocked(beliefs_[size_t(env)], map_of(env).grid, r.x, r.y,
                                 this->waypoints(env), num_waypoints(env));
  }
}

void BatchEnv::ReplaceWaypoints(int env, const Waypoint* waypoints, int count) {
  Slot& s = slots_[env];
  s.wp_next = 0;
  s.wp_count = std::min(count, kMaxWaypoints);
  std::copy(waypoints, waypoints + s.wp_count, &waypoints_[size_t(env) * kMaxWaypoints]);
  // The observation the next action is chosen from names the waypoints its reward measures.
  const RobotState& r = robots_[env];
  sensor_->EncodeWaypoints(RobotPose{r.x, r.y, r.yaw}, s.goal, this->waypoints(env),
                           num_waypoints(env), &vector_obs_[size_t(env) * vector_size_]);
}

void BatchEnv::Reset() {
  for (int e = 0; e < num_envs_; ++e) ResetEnv(e, ScheduledKey(e));
}

void BatchEnv::ResetEnv(int env, const EpisodeKey& key) {
  if (key.scene < 0 || key.scene >= int(scenes_.size()))
    throw ConfigError("BatchEnv: scene index " + std::to_string(key.scene) + " out of range");
  if (key.num_peds < 0 || key.num_peds >= capacity_)
    throw ConfigError("BatchEnv: " + std::to_string(key.num_peds) +
                      " pedestrians exceed the capacity of " + std::to_string(capacity_ - 1) +
                      " (raise crowd.peds_max)");
  Slot& s = slots_[env];
  s.world = WorldFor(env, key);
  AStarPlanner& planner = planners_[std::min(omp_get_thread_num(), threads_ - 1)];
  const EpisodeSpec spec = SampleOn(key, &s.world, &planner);
  const PlanningMap& map = *s.world.map;
  ++s.episode;
  s.serial = (s.episode << 20) | uint64_t(env);
  s.key = key;
  s.scene = key.scene;
  s.rng = Rng(key.seed, key.index, kCrowdStream);
  s.goal = {spec.goal_x, spec.goal_y};
  s.wp_next = 0;
  s.wp_count = std::min<int>(int(spec.waypoints.size()), kMaxWaypoints);
  std::copy(spec.waypoints.begin(), spec.waypoints.begin() + s.wp_count,
            &waypoints_[size_t(env) * kMaxWaypoints]);
  s.prev_action[0] = s.prev_action[1] = 0;
  robots_[env] = RobotState{};
  robots_[env].x = spec.start_x;
  robots_[env].y = spec.start_y;
  robots_[env].yaw = spec.start_yaw;
  crowd_.obstacle_set[env] = key.scene;
  if (scene_is_unlimited(key.scene)) {
    crowd_.obstacle_set[env] = int(scenes_.size()) + env;
    obstacles_.Replace(crowd_.obstacle_set[env], s.world.obstacles);
  }
  SpawnCrowd(map, *s.world.walk, config_.crowd, config_.orca, env, key.num_peds, key.cooperative,
             spec.start_x, spec.start_y, s.rng, planner, crowd_, paths_);
  // Who moves each pedestrian; `mix` draws from a stream of its own, so the crowd's stream (and
  // with it every ORCA episode) stays what it is.
  // A group's members take their leader's model (a lower slot, so drawn already).
  Rng model_rng(key.seed, key.index, kCrowdModelStream);
  for (int i = 0; i < capacity_; ++i) {
    const size_t k = size_t(crowd_.Slot(env, i));
    ped_sfm_[k] = i > 0 && uses_sfm_ && (!uses_orca_ || model_rng.Uniform(0, 1) < 0.5);
    const int leader = paths_.group[k];
    if (leader >= 0) ped_sfm_[k] = ped_sfm_[size_t(crowd_.Slot(env, leader))];
  }
  s.record = EpisodeRecord{};
  s.record.cooperative = key.cooperative;
  s.record.num_peds = key.num_peds;
  s.record.scene = s.world.name;
  s.record.seed = key.seed;
  s.record.index = key.index;
  s.record.env = env;
  s.record.geodesic_m = spec.path_length_m;
  s.path_blocked = false;
  if (observed()) {
    const GlobalPlannerConfig& g = config_.global;
    beliefs_[size_t(env)].Reset(map, g.unknown_cost);
    if (g.observed_prior == "blurred")
      beliefs_[size_t(env)].SetBlurredPrior(map.grid, g.prior_block_m, g.prior_cost);
  }
  s.social.Start(spec.start_x, spec.start_y, spec.start_yaw, spec.goal_x, spec.goal_y,
                 config_.robot.dt_s);
  done_[env] = 0;
  if (!memory_.empty()) {
    PedMemory* mem = &memory_[size_t(env) * (capacity_ - 1)];
    for (int i = 0; i < capacity_ - 1; ++i) mem[i].age = config_.sensor.memory.steps + 1;
  }
  Observe(env);
  if (observed()) PlanOnBelief(env, std::min(omp_get_thread_num(), threads_ - 1));
  PrefetchNext(env);
}

void BatchEnv::PlanOnBelief(int env, int thread) {
  Slot& s = slots_[env];
  const OccupancyGrid& grid = map_of(env).grid;
  const RobotState& r = robots_[env];
  std::vector<Waypoint>& wps = belief_waypoints_[size_t(thread)];
  wps.assign(1, s.goal);
  int sx, sy, gx, gy;
  if (grid.WorldToCell(r.x, r.y, &sx, &sy) && grid.WorldToCell(s.goal.x, s.goal.y, &gx, &gy)) {
    // Seen-occupied cells are truly occupied, so the true path is open in the belief and a
    // path is always found; the goal alone is the fallback all the same.
    GridPath& path = belief_paths_[size_t(thread)];
    CostGrid& cost = belief_costs_[size_t(thread)];
    beliefs_[size_t(env)].FillCost(&cost);
    planners_[size_t(thread)].Plan(cost, grid.Index(sx, sy), grid.Index(gx, gy), &path);
    if (path.found) PathWaypoints(grid, path, config_.planner.waypoint_spacing_m, s.goal, &wps);
  }
  ReplaceWaypoints(env, wps.data(), int(wps.size()));
  s.path_blocked = false;
}

void BatchEnv::Observe(int env) {
  Slot& s = slots_[env];
  const RobotState& r = robots_[env];
  const size_t cells = size_t(sensor_->map_cells()) * sensor_->map_cells();
  const int first = crowd_.Slot(env, 1);  // slot 0 is the robot
  PedView peds;
  peds.x = &crowd_.px[first];
  peds.y = &crowd_.py[first];
  peds.vx = &crowd_.vx[first];
  peds.vy = &crowd_.vy[first];
  peds.radius = &crowd_.radius[first];
  peds.active = &crowd_.active[first];
  peds.count = capacity_ - 1;
  SensorOutput out;
  out.local_map = &local_maps_[env * cells];
  out.ped_map = &ped_maps_[env * cells];
  out.vector_obs = &vector_obs_[size_t(env) * vector_size_];
  if (observed()) {
    out.rays = &ray_stops_[size_t(env) * sensor_->num_rays()];
    out.world_seen = beliefs_[size_t(env)].seen();
  }
  const OccupancyGrid& grid = map_of(env).grid;
  const SensorResult res = sensor_->Sense(grid, RobotPose{r.x, r.y, r.yaw}, peds, s.goal,
                                          waypoints(env), num_waypoints(env), s.prev_action, out);
  s.visible_mask = res.visible_mask;
  s.nearest_visible_m = res.nearest_visible_dist_m;
  if (observed()) {
    MapBelief& belief = beliefs_[size_t(env)];
    belief.Observe(grid, out.rays, sensor_->num_rays());
    if (belief.newly_blocked() > 0 && !s.path_blocked)
      s.path_blocked = PathBlocked(belief, grid, r.x, r.y, waypoints(env), num_waypoints(env));
  }
  if (!memory_.empty()) Remember(env, RobotPose{r.x, r.y, r.yaw}, res.visible_mask);
}

void BatchEnv::Remember(int env, const RobotPose& pose, uint64_t visible) {
  const int forget = config_.sensor.memory.steps + 1;
  const int count = capacity_ - 1, first = crowd_.Slot(env, 1);
  PedMemory* mem = &memory_[size_t(env) * count];
  NearestPeds<int> near;  // the remembered ones (the visible ones have age 0)
  for (int i = 0; i < count; ++i) {
    PedMemory& m = mem[i];
    const int k = first + i;
    if (!crowd_.active[k]) {
      m.age = forget;
    } else if (i < kMaxSensedPeds && (visible >> i & 1)) {
      m = PedMemory{crowd_.px[k], crowd_.py[k], crowd_.vx[k], crowd_.vy[k], 0};
    } else if (m.age < forget) {
      ++m.age;
    }
    if (m.age < forget) near.Offer(i, Dist(pose.x, pose.y, m.x, m.y));
  }
  float* v = &vector_obs_[size_t(env) * vector_size_ + config_.sensor.MemoryOffset()];
  for (int j = 0; j < kObsPeds; ++j) {
    float* f = v + kObsPedFields * j;
    if (j >= near.count) {
      WriteNoPedestrian(f);
      continue;
    }
    const PedMemory& m = mem[near.item[j]];
    sensor_->EncodePedestrian(pose, m.x, m.y, m.vx, m.vy,
                              1.0f - 2.0f * float(m.age) / float(forget), f);
  }
}

int BatchEnv::NearestPedestrian(int env) const {
  const RobotState& robot = robots_[env];
  double best = 1e9;
  int nearest = -1;
  for (int i = 1; i < capacity_; ++i) {  // slot 0 is the robot's
    const int k = crowd_.Slot(env, i);
    if (!crowd_.active[k]) continue;
    const double d = Dist(robot.x, robot.y, crowd_.px[k], crowd_.py[k]);
    if (d < best) {
      best = d;
      nearest = k;
    }
  }
  return nearest;
}

double BatchEnv::NearestPedestrianDistance(int env) const {
  const int k = NearestPedestrian(env);
  if (k < 0) return 1e9;
  const RobotState& robot = robots_[env];
  return Dist(robot.x, robot.y, crowd_.px[k], crowd_.py[k]);
}

double BatchEnv::LeastTimeToCollision(int env, uint64_t among) const {
  // The robot slot carries the robot's velocity of this step (StepEnv).
  const int r = crowd_.Slot(env, 0);
  double ttc = kTtcHorizonS;
  for (int i = 1; i < capacity_; ++i) {
    const int k = crowd_.Slot(env, i);
    const bool listed = i - 1 < 64 ? ((among >> (i - 1)) & 1) != 0 : among == ~uint64_t(0);
    if (!crowd_.active[k] || !listed) continue;
    ttc = std::min(ttc, TimeToCollision(crowd_.px[k] - crowd_.px[r], crowd_.py[k] - crowd_.py[r],
                                        crowd_.vx[k] - crowd_.vx[r], crowd_.vy[k] - crowd_.vy[r],
                                        config_.episode.collision_radius_m));
  }
  return ttc;
}

bool BatchEnv::BrokenState(int env) const {
  const RobotState& r = robots_[env];
  if (!std::isfinite(r.x) || !std::isfinite(r.y) || !std::isfinite(r.yaw)) return true;
  for (int i = 0; i < capacity_; ++i) {
    const int k = crowd_.Slot(env, i);
    if (crowd_.active[k] && !(std::isfinite(crowd_.px[k]) && std::isfinite(crowd_.py[k])))
      return true;
  }
  return false;
}

void BatchEnv::Step() {
  finished_.clear();
  std::vector<std::exception_ptr> errors(threads_);
#pragma omp parallel num_threads(threads_)
  {
    const int t = omp_get_thread_num();
#pragma omp for schedule(dynamic, 4)
    for (int e = 0; e < num_envs_; ++e) {
      try {
        StepEnv(e, t);
      } catch (...) {
        // Exceptions may not leave a parallel region; the first is rethrown below.
        if (!errors[t]) errors[t] = std::current_exception();
      }
    }
  }
  for (auto& err : errors)
    if (err) std::rethrow_exception(err);
  for (int e = 0; e < num_envs_; ++e) {
    if (!ended_now_[e]) continue;
    finished_.push_back(final_records_[e]);
  }
}

void BatchEnv::StepEnv(int env, int thread) {
  Slot& s = slots_[env];
  terminated_[env] = truncated_[env] = info_[env] = ended_now_[env] = 0;
  rewards_[env] = 0;
  if (done_[env]) return;
  const PlanningMap& map = *s.world.map;
  RobotState& robot = robots_[env];
  const double px0 = robot.x, py0 = robot.y, yaw0 = robot.yaw;
  uint8_t info = 0;

  // Robot: clamp, the stuck rule, kinematics and wall contact.
  double a0 = actions_[2 * env], a1 = actions_[2 * env + 1];
  const double r0 = s.rng.Uniform(-1, 1), r1 = s.rng.Uniform(-1, 1);
  const RobotStepResult rs = StepRobot(map.grid, config_.robot, a0, a1, r0, r1, &robot);
  if (rs.blocked) info |= kInfoWallContact;
  if (rs.random_action) info |= kInfoRandomAction;
  if (rs.action_clamped) info |= kInfoActionClamped;
  s.prev_action[0] = float(robot.v / config_.robot.max_speed_mps);
  s.prev_action[1] = float(robot.omega / config_.robot.max_turn_rps);
  if (!std::isfinite(s.prev_action[0])) s.prev_action[0] = 0;
  if (!std::isfinite(s.prev_action[1])) s.prev_action[1] = 0;

  // Pedestrians: the robot slot carries its real velocity, then ORCA's two phases on this env.
  const int rslot = crowd_.Slot(env, 0);
  crowd_.px[rslot] = float(robot.x);
  crowd_.py[rslot] = float(robot.y);
  const double moved = Dist(robot.x, robot.y, px0, py0);
  crowd_.vx[rslot] = float((robot.x - px0) / config_.robot.dt_s);
  crowd_.vy[rslot] = float((robot.y - py0) / config_.robot.dt_s);
  const uint8_t* sfm_row = &ped_sfm_[size_t(rslot)];
  SetPreferredVelocities(config_.orca, env, crowd_, paths_, sfm_row);
  if (uses_orca_)
    OrcaComputeVelocities(config_.orca, obstacles_, crowd_, env, env + 1,
                          workspace_->scratch(thread));
  if (uses_sfm_)  // overwrites the new velocities of its pedestrians
    SfmComputeVelocities(config_.sfm, sfm_factors_, config_.orca, obstacles_, crowd_, env, sfm_row,
                         config_.crowd.group_lambda > 0 ? &paths_.group[size_t(rslot)] : nullptr);
  OrcaCommit(config_.orca, obstacles_, crowd_, env, env + 1);
  UpdatePedestrians(*s.world.walk, config_.crowd, config_.orca, env, s.rng, planners_[thread],
                    crowd_, paths_);

  if (BrokenState(env)) {
    // A NaN state is our bug or a bad config: count it, flag it, and end the episode as a
    // truncation (a failure that is neither success nor collision) so no result goes missing.
#pragma omp atomic
    ++broken_resets_;
    s.record.timeout = true;
    s.record.broken = true;
    info_[env] = kInfoBrokenReset | kInfoTimeout;
    truncated_[env] = 1;
    EndEpisode(env);
    return;
  }

  // Events: pedestrian distances, goal.
  const double min_ped = NearestPedestrianDistance(env);
  const EpisodeConfig& ep = config_.episode;
  const bool collision = min_ped < ep.collision_radius_m;
  const bool success = !collision && Dist(robot.x, robot.y, s.goal.x, s.goal.y) <= ep.goal_radius_m;

  // Waypoints: reaching one of the next few drops it and those before it (never the goal).
  RewardInputs in;
  Waypoint* wp = &waypoints_[size_t(env) * kMaxWaypoints];
  const int look_end = std::min(s.wp_count, s.wp_next + config_.reward.waypoint_lookahead);
  for (int k = look_end - 1; k >= s.wp_next; --k) {
    if (Dist(robot.x, robot.y, wp[k].x, wp[k].y) <= config_.reward.waypoint_radius_m) {
      in.waypoint_reached = true;
      s.wp_next = std::min(k + 1, s.wp_count - 1);
      break;
    }
  }
  const Waypoint next = s.wp_next < s.wp_count ? wp[s.wp_next] : s.goal;
  in.waypoint_dist_prev_m = Dist(px0, py0, next.x, next.y);
  in.waypoint_dist_now_m = Dist(robot.x, robot.y, next.x, next.y);
  in.waypoint_bearing_prev = WrapAngle(std::atan2(next.y - py0, next.x - px0) - yaw0);
  in.waypoint_bearing_now = WrapAngle(std::atan2(next.y - robot.y, next.x - robot.x) - robot.yaw);
  in.reached_goal = success;
  in.ped_collision = collision;
  in.wall_contact = rs.blocked;

  // Observation (also gives the nearest visible pedestrian for the avoidance term).
  Observe(env);
  in.nearest_visible_ped_m = s.nearest_visible_m;
  in.nearest_ped_m = min_ped;
  if (config_.reward.ped_ttc > 0) in.visible_ttc_s = LeastTimeToCollision(env, s.visible_mask);
  const RewardTerms reward =
      ComputeReward(config_.reward, config_.robot, ep.collision_radius_m, in);
  rewards_[env] = float(reward.total);

  // The episode record.
  EpisodeRecord& rec = s.record;
  ++rec.steps;
  if (min_ped < ep.psv_radius_m) ++rec.psv_steps;
  if (rs.blocked) ++rec.wall_contacts;
  if (rs.random_action) ++rec.random_actions;
  if (rs.action_clamped) ++rec.clamped_actions;
  rec.path_length_m += moved;
  rec.min_ped_dist_m = std::min(rec.min_ped_dist_m, min_ped);
  s.social.Step(robot.x, robot.y, robot.yaw, min_ped, min_ped < ep.psv_radius_m,
                LeastTimeToCollision(env));

  // Termination: success and collision end the episode; the time limit truncates it.
  const bool timeout = !success && !collision && rec.steps >= ep.max_steps;
  if (success) info |= kInfoSuccess;
  if (collision) info |= kInfoPedCollision;
  if (timeout) info |= kInfoTimeout;
  info_[env] = info;
  terminated_[env] = success || collision;
  truncated_[env] = timeout;
  if (!(success || collision || timeout)) return;
  rec.success = success;
  rec.ped_collision = collision;
  rec.timeout = timeout;
  EndEpisode(env);
}

void BatchEnv::EndEpisode(int env) {
  ended_now_[env] = 1;
  Slot& s = slots_[env];
  s.record.social = s.social.Finish(s.record.success, s.record.geodesic_m);
  final_records_[env] = slots_[env].record;
  final_nearest_visible_[env] = slots_[env].nearest_visible_m;
  // Keep the last observation for bootstrapping, then start the next episode.
  const size_t cells = size_t(sensor_->map_cells()) * sensor_->map_cells();
  std::memcpy(&final_local_maps_[env * cells], &local_maps_[env * cells], cells);
  std::memcpy(&final_ped_maps_[env * cells], &ped_maps_[env * cells], cells);
  std::memcpy(&final_vector_obs_[size_t(env) * vector_size_],
              &vector_obs_[size_t(env) * vector_size_], sizeof(float) * vector_size_);
  if (auto_reset_) {
    ResetEnv(env, ScheduledKey(env));
  } else {
    done_[env] = 1;
  }
}

}  // namespace socnav
