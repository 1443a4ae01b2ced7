// `socnav maps render … --episode SEED --planner P --step T` (the paper's Figure 4), run as the
// real binary.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "core/files.h"
#include "core/image.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;
using testing::TempDir;

const std::string kBinary = SOCNAV_BINARY;
// An episode of the generated plan whose robot sees a pedestrian near its path at this step.
const std::string kEpisode = "proc:2 --episode 5 --peds 5";
constexpr int kStep = 40;

testing::CommandResult Socnav(const std::string& args) { return RunCommand(kBinary + " " + args); }

void ExpectOneErrorLine(const testing::CommandResult& r, const std::string& args) {
  EXPECT_EQ(r.status, 2) << args << ": " << r.output;
  EXPECT_EQ(r.output.rfind("socnav: error: ", 0), 0u) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

TEST(MapsRenderPlanner, DrawsPppAndAStarAtAStep) {
  const fs::path dir = TempDir("render_planner");
  const std::string step = " --step " + std::to_string(kStep);
  std::string bytes[2];
  int k = 0;
  for (const std::string planner : {"ppp", "astar"}) {
    const fs::path out = dir / (planner + ".png");
    const auto r = Socnav("maps render " + kEpisode + " --planner " + planner + step +
                          " --crop 0 --out " + out.string());
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    for (const std::string& part : {"episode 5, " + planner + ", step " + std::to_string(kStep),
                                    std::string("pedestrians visible"),
                                    std::string("trigger fired"), std::string("old path ")})
      EXPECT_NE(r.output.find(part), std::string::npos) << part << " in " << r.output;
    EXPECT_TRUE(r.output.find("plan found: new path") != std::string::npos ||
                r.output.find("fallback ") != std::string::npos)
        << r.output;
    const Image img = ReadGreyImage(out);
    EXPECT_EQ(img.width, 960);  // --crop 0: the map's 240 cells at 4 px
    EXPECT_EQ(img.height, 960);
    bytes[k++] = ReadFile(out);
  }
  // The planners' costmaps differ (PPP adds Gaussians where A* has only the lethal discs).
  EXPECT_NE(bytes[0], bytes[1]);
  // Reproducible: the same command draws the same picture.
  const fs::path again = dir / "again.png";
  const auto r = Socnav("maps render " + kEpisode + " --planner ppp" + step + " --crop 0 --out " +
                        again.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(ReadFile(again), bytes[0]);
}

TEST(MapsRenderPlanner, CloseUps) {
  const fs::path dir = TempDir("render_planner_crop");
  const std::string base =
      "maps render " + kEpisode + " --planner ppp --step " + std::to_string(kStep);
  // A square of 8 m around the robot: 80 cells at 12 px.
  auto r = Socnav(base + " --crop 8 --out " + (dir / "crop.png").string());
  ASSERT_EQ(r.status, 0) << r.output;
  Image img = ReadGreyImage(dir / "crop.png");
  EXPECT_EQ(img.width, 960);
  EXPECT_EQ(img.height, 960);
  EXPECT_NE(r.output.find("12 px per cell"), std::string::npos) << r.output;
  // The default frames the robot, goal and paths: smaller than the map, at least 6 m a side.
  r = Socnav(base + " --out " + (dir / "auto.png").string());
  ASSERT_EQ(r.status, 0) << r.output;
  img = ReadGreyImage(dir / "auto.png");
  EXPECT_GT(img.width, 0);
  EXPECT_LE(img.width, 1000);
  EXPECT_LE(img.height, 1000);
}

TEST(MapsRenderPlanner, StepZeroNonePlannerAndReplanning) {
  const fs::path dir = TempDir("render_planner_more");
  for (const std::string& extra :
       {std::string(" --planner ppp --step 0"), std::string(" --planner none --step 10"),
        std::string(" --planner astar --step 30 --replan --mode uncoop")}) {
    const auto r = Socnav("maps render " + kEpisode + extra + " --out " + (dir / "p.png").string());
    ASSERT_EQ(r.status, 0) << extra << ": " << r.output;
    EXPECT_TRUE(fs::exists(dir / "p.png"));
  }
  const auto r = Socnav("maps render " + kEpisode + " --planner none --step 10 --out " +
                        (dir / "none.png").string());
  EXPECT_NE(r.output.find("planner none: old waypoints kept"), std::string::npos) << r.output;
}

TEST(MapsRenderPlanner, AStepPastTheEpisodeEndNamesWhereItEnded) {
  const std::string args = "maps render " + kEpisode + " --planner ppp --step 100000 --out " +
                           (TempDir("render_planner_end") / "x.png").string();
  const auto r = Socnav(args);
  ExpectOneErrorLine(r, args);
  EXPECT_NE(r.output.find("episode 5 ended at step "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("before --step 100000"), std::string::npos) << r.output;
}

TEST(MapsRenderPlanner, BadOptionCombinations) {
  const std::string out = " --out " + (TempDir("render_planner_bad") / "x.png").string();
  struct Case {
    std::string args, message;
  };
  for (const Case& c :
       {Case{"maps render proc:2 --planner ppp --step 5", "need --episode"},
        Case{"maps render proc:2 --episode 3 --step 5", "go together"},
        Case{"maps render proc:2 --episode 3 --planner ppp", "go together"},
        Case{"maps render proc:2 --episode 3 --planner ppp --step -2", "--step must be >= 0"}}) {
    const auto r = Socnav(c.args + out);
    ExpectOneErrorLine(r, c.args);
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << ": " << r.output;
  }
  // An unknown planner is refused by the option parser.
  const auto r = Socnav("maps render proc:2 --episode 3 --planner dwa --step 5" + out);
  EXPECT_NE(r.status, 0) << r.output;
}

}  // namespace
}  // namespace socnav
