#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "core/files.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;
const std::string kBin = SOCNAV_BINARY;
const std::string kQuick = std::string(SOCNAV_SOURCE_DIR) + "/configs/eval/quick.yaml";

// Small and fast: 2 generated maps, short episodes.
std::string Small(const fs::path& out, int episodes = 2) {
  return kBin + " eval " + kQuick +
         " episode.max_steps=60 episode.min_path_m=2 episode.max_path_m=6" +
         " --scenes proc:4:16,proc:5:16 --peds 2,3 --episodes " + std::to_string(episodes) +
         " --threads 1 --out " + out.string();
}

int CountLines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

TEST(EvalCli, RunsAndPrintsTheTable) {
  const fs::path dir = testing::TempDir("eval_cli_run");
  const auto r = RunCommand(Small(dir / "a") + " --local straight --global none");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("| planner | CoOp SR | UnCoOp SR | SR | TS | PSV | CO | TO |"),
            std::string::npos);
  EXPECT_NE(r.output.find("scenes: the 2 listed"), std::string::npos) << r.output;
  for (const char* f : {"config.yaml", "episodes.csv", "summary.json", "table.md"})
    EXPECT_TRUE(fs::exists(dir / "a" / f));
  const auto s = nlohmann::json::parse(ReadFile(dir / "a" / "summary.json"));
  EXPECT_EQ(s["pooled"]["episodes"], 2 * 2 * 2 * 2);
  EXPECT_EQ(s["local"], "straight");
  EXPECT_EQ(CountLines(ReadFile(dir / "a" / "episodes.csv")), 1 + 16);
  // The same command again (another folder): byte-identical summary.
  ASSERT_EQ(RunCommand(Small(dir / "b") + " --local straight").status, 0);
  EXPECT_EQ(ReadFile(dir / "a" / "summary.json"), ReadFile(dir / "b" / "summary.json"));
  // Into the finished folder: refused without --force.
  const auto again = RunCommand(Small(dir / "a") + " --local straight");
  EXPECT_EQ(again.status, 2) << again.output;
  EXPECT_NE(again.output.find("finished evaluation"), std::string::npos) << again.output;
  EXPECT_EQ(RunCommand(Small(dir / "a") + " --local straight --force").status, 0);
}

// Exit status 2 and exactly one error line.
void ExpectUsageError(const std::string& cmd, const std::string& needle) {
  const auto r = RunCommand(cmd + " --quiet");
  EXPECT_EQ(r.status, 2) << cmd << "\n" << r.output;
  EXPECT_EQ(CountLines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("socnav: error:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(needle), std::string::npos) << r.output;
}

TEST(EvalCli, BadInputExitsTwoWithOneLine) {
  const fs::path dir = testing::TempDir("eval_cli_bad");
  ExpectUsageError(Small(dir / "x") + " --modes coop,mixed", "'mixed' is not one of: coop, uncoop");
  ExpectUsageError(Small(dir / "x") + " --global teleport", "'teleport' is not one of");
  ExpectUsageError(Small(dir / "x") + " --local teleport", "teleport");
  ExpectUsageError(Small(dir / "x") + " --peds 3,x", "--peds");
  ExpectUsageError(Small(dir / "x") + " eval.episdes=3", "did you mean 'eval.episodes'");
  // Keys eval sets itself, and the one the command sets: refused, not silently overwritten.
  ExpectUsageError(Small(dir / "x") + " env.seed=3", "'env.seed' is set by eval from eval.seed");
  ExpectUsageError(Small(dir / "x") + " crowd.peds_max=9", "from eval.peds");
  ExpectUsageError(Small(dir / "x") + " global.mode=train", "'global.mode' is set by the command");
  ExpectUsageError(kBin + " eval /no/such/config.yaml --out " + (dir / "x").string(),
                   "no such config file");
  // A folder holding a partial run of another config.
  ASSERT_EQ(RunCommand(Small(dir / "p") + " --local straight --stop-after 2 --quiet").status, 3);
  ExpectUsageError(Small(dir / "p", 3) + " --local straight", "another config");
}

TEST(EvalCli, InterruptThenResumeMatchesAWholeRun) {
  const fs::path dir = testing::TempDir("eval_cli_resume");
  const std::string cmd = Small(dir / "whole", 4) + " --local straight --envs 2 --quiet";
  ASSERT_EQ(RunCommand(cmd).status, 0);
  // Start the same run elsewhere, interrupt it once it has saved an episode, then resume.
  const fs::path out = dir / "cut";
  const pid_t pid =
      testing::Spawn(Small(out, 4) + " --local straight --envs 2 --quiet", dir / "log");
  ASSERT_GT(pid, 0);
  // Wait for the first saved episode (or the end of the run): a SIGINT sent before the handler
  // is installed would kill it outright, which is what a loaded machine once made of a fixed
  // 4 s wait.
  const auto partial = out / "episodes.partial.jsonl";
  int status = 0;
  bool exited = false;
  ASSERT_TRUE(testing::WaitUntil(
      [&] {
        std::error_code ec;
        exited = waitpid(pid, &status, WNOHANG) == pid;
        return exited || (fs::exists(partial, ec) && fs::file_size(partial, ec) > 0);
      },
      120))
      << ReadFile(dir / "log");
  if (!exited) {
    kill(pid, SIGINT);
    waitpid(pid, &status, 0);
  }
  ASSERT_TRUE(WIFEXITED(status)) << ReadFile(dir / "log");
  const std::string log = ReadFile(dir / "log");
  if (WEXITSTATUS(status) == 130) {
    EXPECT_NE(log.find("run the same command again to resume"), std::string::npos) << log;
    EXPECT_TRUE(fs::exists(partial));
    EXPECT_FALSE(fs::exists(out / "summary.json"));
  } else {
    EXPECT_EQ(WEXITSTATUS(status), 0) << log;  // it finished before the signal arrived
  }
  const auto r = RunCommand(Small(out, 4) + " --local straight --envs 3 --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"summary.json", "episodes.csv", "table.md"})
    EXPECT_EQ(ReadFile(dir / "whole" / f), ReadFile(out / f)) << f;
}

TEST(EvalCli, TrajectoriesAndRenderEpisode) {
  const fs::path dir = testing::TempDir("eval_cli_traj");
  const auto r = RunCommand(Small(dir / "t", 1) + " --local straight --trajectories --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(fs::exists(dir / "t" / "trajectories.h5"));
  const auto v = RunCommand(kBin + " render-episode " + (dir / "t" / "trajectories.h5").string() +
                            " --episode 3 --every 10 --px 2 --out " + (dir / "frames").string());
  ASSERT_EQ(v.status, 0) << v.output;
  EXPECT_TRUE(fs::exists(dir / "frames" / "frame_00000.png"));
  EXPECT_NE(v.output.find("episode 3 (proc:4:16"), std::string::npos) << v.output;
  const auto bad = RunCommand(kBin + " render-episode " + (dir / "t" / "trajectories.h5").string() +
                              " --episode 99 --out " + (dir / "frames").string());
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("no such episode"), std::string::npos) << bad.output;
}

// A bad crowd model, SFM preset, relaxation time or group setting: one line and exit 2 (issue
// 30).
TEST(EvalCli, BadCrowdModelConfigExitsTwo) {
  const fs::path dir = testing::TempDir("eval_cli_sfm_bad");
  for (const char* bad : {"crowd.model=boids", "sfm.preset=helbing", "sfm.tau_s=-0.5",
                          "crowd.group_lambda=-1", "crowd.group_max=0", "crowd.talk_share=0.5"}) {
    const auto r = RunCommand(Small(dir / "x", 1) + " --local straight " + bad);
    EXPECT_EQ(r.status, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find(std::string(bad).substr(0, std::string(bad).find('='))),
              std::string::npos)
        << r.output;
  }
  const auto ok = RunCommand(Small(dir / "ok", 1) +
                             " --local straight crowd.model=mix crowd.group_lambda=1.1"
                             " crowd.talk_share=0.5 --quiet");
  EXPECT_EQ(ok.status, 0) << ok.output;
}

// One file per animation, GIF or MP4, and every failed episode of a run into a folder.
TEST(EvalCli, RenderEpisodeAnimations) {
  const fs::path dir = testing::TempDir("eval_cli_anim");
  const auto r = RunCommand(Small(dir / "t", 1) + " --local straight --trajectories --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  // The guidelines' metrics pooled: SPL counts successes only and is at most 1 on each.
  const auto summary = nlohmann::json::parse(ReadFile(dir / "t" / "summary.json"));
  const auto& social = summary.at("pooled").at("social");
  const double sr = summary["pooled"]["sr"].get<double>() / 100.0;
  EXPECT_LE(social.at("spl").get<double>(), sr + 1e-9);
  if (sr > 0) EXPECT_GT(social["spl"].get<double>(), 0.0);
  EXPECT_GE(social.at("min_ttc_s").get<double>(), 0.0);
  EXPECT_LE(social["min_ttc_s"].get<double>(), 10.0);
  EXPECT_GT(social.at("mean_speed_mps").get<double>(), 0.0);
  const std::string h5 = (dir / "t" / "trajectories.h5").string();
  for (const char* ext : {"gif", "mp4"}) {
    const fs::path out = dir / (std::string("ep.") + ext);
    const auto v =
        RunCommand(kBin + " render-episode " + h5 + " --episode 2 --out " + out.string());
    ASSERT_EQ(v.status, 0) << v.output;
    const std::string bytes = ReadFile(out);
    if (std::string(ext) == "gif") {
      EXPECT_EQ(bytes.substr(0, 6), "GIF89a");
    } else {
      EXPECT_EQ(bytes.substr(4, 4), "ftyp");  // an MP4 box header
    }
    EXPECT_FALSE(fs::exists(out.string() + ".tmp")) << ext;
  }
  // The failed episodes of the run: as many files as episodes.csv has failures.
  const std::string csv = ReadFile(dir / "t" / "episodes.csv");
  int failed = 0;
  std::istringstream lines(csv);
  std::string line;
  std::getline(lines, line);
  const std::string header = line;
  size_t success_col = 0;
  for (size_t i = 0, c = 0; i < header.size(); ++i) {
    if (header.compare(i, 8, "success,") == 0 && (i == 0 || header[i - 1] == ',')) success_col = c;
    if (header[i] == ',') ++c;
  }
  while (std::getline(lines, line)) {
    std::vector<std::string> cells;
    std::istringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    failed += cells.at(success_col) == "0";
  }
  const auto all = RunCommand(kBin + " render-episode " + h5 +
                              " --episodes failed --every 5 --out " + (dir / "failed").string());
  ASSERT_EQ(all.status, 0) << all.output;
  int files = 0;
  if (fs::exists(dir / "failed"))
    for (const auto& e : fs::directory_iterator(dir / "failed"))
      files += e.path().extension() == ".gif";
  EXPECT_EQ(files, failed) << all.output;
  const auto ext = RunCommand(kBin + " render-episode " + h5 + " --episode 2 --out " +
                              (dir / "ep.avi").string());
  EXPECT_EQ(ext.status, 2) << ext.output;
  EXPECT_NE(ext.output.find(".gif or .mp4"), std::string::npos) << ext.output;
}

}  // namespace
}  // namespace socnav
