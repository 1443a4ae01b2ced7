// `--nprocs N` (learner/dist.h, LaunchLocalRanks): N local ranks of this process's command line.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "core/files.h"
#include "learner/dist.h"

namespace socnav {
namespace {

std::atomic<int> g_forward{0};
extern "C" void RecordSignal(int sig) { g_forward.store(sig); }

// This process's arguments (the exact words, from /proc/self/cmdline) without --nprocs.
std::vector<std::string> ArgsWithoutNprocs() {
  const std::string raw = ReadFile("/proc/self/cmdline");
  std::vector<std::string> args;
  for (size_t at = 0; at < raw.size();) {
    const size_t end = raw.find('\0', at);
    args.push_back(raw.substr(at, end - at));
    at = end == std::string::npos ? raw.size() : end + 1;
  }
  std::vector<std::string> out;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--nprocs") {
      ++i;
      continue;
    }
    if (args[i].rfind("--nprocs=", 0) == 0) continue;
    out.push_back(args[i]);
  }
  return out;
}

int StatusOf(int wstatus) {
  return WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 128 + WTERMSIG(wstatus);
}

}  // namespace

int FreeLoopbackPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    if (fd >= 0) ::close(fd);
    throw Error("--nprocs: could not find a free port on 127.0.0.1: " +
                std::string(std::strerror(errno)));
  }
  ::close(fd);
  return ntohs(a.sin_port);
}

int LaunchLocalRanks(int nprocs, double grace_s) {
  if (nprocs < 1) throw UsageError("--nprocs: must be at least 1");
  const std::vector<std::string> args = ArgsWithoutNprocs();
  const int port = FreeLoopbackPort();
  // The binary by its name (through /proc/self/exe every rank would be called "exe" in ps).
  std::error_code ec;
  std::string self = std::filesystem::read_symlink("/proc/self/exe", ec).string();
  if (ec || self.empty()) self = "/proc/self/exe";
  struct sigaction sa {
  }, old_int{}, old_term{}, old_usr1{};
  sa.sa_handler = RecordSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  sigaction(SIGUSR1, &sa, &old_usr1);
  std::vector<pid_t> pids(size_t(nprocs), -1);
  for (int r = 0; r < nprocs; ++r) {
    const pid_t pid = ::fork();
    if (pid < 0) throw Error("--nprocs: fork failed: " + std::string(std::strerror(errno)));
    if (pid == 0) {
      // Its own process group, so a terminal's Ctrl-C reaches it once (forwarded by us), and
      // SIGTERM when the launcher dies.
      ::setpgid(0, 0);
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      ::setenv("RANK", std::to_string(r).c_str(), 1);
      ::setenv("LOCAL_RANK", std::to_string(r).c_str(), 1);
      ::setenv("WORLD_SIZE", std::to_string(nprocs).c_str(), 1);
      ::setenv("LOCAL_WORLD_SIZE", std::to_string(nprocs).c_str(), 1);
      ::setenv("MASTER_ADDR", "127.0.0.1", 1);
      ::setenv("MASTER_PORT", std::to_string(port).c_str(), 1);
      std::vector<char*> argv;
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(self.c_str(), argv.data());
      std::fprintf(stderr, "--nprocs: exec failed: %s\n", std::strerror(errno));
      ::_exit(127);
    }
    pids[size_t(r)] = pid;
  }
  int result = 0, live = nprocs, failed_rank = -1;
  bool forwarded = false;
  auto t_fail = std::chrono::steady_clock::now();
  while (live > 0) {
    if (const int sig = g_forward.exchange(0)) {
      forwarded = true;
      for (pid_t p : pids)
        if (p > 0) ::kill(p, sig == SIGUSR1 ? SIGTERM : sig);  // USR1: checkpoint, stop
    }
    int ws = 0;
    const pid_t done = ::waitpid(-1, &ws, WNOHANG);
    if (done > 0) {
      for (int r = 0; r < nprocs; ++r) {
        if (pids[size_t(r)] != done) continue;
        pids[size_t(r)] = -1;
        --live;
        const int status = StatusOf(ws);
        if (status != 0 && result == 0) {
          result = status;
          failed_rank = r;
          t_fail = std::chrono::steady_clock::now();
          if (!forwarded)
            std::fprintf(stderr, "socnav: rank %d of %d exited with status %d\n", r, nprocs,
                         status);
        }
      }
      continue;
    }
    // The others detect a lost rank themselves within dist.timeout_s; past the grace, end them.
    if (failed_rank >= 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_fail).count() > grace_s)
      for (pid_t p : pids)
        if (p > 0) ::kill(p, SIGKILL);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  sigaction(SIGUSR1, &old_usr1, nullptr);
  return result;
}

}  // namespace socnav
