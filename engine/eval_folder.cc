#include "engine/eval_folder.h"

#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.h"
#include "engine/records.h"
#include "envs/map_loaders.h"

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
      // The guidelines' metrics: absent (0) in a partial file of an older binary.
      p.outcome.num_peds = ep.num_peds;
      p.outcome.min_ped_dist_m = r.value("min_ped_dist_m", -1.0);
      ForEachSocialMetric(p.outcome.social,
                          [&](const char* name, double& v) { v = r.value(name, 0.0); });
      p.outcome.replans = r.value("replans", 0);
      p.outcome.discovery_replans = r.value("discovery_replans", 0);
      const double geodesic = r.value("geodesic_m", 0.0);
      p.outcome.path_ratio = geodesic > 0 ? r.value("path_length_m", 0.0) / geodesic : 0;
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

// The trajectory file of a resumed or fresh run, with the run's attributes.
h5::File OpenTrajectoryFile(const fs::path& path, const EvalRunConfig& config,
                            const std::string& config_yaml, std::set<int>* complete) {
  std::unique_ptr<h5::File> file;
  if (fs::exists(path)) {
    try {
      file = std::make_unique<h5::File>(h5::File::Open(path, /*writable=*/true));
      *complete = CompleteTrajectories(*file);
    } catch (const Error& e) {
      std::fprintf(stderr, "eval: %s; starting the trajectory file again\n", e.what());
      file.reset();
      complete->clear();
    }
  }
  if (!file) file = std::make_unique<h5::File>(h5::File::Create(path));
  file->SetAttr("format", kTrajectoryFormat);
  file->SetAttr("local", config.eval.local);
  file->SetAttr("global", config.global.planner);
  file->SetAttr("map_knowledge", config.global.map_knowledge);
  file->SetAttr("maps_dir", ResolveMapsDir(config.maps.dir).string());
  file->SetAttr("inflation_radius_m", config.maps.inflation_radius_m);
  file->SetAttr("ped_radius_m", config.orca.radius);
  file->SetAttr("collision_radius_m", config.episode.collision_radius_m);
  file->SetAttr("goal_radius_m", config.episode.goal_radius_m);
  file->SetAttr("dt_s", config.robot.dt_s);
  // What render-episode draws of the sensor: its field of view and rays.
  file->SetAttr("sensor_fov_deg", config.sensor.fov_deg);
  file->SetAttr("sensor_range_m", config.sensor.range_m);
  file->SetAttr("sensor_num_rays", int64_t(config.sensor.ResolvedNumRays()));
  file->SetAttr("config", config_yaml);
  return std::move(*file);
}

}  // namespace

EvalFolder::EvalFolder(const fs::path& dir, const EvalRunConfig& config, bool force)
    : dir_(dir), config_(config) {
  if (dir.empty()) throw UsageError("eval: no output folder given");
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw UsageError(dir.string() + ": exists and is not a folder");
  fresh_ = !fs::exists(dir, ec);
  lock_ = std::make_unique<RunFolderLock>(dir, "eval");
  config_yaml_ = ConfigToYaml(config);
  if (force) {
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
}

EvalFolder::~EvalFolder() {
  if (partial_) std::fclose(partial_);
}

void EvalFolder::Begin() { WriteFileAtomic(dir_ / kConfigFile, config_yaml_); }

std::map<int, PartialLine> EvalFolder::LoadDone(const std::vector<EvalEpisode>& list,
                                                std::unique_ptr<TrajectoryWriter>* writer,
                                                int* skipped) {
  const fs::path partial_path = dir_ / kPartialFile;
  std::map<int, PartialLine> done = LoadPartial(partial_path, list, skipped);
  if (config_.eval.trajectories) {
    std::set<int> have;
    *writer = std::make_unique<TrajectoryWriter>(
        OpenTrajectoryFile(dir_ / kTrajectoriesPartial, config_, config_yaml_, &have));
    for (auto it = done.begin(); it != done.end();)
      it = have.count(it->first) ? std::next(it) : done.erase(it);
  }
  // Rewrite the partial file with the lines kept (drops a torn last line before appending).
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
  partial_ = std::fopen(partial_path.c_str(), "ab");
  if (!partial_) throw InputError(partial_path.string(), "cannot append");
  return done;
}

PartialLine EvalFolder::Append(const EvalEpisode& ep, const EpisodeRecord& r) {
  PartialLine p;
  p.outcome = OutcomeOf(ep.ordinal, r);
  p.csv_row = EpisodesCsvRow(config_, ep, r);
  const std::string line = PartialJson(ep, r, p.csv_row) + "\n";
  std::fwrite(line.data(), 1, line.size(), partial_);
  std::fflush(partial_);
  return p;
}

nlohmann::json EvalFolder::Finish(const std::vector<EvalEpisode>& list,
                                  const std::map<int, PartialLine>& done, std::string* table_md) {
  if (partial_) std::fclose(partial_);
  partial_ = nullptr;
  // Sorted by episode order, so the files never depend on scheduling.
  std::vector<EvalOutcome> outcomes;
  std::string csv = EpisodesCsvHeader() + "\n";
  for (const auto& [ord, p] : done) {
    outcomes.push_back(p.outcome);
    csv += p.csv_row + "\n";
  }
  const nlohmann::json summary = Summarize(config_, list, outcomes);
  *table_md = FormatTable(summary);
  WriteFileAtomic(dir_ / kEpisodesFile, csv);
  WriteFileAtomic(dir_ / kTableFile, *table_md);
  if (config_.eval.trajectories) {
    fs::rename(dir_ / kTrajectoriesPartial, dir_ / kTrajectoriesFile);
  } else {
    RemoveIfPresent(dir_ / kTrajectoriesPartial);
  }
  // summary.json last: its presence marks a finished run.
  WriteFileAtomic(dir_ / kSummaryFile, summary.dump(2) + "\n");
  RemoveIfPresent(dir_ / kPartialFile);
  return summary;
}

void EvalFolder::Abandon(bool any_finished) {
  if (!fresh_ || any_finished) return;
  if (partial_) std::fclose(partial_);
  partial_ = nullptr;
  for (const char* f : {kConfigFile, kPartialFile, kTrajectoriesPartial, ".lock"})
    RemoveIfPresent(dir_ / f);
  RemoveIfPresent(dir_);  // only when empty
}

}  // namespace socnav
