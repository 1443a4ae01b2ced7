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
#include "engine/eval_folder.h"
#include "engine/hdf5.h"
#include "engine/local_policy.h"
#include "engine/policy_registry.h"
#include "engine/progress.h"
#include "engine/records.h"
#include "engine/trajectories.h"
#include "envs/map_loaders.h"
#include "envs/observation.h"
#include "envs/outcomes.h"
#include "envs/scenes.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;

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
struct Stats : OutcomeCounts {
  // The guidelines' metrics as sums of values in units of 1e-4, so they too are exact; the
  // pedestrian distances over episodes that had pedestrians.
  std::map<std::string, int64_t> social;
  int64_t with_peds = 0;
  int64_t replans = 0, discovery_replans = 0, success_path_ratio = 0;  // the ratio in 1e-4
  static int64_t Fixed(double v) { return std::llround(v * 1e4); }
  void Add(const EvalOutcome& o) {
    ForEachSocialMetric(o.social, [&](const char* name, double v) { social[name] += Fixed(v); });
    if (o.num_peds > 0) {
      ++with_peds;
      social["min_ped_dist_m"] += Fixed(o.min_ped_dist_m);
    }
    replans += o.replans;
    discovery_replans += o.discovery_replans;
    if (o.success) success_path_ratio += Fixed(o.path_ratio);
    AddOutcome(o.success, o.collision, o.timeout, o.steps, o.psv_steps);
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
    j["sr"] = Round4(Pct(success));
    j["co"] = Round4(Pct(collision));
    j["to"] = Round4(Pct(timeout));
    j["psv"] = Round4(PsvPct());
    // TS: mean steps of the successful episodes; null when none succeeded.
    j["ts"] = success > 0 ? nlohmann::json(Round4(double(success_steps) / double(success)))
                          : nlohmann::json();
    // Means over the episodes (min_ped_dist_m: over those with pedestrians; null: none).
    nlohmann::json m = nlohmann::json::object();
    for (const auto& [name, sum] : social) {
      const int64_t count = name == "min_ped_dist_m" ? with_peds : episodes;
      m[name] =
          count > 0 ? nlohmann::json(Round4(double(sum) * 1e-4 / double(count))) : nlohmann::json();
    }
    j["social"] = m;
    // Global planning: replans per episode, and the driven path against the shortest one with
    // the whole map known, over the successful episodes (what not knowing the layout costs).
    j["planning"] = {{"replans", Round4(double(replans) / n)},
                     {"discovery_replans", Round4(double(discovery_replans) / n)},
                     {"path_ratio", success > 0 ? nlohmann::json(Round4(double(success_path_ratio) *
                                                                        1e-4 / double(success)))
                                                : nlohmann::json()}};
    return j;
  }
};

}  // namespace

EvalOutcome OutcomeOf(int ordinal, const EpisodeRecord& r) {
  EvalOutcome o;
  o.ordinal = ordinal;
  o.success = r.success;
  o.collision = r.ped_collision;
  o.timeout = r.timeout;
  o.steps = r.steps;
  o.psv_steps = r.psv_steps;
  o.num_peds = r.num_peds;
  o.min_ped_dist_m = r.num_peds > 0 ? r.min_ped_dist_m : -1;
  o.social = r.social;
  o.replans = r.replans;
  o.discovery_replans = r.discovery_replans;
  o.path_ratio = r.geodesic_m > 0 ? r.path_length_m / r.geodesic_m : 0;
  return o;
}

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
    std::string note;
    out.maps = ResolveScenes(set, e.split, ResolveMapsDir(c.maps.dir), &note);
    e.scene_set = set;
    out.scene_note = "scenes: " + note + why;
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
  CheckWorldConfig(c);
  return out;
}

void RefuseKeysEvalSets(const YAML::Node& root) {
  static const char* const kOwned[][3] = {{"env", "scenes", "eval.scenes or eval.scene_set"},
                                          {"env", "split", "eval.split"},
                                          {"env", "seed", "eval.seed"},
                                          {"env", "threads", "eval.threads"},
                                          {"crowd", "peds_min", "eval.peds"},
                                          {"crowd", "peds_max", "eval.peds"}};
  for (const auto& [section, key, instead] : kOwned)
    if (root[section] && root[section].IsMap() && root[section][key])
      throw ConfigError(std::string("config key '") + section + "." + key +
                        "' is set by eval from " + instead + "; remove it, or set that");
}

namespace {

// Equal as numbers where both are numbers ("90" and "90.0"), else as text.
bool SameValue(const std::string& a, const std::string& b) {
  char *ea = nullptr, *eb = nullptr;
  const double x = std::strtod(a.c_str(), &ea), y = std::strtod(b.c_str(), &eb);
  if (!a.empty() && !b.empty() && *ea == 0 && *eb == 0) return x == y;
  return a == b;
}

}  // namespace

void ApplyLocalPolicySensor(YAML::Node& root) {
  const std::string local =
      root["eval"] && root["eval"]["local"] ? root["eval"]["local"].as<std::string>() : "";
  ApplyPolicySensor(root, LocalPolicySensor(local), local);
}

void ApplyPolicySensor(YAML::Node& root, const std::string& sensor_yaml,
                       const std::string& policy) {
  if (sensor_yaml.empty()) return;
  for (const auto& [key, value] : FlatSensor(sensor_yaml)) {
    // Walk (and create) root.sensor.<key parts>; yaml-cpp nodes are handles into the tree.
    YAML::Node node = root["sensor"];
    std::string rest = key;
    for (size_t dot; (dot = rest.find('.')) != std::string::npos; rest = rest.substr(dot + 1))
      node.reset(node[rest.substr(0, dot)]);
    YAML::Node leaf = node[rest];
    if (leaf.IsDefined() && leaf.IsScalar() && !SameValue(leaf.as<std::string>(), value))
      throw ConfigError("config: sensor." + key + " is " + leaf.as<std::string>() + " here but " +
                        value + " in the policy " + policy +
                        ", which was trained with it; drop the override (the policy's settings "
                        "are applied)");
    leaf = YAML::Load(value);
  }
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
  j["map_knowledge"] = config.global.map_knowledge;
  if (config.global.observed()) j["observed_prior"] = config.global.observed_prior;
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
namespace {

// The episode loop: hands the pending episodes to the env slots, steps the local and global
// planners, and records every episode as it ends. Run() returns false when stopped before the
// end.
class EpisodeLoop {
 public:
  EpisodeLoop(const EvalRunConfig& config, const std::vector<std::string>& maps,
              const std::vector<EvalEpisode>& list, const std::vector<int>& pending,
              LocalPolicy& policy, EvalFolder& folder, TrajectoryWriter* writer,
              const EvalOptions& options, std::map<int, PartialLine>* done, int64_t* finished_here)
      : config_(config),
        list_(list),
        pending_(pending),
        policy_(policy),
        folder_(folder),
        writer_(writer),
        options_(options),
        done_(*done),
        finished_here_(*finished_here),
        num_envs_(std::max(1, std::min<int>(config.eval.num_envs, int(pending.size())))),
        env_(config, num_envs_, maps),
        replanner_(config.global, env_),
        progress_(options.progress, 0.25),
        resumed_(int64_t(done->size())),
        t0_(std::chrono::steady_clock::now()),
        slot_ordinal_(static_cast<size_t>(num_envs_), -1),
        traj_(static_cast<size_t>(num_envs_)) {
    env_.set_auto_reset(false);
  }

  bool Run() {
    for (int e = 0; e < num_envs_; ++e) HandOut(e);
    replanner_.Update(env_);
    Record(RecordWaypoints);
    bool stopped = false;
    for (int64_t step = 0; active_ > 0; ++step) {
      if (StopRequested()) {
        stopped = true;
        break;
      }
      policy_.Act(env_, step);
      env_.Step();
      // With auto-reset off an env that ended keeps its final state until it is handed a key.
      Record(RecordState);
      for (const EpisodeRecord& r : env_.finished()) Finish(r);
      if (!StopRequested())
        for (int e = 0; e < num_envs_; ++e)
          if (env_.done()[e] && slot_ordinal_[size_t(e)] < 0) HandOut(e);
      replanner_.Update(env_);
      Record(RecordWaypoints);
      if (progress_.Due()) PrintProgress();
    }
    replanner_.Drain();
    if (writer_) writer_->Finish();
    PrintProgress();
    return !stopped && active_ == 0;
  }

 private:
  // The next pending episode into slot e, with its trajectory started when one is written.
  void HandOut(int e) {
    if (next_ >= pending_.size()) return;
    const EvalEpisode& ep = list_[size_t(pending_[next_++])];
    env_.ResetEnv(e, ep.key);
    slot_ordinal_[size_t(e)] = ep.ordinal;
    ++active_;
    if (!writer_) return;
    auto t = std::make_unique<EpisodeTrajectory>();
    t->ordinal = ep.ordinal;
    t->num_peds = ep.num_peds;
    t->goal_x = env_.goal(e).x;
    t->goal_y = env_.goal(e).y;
    for (int i = 1; i <= ep.num_peds; ++i) {
      const int k = env_.crowd().Slot(e, i);
      t->peds_model.push_back(env_.ped_uses_sfm(k) ? 1 : 0);
      t->peds_group.push_back(uint8_t(std::max(0, env_.ped_group(k))));  // crowd index = 1-based
    }
    RecordState(env_, e, *t);
    traj_[size_t(e)] = std::move(t);
  }

  void Record(void (*what)(const BatchEnv&, int, EpisodeTrajectory&)) {
    if (!writer_) return;
    for (int e = 0; e < num_envs_; ++e)
      if (slot_ordinal_[size_t(e)] >= 0) what(env_, e, *traj_[size_t(e)]);
  }

  bool StopRequested() const {
    return (options_.stop && options_.stop->load()) ||
           (options_.stop_after >= 0 && finished_here_ >= options_.stop_after);
  }

  // An ended episode: its line in the partial file, its trajectory to the writer.
  void Finish(const EpisodeRecord& r) {
    const int ord = slot_ordinal_[size_t(r.env)];
    if (ord < 0) return;
    const EvalEpisode& ep = list_[size_t(ord)];
    if (writer_) {
      auto& t = traj_[size_t(r.env)];
      t->attrs = RecordToJson(r);
      t->attrs.erase("env");
      t->attrs["episode"] = ord;
      t->attrs["mode"] = ep.cooperative ? "coop" : "uncoop";
      t->attrs["local"] = config_.eval.local;
      t->attrs["global"] = config_.global.planner;
      writer_->Push(std::move(t));
    }
    done_[ord] = folder_.Append(ep, r);
    slot_ordinal_[size_t(r.env)] = -1;
    --active_;
    ++finished_here_;
  }

  void PrintProgress() {
    const int64_t total = int64_t(list_.size()), n = int64_t(done_.size()), here = n - resumed_;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    const std::string eta =
        here > 0 ? FormatClock(elapsed / double(here) * double(total - n)) : std::string("?");
    char buf[160];
    std::snprintf(buf, sizeof buf, "eval: %lld/%lld episodes (%.1f%%), elapsed %s, ETA %s",
                  (long long)n, (long long)total,
                  total > 0 ? 100.0 * double(n) / double(total) : 100.0,
                  FormatClock(elapsed).c_str(), eta.c_str());
    progress_.Print(buf);
  }

  const EvalRunConfig& config_;
  const std::vector<EvalEpisode>& list_;
  const std::vector<int>& pending_;
  LocalPolicy& policy_;
  EvalFolder& folder_;
  TrajectoryWriter* writer_;
  const EvalOptions& options_;
  std::map<int, PartialLine>& done_;
  int64_t& finished_here_;
  const int num_envs_;
  BatchEnv env_;
  Replanner replanner_;
  ProgressLine progress_;
  const int64_t resumed_;
  const std::chrono::steady_clock::time_point t0_;
  std::vector<int> slot_ordinal_;  // per slot: the episode it runs, -1 when idle
  std::vector<std::unique_ptr<EpisodeTrajectory>> traj_;
  size_t next_ = 0;  // into pending_
  int active_ = 0;
};

}  // namespace

EvalResult RunEval(const EvalRunConfig& input, const EvalOptions& options) {
  const ResolvedEval resolved = ResolveEvalConfig(input);
  const EvalRunConfig& config = resolved.config;
  const std::vector<EvalEpisode> list = MakeEpisodeList(config, resolved.maps);
  EvalFolder folder(options.out_dir, config, options.force);
  std::unique_ptr<LocalPolicy> policy =
      MakeLocalPolicy(config.eval.local, config, config.dwa, config.eval.seed);
  folder.Begin();
  int64_t finished_here = 0;
  try {
    std::unique_ptr<TrajectoryWriter> writer;
    int skipped = 0;
    std::map<int, PartialLine> done = folder.LoadDone(list, &writer, &skipped);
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
          config.eval.episodes, (long long)list.size(), options.out_dir.string().c_str());
      if (!done.empty())
        std::fprintf(stderr, "eval: resuming: %zu of %zu episodes already done%s\n", done.size(),
                     list.size(), skipped ? " (skipped unreadable lines)" : "");
    }
    const bool finished =
        pending.empty() || EpisodeLoop(config, resolved.maps, list, pending, *policy, folder,
                                       writer.get(), options, &done, &finished_here)
                               .Run();
    writer.reset();
    result.done = int64_t(done.size());
    if (!finished || result.done < result.total) return result;
    result.summary = folder.Finish(list, done, &result.table_md);
    result.complete = true;
    return result;
  } catch (...) {
    folder.Abandon(finished_here > 0);
    throw;
  }
}

}  // namespace socnav
