#include "engine/replanner.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include "core/error.h"

namespace socnav {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int kLatencyRing = 1024;

// Nearest-rank percentile of sorted values.
double Percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const size_t rank = size_t(std::ceil(q * double(sorted.size())));
  return sorted[std::min(sorted.size(), std::max<size_t>(rank, 1)) - 1];
}

}  // namespace

void SnapshotRequest(const BatchEnv& env, int e, GlobalPlanRequest* req) {
  // Visible pedestrians: bit i of the mask is crowd slot e * capacity + i + 1.
  const CrowdState& crowd = env.crowd();
  req->num_peds = 0;
  uint64_t mask = env.visible_mask(e);
  while (mask) {
    const int i = __builtin_ctzll(mask);
    mask &= mask - 1;
    const int k = crowd.Slot(e, i + 1);
    if (i + 1 >= crowd.capacity() || !crowd.active[size_t(k)]) continue;
    req->AddPed(crowd.px[size_t(k)], crowd.py[size_t(k)], crowd.vx[size_t(k)], crowd.vy[size_t(k)]);
  }
  const RobotState& robot = env.robot(e);
  req->map = &env.map_of(e);
  req->robot_x = robot.x;
  req->robot_y = robot.y;
  req->robot_yaw = robot.yaw;
  req->goal = env.goal(e);
  req->remaining_steps = env.config().episode.max_steps - env.episode_steps(e);
  req->base_cost = nullptr;
}

struct Replanner::Impl {
  // One env's request and result. While `outstanding`, req and result belong to the worker
  // until `done` is set (release); the main thread reads the result after seeing it (acquire).
  struct Slot {
    GlobalPlanRequest req;
    GlobalPlanResult result;
    std::atomic<bool> done{false};
    bool outstanding = false;
    uint64_t serial = 0;        // the env's episode serial at the request
    int request_step = 0;       // the episode step at the request
    int retry_step = 0;         // after a fallback: no request before this step ...
    uint64_t retry_serial = 0;  // ... of this episode (a later episode is not held back)
    bool discovery = false;     // a newly seen wall on the path triggered the request
    CostGrid belief;            // map_knowledge observed: the env's belief costs at the request
    // The map req.map points at, held until the next request: an unlimited scene's slot may
    // start an episode on a new layout while this one is still being planned on.
    std::shared_ptr<const PlanningMap> map;
    Clock::time_point enqueued;
  };

  GlobalPlannerConfig config;
  GlobalPlannerKind kind = GlobalPlannerKind::kNone;
  bool eval = false;
  std::vector<std::unique_ptr<Slot>> slots;
  uint64_t next_version = 0;

  // Guarded by mu: the queue, in_flight, stop, completed and the latency rings.
  std::mutex mu;
  std::condition_variable work_cv;  // a request was queued, or stop
  std::condition_variable done_cv;  // a request finished, or queue space freed
  std::vector<int> queue;           // ring of env indices
  size_t queue_head = 0, queue_size = 0;
  int64_t in_flight = 0;
  bool stop = false;
  int64_t completed = 0;
  double plan_total_ms = 0;
  std::vector<double> latency_ms, plan_ms;  // rings of kLatencyRing
  int64_t latency_count = 0;

  // Main thread only.
  ReplanCounters main_counters;

  std::vector<std::unique_ptr<GlobalPlanner>> planners;  // one per worker
  std::vector<std::thread> workers;

  void Work(int worker) {
    GlobalPlanner& planner = *planners[size_t(worker)];
    for (;;) {
      int e;
      {
        std::unique_lock<std::mutex> lock(mu);
        work_cv.wait(lock, [&] { return stop || queue_size > 0; });
        if (stop) return;
        e = queue[queue_head];
        queue_head = (queue_head + 1) % queue.size();
        --queue_size;
      }
      done_cv.notify_all();  // queue space for a waiting eval-mode Update
      Slot& s = *slots[size_t(e)];
      planner.Plan(s.req, &s.result);
      const double ms =
          std::chrono::duration<double, std::milli>(Clock::now() - s.enqueued).count();
      {
        std::lock_guard<std::mutex> lock(mu);
        ++completed;
        const size_t k = size_t(latency_count++ % kLatencyRing);
        latency_ms[k] = ms;
        plan_ms[k] = s.result.ms;
        plan_total_ms += s.result.ms;
        --in_flight;
        s.done.store(true, std::memory_order_release);
      }
      done_cv.notify_all();
    }
  }

  void Wait(Slot& s) {
    if (s.done.load(std::memory_order_acquire)) return;
    std::unique_lock<std::mutex> lock(mu);
    done_cv.wait(lock, [&] { return s.done.load(std::memory_order_acquire); });
  }

  // Takes a finished, current result: new waypoints or a counted fallback.
  void Take(BatchEnv& env, int e, Slot& s) {
    s.outstanding = false;
    ReplanCounters& c = main_counters;
    if (s.result.version != s.req.version) {
      ++c.stale;
      return;
    }
    if (s.result.found) {
      env.SetWaypoints(e, s.result.waypoints.data(), int(s.result.waypoints.size()), s.discovery);
      ++c.applied;
      return;
    }
    ++c.fallbacks;
    s.retry_serial = s.serial;
    s.retry_step = s.request_step + config.fallback_backoff_steps;
    if (s.result.fallback == PlanFallback::kTooLong)
      ++c.fallback_too_long;
    else if (s.result.fallback == PlanFallback::kStartBlocked)
      ++c.fallback_start_blocked;
    else
      ++c.fallback_no_path;
  }

  // Snapshots env e into its slot and queues it when a trigger holds: a visible pedestrian near
  // the next waypoints, or (map_knowledge observed) a newly seen wall across the path. True
  // when queued.
  bool MaybeRequest(const BatchEnv& env, int e, Slot& s) {
    if (s.retry_serial == env.episode_serial(e) && env.episode_steps(e) < s.retry_step)
      return false;
    GlobalPlanRequest& req = s.req;
    SnapshotRequest(env, e, &req);
    s.map = env.shared_map_of(e);
    const bool discovery = env.path_blocked(e);
    if (!discovery &&
        (req.num_peds == 0 || !ReplanTriggered(config, env.waypoints(e), env.num_waypoints(e),
                                               req.peds.data(), req.num_peds)))
      return false;
    s.discovery = discovery;
    if (const MapBelief* belief = env.belief(e)) {
      // The belief as it is now: the env goes on updating its own while the plan is made.
      // One request per env at a time, so the slot's copy is the worker's until it is done.
      belief->FillCost(&s.belief);
      req.base_cost = &s.belief;
    }
    req.version = ++next_version;
    s.serial = env.episode_serial(e);
    s.request_step = env.episode_steps(e);
    {
      std::unique_lock<std::mutex> lock(mu);
      if (queue_size == queue.size()) {
        if (!eval) {
          ++main_counters.refused;
          return false;
        }
        // Eval: back-pressure by waiting, so what runs never depends on timing.
        done_cv.wait(lock, [&] { return queue_size < queue.size(); });
      }
      s.done.store(false, std::memory_order_relaxed);
      s.outstanding = true;
      s.enqueued = Clock::now();
      queue[(queue_head + queue_size++) % queue.size()] = e;
      ++in_flight;
    }
    work_cv.notify_one();
    ++main_counters.requests;
    return true;
  }
};

Replanner::Replanner(const GlobalPlannerConfig& config, const BatchEnv& env)
    : config_(config), impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.config = config;
  m.kind = ParseGlobalPlannerKind(config.planner);
  m.eval = config.mode == "eval";
  if (m.kind == GlobalPlannerKind::kNone) return;
  if (env.capacity() - 1 > kMaxPlanPeds)
    throw ConfigError("global planner: " + std::to_string(env.capacity() - 1) +
                      " pedestrian slots exceed the planner's " + std::to_string(kMaxPlanPeds));
  m.slots.reserve(size_t(env.num_envs()));
  for (int e = 0; e < env.num_envs(); ++e) {
    m.slots.push_back(std::make_unique<Impl::Slot>());
    // Room for a long detour, so applying a plan does not allocate.
    m.slots.back()->result.waypoints.reserve(BatchEnv::kMaxWaypoints);
  }
  m.queue.assign(size_t(config.queue_capacity), 0);
  m.latency_ms.assign(kLatencyRing, 0.0);
  m.plan_ms.assign(kLatencyRing, 0.0);
  for (int t = 0; t < config.threads; ++t) {
    m.planners.push_back(std::make_unique<GlobalPlanner>(m.kind, config, env.config()));
    // Every scene's buffers now: allocating them later, in a worker, page-faults and flushes
    // TLBs under the running env step.
    for (int scene = 0; scene < int(env.scene_names().size()); ++scene)
      if (!env.scene_is_unlimited(scene)) m.planners.back()->Warm(env.map(scene));
  }
  for (int t = 0; t < config.threads; ++t) m.workers.emplace_back([&m, t] { m.Work(t); });
}

Replanner::~Replanner() {
  Impl& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.mu);
    m.stop = true;
  }
  m.work_cv.notify_all();
  // A worker finishes the plan it holds; queued requests are abandoned.
  for (std::thread& t : m.workers) t.join();
}

void Replanner::Update(BatchEnv& env) {
  Impl& m = *impl_;
  if (m.kind == GlobalPlannerKind::kNone) return;
  const uint8_t* done = env.done();
  const int latency = config_.latency_steps;
  for (int e = 0; e < env.num_envs(); ++e) {
    Impl::Slot& s = *m.slots[size_t(e)];
    const int step = env.episode_steps(e);
    if (s.outstanding) {
      bool ready = s.done.load(std::memory_order_acquire);
      if (s.serial != env.episode_serial(e) || done[e]) {
        // The episode ended: drop the result. Eval waits it out so the env's next request
        // is not delayed by timing.
        if (!ready && m.eval) {
          m.Wait(s);
          ready = true;
        }
        if (!ready) continue;
        s.outstanding = false;
        ++m.main_counters.stale;
      } else if (m.eval) {
        if (step < s.request_step + latency) continue;
        m.Wait(s);
        m.Take(env, e, s);
      } else {
        if (!ready) continue;
        m.Take(env, e, s);
      }
    }
    if (done[e]) continue;
    if (m.MaybeRequest(env, e, s) && m.eval && latency == 0) {
      // Zero latency: the plan is used in this very step.
      m.Wait(s);
      m.Take(env, e, s);
    }
  }
}

void Replanner::Drain() {
  Impl& m = *impl_;
  if (m.kind == GlobalPlannerKind::kNone) return;
  std::unique_lock<std::mutex> lock(m.mu);
  m.done_cv.wait(lock, [&] { return m.in_flight == 0; });
}

bool Replanner::Outstanding(int env) const {
  const Impl& m = *impl_;
  return env >= 0 && env < int(m.slots.size()) && m.slots[size_t(env)]->outstanding;
}

ReplanCounters Replanner::counters() const {
  Impl& m = *impl_;
  ReplanCounters c = m.main_counters;
  std::vector<double> lat, plan;
  {
    std::lock_guard<std::mutex> lock(m.mu);
    c.completed = m.completed;
    c.in_flight = m.in_flight;
    c.plan_total_ms = m.plan_total_ms;
    const size_t n = size_t(std::min<int64_t>(m.latency_count, kLatencyRing));
    lat.assign(m.latency_ms.begin(), m.latency_ms.begin() + long(n));
    plan.assign(m.plan_ms.begin(), m.plan_ms.begin() + long(n));
  }
  c.dropped = c.stale + c.refused;
  for (const auto& s : m.slots) c.awaiting += s->outstanding;
  std::sort(lat.begin(), lat.end());
  std::sort(plan.begin(), plan.end());
  c.latency_p50_ms = Percentile(lat, 0.50);
  c.latency_p95_ms = Percentile(lat, 0.95);
  c.latency_p99_ms = Percentile(lat, 0.99);
  c.plan_p50_ms = Percentile(plan, 0.50);
  return c;
}

}  // namespace socnav
