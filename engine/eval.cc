#include "engine/eval.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "core/error.h"
#include "core/files.h"
#include "engine/hdf5.h"
#include "engine/local_policy.h"
#include "engine/records.h"
#include "envs/map_loaders.h"
#include "envs/scenes.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;

constexpr const char* kConfigFile = "config.yaml";
constexpr const char* kEpisodesFile = "episodes.csv";
constexpr const char* kSummaryFile = "summary.json";
constexpr const char* kTableFile = "table.md";
constexpr const char* kPartialFile = "episodes.partial.jsonl";
constexpr const char* kTrajectoriesFile = "trajectories.h5";
constexpr const char* kTrajectoriesPartial = "trajectories.partial.h5";
constexpr const char* kTrajectoryFormat = "socnav-trajectories/1";

std::string Join(const std::vector<std::string>& items, const char* sep) {
  std::string s;
  for (const auto& i : items) s += (s.empty() ? "" : sep) + i;
  return s;
}

std::string PedsText(const std::vector<int>& peds) {
  std::vector<int> sorted = peds;
  std::sort(sorted.begin(), sorted.end());
  bool contiguous = sorted.size() > 2;
  for (size_t i = 1; i < sorted.size(); ++i) contiguous &= sorted[i] == sorted[i - 1] + 1;
  if (contiguous && sorted == peds)
    return std::to_string(sorted.front()) + ".." + std::to_string(sorted.back());
  std::vector<std::string> s;
  for (int p : peds) s.push_back(std::to_string(p));
  return Join(s, ",");
}

// FNV-1a: a stable hash of a scene name (std::hash may differ between library versions).
uint32_t Fnv1a(const std::string& s) {
  uint32_t h = 2166136261u;
  for (unsigned char c : s) h = (h ^ c) * 16777619u;
  return h;
}

double Round4(double x) { return std::round(x * 1e4) / 1e4; }

// ---------------------------------------------------------------------------------------------
// Summary statistics over integer counts, so they never depend on summation order.
struct Stats {
  int64_t episodes = 0, success = 0, collision = 0, timeout = 0;
  int64_t steps = 0, psv_steps = 0, success_steps = 0;
  void Add(const EvalOutcome& o) {
    ++episodes;
    success += o.success;
    collision += o.collision;
    timeout += o.timeout;
    steps += o.steps;
    psv_steps += o.psv_steps;
    if (o.success) success_steps += o.steps;
  }
  nlohmann::json ToJson() const {
    nlohmann::json j = nlohmann::json::object();
    const double n = double(std::max<int64_t>(1, episodes));
    j["episodes"] = episodes;
    j["success"] = success;
    j["collision"] = collision;
    j["timeout"] = timeout;
    j["steps"] = steps;
    j["psv_steps"] = psv_steps;
    j["sr"] = Round4(100.0 * double(success) / n);
    j["co"] = Round4(100.0 * double(collision) / n);
    j["to"] = Round4(100.0 * double(timeout) / n);
    j["psv"] = Round4(steps > 0 ? 100.0 * double(psv_steps) / double(steps) : 0.0);
    // TS: mean steps of the successful episodes; null when none succeeded.
    j["ts"] = success > 0 ? nlohmann::json(Round4(double(success_steps) / double(success)))
                          : nlohmann::json();
    return j;
  }
};

// ---------------------------------------------------------------------------------------------
// CSV: our columns first, then the record's, without its env slot (that depends on scheduling).
std::vector<std::string> SplitCsv(const std::string& row) {
  std::vector<std::string> cells;
  std::string cur;
  for (char c : row) {
    if (c == ',') {
      cells.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  cells.push_back(cur);
  return cells;
}

int RecordEnvColumn() {
  const auto header = SplitCsv(RecordCsvHeader());
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == "env") return int(i);
  return -1;
}

std::string DropColumn(const std::string& row, int column) {
  if (column < 0) return row;
  auto cells = SplitCsv(row);
  if (column < int(cells.size())) cells.erase(cells.begin() + column);
  return Join(cells, ",");
}

std::string EpisodesCsvHeader() {
  return "episode,local,global,mode," + DropColumn(RecordCsvHeader(), RecordEnvColumn());
}

std::string EpisodesCsvRow(const EvalRunConfig& config, const EvalEpisode& ep,
                           const EpisodeRecord& r) {
  return std::to_string(ep.ordinal) + "," + config.eval.local + "," + config.global.planner + "," +
         (ep.cooperative ? "coop" : "uncoop") + "," +
         DropColumn(RecordCsvRow(r), RecordEnvColumn());
}

// ---------------------------------------------------------------------------------------------
// What decides an episode's outcome; thread, env counts and output options are left out so a
// run may resume with other values of them.
std::string ResultDefiningYaml(EvalRunConfig c) {
  c.eval.num_envs = 1;
  c.eval.threads = 0;
  c.eval.trajectories = false;
  c.env.threads = 0;
  c.global.threads = 1;
  return ConfigToYaml(c);
}

// The first line where two YAML texts differ, for the refusal message.
std::string FirstDifference(const std::string& a, const std::string& b) {
  std::istringstream sa(a), sb(b);
  std::string la, lb;
  while (true) {
    const bool ga = bool(std::getline(sa, la)), gb = bool(std::getline(sb, lb));
    if (!ga && !gb) return "";
    if (!ga) la = "(end)";
    if (!gb) lb = "(end)";
    if (la != lb) {
      auto trim = [](std::string s) {
        return s.substr(std::min(s.find_first_not_of(' '), s.size()));
      };
      return "'" + trim(la) + "' there, '" + trim(lb) + "' here";
    }
  }
}

std::string Clock(double seconds) {
  const int64_t s = int64_t(std::max(0.0, seconds));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", (long long)(s / 3600),
                (long long)(s / 60 % 60), (long long)(s % 60));
  return buf;
}

// The progress line: \r-updated on a terminal, a plain line every ~10 s otherwise.
class Progress {
 public:
  Progress(bool enabled, int64_t total, int64_t already)
      : enabled_(enabled),
        tty_(::isatty(::fileno(stderr)) == 1),
        total_(total),
        already_(already),
        start_(std::chrono::steady_clock::now()),
        last_(start_) {}
  void Update(int64_t done, bool force = false) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    if (!force && since < (tty_ ? 0.25 : 10.0)) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const int64_t here = done - already_;
    const std::string eta =
        here > 0 ? Clock(elapsed / double(here) * double(total_ - done)) : std::string("?");
    std::fprintf(stderr, "%seval: %lld/%lld episodes (%.1f%%), elapsed %s, ETA %s%s",
                 tty_ ? "\r" : "", (long long)done, (long long)total_,
                 total_ > 0 ? 100.0 * double(done) / double(total_) : 100.0, Clock(elapsed).c_str(),
                 eta.c_str(), tty_ ? "\033[K" : "\n");
    std::fflush(stderr);
    dirty_ = tty_;
  }
  void End() {
    if (dirty_) std::fprintf(stderr, "\n");
    dirty_ = false;
  }

 private:
  bool enabled_, tty_;
  int64_t total_, already_;
  std::chrono::steady_clock::time_point start_, last_;
  bool dirty_ = false;
};

// ---------------------------------------------------------------------------------------------
// Trajectories: the step loop copies state into per-slot buffers; one writer thread owns the
// HDF5 file and writes each finished episode as a group.
struct EpisodeTrajectory {
  int ordinal = 0;
  int num_peds = 0;
  std::vector<float> robot;          // [T+1, 5] x, y, yaw, v, omega; row 0 is the start
  std::vector<float> peds_xy;        // [T+1, P, 2]
  std::vector<uint8_t> peds_active;  // [T+1, P]
  std::vector<float> waypoints;      // [R, 3] step, x, y: each set in force from that step on
  std::vector<Waypoint> last_set;    // the last recorded set (for change detection)
  double goal_x = 0, goal_y = 0;
  nlohmann::json attrs;  // record fields and episode identity
  int rows() const { return int(robot.size() / 5); }
};

void RecordState(const BatchEnv& env, int e, EpisodeTrajectory& t) {
  const RobotState& r = env.robot(e);
  t.robot.insert(t.robot.end(), {float(r.x), float(r.y), float(r.yaw), float(r.v), float(r.omega)});
  const CrowdState& c = env.crowd();
  for (int i = 1; i <= t.num_peds; ++i) {
    const int k = c.Slot(e, i);
    t.peds_xy.push_back(c.px[k]);
    t.peds_xy.push_back(c.py[k]);
    t.peds_active.push_back(c.active[k]);
  }
}

// A new waypoint set is recorded when the remaining waypoints are not the tail of the last
// recorded set: reaching waypoints adds nothing, a replan does.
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

class TrajectoryWriter {
 public:
  explicit TrajectoryWriter(h5::File file) : file_(std::move(file)) {
    episodes_ = std::make_unique<h5::Group>(file_.Has("episodes") ? file_.OpenGroup("episodes")
                                                                  : file_.CreateGroup("episodes"));
    thread_ = std::thread([this] { Loop(); });
  }
  ~TrajectoryWriter() { Finish(); }

  void Push(std::unique_ptr<EpisodeTrajectory> t) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      queue_.push_back(std::move(t));
    }
    cv_.notify_one();
  }
  // Writes what is queued, stops the thread and closes the file; rethrows a write error.
  void Finish() {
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

 private:
  void Loop() {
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

  void Write(const EpisodeTrajectory& t) {
    const std::string name = std::to_string(t.ordinal);
    if (episodes_->Has(name)) episodes_->Remove(name);  // a half-written group of a killed run
    h5::Group g = episodes_->CreateGroup(name);
    const size_t rows = size_t(t.rows()), peds = size_t(t.num_peds);
    g.Write<float>("robot", t.robot, {rows, 5});
    g.Write<float>("peds_xy", t.peds_xy, {rows, peds, 2});
    g.Write<uint8_t>("peds_active", t.peds_active, {rows, peds});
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

// ---------------------------------------------------------------------------------------------
// Resume: one JSON line per finished episode.
struct PartialLine {
  EvalOutcome outcome;
  std::string csv_row;
};

std::string PartialJson(const EvalEpisode& ep, const EpisodeRecord& r, const std::string& csv_row) {
  nlohmann::json j = nlohmann::json::object();
  j["episode"] = ep.ordinal;
  j["csv"] = csv_row;
  j["record"] = RecordToJson(r);
  return j.dump();
}

// Reads the lines that match the episode list; a torn last line (a kill mid-write) or a line
// of another list is skipped.
std::map<int, PartialLine> LoadPartial(const fs::path& path, const std::vector<EvalEpisode>& list,
                                       int* skipped) {
  std::map<int, PartialLine> out;
  *skipped = 0;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    try {
      const auto j = nlohmann::json::parse(line);
      const int ord = j.at("episode").get<int>();
      if (ord < 0 || ord >= int(list.size())) throw std::runtime_error("ordinal");
      const EvalEpisode& ep = list[size_t(ord)];
      const auto& r = j.at("record");
      if (r.at("scene").get<std::string>() != ep.scene ||
          r.at("seed").get<uint64_t>() != ep.key.seed ||
          r.at("index").get<uint64_t>() != ep.key.index || r.at("peds").get<int>() != ep.num_peds ||
          r.at("coop").get<bool>() != ep.cooperative)
        throw std::runtime_error("key");
      PartialLine p;
      p.outcome.ordinal = ord;
      p.outcome.success = r.at("success").get<bool>();
      p.outcome.collision = r.at("collision").get<bool>();
      p.outcome.timeout = r.at("timeout").get<bool>();
      p.outcome.steps = r.at("steps").get<int>();
      p.outcome.psv_steps = r.at("psv_steps").get<int>();
      p.csv_row = j.at("csv").get<std::string>();
      out[ord] = std::move(p);
    } catch (const std::exception&) {
      ++*skipped;
    }
  }
  return out;
}

void RemoveIfPresent(const fs::path& p) {
  std::error_code ec;
  fs::remove(p, ec);
}

}  // namespace

// -----------------------------------------------------------------------------------------------
ResolvedEval ResolveEvalConfig(const EvalRunConfig& input) {
  ResolvedEval out;
  out.config = input;
  EvalRunConfig& c = out.config;
  EvalConfig& e = c.eval;
  if (e.modes.empty()) throw ConfigError("config: eval.modes is empty (use coop, uncoop or both)");
  for (size_t i = 0; i < e.modes.size(); ++i) {
    if (e.modes[i] != "coop" && e.modes[i] != "uncoop")
      throw ConfigError("config: eval.modes[" + std::to_string(i) + "]: '" + e.modes[i] +
                        "' is not one of: coop, uncoop");
    if (std::count(e.modes.begin(), e.modes.end(), e.modes[i]) > 1)
      throw ConfigError("config: eval.modes lists '" + e.modes[i] + "' twice");
  }
  if (e.peds.empty()) throw ConfigError("config: eval.peds is empty");
  for (int p : e.peds)
    if (std::count(e.peds.begin(), e.peds.end(), p) > 1)
      throw ConfigError("config: eval.peds lists " + std::to_string(p) + " twice");
  if (e.local.empty()) throw ConfigError("config: eval.local is empty");

  // Scenes: an explicit list, or the split of a scene set ("auto" picks one and says why).
  if (!e.scenes.empty()) {
    out.maps = e.scenes;
    out.scene_note = "scenes: the " + std::to_string(out.maps.size()) + " listed in eval.scenes";
  } else {
    std::string set = e.scene_set;
    std::string why;
    if (set == "auto") {
      set = ResolveAutoSceneSet(e.split, ResolveMapsDir(c.maps.dir), &why);
      why = " (" + why + ")";
    }
    const SceneSet scene_set = LoadSceneSet(ResolveSceneSetPath(set));
    out.maps = scene_set.Split(e.split);
    e.scene_set = set;
    out.scene_note =
        "scenes: " + set + "/" + e.split + " (" + std::to_string(out.maps.size()) + ")" + why;
  }
  if (out.maps.empty()) throw ConfigError("config: no scenes to evaluate");
  for (const auto& m : out.maps)
    if (std::count(out.maps.begin(), out.maps.end(), m) > 1)
      throw ConfigError("config: scene '" + m + "' is listed twice");

  // The world follows eval: the same scenes, seed and threads; room for the largest crowd.
  c.env.scenes = e.scenes.empty() ? e.scene_set : c.env.scenes;
  c.env.split = e.split;
  c.env.seed = e.seed;
  c.env.threads = e.threads;
  c.crowd.peds_min = *std::min_element(e.peds.begin(), e.peds.end());
  c.crowd.peds_max = *std::max_element(e.peds.begin(), e.peds.end());
  // Evaluation applies plans after a fixed number of steps, so results never depend on timing.
  c.global.mode = "eval";
  return out;
}

uint64_t EvalEpisodeIndex(const std::string& scene, int num_peds, int i) {
  // 31 hash bits keep the index below 2^63 (it is stored as a signed 64-bit attribute).
  return (uint64_t(Fnv1a(scene) & 0x7fffffffu) << 32) | (uint64_t(num_peds & 0xfff) << 20) |
         uint64_t(i & 0xfffff);
}

std::vector<EvalEpisode> MakeEpisodeList(const EvalRunConfig& config,
                                         const std::vector<std::string>& maps) {
  std::vector<EvalEpisode> list;
  const EvalConfig& e = config.eval;
  for (size_t s = 0; s < maps.size(); ++s)
    for (int peds : e.peds)
      for (const std::string& mode : e.modes)
        for (int i = 0; i < e.episodes; ++i) {
          EvalEpisode ep;
          ep.ordinal = int(list.size());
          ep.scene = maps[s];
          ep.num_peds = peds;
          ep.cooperative = mode == "coop";
          ep.key.scene = int(s);
          ep.key.num_peds = peds;
          ep.key.cooperative = ep.cooperative;
          ep.key.seed = e.seed;
          ep.key.index = EvalEpisodeIndex(maps[s], peds, i);
          list.push_back(ep);
        }
  return list;
}

nlohmann::json Summarize(const EvalRunConfig& config, const std::vector<EvalEpisode>& episodes,
                         const std::vector<EvalOutcome>& outcomes) {
  Stats pooled;
  std::map<std::string, Stats> by_mode, by_peds;
  std::map<std::string, Stats> by_scene;
  std::map<std::string, std::map<std::string, Stats>> by_scene_mode;
  for (const EvalOutcome& o : outcomes) {
    const EvalEpisode& ep = episodes.at(size_t(o.ordinal));
    const std::string mode = ep.cooperative ? "coop" : "uncoop";
    pooled.Add(o);
    by_mode[mode].Add(o);
    by_peds[std::to_string(ep.num_peds)].Add(o);
    by_scene[ep.scene].Add(o);
    by_scene_mode[ep.scene][mode].Add(o);
  }
  nlohmann::json j = nlohmann::json::object();
  j["local"] = config.eval.local;
  j["global"] = config.global.planner;
  j["scene_set"] = config.eval.scenes.empty() ? config.eval.scene_set : std::string("list");
  j["split"] = config.eval.split;
  j["seed"] = config.eval.seed;
  j["episodes_per_scene"] = config.eval.episodes;
  j["peds"] = config.eval.peds;
  j["modes"] = config.eval.modes;
  j["max_steps"] = config.episode.max_steps;
  j["pooled"] = pooled.ToJson();
  j["by_mode"] = nlohmann::json::object();
  for (const auto& [k, s] : by_mode) j["by_mode"][k] = s.ToJson();
  j["by_peds"] = nlohmann::json::object();
  for (const auto& [k, s] : by_peds) j["by_peds"][k] = s.ToJson();
  j["by_scene"] = nlohmann::json::object();
  for (const auto& [k, s] : by_scene) {
    nlohmann::json sj = s.ToJson();
    sj["by_mode"] = nlohmann::json::object();
    for (const auto& [m, ms] : by_scene_mode[k]) sj["by_mode"][m] = ms.ToJson();
    j["by_scene"][k] = sj;
  }
  // The scene order of the run, for the table (the object keys are sorted).
  std::vector<std::string> order;
  for (const EvalEpisode& ep : episodes)
    if (order.empty() || order.back() != ep.scene) order.push_back(ep.scene);
  j["scenes"] = order;
  return j;
}

std::string FormatTable(const nlohmann::json& s) {
  auto num = [](const nlohmann::json& v) -> std::string {
    if (v.is_null()) return "–";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", v.get<double>());
    return buf;
  };
  auto mode_sr = [&](const nlohmann::json& g, const char* mode) -> std::string {
    return g.contains("by_mode") && g["by_mode"].contains(mode) ? num(g["by_mode"][mode]["sr"])
                                                                : "–";
  };
  auto row = [&](const std::string& name, const nlohmann::json& g, const nlohmann::json& modes) {
    return "| " + name + " | " + mode_sr(modes, "coop") + " | " + mode_sr(modes, "uncoop") + " | " +
           num(g["sr"]) + " | " + num(g["ts"]) + " | " + num(g["psv"]) + " | " + num(g["co"]) +
           " | " + num(g["to"]) + " | " + std::to_string(g["episodes"].get<int64_t>()) + " |\n";
  };
  const std::string local = s["local"].get<std::string>(), global = s["global"].get<std::string>();
  const std::string planner = global == "none" ? local : local + "+" + global;
  std::vector<std::string> peds;
  for (const auto& p : s["peds"]) peds.push_back(std::to_string(p.get<int>()));
  std::vector<std::string> modes;
  for (const auto& m : s["modes"]) modes.push_back(m.get<std::string>());
  std::string t = "## Evaluation: " + planner + "\n\n";
  std::vector<std::string> scenes;
  for (const auto& n : s["scenes"]) scenes.push_back(n.get<std::string>());
  const std::string set = s["scene_set"].get<std::string>();
  t += "Scenes " +
       (set == "list" ? Join(scenes, ", ") : set + "/" + s["split"].get<std::string>()) + " (" +
       std::to_string(s["scenes"].size()) + "), pedestrians " + Join(peds, ",") + ", modes " +
       Join(modes, ",") + ", " + std::to_string(s["episodes_per_scene"].get<int>()) +
       " episodes per scene, count and mode, seed " + std::to_string(s["seed"].get<uint64_t>()) +
       ". SR, PSV, CO, TO in %; TS in steps (mean of successful episodes); SR, TS, PSV, CO, TO "
       "pooled over both modes.\n\n";
  const std::string header =
      " | CoOp SR | UnCoOp SR | SR | TS | PSV | CO | TO | episodes "
      "|\n|---|---|---|---|---|---|---|---|---|\n";
  // The pooled row: by_mode holds the per-mode SR.
  nlohmann::json pooled_modes = nlohmann::json::object();
  pooled_modes["by_mode"] = s["by_mode"];
  t += "| planner" + header + row(planner, s["pooled"], pooled_modes) + "\n";
  t += "| scene" + header;
  for (const auto& name : s["scenes"]) {
    const std::string n = name.get<std::string>();
    if (s["by_scene"].contains(n)) t += row(n, s["by_scene"][n], s["by_scene"][n]);
  }
  return t;
}

// -----------------------------------------------------------------------------------------------
EvalResult RunEval(const EvalRunConfig& input, const EvalOptions& options) {
  const ResolvedEval resolved = ResolveEvalConfig(input);
  const EvalRunConfig& config = resolved.config;
  const std::vector<EvalEpisode> list = MakeEpisodeList(config, resolved.maps);
  const fs::path dir = options.out_dir;
  if (dir.empty()) throw UsageError("eval: no output folder given");
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw UsageError(dir.string() + ": exists and is not a folder");

  // The output folder: fresh, a resumable run of this config, or refused.
  const std::string config_yaml = ConfigToYaml(config);
  const fs::path partial_path = dir / kPartialFile;
  const fs::path traj_partial = dir / kTrajectoriesPartial;
  if (options.force) {
    for (const char* f : {kConfigFile, kEpisodesFile, kSummaryFile, kTableFile, kPartialFile,
                          kTrajectoriesFile, kTrajectoriesPartial})
      RemoveIfPresent(dir / f);
  } else if (fs::exists(dir / kSummaryFile)) {
    throw UsageError(dir.string() +
                     ": holds a finished evaluation (summary.json); use --force to overwrite it, "
                     "or another --out");
  } else if (fs::exists(dir / kConfigFile)) {
    std::string theirs;
    try {
      theirs = ResultDefiningYaml(LoadConfig<EvalRunConfig>(dir / kConfigFile));
    } catch (const Error&) {
      theirs = "(unreadable)";
    }
    const std::string ours = ResultDefiningYaml(config);
    if (theirs != ours)
      throw UsageError(dir.string() + ": holds a run with another config (first difference: " +
                       FirstDifference(theirs, ours) +
                       "); use --force to start over, or another --out");
  }
  // A config the run cannot start with (an unknown local planner, a bad map) leaves no folder
  // behind that a corrected command would then refuse.
  std::unique_ptr<LocalPolicy> policy =
      config.eval.local == "dwa" ? MakeDwaPolicy(config.dwa, config)
                                 : MakeLocalPolicy(config.eval.local, config, config.eval.seed);
  const bool fresh = !fs::exists(dir / kConfigFile);
  fs::create_directories(dir);
  WriteFileAtomic(dir / kConfigFile, config_yaml);
  int64_t finished_here = 0;
  auto body = [&]() -> EvalResult {
    // Resume: the episodes already done (with trajectories, only those whose group is complete).
    int skipped = 0;
    std::map<int, PartialLine> done = LoadPartial(partial_path, list, &skipped);
    std::unique_ptr<h5::File> traj_file;
    if (config.eval.trajectories) {
      std::set<int> have;
      if (fs::exists(traj_partial)) {
        try {
          traj_file = std::make_unique<h5::File>(h5::File::Open(traj_partial, /*writable=*/true));
          have = CompleteTrajectories(*traj_file);
        } catch (const Error& e) {
          std::fprintf(stderr, "eval: %s; starting the trajectory file again\n", e.what());
          traj_file.reset();
        }
      }
      if (!traj_file) traj_file = std::make_unique<h5::File>(h5::File::Create(traj_partial));
      for (auto it = done.begin(); it != done.end();)
        it = have.count(it->first) ? std::next(it) : done.erase(it);
      traj_file->SetAttr("format", kTrajectoryFormat);
      traj_file->SetAttr("local", config.eval.local);
      traj_file->SetAttr("global", config.global.planner);
      traj_file->SetAttr("maps_dir", ResolveMapsDir(config.maps.dir).string());
      traj_file->SetAttr("inflation_radius_m", config.maps.inflation_radius_m);
      traj_file->SetAttr("ped_radius_m", config.orca.radius);
      traj_file->SetAttr("collision_radius_m", config.episode.collision_radius_m);
      traj_file->SetAttr("goal_radius_m", config.episode.goal_radius_m);
      traj_file->SetAttr("dt_s", config.robot.dt_s);
      traj_file->SetAttr("config", config_yaml);
    }
    // Rewrite the partial file with the lines kept (drops a torn last line before appending).
    {
      std::string kept;
      std::ifstream in(partial_path);
      std::string line;
      std::set<int> written;
      while (std::getline(in, line)) {
        try {
          const int ord = nlohmann::json::parse(line).at("episode").get<int>();
          if (done.count(ord) && written.insert(ord).second) kept += line + "\n";
        } catch (const std::exception&) {
        }
      }
      WriteFileAtomic(partial_path, kept);
    }
    std::vector<int> pending;
    for (const EvalEpisode& ep : list)
      if (!done.count(ep.ordinal)) pending.push_back(ep.ordinal);

    EvalResult result;
    result.total = int64_t(list.size());
    result.resumed = int64_t(done.size());
    if (options.progress) {
      std::fprintf(
          stderr, "eval: %s + %s; %s; peds %s; modes %s; %d episodes each: %lld episodes -> %s\n",
          config.eval.local.c_str(), config.global.planner.c_str(), resolved.scene_note.c_str(),
          PedsText(config.eval.peds).c_str(), Join(config.eval.modes, ",").c_str(),
          config.eval.episodes, (long long)list.size(), dir.string().c_str());
      if (!done.empty())
        std::fprintf(stderr, "eval: resuming: %zu of %zu episodes already done%s\n", done.size(),
                     list.size(), skipped ? " (skipped unreadable lines)" : "");
    }

    bool stopped = false;
    if (!pending.empty()) {
      const int num_envs = std::max(1, std::min<int>(config.eval.num_envs, int(pending.size())));
      BatchEnv env(config, num_envs, resolved.maps);
      env.set_auto_reset(false);
      Replanner replanner(config.global, env);
      std::unique_ptr<TrajectoryWriter> writer;
      if (traj_file) {
        writer = std::make_unique<TrajectoryWriter>(std::move(*traj_file));
        traj_file.reset();
      }
      std::FILE* partial = std::fopen(partial_path.c_str(), "ab");
      if (!partial) throw InputError(partial_path.string(), "cannot append");
      Progress progress(options.progress, result.total, result.resumed);

      std::vector<int> slot_ordinal(static_cast<size_t>(num_envs), -1);
      std::vector<std::unique_ptr<EpisodeTrajectory>> traj(static_cast<size_t>(num_envs));
      size_t next = 0;
      int active = 0;
      auto hand_out = [&](int e) {
        if (next >= pending.size()) return;
        const EvalEpisode& ep = list[size_t(pending[next++])];
        env.ResetEnv(e, ep.key);
        slot_ordinal[size_t(e)] = ep.ordinal;
        ++active;
        if (writer) {
          auto t = std::make_unique<EpisodeTrajectory>();
          t->ordinal = ep.ordinal;
          t->num_peds = ep.num_peds;
          t->goal_x = env.goal(e).x;
          t->goal_y = env.goal(e).y;
          RecordState(env, e, *t);
          traj[size_t(e)] = std::move(t);
        }
      };
      auto stop_requested = [&] {
        return (options.stop && options.stop->load()) ||
               (options.stop_after >= 0 && finished_here >= options.stop_after);
      };
      for (int e = 0; e < num_envs; ++e) hand_out(e);
      replanner.Update(env);
      if (writer)
        for (int e = 0; e < num_envs; ++e)
          if (traj[size_t(e)]) RecordWaypoints(env, e, *traj[size_t(e)]);

      for (int64_t step = 0; active > 0; ++step) {
        if (stop_requested()) {
          stopped = true;
          break;
        }
        policy->Act(env, step);
        env.Step();
        // With auto-reset off an env that ended keeps its final state until it is handed a key.
        if (writer)
          for (int e = 0; e < num_envs; ++e)
            if (slot_ordinal[size_t(e)] >= 0) RecordState(env, e, *traj[size_t(e)]);
        for (const EpisodeRecord& r : env.finished()) {
          const int ord = slot_ordinal[size_t(r.env)];
          if (ord < 0) continue;
          const EvalEpisode& ep = list[size_t(ord)];
          PartialLine p;
          p.outcome = {ord, r.success, r.ped_collision, r.timeout, r.steps, r.psv_steps};
          p.csv_row = EpisodesCsvRow(config, ep, r);
          const std::string line = PartialJson(ep, r, p.csv_row) + "\n";
          if (writer) {
            auto& t = traj[size_t(r.env)];
            t->attrs = RecordToJson(r);
            t->attrs.erase("env");
            t->attrs["episode"] = ord;
            t->attrs["mode"] = ep.cooperative ? "coop" : "uncoop";
            t->attrs["local"] = config.eval.local;
            t->attrs["global"] = config.global.planner;
            writer->Push(std::move(t));
          }
          // One flushed line per episode: a kill loses at most the line being written.
          std::fwrite(line.data(), 1, line.size(), partial);
          std::fflush(partial);
          done[ord] = std::move(p);
          slot_ordinal[size_t(r.env)] = -1;
          --active;
          ++finished_here;
        }
        if (!stop_requested())
          for (int e = 0; e < num_envs; ++e)
            if (env.done()[e] && slot_ordinal[size_t(e)] < 0) hand_out(e);
        replanner.Update(env);
        if (writer)
          for (int e = 0; e < num_envs; ++e)
            if (slot_ordinal[size_t(e)] >= 0) RecordWaypoints(env, e, *traj[size_t(e)]);
        progress.Update(int64_t(done.size()));
      }
      replanner.Drain();
      std::fclose(partial);
      if (writer) writer->Finish();
      progress.Update(int64_t(done.size()), /*force=*/true);
      progress.End();
      if (active > 0) stopped = true;
    } else {
      traj_file.reset();
    }
    result.done = int64_t(done.size());
    if (stopped || result.done < result.total) return result;

    // Final files, sorted by episode order so they never depend on scheduling.
    std::vector<EvalOutcome> outcomes;
    std::string csv = EpisodesCsvHeader() + "\n";
    for (const auto& [ord, p] : done) {
      outcomes.push_back(p.outcome);
      csv += p.csv_row + "\n";
    }
    const nlohmann::json summary = Summarize(config, list, outcomes);
    result.table_md = FormatTable(summary);
    WriteFileAtomic(dir / kEpisodesFile, csv);
    WriteFileAtomic(dir / kTableFile, result.table_md);
    if (config.eval.trajectories) {
      fs::rename(traj_partial, dir / kTrajectoriesFile);
    } else {
      RemoveIfPresent(traj_partial);
    }
    // summary.json last: its presence marks a finished run.
    WriteFileAtomic(dir / kSummaryFile, summary.dump(2) + "\n");
    RemoveIfPresent(partial_path);
    result.complete = true;
    return result;
  };
  try {
    return body();
  } catch (...) {
    if (fresh && finished_here == 0)
      for (const char* f : {kConfigFile, kPartialFile, kTrajectoriesPartial})
        RemoveIfPresent(dir / f);
    if (fresh && finished_here == 0) RemoveIfPresent(dir);  // only when empty
    throw;
  }
}

}  // namespace socnav
