// `socnav bench learner`: SAC updates per second for an encoder at a batch size, on synthetic
// replay contents (learner/bench.h). Torch-free: the learner library does the work.
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/socnav/commands.h"
#include "core/config.h"
#include "core/error.h"
#include "learner/bench.h"

namespace socnav::cli {
namespace {

struct LearnerSection {
  SacConfig learner;
  template <class V>
  void Visit(V& v) {
    v.Field("learner", learner);
  }
};

struct BenchLearnerArgs {
  std::string encoder = "all";
  int batch = 256;
  int threads = 1;
  double seconds = 10;
  int min_updates = 3;
  int fill = 20000;
  std::string device = "cpu";
  bool json = false;
  std::vector<std::string> overrides;  // learner.key=value
};

int RunBenchLearner(const BenchLearnerArgs& args) {
  const SacConfig base = ConfigFromYaml<LearnerSection>(LoadYamlTree("", args.overrides)).learner;
  std::vector<std::string> encoders = {args.encoder};
  if (args.encoder == "all") encoders = {"rays", "cnn", "vector", "paper"};
  if (args.batch < 1) throw UsageError("--batch: must be at least 1");
  if (args.fill < 2) throw UsageError("--fill: must be at least 2");
  for (const std::string& e : encoders) {
    SacConfig c = base;
    c.encoder = e;
    c.batch_size = args.batch;
    c.torch_threads = args.threads;
    c.device = args.device;
    const ObsSpec spec{100, 26};
    // The paper's encoder takes seconds per update: one warm-up, at least one timed update.
    const bool slow = e == "paper";
    const LearnerBenchResult r = RunLearnerBench(c, spec, args.seconds, slow ? 1 : args.min_updates,
                                                 slow ? 1 : 5, args.fill, 64);
    if (args.json) {
      nlohmann::json j;
      j["bench"] = "learner";
      j["encoder"] = e;
      j["batch"] = args.batch;
      j["updates_per_s"] = r.updates_per_s;
      j["update_ms"] = r.update_ms;
      j["sample_ms"] = r.sample_ms;
      j["act_ms"] = r.act_ms;
      j["act_batch"] = r.act_batch;
      j["updates"] = r.updates;
      j["parameters"] = r.parameters;
      j["flops_per_update"] = r.flops_per_update;
      j["gflops"] = r.gflops;
      j["gemm_gflops"] = r.gemm_gflops;
      j["hidden"] = c.hidden;
      j["torch_threads"] = c.torch_threads;
      j["device"] = c.device;
      std::printf("%s\n", j.dump().c_str());
    } else {
      std::printf(
          "%-7s batch %d: %.1f updates/s (%.2f ms per update, of which sampling %.2f ms), "
          "act %.2f ms for %d observations, %lld parameters, %d thread(s), %s; %.1f GFLOP/s "
          "of a %.1f GFLOP/s GEMM\n",
          e.c_str(), args.batch, r.updates_per_s, r.update_ms, r.sample_ms, r.act_ms, r.act_batch,
          static_cast<long long>(r.parameters), c.torch_threads, c.device.c_str(), r.gflops,
          r.gemm_gflops);
    }
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

void AddBenchLearnerCommand(CLI::App* bench, Runner* run) {
  auto args = std::make_shared<BenchLearnerArgs>();
  CLI::App* cmd = bench->add_subcommand(
      "learner", "SAC updates per second for an encoder on synthetic replay contents");
  cmd->add_option("--encoder", args->encoder, "rays | cnn | paper | vector | all (default all)")
      ->check(CLI::IsMember({"rays", "cnn", "paper", "vector", "all"}));
  cmd->add_option("--batch", args->batch, "batch size (default 256)");
  cmd->add_option("--threads", args->threads,
                  "learner threads, over which each update's batch is split (default 1)");
  cmd->add_option("--seconds", args->seconds, "timed seconds per encoder (default 10)");
  cmd->add_option("--fill", args->fill, "synthetic transitions in the replay (default 20000)");
  cmd->add_option("--device", args->device, "cpu | cuda (default cpu)")
      ->check(CLI::IsMember({"cpu", "cuda"}));
  cmd->add_flag("--json", args->json, "one JSON object per encoder");
  cmd->add_option("overrides", args->overrides,
                  "learner.key=value overrides (e.g. learner.hidden=[128,128])");
  cmd->callback([args, run] { *run = [args] { return RunBenchLearner(*args); }; });
}

}  // namespace socnav::cli
