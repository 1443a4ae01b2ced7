// c10d process groups for data-parallel SAC (learner/dist.h). The one translation unit with
// the c10d headers (Gloo's come from libgloo-dev).
#include "learner/dist.h"

#include <glog/logging.h>
#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <mutex>
#include <sstream>
#include <system_error>
#include <thread>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

namespace socnav {
namespace {

using Ms = std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

const char* Getenv(const GetenvFn& f, const char* name) {
  const char* v = f ? f(name) : std::getenv(name);
  return v && *v ? v : nullptr;
}

int ParseInt(const char* name, const char* text, int lo, int hi) {
  char* end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (end == text || v < lo || v > hi)
    throw UsageError(std::string("dist: ") + name + "='" + text + "' is not an integer in [" +
                     std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return int(v);
}

// The first line of an exception's text (c10 errors append a backtrace).
std::string FirstLine(const std::exception& e) {
  std::string s = e.what();
  const size_t nl = s.find('\n');
  return nl == std::string::npos ? s : s.substr(0, nl);
}

// c10d's store clients read their socket on threads of their own, which throw
// std::system_error when rank 0's store goes away (rank 0 died): std::terminate. In a process
// with a group that is a lost rank 0, said in one line as every other failure is.
std::atomic<std::terminate_handler> g_previous_terminate{nullptr};
std::string g_rank_text;  // "rank 1 of 2", set before the handler is installed

[[noreturn]] void OnTerminate() {
  std::string what;
  if (const std::exception_ptr e = std::current_exception()) {
    try {
      std::rethrow_exception(e);
    } catch (const std::system_error& x) {
      what = x.what();
    } catch (...) {
    }
  }
  if (!what.empty()) {
    std::fprintf(stderr,
                 "socnav: error: dist: %s: lost rank 0 (its store closed the connection: %s)\n",
                 g_rank_text.c_str(), what.c_str());
    std::_Exit(2);
  }
  if (auto prev = g_previous_terminate.load()) prev();
  std::abort();
}

// c10d logs every failed connection attempt through glog (with a "logging before
// InitGoogleLogging" banner) before we report the failure in one line: quiet while it lives.
class QuietGlog {
 public:
  QuietGlog() : saved_(FLAGS_minloglevel) { FLAGS_minloglevel = google::GLOG_FATAL; }
  ~QuietGlog() { FLAGS_minloglevel = saved_; }

 private:
  int saved_;
};

std::string HeartbeatKey(int rank) { return "socnav/hb/" + std::to_string(rank); }
std::string FailureKey(int rank) { return "socnav/failed/" + std::to_string(rank); }

}  // namespace

std::string FirstSlurmHost(const std::string& nodelist) {
  // The first entry: up to a comma outside brackets.
  std::string first;
  int depth = 0;
  for (char c : nodelist) {
    if (c == ',' && depth == 0) break;
    depth += c == '[' ? 1 : c == ']' ? -1 : 0;
    first += c;
  }
  const size_t open = first.find('[');
  if (open == std::string::npos) return first;
  // The first number of the range list, with its zero padding: "001-004,7" -> "001".
  const std::string ranges = first.substr(open + 1);
  const size_t stop = ranges.find_first_of("-,]");
  return first.substr(0, open) + ranges.substr(0, stop);
}

DistEnv DistEnvFromEnvironment(const GetenvFn& getenv) {
  DistEnv d;
  auto get = [&](const char* n) { return Getenv(getenv, n); };
  const char* port = get("MASTER_PORT");
  if (get("WORLD_SIZE") || get("RANK")) {
    if (!get("WORLD_SIZE") || !get("RANK"))
      throw UsageError("dist: RANK and WORLD_SIZE must be set together (torchrun's variables)");
    d.source = "torchrun";
    d.world_size = ParseInt("WORLD_SIZE", get("WORLD_SIZE"), 1, 1 << 16);
    d.rank = ParseInt("RANK", get("RANK"), 0, d.world_size - 1);
    d.local_rank = get("LOCAL_RANK") ? ParseInt("LOCAL_RANK", get("LOCAL_RANK"), 0, 1 << 16) : 0;
    d.local_world_size = get("LOCAL_WORLD_SIZE")
                             ? ParseInt("LOCAL_WORLD_SIZE", get("LOCAL_WORLD_SIZE"), 1, 1 << 16)
                             : 1;
    if (d.world_size > 1 && !get("MASTER_ADDR"))
      throw UsageError("dist: WORLD_SIZE is " + std::to_string(d.world_size) +
                       " but MASTER_ADDR is not set (the host of rank 0)");
    if (get("MASTER_ADDR")) d.master_addr = get("MASTER_ADDR");
    if (port) d.master_port = ParseInt("MASTER_PORT", port, 1, 65535);
    return d;
  }
  if (get("SLURM_PROCID") && get("SLURM_NTASKS")) {
    d.source = "slurm";
    d.world_size = ParseInt("SLURM_NTASKS", get("SLURM_NTASKS"), 1, 1 << 16);
    d.rank = ParseInt("SLURM_PROCID", get("SLURM_PROCID"), 0, d.world_size - 1);
    d.local_rank =
        get("SLURM_LOCALID") ? ParseInt("SLURM_LOCALID", get("SLURM_LOCALID"), 0, 1 << 16) : 0;
    // SLURM_NTASKS_PER_NODE is "2" or "2(x3)"; without it, the tasks spread over the nodes.
    if (const char* per = get("SLURM_NTASKS_PER_NODE")) {
      d.local_world_size = std::max(1, std::atoi(per));
    } else if (const char* nodes = get("SLURM_NNODES")) {
      const int n = std::max(1, std::atoi(nodes));
      d.local_world_size = std::max(1, (d.world_size + n - 1) / n);
    }
    if (const char* addr = get("MASTER_ADDR")) {
      d.master_addr = addr;
    } else if (const char* list = get("SLURM_JOB_NODELIST")) {
      d.master_addr = FirstSlurmHost(list);
    } else if (d.world_size > 1) {
      throw UsageError("dist: SLURM_NTASKS > 1 but neither MASTER_ADDR nor SLURM_JOB_NODELIST");
    }
    if (port)
      d.master_port = ParseInt("MASTER_PORT", port, 1, 65535);
    else if (const char* job = get("SLURM_JOB_ID"))
      d.master_port = 20000 + int(std::strtoull(job, nullptr, 10) % 10000);
    return d;
  }
  return d;
}

// -----------------------------------------------------------------------------------------------
struct DistGroup::Impl {
  std::chrono::milliseconds timeout;
  c10::intrusive_ptr<c10d::TCPStore> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> grad, ctl;
  std::thread heartbeat;
  std::atomic<bool> quit{false};
  std::mutex times_mu;
  std::vector<double> update_ms;
  double pending_ms = 0;
};

namespace {

// The group's own store (`member`: rank 0 serves and waits for every rank to check in), or an
// extra client of it (heartbeats, failure notes).
c10::intrusive_ptr<c10d::TCPStore> Connect(const DistEnv& env, bool member, Ms timeout) {
  c10d::TCPStoreOptions o;
  o.port = uint16_t(env.master_port);
  o.isServer = member && env.rank == 0;
  o.timeout = timeout;
  o.waitWorkers = member;
  if (member) o.numWorkers = size_t(env.world_size);
  return c10::make_intrusive<c10d::TCPStore>(env.master_addr, o);
}

// GLOO_SOCKET_IFNAME (comma-separated interfaces) as PyTorch does; loopback for a loopback
// rendezvous; else the address this host's name resolves to.
std::vector<std::shared_ptr<::gloo::transport::Device>> GlooDevices(const DistEnv& env) {
  std::vector<std::shared_ptr<::gloo::transport::Device>> out;
  if (const char* ifs = std::getenv("GLOO_SOCKET_IFNAME"); ifs && *ifs) {
    std::stringstream ss(ifs);
    for (std::string name; std::getline(ss, name, ',');)
      if (!name.empty()) out.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(name));
    return out;
  }
  const std::string& a = env.master_addr;
  if (a == "localhost" || a.rfind("127.", 0) == 0 || a == "::1")
    out.push_back(c10d::ProcessGroupGloo::createDeviceForHostname(a == "::1" ? a : "127.0.0.1"));
  else
    out.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
  return out;
}

}  // namespace

DistGroup::DistGroup(const DistEnv& env, double timeout_s)
    : env_(env), impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  if (env.rank != 0 && !g_previous_terminate.load()) {
    g_rank_text = "rank " + std::to_string(env.rank) + " of " + std::to_string(env.world_size);
    g_previous_terminate = std::set_terminate(OnTerminate);
  }
  m.timeout = Ms(int64_t(timeout_s * 1000));
  const std::string where = env.master_addr + ":" + std::to_string(env.master_port);
  const QuietGlog quiet;
  try {
    m.store = Connect(env, true, m.timeout);
  } catch (const std::exception& e) {
    throw DistError("dist: rank " + std::to_string(env.rank) + " of " +
                    std::to_string(env.world_size) +
                    (env.rank == 0 ? " could not host the rendezvous at "
                                   : " could not join the rendezvous at ") +
                    where + " within " + std::to_string(int(timeout_s)) + " s: " + FirstLine(e));
  }
  try {
    auto opts = c10d::ProcessGroupGloo::Options::create(m.timeout);
    opts->devices = GlooDevices(env);
    m.grad = c10::make_intrusive<c10d::ProcessGroupGloo>(
        c10::make_intrusive<c10d::PrefixStore>("grad", m.store), env.rank, env.world_size, opts);
    m.ctl = c10::make_intrusive<c10d::ProcessGroupGloo>(
        c10::make_intrusive<c10d::PrefixStore>("ctl", m.store), env.rank, env.world_size, opts);
  } catch (const std::exception& e) {
    throw DistError("dist: rank " + std::to_string(env.rank) +
                    ": the Gloo process group did not form (rendezvous " + where +
                    "): " + FirstLine(e));
  }
  // Heartbeats on a client of their own (a TCPStore client is not shared between threads).
  m.heartbeat = std::thread([this, env] {
    try {
      auto hb = Connect(env, false, Ms(5000));
      while (!impl_->quit.load()) {
        hb->add(HeartbeatKey(env.rank), 1);
        for (int i = 0; i < 10 && !impl_->quit.load(); ++i) std::this_thread::sleep_for(Ms(50));
      }
    } catch (const std::exception&) {
      // The store went away (rank 0 ended or died): the collectives report it.
    }
  });
}

DistGroup::~DistGroup() {
  impl_->quit = true;
  if (impl_->heartbeat.joinable()) impl_->heartbeat.join();
}

// Names the rank that went away: a failure note in the store, else heartbeats that stopped.
void DistGroup::Lost(const std::exception& e, const char* during) {
  const QuietGlog quiet;
  std::string who;
  try {
    auto s = Connect(env_, false, Ms(3000));
    for (int r = 0; r < size() && who.empty(); ++r)
      if (r != rank() && s->check({FailureKey(r)})) {
        const std::vector<uint8_t> v = s->get(FailureKey(r));
        who = "rank " + std::to_string(r) + " failed: " + std::string(v.begin(), v.end());
      }
    if (who.empty()) {
      std::vector<int64_t> beats(static_cast<size_t>(size()), 0);
      for (int r = 0; r < size(); ++r) beats[size_t(r)] = s->add(HeartbeatKey(r), 0);
      std::this_thread::sleep_for(Ms(1500));
      for (int r = 0; r < size(); ++r)
        if (r != rank() && s->add(HeartbeatKey(r), 0) == beats[size_t(r)])
          who += (who.empty() ? "lost rank " : ", rank ") + std::to_string(r);
      if (!who.empty()) who += " (its heartbeat stopped)";
    }
    s->add("socnav/failure_seen", 1);
  } catch (const std::exception&) {
    who = "lost rank 0 (its rendezvous at " + env_.master_addr + ":" +
          std::to_string(env_.master_port) + " is unreachable)";
  }
  if (who.empty()) who = "a collective failed";
  throw DistError("dist: rank " + std::to_string(rank()) + " of " + std::to_string(size()) + ": " +
                  who + " during " + during + "; stopping (" + FirstLine(e) + ")");
}

void DistGroup::AllReduceMean(float* data, int64_t n) {
  const auto t0 = Clock::now();
  std::vector<at::Tensor> t = {torch::from_blob(data, {n}, torch::kFloat)};
  try {
    impl_->grad->allreduce(t)->wait();
  } catch (const std::exception& e) {
    Lost(e, "a gradient all-reduce");
  }
  t[0].div_(double(size()));
  std::lock_guard<std::mutex> lk(impl_->times_mu);
  impl_->pending_ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void DistGroup::EndUpdate() {
  std::lock_guard<std::mutex> lk(impl_->times_mu);
  impl_->update_ms.push_back(impl_->pending_ms);
  impl_->pending_ms = 0;
}

double DistGroup::MedianAllreduceMs() {
  std::lock_guard<std::mutex> lk(impl_->times_mu);
  std::vector<double> v = impl_->update_ms;
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

void DistGroup::SumInPlace(double* data, int n) {
  std::vector<at::Tensor> t = {torch::from_blob(data, {n}, torch::kDouble)};
  try {
    impl_->ctl->allreduce(t)->wait();
  } catch (const std::exception& e) {
    Lost(e, "a metrics all-reduce");
  }
}

void DistGroup::MaxInPlace(int64_t* data, int n) {
  std::vector<at::Tensor> t = {torch::from_blob(data, {n}, torch::kLong)};
  c10d::AllreduceOptions o;
  o.reduceOp = c10d::ReduceOp::MAX;
  try {
    impl_->ctl->allreduce(t, o)->wait();
  } catch (const std::exception& e) {
    Lost(e, "the step agreement");
  }
}

std::string DistGroup::Broadcast(const std::string& data) {
  try {
    std::vector<at::Tensor> len = {torch::full({1}, int64_t(data.size()), torch::kLong)};
    impl_->ctl->broadcast(len)->wait();
    const int64_t n = len[0].item<int64_t>();
    at::Tensor buf = torch::empty({std::max<int64_t>(n, 1)}, torch::kUInt8);
    if (rank() == 0) std::memcpy(buf.data_ptr<uint8_t>(), data.data(), data.size());
    std::vector<at::Tensor> b = {buf};
    impl_->ctl->broadcast(b)->wait();
    return std::string(reinterpret_cast<const char*>(buf.data_ptr<uint8_t>()), size_t(n));
  } catch (const std::exception& e) {
    Lost(e, "the broadcast of rank 0's state");
  }
}

void DistGroup::CheckSame(const std::string& value, const std::string& what) {
  // max(h) == -max(-h) for every 32-bit piece of the value's hash iff all ranks agree.
  const uint64_t h = std::hash<std::string>{}(value);
  int64_t v[4] = {int64_t(h >> 32), int64_t(h & 0xffffffffu), -int64_t(h >> 32),
                  -int64_t(h & 0xffffffffu)};
  MaxInPlace(v, 4);
  if (v[0] == -v[2] && v[1] == -v[3]) return;
  throw DistError("dist: rank " + std::to_string(rank()) + ": the ranks disagree on " + what +
                  " (this rank: " + value + "); stopping, as their networks must be identical");
}

void DistGroup::WaitForRoot(const std::string& tag) {
  const std::string key = "socnav/root/" + tag;
  try {
    if (rank() == 0) {
      impl_->store->set(key, std::vector<uint8_t>{1});
      return;
    }
    // Rank 0 may be validating for minutes: wait while its heartbeat advances.
    int64_t beat = impl_->store->add(HeartbeatKey(0), 0);
    auto seen = Clock::now();
    while (!impl_->store->check({key})) {
      std::this_thread::sleep_for(Ms(50));
      const int64_t b = impl_->store->add(HeartbeatKey(0), 0);
      if (b != beat) {
        beat = b;
        seen = Clock::now();
      } else if (Clock::now() - seen > impl_->timeout) {
        throw std::runtime_error("no heartbeat from rank 0 within the timeout");
      }
    }
  } catch (const std::exception& e) {
    Lost(e, "a wait for rank 0");
  }
}

void DistGroup::ReportFailure(const std::string& what) {
  try {
    impl_->store->set(FailureKey(rank()), std::vector<uint8_t>(what.begin(), what.end()));
    if (rank() != 0) return;
    // Rank 0's store goes when it exits: give the others a moment to read the note.
    const auto t0 = Clock::now();
    while (impl_->store->add("socnav/failure_seen", 0) < size() - 1 &&
           Clock::now() - t0 < std::min<Ms>(impl_->timeout, Ms(5000)))
      std::this_thread::sleep_for(Ms(50));
  } catch (const std::exception&) {
  }
}

void DistGroup::Finalize() {
  Impl& m = *impl_;
  try {
    if (rank() != 0) {
      // Close everything that talks to rank 0 before telling it: its store goes when it exits,
      // and a c10d client still connected then would end this process.
      m.quit = true;
      if (m.heartbeat.joinable()) m.heartbeat.join();
      m.grad.reset();
      m.ctl.reset();
      m.store->add("socnav/finished", 1);
      m.store.reset();
      return;
    }
    m.store->add("socnav/finished", 1);
    const auto t0 = Clock::now();
    while (m.store->add("socnav/finished", 0) < size() && Clock::now() - t0 < m.timeout)
      std::this_thread::sleep_for(Ms(20));
    std::this_thread::sleep_for(Ms(200));  // their last client closes after its add
  } catch (const std::exception&) {
  }
}

}  // namespace socnav
