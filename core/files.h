#pragma once
// File helpers: whole-file reads with clear errors, and atomic writes (temp file, then rename)
// so that a crash never leaves a half-written result or checkpoint.
#include <filesystem>
#include <string>
#include <string_view>

namespace socnav {

// Reads a whole file; throws InputError naming the path when it is missing or unreadable.
std::string ReadFile(const std::filesystem::path& path);

// Writes `data` to `path` atomically: writes `path.tmp.<pid>`, flushes, then renames.
// Creates the parent directory when missing.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view data);

// A run folder belongs to one process at a time. RunFolderLock takes an exclusive flock(2) on
// `<dir>/.lock` (creating the folder) and writes "host pid" into it; a second process refuses at
// once with a UsageError naming the holder. The kernel drops the lock when the holder exits or
// dies (kill -9 included), so a folder left behind is taken over without a manual step. The
// descriptor is close-on-exec: a process that re-execs itself gives the folder up.
class RunFolderLock {
 public:
  // `what` names the command for the message ("train", "eval").
  RunFolderLock(const std::filesystem::path& dir, const std::string& what);
  ~RunFolderLock();
  RunFolderLock(const RunFolderLock&) = delete;
  RunFolderLock& operator=(const RunFolderLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace socnav
