// A real Slurm launch (issue 18), labelled `slow`: experiments/dist/slurm_one_node.sh starts a
// one-node Slurm on this machine (munge, slurmctld, slurmd; a temporary slurm.conf) and runs
// experiments/slurm/train.sbatch with 2 tasks, preempted once (SIGUSR1: checkpoint, requeue,
// resume) and run to completion. Needs root and slurm-wlm + munge.
#include <gtest/gtest.h>
#include <unistd.h>

#include "core/files.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

TEST(SlurmSlow, TrainSbatchWithTwoTasksOnAOneNodeSlurm) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root (munged, slurmd)";
  if (testing::RunCommand("command -v slurmctld slurmd munged sbatch").status != 0)
    GTEST_SKIP() << "slurm-wlm or munge is not installed (scripts/setup.sh installs them)";
  const auto dir = testing::TempDir("slurm_slow");
  // REQUEUE=1: the preemption warning once the run logs: checkpoint, requeue, resume, finish.
  const auto r = testing::RunCommand(
      "REQUEUE=1 bash " + std::string(SOCNAV_SOURCE_DIR) + "/experiments/dist/slurm_one_node.sh " +
      SOCNAV_BINARY + " " + (dir / "run").string() + testing::kTinyLearner +
      " replay.capacity=4000 train.warmup_steps=100 validation.interval_steps=0"
      " train.log_interval=400 checkpoint.interval_steps=100000 train.budget_steps=40000"
      " dist.save_all_ranks=true");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("2 ranks (slurm)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("terminated; checkpoint saved"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("resumed from"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("40000 env steps"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("COMPLETED, Restarts=1"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "rank1.ckpt"));
}

}  // namespace
}  // namespace socnav
