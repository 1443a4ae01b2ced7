// rvo2_driver: runs a `socnav crowd` scenario JSON through the RVO2 library (RVOSimulator) and
// writes the same CSV as `socnav crowd`, so the two can be compared row by row.
//
//   rvo2_driver <scenario.json> --steps N --out traj.csv [--perturb EPS]
//
// Semantics, as apps/socnav/cmd_crowd.cc: agents start at rest; for step = 1..N every agent's
// preferred velocity is (goal - position), shortened to pref_speed when longer (float arithmetic,
// the same operation order), then one doStep; the CSV row of each agent is written after the step.
// --perturb EPS moves each initial position by EPS metres in a fixed per-agent direction (at
// least one float ulp per non-zero component, so the shift survives rounding far from the
// origin): a run to measure how fast tiny differences grow (the chaos horizon).
//
// Built against RVO2's sources by experiments/rvo2/run.sh; no RVO2 code lives in this repo.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "RVO.h"

namespace {

using nlohmann::json;

struct AgentSpec {
  float x, y, goal_x, goal_y;
};

float Num(const json& v, const char* what) {
  if (!v.is_number()) throw std::runtime_error(std::string("'") + what + "' must be a number");
  return float(v.get<double>());  // double -> float, as socnav crowd
}

// x + offset in float; when rounding swallows a non-zero offset, one ulp in its direction.
float Nudge(float x, double offset) {
  float y = float(double(x) + offset);
  if (y == x && offset != 0.0) y = std::nextafter(x, offset > 0 ? INFINITY : -INFINITY);
  return y;
}

int Usage() {
  std::fprintf(stderr,
               "usage: rvo2_driver <scenario.json> --steps N --out traj.csv [--perturb EPS]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario_path, out_path;
  long steps = -1;
  double perturb = 0.0;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if ((arg == "--steps" || arg == "--out" || arg == "--perturb") && a + 1 < argc) {
      const char* value = argv[++a];
      if (arg == "--steps")
        steps = std::strtol(value, nullptr, 10);
      else if (arg == "--out")
        out_path = value;
      else
        perturb = std::strtod(value, nullptr);
    } else if (!arg.empty() && arg[0] != '-' && scenario_path.empty()) {
      scenario_path = arg;
    } else {
      return Usage();
    }
  }
  if (scenario_path.empty() || out_path.empty() || steps < 0) return Usage();

  std::ifstream in(scenario_path);
  if (!in) {
    std::fprintf(stderr, "rvo2_driver: cannot read %s\n", scenario_path.c_str());
    return 1;
  }
  RVO::RVOSimulator sim;
  std::vector<AgentSpec> agents;
  float pref = 0.0f;
  try {
    const json root = json::parse(in);
    const json& d = root.at("defaults");
    sim.setTimeStep(Num(root.at("time_step"), "time_step"));
    const double max_neighbors = d.at("max_neighbors").get<double>();
    sim.setAgentDefaults(Num(d.at("neighbor_dist"), "neighbor_dist"), size_t(max_neighbors),
                         Num(d.at("time_horizon"), "time_horizon"),
                         Num(d.at("time_horizon_obst"), "time_horizon_obst"),
                         Num(d.at("radius"), "radius"), Num(d.at("max_speed"), "max_speed"));
    pref = Num(root.at("pref_speed"), "pref_speed");
    const json& list = root.at("agents");
    for (size_t i = 0; i < list.size(); ++i) {
      const json& p = list[i].at("position");
      const json& g = list[i].at("goal");
      AgentSpec s{Num(p.at(0), "position"), Num(p.at(1), "position"), Num(g.at(0), "goal"),
                  Num(g.at(1), "goal")};
      if (perturb != 0.0) {
        const double angle = 2.399963229728653 * double(i);  // golden angle: spread directions
        s.x = Nudge(s.x, perturb * std::cos(angle));
        s.y = Nudge(s.y, perturb * std::sin(angle));
      }
      agents.push_back(s);
      sim.addAgent(RVO::Vector2(s.x, s.y));
    }
    if (root.contains("obstacles")) {
      for (const json& poly : root.at("obstacles")) {
        std::vector<RVO::Vector2> vertices;
        for (const json& v : poly)
          vertices.emplace_back(Num(v.at(0), "vertex"), Num(v.at(1), "vertex"));
        sim.addObstacle(vertices);
      }
      sim.processObstacles();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rvo2_driver: %s: %s\n", scenario_path.c_str(), e.what());
    return 1;
  }

  const int n = int(agents.size());
  std::string csv = "step,agent,x,y,vx,vy\n";
  char line[160];
  for (long step = 1; step <= steps; ++step) {
    for (int i = 0; i < n; ++i) {
      const RVO::Vector2 p = sim.getAgentPosition(size_t(i));
      float dx = agents[i].goal_x - p.x(), dy = agents[i].goal_y - p.y();
      const float len_sq = dx * dx + dy * dy;
      if (len_sq > pref * pref) {
        const float inv = 1.0f / std::sqrt(len_sq);
        dx = dx * inv * pref;
        dy = dy * inv * pref;
      }
      sim.setAgentPrefVelocity(size_t(i), RVO::Vector2(dx, dy));
    }
    sim.doStep();
    for (int i = 0; i < n; ++i) {
      const RVO::Vector2 p = sim.getAgentPosition(size_t(i));
      const RVO::Vector2 v = sim.getAgentVelocity(size_t(i));
      std::snprintf(line, sizeof line, "%ld,%d,%.9g,%.9g,%.9g,%.9g\n", step, i, p.x(), p.y(), v.x(),
                    v.y());
      csv += line;
    }
  }
  std::ofstream out(out_path, std::ios::binary);
  out << csv;
  if (!out.flush()) {
    std::fprintf(stderr, "rvo2_driver: cannot write %s\n", out_path.c_str());
    return 1;
  }
  std::printf("rvo2: %d agents, %ld steps -> %s\n", n, steps, out_path.c_str());
  return 0;
}
