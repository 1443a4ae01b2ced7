// `socnav crowd <scenario.json> --steps N --out traj.csv [--model orca|sfm] [--sfm-preset P]`:
// a standalone crowd run, the same scenario format as an RVO2 test harness would take, for
// comparing trajectories with RVO2; `--model sfm` moves the agents by the social force model
// (envs/sfm.h) instead, with the scenario's radius, speeds and time step.
// An agent may name a group ("group": a whole number >= 0): agents of one group walk together
// (envs/groups.h) to the goal of its first-listed agent, its leader; a member's own "goal" is
// optional and unused.
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/socnav/commands.h"
#include "core/error.h"
#include "core/files.h"
#include "envs/groups.h"
#include "envs/orca.h"
#include "envs/sfm.h"

namespace socnav::cli {
namespace {

using nlohmann::json;

struct AgentSpec {
  float x, y, goal_x, goal_y;
  int group = -1;  // the index of its group's leader among the agents; -1 alone
};

struct Scenario {
  OrcaConfig config;
  std::vector<AgentSpec> agents;
  std::vector<Polygon2f> obstacles;
};

// Field readers that name the file and the offending key in every error.
class ScenarioReader {
 public:
  explicit ScenarioReader(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void Fail(const std::string& problem) const { throw InputError(path_, problem); }

  const json& Member(const json& object, const std::string& key, const std::string& where) const {
    if (!object.is_object()) Fail(where + ": expected an object");
    const auto it = object.find(key);
    if (it == object.end()) Fail("missing key '" + Join(where, key) + "'");
    return *it;
  }

  double Number(const json& value, const std::string& where) const {
    if (!value.is_number())
      Fail("'" + where + "' must be a number, got " + std::string(value.type_name()));
    const double v = value.get<double>();
    if (!std::isfinite(v)) Fail("'" + where + "' is not finite");
    return v;
  }

  double NumberAtLeast(const json& object, const std::string& key, const std::string& where,
                       double lo, bool strict) const {
    const double v = Number(Member(object, key, where), Join(where, key));
    if (strict ? !(v > lo) : !(v >= lo))
      Fail("'" + Join(where, key) + "' must be " + (strict ? "> " : ">= ") + Format(lo));
    return v;
  }

  Point2f Point(const json& value, const std::string& where) const {
    if (!value.is_array() || value.size() != 2) Fail("'" + where + "' must be a pair [x, y]");
    return {float(Number(value[0], where + "[0]")), float(Number(value[1], where + "[1]"))};
  }

  static std::string Join(const std::string& where, const std::string& key) {
    return where.empty() ? key : where + "." + key;
  }
  static std::string Format(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
  }

 private:
  std::string path_;
};

Scenario LoadScenario(const std::string& path) {
  const std::string text = ReadFile(path);
  ScenarioReader r(path);
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {  // syntax errors, number overflow
    r.Fail(std::string("not valid JSON: ") + e.what());
  }
  if (!root.is_object()) r.Fail("the top level must be an object");
  Scenario s;
  OrcaConfig& c = s.config;
  c.dt = r.NumberAtLeast(root, "time_step", "", 0.0, true);
  const json& d = r.Member(root, "defaults", "");
  c.neighbor_dist = r.NumberAtLeast(d, "neighbor_dist", "defaults", 0.0, false);
  const double max_neighbors = r.NumberAtLeast(d, "max_neighbors", "defaults", 0.0, false);
  if (max_neighbors != std::floor(max_neighbors) || max_neighbors > 1e6)
    r.Fail("'defaults.max_neighbors' must be a whole number");
  c.max_neighbors = int(max_neighbors);
  c.time_horizon = r.NumberAtLeast(d, "time_horizon", "defaults", 0.0, true);
  c.time_horizon_obst = r.NumberAtLeast(d, "time_horizon_obst", "defaults", 0.0, true);
  c.radius = r.NumberAtLeast(d, "radius", "defaults", 0.0, false);
  c.max_speed = r.NumberAtLeast(d, "max_speed", "defaults", 0.0, false);
  c.pref_speed = r.NumberAtLeast(root, "pref_speed", "", 0.0, false);

  const json& agents = r.Member(root, "agents", "");
  if (!agents.is_array()) r.Fail("'agents' must be a list");
  std::map<int, int> leaders;  // group id -> its first agent
  for (size_t i = 0; i < agents.size(); ++i) {
    const std::string where = "agents[" + std::to_string(i) + "]";
    const Point2f p = r.Point(r.Member(agents[i], "position", where), where + ".position");
    AgentSpec a{p.x, p.y, 0, 0};
    if (agents[i].is_object() && agents[i].contains("group")) {
      const double id = r.NumberAtLeast(agents[i], "group", where, 0.0, false);
      if (id != std::floor(id) || id > 1e6) r.Fail("'" + where + ".group' must be a whole number");
      const auto leader = leaders.find(int(id));
      a.group = leader == leaders.end() ? int(i) : leader->second;
      leaders.emplace(int(id), int(i));
    }
    if (a.group < 0 || a.group == int(i)) {  // a member walks to its leader's goal
      const Point2f g = r.Point(r.Member(agents[i], "goal", where), where + ".goal");
      a.goal_x = g.x, a.goal_y = g.y;
    }
    s.agents.push_back(a);
  }
  if (!leaders.empty() && s.agents.size() > size_t(kMaxCrowdSlots))
    r.Fail("groups take at most " + std::to_string(kMaxCrowdSlots) + " agents, got " +
           std::to_string(s.agents.size()));
  if (root.contains("obstacles")) {
    const json& obstacles = root["obstacles"];
    if (!obstacles.is_array()) r.Fail("'obstacles' must be a list of polygons");
    for (size_t k = 0; k < obstacles.size(); ++k) {
      const std::string where = "obstacles[" + std::to_string(k) + "]";
      const json& poly = obstacles[k];
      if (!poly.is_array()) r.Fail("'" + where + "' must be a list of [x, y] vertices");
      if (poly.size() < 2) r.Fail("'" + where + "' has fewer than 2 vertices");
      Polygon2f p;
      for (size_t v = 0; v < poly.size(); ++v) {
        p.push_back(r.Point(poly[v], where + "[" + std::to_string(v) + "]"));
        if (v > 0 && p[v].x == p[v - 1].x && p[v].y == p[v - 1].y)
          r.Fail("'" + where + "' repeats vertex " + std::to_string(v));
      }
      if (p.size() > 2 && p.front().x == p.back().x && p.front().y == p.back().y)
        r.Fail("'" + where + "' repeats its first vertex at the end");
      s.obstacles.push_back(std::move(p));
    }
  }
  return s;
}

int RunCrowd(const std::string& scenario_path, int steps, const std::string& out_path,
             const std::string& model, const std::string& sfm_preset) {
  SfmConfig sfm;
  sfm.preset = sfm_preset;
  const SfmFactors factors = SfmPresetFactors(sfm.preset);
  const Scenario s = LoadScenario(scenario_path);
  const OrcaConfig& c = s.config;
  const int n = int(s.agents.size());
  // One env holding every agent; the obstacles as one shared set.
  ObstacleSetTable table;
  if (!s.obstacles.empty())
    table.Add(std::make_shared<ObstacleSet>(BuildObstacleSet(s.obstacles, OrcaObstacleReach(c))));
  CrowdState crowd(1, std::max(n, 1));
  crowd.obstacle_set[0] = s.obstacles.empty() ? -1 : 0;
  for (int i = 0; i < n; ++i) crowd.SetAgent(c, 0, i, s.agents[i].x, s.agents[i].y);
  OrcaWorkspace workspace(table, crowd, 1);
  const float pref = float(c.pref_speed);
  std::vector<int8_t> group(size_t(std::max(n, 1)), -1);
  bool groups = false;
  for (int i = 0; i < n; ++i) {
    group[size_t(i)] = int8_t(s.agents[i].group);
    groups = groups || s.agents[i].group >= 0;
  }
  std::string csv = "step,agent,x,y,vx,vy\n";
  csv.reserve(csv.size() + size_t(steps) * n * 48);
  char line[160];
  for (int step = 1; step <= steps; ++step) {
    GroupCentres centres;
    if (groups) ComputeGroupCentres(crowd, 0, group.data(), &centres);
    // Preferred velocity: toward the goal, shortened to pref_speed when longer; ORCA's group
    // members in formation toward their leader's goal.
    for (int i = 0; i < n; ++i) {
      const AgentSpec& goal = s.agents[group[size_t(i)] < 0 ? i : group[size_t(i)]];
      if (group[size_t(i)] >= 0 && model != "sfm") {
        const int l = group[size_t(i)];
        const Vec2 center{centres.x[l], centres.y[l]};
        const double gx = goal.goal_x - center.x, gy = goal.goal_y - center.y;
        const double d = std::hypot(gx, gy);
        Vec2 v{};
        if (d > 1e-6)
          v = MemberFormationVelocity(crowd, 0, group.data(), centres, i, {gx / d, gy / d},
                                      std::min(double(pref), d / kFormationLookAheadS));
        crowd.pref_vx[i] = float(v.x);
        crowd.pref_vy[i] = float(v.y);
        continue;
      }
      float dx = goal.goal_x - crowd.px[i], dy = goal.goal_y - crowd.py[i];
      const float len_sq = dx * dx + dy * dy;
      if (len_sq > pref * pref) {
        const float inv = 1.0f / std::sqrt(len_sq);
        dx = dx * inv * pref;
        dy = dy * inv * pref;
      }
      crowd.pref_vx[i] = dx;
      crowd.pref_vy[i] = dy;
    }
    if (model == "sfm") {
      SfmComputeVelocities(sfm, factors, c, table, crowd, 0, nullptr,
                           groups ? group.data() : nullptr);
      OrcaCommit(c, table, crowd, 0, 1);
    } else {
      OrcaStep(c, table, crowd, workspace);
    }
    for (int i = 0; i < n; ++i) {
      std::snprintf(line, sizeof line, "%d,%d,%.9g,%.9g,%.9g,%.9g\n", step, i, crowd.px[i],
                    crowd.py[i], crowd.vx[i], crowd.vy[i]);
      csv += line;
    }
  }
  WriteFileAtomic(out_path, csv);
  std::printf("crowd: %d agents, %zu obstacles, %d steps (%s) -> %s\n", n, s.obstacles.size(),
              steps, model == "sfm" ? ("sfm, " + sfm.preset).c_str() : "orca", out_path.c_str());
  return 0;
}

}  // namespace

void AddCrowdCommand(CLI::App& root, Runner* run) {
  struct Args {
    std::string scenario, out, model = "orca", sfm_preset = "pysocialforce";
    int steps = 0;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = root.add_subcommand(
      "crowd", "run a crowd scenario (JSON; ORCA or SFM) and write its trajectories");
  cmd->add_option("scenario", args->scenario, "scenario JSON")->required();
  cmd->add_option("--steps", args->steps, "number of steps")
      ->required()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--out", args->out, "output CSV: step,agent,x,y,vx,vy")->required();
  cmd->add_option("--model", args->model, "orca (default) or sfm, the social force model")
      ->check(CLI::IsMember({"orca", "sfm"}));
  cmd->add_option("--sfm-preset", args->sfm_preset,
                  "with --model sfm: pedsim, lightsfm or pysocialforce (default)")
      ->check(CLI::IsMember({"pedsim", "lightsfm", "pysocialforce"}));
  cmd->callback([run, args] {
    *run = [args] {
      return RunCrowd(args->scenario, args->steps, args->out, args->model, args->sfm_preset);
    };
  });
}

}  // namespace socnav::cli
