#pragma once
// The output folder of one evaluation (engine/eval.h lists its files). It belongs to one process
// at a time (RunFolderLock, core/files.h) and resumes: every finished episode is one flushed line
// of episodes.partial.jsonl, and a rerun of the same config skips the episodes listed there.
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/files.h"
#include "engine/eval.h"
#include "engine/trajectories.h"

namespace socnav {

// One finished episode as the partial file and the final files need it.
struct PartialLine {
  EvalOutcome outcome;
  std::string csv_row;
};

class EvalFolder {
 public:
  // Locks `dir` and checks it: a fresh folder, a resumable run of this config, or a UsageError
  // (a finished run, another config); `force` clears the previous outputs instead.
  EvalFolder(const std::filesystem::path& dir, const EvalRunConfig& config, bool force);
  // Writes config.yaml. Called once the run can start, so a config it cannot start with (an
  // unknown planner, a bad map) leaves no folder behind that a corrected command would refuse.
  void Begin();
  // The episodes already done, the partial file rewritten with just them (a torn last line
  // goes). With eval.trajectories, also opens the trajectory file into `*writer` and keeps only
  // the episodes whose trajectory is complete. `*skipped`: unreadable lines.
  std::map<int, PartialLine> LoadDone(const std::vector<EvalEpisode>& list,
                                      std::unique_ptr<TrajectoryWriter>* writer, int* skipped);
  // One finished episode: a flushed line, so a kill loses at most the line being written.
  PartialLine Append(const EvalEpisode& ep, const EpisodeRecord& r);
  // The final files (episodes.csv, table.md, trajectories.h5, then summary.json, whose presence
  // marks a finished run); returns the summary and sets *table_md.
  nlohmann::json Finish(const std::vector<EvalEpisode>& list,
                        const std::map<int, PartialLine>& done, std::string* table_md);
  // After a failure: a fresh folder in which no episode finished is removed again.
  void Abandon(bool any_finished);
  ~EvalFolder();

 private:
  std::filesystem::path dir_;
  const EvalRunConfig& config_;
  std::unique_ptr<RunFolderLock> lock_;
  std::string config_yaml_;
  bool fresh_ = true;
  std::FILE* partial_ = nullptr;
};

}  // namespace socnav
