#pragma once
// A training run's folder (learner/train.h lists its files). It belongs to one process at a
// time: the constructor takes the folder's lock (core/files.h, RunFolderLock) before anything is
// read or written, so a second `socnav train` or `socnav eval` on it refuses at once, naming the
// holder. Checkpoint folders are written under a temporary name and renamed, so a crash leaves
// either the old or the new one; `checkpoints/latest` names the newest.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "core/files.h"

namespace socnav {

class RunFolder {
 public:
  // Locks `dir`. UsageError for a folder that holds checkpoints without `resume`, or nothing to
  // resume with it; InputError when checkpoints/latest names a missing folder.
  RunFolder(const std::filesystem::path& dir, bool resume);
  // The same refusals without the lock: `--nprocs` checks before its ranks start.
  static void CheckResume(const std::filesystem::path& dir, bool resume);

  const std::filesystem::path& dir() const { return dir_; }
  std::filesystem::path checkpoints() const { return dir_ / "checkpoints"; }
  // The checkpoint folder a resume starts from; empty for a fresh run.
  const std::filesystem::path& resume_from() const { return resume_from_; }
  // The validation SR in checkpoints/best.json (-1: none). best.json is written after the
  // checkpoint it names, so it may be newer than that checkpoint's counters.
  double RecordedBestSr() const;

  // Writes a checkpoint for `env_steps`: `fill` writes its files into a temporary folder, which
  // then replaces any folder of the same step, becomes `latest`, and the oldest beyond
  // `keep_last` are removed. Returns the checkpoint folder.
  std::filesystem::path WriteCheckpoint(
      int64_t env_steps, int keep_last,
      const std::function<void(const std::filesystem::path&)>& fill);
  // checkpoints/best.ckpt (a copy of the checkpoint's learner file) and best.json.
  void WriteBest(const std::filesystem::path& checkpoint, int64_t env_steps, double val_sr);
  // One line of validation.jsonl.
  void AppendValidation(const nlohmann::json& line);
  // Where the evaluation of one validation goes: val/<name>/.
  std::filesystem::path ValidationDir(const std::string& name) const { return dir_ / "val" / name; }

  static std::string CheckpointName(int64_t env_steps);
  static constexpr const char* kLearnerFile = "learner.ckpt";
  static constexpr const char* kReplayFile = "replay.h5";
  static constexpr const char* kStateFile = "state.json";

 private:
  std::filesystem::path dir_;
  RunFolderLock lock_;
  std::filesystem::path resume_from_;
};

}  // namespace socnav
