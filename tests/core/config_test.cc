#include "core/config.h"

#include <gtest/gtest.h>

namespace socnav {
namespace {

struct Inner {
  double speed = 0.5;
  int count = 3;
  template <class V>
  void Visit(V& v) {
    v.Field("speed", speed, Range{0.0, 2.0});
    v.Field("count", count, Range{1, 10});
  }
};
struct Outer {
  Inner robot;
  std::string mode = "coop";
  std::vector<int> peds = {3, 4};
  bool verbose = false;
  template <class V>
  void Visit(V& v) {
    v.Field("robot", robot);
    v.Field("mode", mode, OneOf{{"coop", "uncoop", "mixed"}});
    v.Field("peds", peds, Range{0, 100});
    v.Field("verbose", verbose);
  }
};

Outer FromText(const std::string& text, std::vector<std::string> overrides = {}) {
  YAML::Node root = YAML::Load(text);
  for (const auto& o : overrides) ApplyOverride(root, o);
  return ConfigFromYaml<Outer>(root);
}

std::string ErrorOf(const std::string& text, std::vector<std::string> overrides = {}) {
  try {
    FromText(text, overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, DefaultsWhenEmpty) {
  Outer c = FromText("");
  EXPECT_EQ(c.robot.speed, 0.5);
  EXPECT_EQ(c.mode, "coop");
}

TEST(Config, ReadsNestedValues) {
  Outer c = FromText("robot: {speed: 1.5, count: 7}\nmode: mixed\npeds: [5, 6, 7]\nverbose: true");
  EXPECT_EQ(c.robot.speed, 1.5);
  EXPECT_EQ(c.robot.count, 7);
  EXPECT_EQ(c.mode, "mixed");
  EXPECT_EQ(c.peds, (std::vector<int>{5, 6, 7}));
  EXPECT_TRUE(c.verbose);
}

TEST(Config, UnknownKeySuggestsNearest) {
  const std::string e = ErrorOf("robot: {sped: 1.0}");
  EXPECT_NE(e.find("unknown key 'robot.sped'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'robot.speed'"), std::string::npos) << e;
  EXPECT_NE(ErrorOf("robto: {}").find("did you mean 'robot'"), std::string::npos);
}

TEST(Config, WrongTypeNamesKeyAndValue) {
  const std::string e = ErrorOf("robot: {count: fast}");
  EXPECT_NE(e.find("robot.count"), std::string::npos) << e;
  EXPECT_NE(e.find("fast"), std::string::npos) << e;
  EXPECT_NE(ErrorOf("robot: {count: 2.5}").find("robot.count"), std::string::npos);
  EXPECT_NE(ErrorOf("robot: 3").find("expected a section"), std::string::npos);
  EXPECT_NE(ErrorOf("peds: 3").find("expected a list"), std::string::npos);
}

TEST(Config, OutOfRangeNamesKeyAndValue) {
  const std::string e = ErrorOf("robot: {speed: 9}");
  EXPECT_NE(e.find("robot.speed"), std::string::npos) << e;
  EXPECT_NE(e.find("9"), std::string::npos) << e;
  EXPECT_NE(ErrorOf("peds: [1, 200]").find("peds[1]"), std::string::npos);
  EXPECT_NE(ErrorOf("mode: sideways").find("not one of"), std::string::npos);
}

TEST(Config, OverridesApplyAndAreChecked) {
  Outer c = FromText("robot: {speed: 1.0}", {"robot.speed=0.25", "robot.count=9", "peds=[1]"});
  EXPECT_EQ(c.robot.speed, 0.25);
  EXPECT_EQ(c.robot.count, 9);
  EXPECT_EQ(c.peds, std::vector<int>{1});
  EXPECT_NE(ErrorOf("", {"robot.sped=1"}).find("did you mean 'robot.speed'"), std::string::npos);
  EXPECT_NE(ErrorOf("", {"robot.speed"}).find("expected key.sub=value"), std::string::npos);
}

TEST(Config, WriterRoundTrips) {
  Outer c = FromText("robot: {speed: 0.123456789}\nmode: uncoop\npeds: [9]");
  Outer back = ConfigFromYaml<Outer>(YAML::Load(ConfigToYaml(c)));
  EXPECT_DOUBLE_EQ(back.robot.speed, 0.123456789);
  EXPECT_EQ(back.mode, "uncoop");
  EXPECT_EQ(back.peds, std::vector<int>{9});
}

TEST(Config, NearestKeyIgnoresFarKeys) {
  EXPECT_EQ(NearestKey("speeed", {"speed", "count"}), "speed");
  EXPECT_EQ(NearestKey("zzzzzzzz", {"speed", "count"}), "");
}

}  // namespace
}  // namespace socnav
