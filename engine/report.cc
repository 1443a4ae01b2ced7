#include "engine/report.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "engine/episode_render.h"
#include "engine/hdf5.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                    "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};
const char* SeriesColor(size_t i) { return kPalette[i % (sizeof kPalette / sizeof *kPalette)]; }

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string Num(double v, int decimals = 2) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}
std::string Num(const json& v, int decimals = 2) {
  return v.is_number() ? Num(v.get<double>(), decimals) : "–";
}

// ---------------------------------------------------------------------------------------------
// Plots as inline SVG.

struct Series {
  std::string name;
  std::vector<double> values;                     // one per category (bar charts)
  std::vector<std::pair<double, double>> points;  // (x, y) (line charts)
};

std::string Legend(const std::vector<Series>& series, int x, int y) {
  std::string s;
  for (size_t i = 0; i < series.size(); ++i) {
    const int yy = y + int(i) * 16;
    s += "<rect x='" + std::to_string(x) + "' y='" + std::to_string(yy - 9) +
         "' width='10' height='10' fill='" + SeriesColor(i) + "'/>";
    s += "<text x='" + std::to_string(x + 14) + "' y='" + std::to_string(yy) + "' font-size='11'>" +
         Escape(series[i].name) + "</text>";
  }
  return s;
}

// Grouped bars: one group per category, one bar per series; y from 0 to y_max.
std::string BarChart(const std::string& title, const std::vector<std::string>& categories,
                     const std::vector<Series>& series, double y_max, const std::string& unit) {
  const int bar = 12, gap = 14, left = 46, top = 28, plot_h = 170;
  const int group = int(series.size()) * bar + gap;
  const int plot_w = std::max(200, int(categories.size()) * group);
  const int legend_w = 190, width = left + plot_w + 20 + legend_w, height = top + plot_h + 90;
  std::string s = "<svg xmlns='http://www.w3.org/2000/svg' class='plot' width='" +
                  std::to_string(width) + "' height='" + std::to_string(height) + "'>";
  s += "<text x='" + std::to_string(left) + "' y='16' font-size='13' font-weight='bold'>" +
       Escape(title) + "</text>";
  const int ticks = y_max == 100 ? 4 : 5;  // round tick values for 5, 10, 25 and 50 too
  for (int k = 0; k <= ticks; ++k) {
    const double v = y_max * k / ticks;
    const int y = top + plot_h - int(plot_h * k / ticks);
    s += "<line x1='" + std::to_string(left) + "' x2='" + std::to_string(left + plot_w) + "' y1='" +
         std::to_string(y) + "' y2='" + std::to_string(y) + "' stroke='#ddd'/>";
    s += "<text x='" + std::to_string(left - 4) + "' y='" + std::to_string(y + 4) +
         "' font-size='10' text-anchor='end'>" + Num(v, y_max >= 10 ? 0 : 1) + unit + "</text>";
  }
  for (size_t c = 0; c < categories.size(); ++c) {
    const int x0 = left + int(c) * group + gap / 2;
    for (size_t i = 0; i < series.size(); ++i) {
      const double v = c < series[i].values.size() ? series[i].values[c] : NAN;
      if (!std::isfinite(v)) continue;
      const int h = int(std::lround(plot_h * std::clamp(v / y_max, 0.0, 1.0)));
      s += "<rect x='" + std::to_string(x0 + int(i) * bar) + "' y='" +
           std::to_string(top + plot_h - h) + "' width='" + std::to_string(bar - 1) + "' height='" +
           std::to_string(h) + "' fill='" + SeriesColor(i) + "'><title>" +
           Escape(series[i].name + ", " + categories[c] + ": " + Num(v)) + "</title></rect>";
    }
    const int cx = x0 + int(series.size()) * bar / 2, ly = top + plot_h + 12;
    s += "<text x='" + std::to_string(cx) + "' y='" + std::to_string(ly) +
         "' font-size='10' text-anchor='end' transform='rotate(-35 " + std::to_string(cx) + " " +
         std::to_string(ly) + ")'>" + Escape(categories[c]) + "</text>";
  }
  s += "<line x1='" + std::to_string(left) + "' x2='" + std::to_string(left) + "' y1='" +
       std::to_string(top) + "' y2='" + std::to_string(top + plot_h) + "' stroke='#333'/>";
  s += Legend(series, left + plot_w + 20, top + 8);
  return s + "</svg>";
}

// Lines through each series' points, axes fitted to the data.
std::string LineChart(const std::string& title, const std::vector<Series>& series,
                      const std::string& x_label, const std::string& y_label) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const Series& se : series)
    for (const auto& [x, y] : se.points) {
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  if (x0 > x1) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  if (x1 == x0) x1 = x0 + 1;
  if (y1 == y0) y1 = y0 + 1;
  const int left = 56, top = 28, plot_w = 420, plot_h = 180, legend_w = 190;
  const int width = left + plot_w + 20 + legend_w, height = top + plot_h + 44;
  auto X = [&](double x) { return left + (x - x0) / (x1 - x0) * plot_w; };
  auto Y = [&](double y) { return top + plot_h - (y - y0) / (y1 - y0) * plot_h; };
  std::string s = "<svg xmlns='http://www.w3.org/2000/svg' class='plot' width='" +
                  std::to_string(width) + "' height='" + std::to_string(height) + "'>";
  s += "<text x='" + std::to_string(left) + "' y='16' font-size='13' font-weight='bold'>" +
       Escape(title) + "</text>";
  for (int k = 0; k <= 4; ++k) {
    const double yv = y0 + (y1 - y0) * k / 4, xv = x0 + (x1 - x0) * k / 4;
    s += "<line x1='" + std::to_string(left) + "' x2='" + std::to_string(left + plot_w) + "' y1='" +
         Num(Y(yv), 1) + "' y2='" + Num(Y(yv), 1) + "' stroke='#ddd'/>";
    s += "<text x='" + std::to_string(left - 4) + "' y='" + Num(Y(yv) + 4, 1) +
         "' font-size='10' text-anchor='end'>" + Num(yv, std::abs(y1 - y0) < 1 ? 3 : 1) + "</text>";
    s += "<text x='" + Num(X(xv), 1) + "' y='" + std::to_string(top + plot_h + 14) +
         "' font-size='10' text-anchor='middle'>" + Num(xv, std::abs(x1 - x0) < 10 ? 1 : 0) +
         "</text>";
  }
  for (size_t i = 0; i < series.size(); ++i) {
    std::string pts;
    for (const auto& [x, y] : series[i].points)
      if (std::isfinite(x) && std::isfinite(y)) pts += Num(X(x), 1) + "," + Num(Y(y), 1) + " ";
    s += "<polyline fill='none' stroke-width='1.5' stroke='" + std::string(SeriesColor(i)) +
         "' points='" + pts + "'/>";
  }
  s += "<text x='" + std::to_string(left + plot_w / 2) + "' y='" +
       std::to_string(top + plot_h + 32) + "' font-size='11' text-anchor='middle'>" +
       Escape(x_label) + "</text>";
  s += "<text x='12' y='" + std::to_string(top + plot_h / 2) +
       "' font-size='11' text-anchor='middle' transform='rotate(-90 12 " +
       std::to_string(top + plot_h / 2) + ")'>" + Escape(y_label) + "</text>";
  s += Legend(series, left + plot_w + 20, top + 8);
  return s + "</svg>";
}

// ---------------------------------------------------------------------------------------------
// Eval folders.

struct EvalRun {
  fs::path dir;
  std::string label;
  json summary;
  std::vector<std::map<std::string, std::string>> episodes;  // episodes.csv rows by column
};

std::string PlannerLabel(const json& summary) {
  std::string local = summary.at("local").get<std::string>();
  // sac:path/to/policy.ckpt reads as sac:policy
  if (local.rfind("sac:", 0) == 0) local = "sac:" + fs::path(local.substr(4)).stem().string();
  const std::string global = summary.at("global").get<std::string>();
  return global == "none" ? local : local + "+" + global;
}

std::vector<std::map<std::string, std::string>> ReadCsv(const fs::path& path) {
  std::vector<std::map<std::string, std::string>> rows;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return rows;
  std::vector<std::string> header;
  std::istringstream h(line);
  for (std::string c; std::getline(h, c, ',');) header.push_back(c);
  while (std::getline(in, line)) {
    std::map<std::string, std::string> row;
    std::istringstream r(line);
    size_t i = 0;
    for (std::string c; std::getline(r, c, ',') && i < header.size(); ++i) row[header[i]] = c;
    rows.push_back(std::move(row));
  }
  return rows;
}

EvalRun LoadEvalRun(const fs::path& dir) {
  EvalRun run;
  run.dir = dir;
  try {
    run.summary = json::parse(ReadFile(dir / "summary.json"));
    run.label = PlannerLabel(run.summary);
  } catch (const json::exception& e) {
    throw InputError((dir / "summary.json").string(), std::string("not a summary: ") + e.what());
  }
  if (fs::exists(dir / "episodes.csv")) run.episodes = ReadCsv(dir / "episodes.csv");
  return run;
}

// Values of `field` of each run's `group` (by_scene, by_peds, by_mode) over the categories.
std::vector<Series> GroupSeries(const std::vector<EvalRun>& runs, const std::string& group,
                                const std::vector<std::string>& cats, const std::string& field) {
  std::vector<Series> out;
  for (const EvalRun& r : runs) {
    Series s{r.label, {}, {}};
    for (const auto& c : cats) {
      const json& g = r.summary[group];
      s.values.push_back(g.contains(c) && g[c][field].is_number() ? g[c][field].get<double>()
                                                                  : NAN);
    }
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<std::string> Categories(const std::vector<EvalRun>& runs, const std::string& group) {
  std::vector<std::string> cats;
  for (const EvalRun& r : runs) {
    std::vector<std::string> order;
    if (group == "by_scene") {
      for (const auto& s : r.summary["scenes"]) order.push_back(s.get<std::string>());
    } else {
      for (const auto& [k, v] : r.summary[group].items()) order.push_back(k);
    }
    for (const auto& c : order)
      if (std::find(cats.begin(), cats.end(), c) == cats.end()) cats.push_back(c);
  }
  if (group == "by_peds")  // numeric order, not the keys' text order
    std::sort(cats.begin(), cats.end(), [](const std::string& a, const std::string& b) {
      return std::stoi(a) < std::stoi(b);
    });
  return cats;
}

std::string GroupSection(const std::vector<EvalRun>& runs, const std::string& group,
                         const std::string& title) {
  const std::vector<std::string> cats = Categories(runs, group);
  std::string s = "<h2>By " + Escape(title) + "</h2><div class='plots'>";
  for (const auto& [field, name] : std::vector<std::pair<std::string, std::string>>{
           {"sr", "success rate"}, {"co", "collisions"}, {"to", "time-outs"}}) {
    const std::vector<Series> series = GroupSeries(runs, group, cats, field);
    // SR on 0-100; failures on the smallest of 5, 10, 25, 50, 100 % that holds them.
    double top = 100;
    if (field != "sr") {
      double most = 0;
      for (const Series& se : series)
        for (double v : se.values)
          if (std::isfinite(v)) most = std::max(most, v);
      for (double t : {5.0, 10.0, 25.0, 50.0, 100.0})
        if (most <= t) {
          top = t;
          break;
        }
    }
    s += BarChart(name + " by " + title, cats, series, top, "%");
  }
  s += "</div><table><tr><th>" + Escape(title) + "</th>";
  for (const EvalRun& r : runs) s += "<th>" + Escape(r.label) + "<br>SR / CO / TO</th>";
  s += "</tr>";
  for (const auto& c : cats) {
    s += "<tr><td>" + Escape(c) + "</td>";
    for (const EvalRun& r : runs) {
      const json& g = r.summary[group];
      s += g.contains(c) ? "<td>" + Num(g[c]["sr"]) + " / " + Num(g[c]["co"]) + " / " +
                               Num(g[c]["to"]) + "</td>"
                         : "<td>–</td>";
    }
    s += "</tr>";
  }
  return s + "</table>";
}

std::string OverviewTable(const std::vector<EvalRun>& runs) {
  std::string s =
      "<h2>Overview</h2><table><tr><th>planner</th><th>CoOp SR</th><th>UnCoOp SR</th><th>SR</th>"
      "<th>TS</th><th>PSV</th><th>CO</th><th>TO</th><th>episodes</th></tr>";
  for (const EvalRun& r : runs) {
    const json& p = r.summary["pooled"];
    const json& m = r.summary["by_mode"];
    auto mode_sr = [&](const char* k) { return m.contains(k) ? Num(m[k]["sr"]) : "–"; };
    s += "<tr><td>" + Escape(r.label) + "</td><td>" + mode_sr("coop") + "</td><td>" +
         mode_sr("uncoop") + "</td><td>" + Num(p["sr"]) + "</td><td>" + Num(p["ts"], 1) +
         "</td><td>" + Num(p["psv"]) + "</td><td>" + Num(p["co"]) + "</td><td>" + Num(p["to"]) +
         "</td><td>" + std::to_string(p["episodes"].get<int64_t>()) + "</td></tr>";
  }
  s += "</table><p class='note'>SR, PSV, CO, TO in %; TS in steps (successful episodes); "
       "pooled over the modes evaluated.</p>";
  // The guidelines' metrics, where the summaries have them (binaries since issue 32).
  std::vector<std::string> keys;
  for (const EvalRun& r : runs)
    if (r.summary["pooled"].contains("social"))
      for (const auto& [k, v] : r.summary["pooled"]["social"].items())
        if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
  if (keys.empty()) return s;
  // Metrics as rows, planners as columns: the table stays narrow with many metrics.
  s += "<h2>Social-navigation metrics</h2><table><tr><th>metric</th>";
  for (const EvalRun& r : runs) s += "<th>" + Escape(r.label) + "</th>";
  s += "</tr>";
  for (const auto& k : keys) {
    s += "<tr><td>" + Escape(k) + "</td>";
    for (const EvalRun& r : runs) {
      const json social = r.summary["pooled"].value("social", json::object());
      s += "<td>" + Num(social.value(k, json()), 3) + "</td>";
    }
    s += "</tr>";
  }
  return s +
         "</table><p class='note'>Means over episodes (min_ped_dist_m over episodes with "
         "pedestrians); definitions in envs/social_metrics.h.</p>";
}

// The failures of one run by kind, with up to `n` animated episodes of each.
std::string FailureSection(const EvalRun& run, const ReportOptions& opt) {
  std::map<std::string, std::vector<int>> kinds;
  for (const auto& row : run.episodes) {
    if (row.count("success") && row.at("success") == "1") continue;
    const std::string what =
        row.count("collision") && row.at("collision") == "1" ? "collision" : "time-out";
    kinds[what + ", " + (row.count("mode") ? row.at("mode") : "?")].push_back(
        std::stoi(row.at("episode")));
  }
  std::string s = "<h3>" + Escape(run.label) + "</h3>";
  if (kinds.empty()) return s + "<p>No failures.</p>";
  s += "<table><tr><th>failure</th><th>episodes</th><th>share of all</th></tr>";
  for (const auto& [k, eps] : kinds)
    s += "<tr><td>" + Escape(k) + "</td><td>" + std::to_string(eps.size()) + "</td><td>" +
         Num(100.0 * double(eps.size()) / double(std::max<size_t>(1, run.episodes.size()))) +
         " %</td></tr>";
  s += "</table>";
  const fs::path h5 = run.dir / "trajectories.h5";
  if (!fs::exists(h5))
    return s +
           "<p class='note'>No trajectories.h5 here: run <code>socnav eval … "
           "--trajectories</code> to see the episodes.</p>";
  const h5::File file = h5::File::Open(h5.string());
  std::set<int> complete;
  for (const auto& [k, outcome] : ListEpisodes(file)) complete.insert(k);
  const fs::path tmp = fs::temp_directory_path() / ("socnav_report_" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  for (const auto& [kind, eps] : kinds) {
    s += "<h4>" + Escape(kind) + "</h4><div class='episodes'>";
    int shown = 0;
    for (int k : eps) {
      if (shown >= opt.examples_per_kind) break;
      if (!complete.count(k)) continue;
      const EpisodeView view = LoadEpisodeView(file, k, opt.maps_dir);
      const fs::path gif = tmp / ("episode_" + std::to_string(k) + ".gif");
      AnimateEpisode(view, gif, opt.every, opt.px_per_cell);
      s += "<figure><img alt='episode " + std::to_string(k) + "' src='data:image/gif;base64," +
           Base64(ReadFile(gif)) + "'><figcaption>episode " + std::to_string(k) + ": " +
           Escape(view.scene) + ", " + std::to_string(view.num_peds) + " pedestrians, " +
           Escape(view.mode) + ", " + std::to_string(view.rows - 1) +
           " steps</figcaption></figure>";
      fs::remove(gif);
      ++shown;
    }
    if (shown == 0) s += "<p class='note'>none of these episodes is in trajectories.h5</p>";
    s += "</div>";
  }
  fs::remove_all(tmp);
  return s;
}

// ---------------------------------------------------------------------------------------------
// Training run folders.

std::vector<json> ReadJsonl(const fs::path& path) {
  std::vector<json> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    try {
      out.push_back(json::parse(line));
    } catch (const json::exception&) {  // a torn last line of a running or killed run
    }
  }
  return out;
}

Series Points(const std::string& name, const std::vector<json>& rows, const std::string& x,
              const std::string& y, double x_scale = 1.0) {
  Series s{name, {}, {}};
  for (const json& r : rows)
    if (r.contains(x) && r.contains(y) && r[x].is_number() && r[y].is_number())
      s.points.emplace_back(r[x].get<double>() * x_scale, r[y].get<double>());
  return s;
}

std::string TrainingSection(const fs::path& dir) {
  const std::vector<json> val = ReadJsonl(dir / "validation.jsonl");
  const std::vector<json> metrics = ReadJsonl(dir / "metrics.jsonl");
  std::string s = "<h2>Training run: " + Escape(dir.filename().string()) + "</h2>";
  std::string baseline;
  for (const json& v : val)
    if (v.contains("baseline"))
      baseline = " The " + v["baseline"].get<std::string>() + " baseline scores " + Num(v["sr"]) +
                 " % on the same validation episodes.";
  s += "<p>" + std::to_string(val.size()) + " validation rows, " + std::to_string(metrics.size()) +
       " metrics rows." + Escape(baseline) + "</p>";
  s += "<div class='plots'>";
  s += LineChart("validation SR against env steps",
                 {Points("validation SR", val, "env_steps", "sr"),
                  Points("training episodes SR", metrics, "env_steps", "sr")},
                 "env steps", "SR %");
  s += LineChart("validation SR against wall-clock",
                 {Points("validation SR", val, "wall_s", "sr", 1.0 / 60)}, "minutes", "SR %");
  s += LineChart("losses",
                 {Points("critic", metrics, "env_steps", "critic_loss"),
                  Points("actor", metrics, "env_steps", "actor_loss")},
                 "env steps", "loss");
  s += LineChart("entropy temperature", {Points("alpha", metrics, "env_steps", "alpha")},
                 "env steps", "alpha");
  return s + "</div>";
}

constexpr const char* kStyle =
    "body{font-family:sans-serif;margin:24px;color:#222;max-width:1400px}"
    "table{border-collapse:collapse;margin:8px 0 16px}"
    "td,th{border:1px solid #ccc;padding:3px 8px;font-size:13px;text-align:right}"
    "td:first-child,th:first-child{text-align:left}th{background:#f3f3f3}"
    ".plots{display:flex;flex-wrap:wrap;gap:12px}.note{color:#666;font-size:12px}"
    ".episodes{display:flex;flex-wrap:wrap;gap:12px}figure{margin:0}"
    "figcaption{font-size:12px;color:#444}img{max-width:640px;border:1px solid #ddd}";

}  // namespace

std::string Base64(const std::string& bytes) {
  static const char* kDigits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = uint32_t(uint8_t(bytes[i])) << 16 | uint32_t(uint8_t(bytes[i + 1])) << 8 |
                       uint8_t(bytes[i + 2]);
    for (int k = 3; k >= 0; --k) out += kDigits[(v >> (6 * k)) & 63];
  }
  if (i < bytes.size()) {
    uint32_t v = uint32_t(uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) v |= uint32_t(uint8_t(bytes[i + 1])) << 8;
    out += kDigits[(v >> 18) & 63];
    out += kDigits[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kDigits[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string BuildReport(const ReportOptions& opt) {
  std::vector<EvalRun> evals;
  std::vector<fs::path> trainings;
  for (const fs::path& d : opt.dirs) {
    if (fs::exists(d / "summary.json"))
      evals.push_back(LoadEvalRun(d));
    else if (fs::exists(d / "validation.jsonl") || fs::exists(d / "metrics.jsonl"))
      trainings.push_back(d);
    else
      throw InputError(d.string(),
                       "neither an eval folder (summary.json) nor a training run "
                       "(validation.jsonl, metrics.jsonl)");
  }
  std::string body;
  if (!evals.empty()) {
    body += OverviewTable(evals);
    body += GroupSection(evals, "by_scene", "scene");
    body += GroupSection(evals, "by_peds", "pedestrian count");
    body += GroupSection(evals, "by_mode", "mode");
    body += "<h2>Failures</h2>";
    for (const EvalRun& r : evals) body += FailureSection(r, opt);
  }
  for (const fs::path& t : trainings) body += TrainingSection(t);
  std::string title = "socnav report";
  for (const EvalRun& r : evals) title += " · " + r.label;
  return "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>" + Escape(title) +
         "</title><style>" + kStyle + "</style></head><body><h1>" + Escape(title) + "</h1>" + body +
         "</body></html>\n";
}

}  // namespace socnav
