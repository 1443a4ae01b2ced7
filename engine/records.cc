#include "engine/records.h"

#include <cstdio>

namespace socnav {
namespace {

// The columns, declared once for both formats.
template <class F>
void ForEachColumn(const EpisodeRecord& r, F&& f) {
  f("scene", nlohmann::json(r.scene));
  f("seed", nlohmann::json(r.seed));
  f("index", nlohmann::json(r.index));
  f("env", nlohmann::json(r.env));
  f("peds", nlohmann::json(r.num_peds));
  f("coop", nlohmann::json(r.cooperative));
  f("success", nlohmann::json(r.success));
  f("collision", nlohmann::json(r.ped_collision));
  f("timeout", nlohmann::json(r.timeout));
  f("broken", nlohmann::json(r.broken));
  f("steps", nlohmann::json(r.steps));
  f("psv_steps", nlohmann::json(r.psv_steps));
  f("wall_contacts", nlohmann::json(r.wall_contacts));
  f("random_actions", nlohmann::json(r.random_actions));
  f("clamped_actions", nlohmann::json(r.clamped_actions));
  f("path_length_m", nlohmann::json(r.path_length_m));
  f("geodesic_m", nlohmann::json(r.geodesic_m));
  f("min_ped_dist_m", nlohmann::json(r.num_peds > 0 ? r.min_ped_dist_m : -1.0));
  f("replans", nlohmann::json(r.replans));
  f("discovery_replans", nlohmann::json(r.discovery_replans));
  ForEachSocialMetric(r.social, [&](const char* name, double v) { f(name, nlohmann::json(v)); });
}

}  // namespace

nlohmann::json RecordToJson(const EpisodeRecord& record) {
  nlohmann::json j = nlohmann::json::object();
  ForEachColumn(record, [&](const char* name, const nlohmann::json& v) { j[name] = v; });
  return j;
}

std::string RecordCsvHeader() {
  std::string h;
  ForEachColumn(EpisodeRecord{}, [&](const char* name, const nlohmann::json&) {
    h += (h.empty() ? "" : ",") + std::string(name);
  });
  return h;
}

std::string RecordCsvRow(const EpisodeRecord& record) {
  std::string row;
  bool first = true;
  ForEachColumn(record, [&](const char*, const nlohmann::json& v) {
    if (!first) row += ',';
    first = false;
    if (v.is_boolean()) {
      row += v.get<bool>() ? "1" : "0";
    } else if (v.is_number_float()) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.4f", v.get<double>());
      row += buf;
    } else if (v.is_string()) {
      row += v.get<std::string>();  // scene names carry no commas
    } else {
      row += v.dump();
    }
  });
  return row;
}

}  // namespace socnav
