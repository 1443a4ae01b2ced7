#pragma once
// Helpers shared by the test binaries.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace socnav::testing {

// The iGibson maps folder when present (SOCNAV_MAPS or ../shared/maps/igibson), else "".
inline std::filesystem::path IgibsonMapsDir() {
  if (const char* env = std::getenv("SOCNAV_MAPS")) return env;
  std::filesystem::path p = std::filesystem::path(SOCNAV_SOURCE_DIR) / ".." / "shared" / "maps" / "igibson";
  return std::filesystem::exists(p / "Rs.png") ? p : std::filesystem::path();
}

// Runs a shell command, returning its exit status and capturing stdout (and stderr, merged).
struct CommandResult {
  int status = -1;
  std::string output;
};
inline CommandResult RunCommand(const std::string& command) {
  CommandResult r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int s = pclose(p);
  r.status = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
  return r;
}

// A fresh temporary directory for one test.
inline std::filesystem::path TempDir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("socnav_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace socnav::testing
