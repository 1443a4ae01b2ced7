#pragma once
// Helpers shared by the test binaries.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <system_error>
#include <thread>

namespace socnav::testing {

// The iGibson maps folder when present (SOCNAV_MAPS or ../shared/maps/igibson), else "".
inline std::filesystem::path IgibsonMapsDir() {
  if (const char* env = std::getenv("SOCNAV_MAPS")) return env;
  std::filesystem::path p =
      std::filesystem::path(SOCNAV_SOURCE_DIR) / ".." / "shared" / "maps" / "igibson";
  return std::filesystem::exists(p / "Rs.png") ? p : std::filesystem::path();
}

// Overrides that make the quick preset's learner tiny (the vector encoder, 32-unit networks,
// small batches, 4 envs of short episodes): what the CLI tests train in seconds.
inline const std::string kTinyLearner =
    " learner.encoder=vector learner.hidden=[32,32] learner.batch_size=32 train.num_envs=4"
    " episode.max_steps=60";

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
  auto dir = std::filesystem::temp_directory_path() /
             ("socnav_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Writes a ROS map_server map of a walled room (width_m x height_m, one inner wall with a
// doorway) at `resolution_m` per pixel into `dir`; returns the YAML's path.
inline std::filesystem::path WriteRosRoom(const std::filesystem::path& dir, double resolution_m,
                                          double width_m = 16.0, double height_m = 10.0) {
  const int w = int(width_m / resolution_m + 0.5), h = int(height_m / resolution_m + 0.5);
  const int wall = std::max(1, int(0.2 / resolution_m + 0.5));
  std::string pixels(size_t(w) * size_t(h), char(254));  // free (map_server: white)
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool border = x < wall || y < wall || x >= w - wall || y >= h - wall;
      const bool inner =
          x >= w / 2 && x < w / 2 + wall && (y < h / 3 || y > h / 3 + int(1.2 / resolution_m));
      if (border || inner) pixels[size_t(y) * size_t(w) + size_t(x)] = char(0);  // occupied
    }
  const std::filesystem::path pgm = dir / "room.pgm", yaml = dir / "room.yaml";
  FILE* f = std::fopen(pgm.c_str(), "wb");
  std::fprintf(f, "P5\n%d %d\n255\n", w, h);
  std::fwrite(pixels.data(), 1, pixels.size(), f);
  std::fclose(f);
  f = std::fopen(yaml.c_str(), "w");
  std::fprintf(f,
               "image: room.pgm\nresolution: %g\norigin: [-1.0, -2.0, 0.0]\nnegate: 0\n"
               "occupied_thresh: 0.65\nfree_thresh: 0.196\n",
               resolution_m);
  std::fclose(f);
  return yaml;
}

// Spawn-and-wait. Each wait returns whether it happened in time, for the test to assert: a
// timeout fails where it happens, not later on a missing file.

// `command` through /bin/sh in the background, `vars` added to its environment, its output
// (stdout and stderr) into `log`; returns its pid.
inline pid_t Spawn(const std::string& command, const std::filesystem::path& log,
                   const std::map<std::string, std::string>& vars = {}) {
  const pid_t pid = fork();
  if (pid == 0) {
    for (const auto& [k, v] : vars) setenv(k.c_str(), v.c_str(), 1);
    const std::string cmd = "exec " + command + " > " + log.string() + " 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), (char*)nullptr);
    _exit(127);
  }
  return pid;
}

// Polls `ready` every 5 ms; false when it is still not true after `seconds`.
inline bool WaitUntil(const std::function<bool()>& ready, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!ready()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// True once `path` exists and is not empty.
inline bool WaitForFile(const std::filesystem::path& path, double seconds) {
  return WaitUntil(
      [&] {
        std::error_code ec;
        return std::filesystem::exists(path, ec) && std::filesystem::file_size(path, ec) > 0;
      },
      seconds);
}

// The exit status of `pid` (128 + signal when killed), or -1 when it did not end in `seconds`.
inline int WaitFor(pid_t pid, double seconds) {
  int st = 0;
  if (!WaitUntil([&] { return waitpid(pid, &st, WNOHANG) == pid; }, seconds)) return -1;
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

}  // namespace socnav::testing
