#include "envs/scenes.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

TEST(SceneSet, BuiltinIgibsonHasThePapersSplits) {
  const SceneSet s = LoadSceneSet(ResolveSceneSetPath("igibson"));
  EXPECT_EQ(s.name, "igibson");
  EXPECT_EQ(s.train.size(), 7u);
  EXPECT_EQ(s.val.size(), 2u);
  EXPECT_EQ(s.test.size(), 6u);
  EXPECT_EQ(s.Split("validation"), s.val);
  EXPECT_THROW(s.Split("dev"), ConfigError);
}

TEST(SceneSet, BuiltinProcIsComplete) {
  const SceneSet s = LoadSceneSet(ResolveSceneSetPath("proc"));
  EXPECT_FALSE(s.train.empty());
  EXPECT_FALSE(s.val.empty());
  EXPECT_FALSE(s.test.empty());
}

std::string ErrorFor(const std::string& yaml) {
  const auto dir = testing::TempDir("scenes");
  const auto path = dir / "set.yaml";
  std::ofstream(path) << yaml;
  try {
    LoadSceneSet(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SceneSet, BadFilesGiveClearErrors) {
  EXPECT_NE(ErrorFor("splits: {train: [a]}").find("missing field 'name'"), std::string::npos);
  EXPECT_NE(ErrorFor("name: x").find("missing field 'splits'"), std::string::npos);
  EXPECT_NE(ErrorFor("name: x\nsplits: {dev: [a]}").find("split 'dev'"), std::string::npos);
  EXPECT_NE(ErrorFor("name: x\nsplit: {train: [a]}").find("did you mean 'splits'"),
            std::string::npos);
  EXPECT_NE(ErrorFor("name: x\nsplits: {train: a}").find("must be a list"), std::string::npos);
  EXPECT_NE(ErrorFor("name: [").find("invalid YAML"), std::string::npos);
  EXPECT_THROW(ResolveSceneSetPath("no_such_set"), InputError);
}

}  // namespace
}  // namespace socnav
