// `socnav report` opened in a real browser: headless Chromium (Debian's `chromium`, installed by
// scripts/setup.sh) renders the page; the test checks its DOM and that the screenshot is not
// blank, and that the browser logged no console error.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/files.h"
#include "core/image.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;

const std::string kBin = SOCNAV_BINARY;

std::string Chromium(const fs::path& profile) {
  return "chromium --headless=new --no-sandbox --disable-gpu --no-first-run "
         "--enable-logging=stderr --v=0 --user-data-dir=" +
         profile.string();
}

TEST(ReportCli, PageRendersInChromiumWithTablesPlotsAndEpisodes) {
  const fs::path dir = testing::TempDir("report_cli");
  // Short episodes in small generated maps: some fail, so the failure section has animations.
  const auto ev = RunCommand(kBin + " eval " + std::string(SOCNAV_SOURCE_DIR) +
                             "/configs/eval/quick.yaml episode.max_steps=60 episode.min_path_m=2 "
                             "episode.max_path_m=6 --scenes proc:4:16,proc:5:16 --peds 2,3 "
                             "--episodes 2 --threads 1 --local straight --trajectories --quiet "
                             "--out " +
                             (dir / "eval").string());
  ASSERT_EQ(ev.status, 0) << ev.output;
  const fs::path page = dir / "report.html";
  const auto rep = RunCommand(
      kBin + " report " + (dir / "eval").string() + " " + std::string(SOCNAV_SOURCE_DIR) +
      "/experiments/results/general/runs/general-s0 --out " + page.string());
  ASSERT_EQ(rep.status, 0) << rep.output;
  const std::string html = ReadFile(page);
  EXPECT_EQ(html.find("http://"), html.find("http://www.w3.org/2000/svg"));  // no fetches
  EXPECT_EQ(html.find("<script"), std::string::npos);

  const auto dom = RunCommand(Chromium(dir / "profile") + " --dump-dom file://" + page.string());
  ASSERT_EQ(dom.status, 0) << dom.output;
  EXPECT_NE(dom.output.find("<table>"), std::string::npos);
  EXPECT_NE(dom.output.find("<svg"), std::string::npos);
  EXPECT_NE(dom.output.find("data:image/gif;base64,"), std::string::npos);  // failed episodes
  EXPECT_NE(dom.output.find("validation SR against env steps"), std::string::npos);
  EXPECT_EQ(dom.output.find("CONSOLE"), std::string::npos) << dom.output;

  const fs::path shot = dir / "shot.png";
  const auto ss = RunCommand(Chromium(dir / "profile") + " --window-size=1200,1600 --screenshot=" +
                             shot.string() + " file://" + page.string());
  ASSERT_EQ(ss.status, 0) << ss.output;
  const Image im = ReadGreyImage(shot);
  ASSERT_GT(im.width, 0);
  // Not blank: text, bars and table rules put dark pixels on a good share of the page.
  size_t dark = 0;
  for (uint8_t p : im.pixels) dark += p < 128;
  EXPECT_GT(double(dark) / double(im.pixels.size()), 0.005);
}

TEST(ReportCli, RefusesAFolderThatIsNeitherEvalNorRun) {
  const fs::path dir = testing::TempDir("report_cli_bad");
  fs::create_directories(dir / "empty");
  const auto r = RunCommand(kBin + " report " + (dir / "empty").string() + " --out " +
                            (dir / "r.html").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("neither an eval folder"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "r.html"));
}

}  // namespace
}  // namespace socnav
