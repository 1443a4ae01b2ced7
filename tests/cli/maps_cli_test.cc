// `socnav maps info|render`, run as the real binary.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "core/files.h"
#include "core/image.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;
using testing::IgibsonMapsDir;
using testing::RunCommand;
using testing::TempDir;

const std::string kBinary = SOCNAV_BINARY;

testing::CommandResult Socnav(const std::string& args) { return RunCommand(kBinary + " " + args); }

nlohmann::json InfoJson(const std::string& args) {
  const auto r = Socnav("maps info " + args + " --json");
  EXPECT_EQ(r.status, 0) << r.output;
  return nlohmann::json::parse(r.output);  // exactly one JSON object, nothing else
}

TEST(MapsInfo, JsonOnAnIgibsonScene) {
  const fs::path dir = IgibsonMapsDir();
  if (dir.empty()) GTEST_SKIP() << "iGibson maps not found (set SOCNAV_MAPS or add ../shared/maps)";
  const nlohmann::json j = InfoJson("Rs maps.dir=" + dir.string());
  for (const char* key : {"width", "height", "resolution", "origin", "free", "occupied", "unknown",
                          "free_inflated", "components", "largest_component"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["width"], 100);
  EXPECT_EQ(j["height"], 100);
  EXPECT_DOUBLE_EQ(j["resolution"].get<double>(), 0.1);
  EXPECT_EQ(j["origin"], nlohmann::json({-5.0, -5.0, 0.0}));
  EXPECT_EQ(j["free"].get<int>() + j["occupied"].get<int>() + j["unknown"].get<int>(), 10000);
  EXPECT_EQ(j["free_inflated"], 892);
  EXPECT_EQ(j["largest_component"], 876);
  // Also by path, and the plain listing.
  EXPECT_EQ(InfoJson((dir / "Rs.png").string())["free_inflated"], 892);
  const auto plain = Socnav("maps info " + (dir / "Rs.png").string());
  EXPECT_EQ(plain.status, 0);
  EXPECT_NE(plain.output.find("free inflated      892"), std::string::npos) << plain.output;
  EXPECT_NE(plain.output.find("largest component  876"), std::string::npos) << plain.output;
}

TEST(MapsInfo, JsonOnAGeneratedPlanAndOverrides) {
  const nlohmann::json j = InfoJson("proc:5");
  EXPECT_EQ(j["width"], 240);
  EXPECT_EQ(j["components"], 1);
  EXPECT_EQ(j["unknown"], 0);
  EXPECT_EQ(j["largest_component"], j["free_inflated"]);
  EXPECT_LT(j["free_inflated"].get<int>(), j["free"].get<int>());
  // No inflation: every free cell counts.
  const nlohmann::json k = InfoJson("proc:5 maps.inflation_radius_m=0");
  EXPECT_EQ(k["free_inflated"], k["free"]);
}

TEST(MapsInfo, RosMap) {
  const nlohmann::json j = InfoJson(std::string(SOCNAV_TEST_DATA) + "/ros/tiny_p2.yaml");
  EXPECT_EQ(j["width"], 5);
  EXPECT_EQ(j["height"], 4);
  EXPECT_EQ(j["origin"], nlohmann::json({1.5, -2.0, 0.3}));
  EXPECT_EQ(j["unknown"], 1);
  EXPECT_EQ(j["free"], 11);
}

TEST(MapsRender, WritesAPngWithAndWithoutAnEpisode) {
  const fs::path dir = TempDir("maps_render");
  auto r = Socnav("maps render proc:2 --out " + (dir / "plain.png").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const Image plain = ReadGreyImage(dir / "plain.png");
  EXPECT_EQ(plain.width, 960);  // 240 cells at 4 px
  EXPECT_EQ(plain.height, 960);
  r = Socnav("maps render proc:2 --episode 3 --out " + (dir / "episode.png").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("episode 3"), std::string::npos) << r.output;
  EXPECT_NE(ReadFile(dir / "episode.png"), ReadFile(dir / "plain.png"));
  // Deterministic: the same command draws the same picture.
  r = Socnav("maps render proc:2 --episode 3 --out " + (dir / "again.png").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(ReadFile(dir / "episode.png"), ReadFile(dir / "again.png"));
}

TEST(MapsRender, WorldYPointsUpInThePicture) {
  // The tiny ROS map at 2 px per cell: its top image row (cy = 3, occupied) is the picture's top.
  const fs::path out = TempDir("maps_render_frame") / "tiny.png";
  const auto r = Socnav("maps render " + std::string(SOCNAV_TEST_DATA) +
                        "/ros/tiny_p2.yaml --scale 2 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const Image img = ReadGreyImage(out);  // grey of the RGB picture
  ASSERT_EQ(img.width, 10);
  ASSERT_EQ(img.height, 8);
  auto cell = [&](int cx, int cy) { return img.at((3 - cy) * 2 + 1, cx * 2); };
  EXPECT_LT(cell(0, 3), 80);   // occupied
  EXPECT_GT(cell(0, 0), 240);  // free
  EXPECT_LT(cell(1, 0), 80);   // occupied, bottom row of the picture
  EXPECT_GT(cell(2, 2), 100);  // unknown: mid grey
  EXPECT_LT(cell(2, 2), 200);
}

TEST(MapsCli, BadMapsExitWithStatus2AndOneLine) {
  for (const std::string& args :
       {std::string("maps info Nowhere_0"), std::string("maps info proc:abc"),
        std::string("maps info /no/such/map.yaml"),
        std::string("maps render Nowhere_0 --out /tmp/socnav_never.png")}) {
    const auto r = Socnav(args);
    EXPECT_EQ(r.status, 2) << args << ": " << r.output;
    EXPECT_EQ(r.output.rfind("socnav: error: ", 0), 0u) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  }
  const auto r = Socnav("maps info Nowhere_0");
  EXPECT_NE(r.output.find("Nowhere_0.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("SOCNAV_MAPS"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace socnav
