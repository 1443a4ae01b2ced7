#include "learner/run_folder.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <vector>

#include "core/error.h"

namespace socnav {
namespace fs = std::filesystem;
namespace {

constexpr const char* kLatestFile = "latest";

// Checkpoint folders, oldest first.
std::vector<fs::path> CheckpointFolders(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (e.is_directory() && n.rfind("ckpt-", 0) == 0) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

std::string RunFolder::CheckpointName(int64_t env_steps) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "ckpt-%012lld", (long long)env_steps);
  return buf;
}

RunFolder::RunFolder(const fs::path& dir, bool resume)
    : dir_(dir.empty() ? throw UsageError("train: no output folder given") : dir),
      lock_(dir, "train") {
  CheckResume(dir_, resume);
  if (!resume) return;
  const fs::path latest = checkpoints() / kLatestFile;
  const std::string name = ReadFile(latest);
  resume_from_ = checkpoints() / name.substr(0, name.find_first_of("\r\n"));
  if (!fs::is_directory(resume_from_))
    throw InputError(latest.string(), "names " + resume_from_.string() + ", which does not exist");
}

void RunFolder::CheckResume(const fs::path& dir, bool resume) {
  const bool have_ckpt = fs::exists(dir / "checkpoints" / kLatestFile);
  if (have_ckpt && !resume)
    throw UsageError(dir.string() +
                     ": holds a training run (checkpoints/latest); use --resume "
                     "to continue it, or another --out");
  if (resume && !have_ckpt)
    throw UsageError(dir.string() + ": nothing to resume (no checkpoints/latest)");
}

double RunFolder::RecordedBestSr() const {
  const fs::path best = checkpoints() / "best.json";
  if (!fs::exists(best)) return -1;
  try {
    return nlohmann::json::parse(ReadFile(best)).at("val_sr").get<double>();
  } catch (const std::exception&) {
    return -1;
  }
}

fs::path RunFolder::WriteCheckpoint(int64_t env_steps, int keep_last,
                                    const std::function<void(const fs::path&)>& fill) {
  const fs::path ckpt_dir = checkpoints();
  const std::string name = CheckpointName(env_steps);
  const std::string pid = std::to_string(::getpid());
  const fs::path tmp = ckpt_dir / (".tmp-" + name + "." + pid);
  const fs::path final_dir = ckpt_dir / name;
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  fill(tmp);
  // The same step again (the final checkpoint right after a periodic one): move the old
  // folder aside first, so `latest` names a complete folder but for one rename's moment.
  const fs::path old = ckpt_dir / (".old-" + name + "." + pid);
  fs::remove_all(old);
  if (fs::exists(final_dir)) fs::rename(final_dir, old);
  fs::rename(tmp, final_dir);
  fs::remove_all(old);
  WriteFileAtomic(ckpt_dir / kLatestFile, name + "\n");
  const std::vector<fs::path> all = CheckpointFolders(ckpt_dir);
  for (size_t i = 0; i + size_t(keep_last) < all.size(); ++i) fs::remove_all(all[i]);
  return final_dir;
}

void RunFolder::WriteBest(const fs::path& checkpoint, int64_t env_steps, double val_sr) {
  WriteFileAtomic(checkpoints() / "best.ckpt", ReadFile(checkpoint / kLearnerFile));
  const nlohmann::json b = {
      {"env_steps", env_steps}, {"val_sr", val_sr}, {"checkpoint", checkpoint.filename().string()}};
  WriteFileAtomic(checkpoints() / "best.json", b.dump(1) + "\n");
}

void RunFolder::AppendValidation(const nlohmann::json& line) {
  std::ofstream(dir_ / "validation.jsonl", std::ios::app) << line.dump() << "\n";
}

}  // namespace socnav
