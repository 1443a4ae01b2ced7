#include "envs/map_loaders.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <map>

#include "core/error.h"
#include "core/files.h"
#include "core/image.h"
#include "core/rng.h"
#include "envs/grid_ops.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;
using testing::IgibsonMapsDir;
using testing::TempDir;

const fs::path kRosData = fs::path(SOCNAV_TEST_DATA) / "ros";

// The error of `f`, or "" when it did not throw InputError. Errors must be one line.
template <class F>
std::string InputErrorOf(F f) {
  try {
    f();
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    return what;
  }
  return "";
}

#define EXPECT_CONTAINS(text, part)                          \
  EXPECT_NE(std::string(text).find(part), std::string::npos) \
      << "'" << (text) << "' lacks '" << (part) << "'"

Image GreyImage(int w, int h, std::vector<uint8_t> pixels) {
  Image img;
  img.width = w;
  img.height = h;
  img.pixels = std::move(pixels);
  return img;
}

void WriteText(const fs::path& p, const std::string& text) { WriteFileAtomic(p, text); }

std::string P5(int w, int h, const std::vector<uint8_t>& px) {
  return "P5\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n" +
         std::string(px.begin(), px.end());
}

std::string RosYaml(const std::string& image, int negate, const std::string& extra = "") {
  return "image: " + image +
         "\nresolution: 0.5\norigin: [1.5, -2.0, 0.3]\nnegate: " + std::to_string(negate) +
         "\noccupied_thresh: 0.65\nfree_thresh: 0.196\n" + extra;
}

// The tiny map of tests/data/ros: row 0 of the image (all occupied) is the top, cy = 3.
void ExpectTinyMap(const OccupancyGrid& g) {
  ASSERT_EQ(g.width(), 5);
  ASSERT_EQ(g.height(), 4);
  EXPECT_DOUBLE_EQ(g.resolution(), 0.5);
  EXPECT_DOUBLE_EQ(g.origin().x, 1.5);
  EXPECT_DOUBLE_EQ(g.origin().y, -2.0);
  EXPECT_DOUBLE_EQ(g.origin().yaw, 0.3);
  for (int cx = 0; cx < 5; ++cx) EXPECT_EQ(g.at(cx, 3), Cell::kOccupied) << cx;
  EXPECT_EQ(g.at(0, 2), Cell::kFree);
  EXPECT_EQ(g.at(2, 2), Cell::kUnknown);  // grey 128: between the thresholds
  EXPECT_EQ(g.at(4, 2), Cell::kOccupied);
  EXPECT_EQ(g.at(4, 1), Cell::kOccupied);
  EXPECT_EQ(g.at(0, 0), Cell::kFree);  // the image's last row
  EXPECT_EQ(g.at(1, 0), Cell::kOccupied);
  EXPECT_EQ(g.at(4, 0), Cell::kFree);
  EXPECT_EQ(g.Count(Cell::kFree), 11);
  EXPECT_EQ(g.Count(Cell::kUnknown), 1);
  // The origin is the lower-left corner of cell (0, 0).
  EXPECT_DOUBLE_EQ(g.CellCenterX(0), 1.75);
  EXPECT_DOUBLE_EQ(g.CellCenterY(0), -1.75);
  EXPECT_FALSE(g.IsFreeAt(2.1, -1.9));  // cell (1, 0)
  EXPECT_TRUE(g.IsFreeAt(1.6, -1.9));   // cell (0, 0)
}

TEST(RosMap, AsciiPgmWithNegateOriginAndFlip) {
  ExpectTinyMap(LoadRosMap(kRosData / "tiny_p2.yaml"));
  ExpectTinyMap(LoadMap((kRosData / "tiny_p2.yaml").string(), ""));
}

TEST(RosMap, BinaryPgmAndPngWithoutNegate) {
  const fs::path dir = TempDir("ros_p5");
  // The tiny map's pixels inverted (negate 0: black = occupied).
  const std::vector<uint8_t> px = {0,   0,   0,   0,   0,  //
                                   255, 255, 127, 255, 0,  //
                                   255, 255, 255, 255, 0,  //
                                   255, 0,   255, 255, 255};
  WriteText(dir / "m.pgm", P5(5, 4, px));
  WriteText(dir / "p5.yaml", RosYaml("m.pgm", 0));
  ExpectTinyMap(LoadRosMap(dir / "p5.yaml"));
  WritePng(dir / "m.png", GreyImage(5, 4, px));
  WriteText(dir / "png.yml", RosYaml("m.png", 0));
  ExpectTinyMap(LoadMap((dir / "png.yml").string(), ""));
  // An absolute image path works too, and `negate: false` reads as 0.
  WriteText(dir / "abs.yaml", "image: " + (dir / "m.png").string() +
                                  "\nresolution: 0.5\norigin: [1.5, -2.0, 0.3]\nnegate: false\n"
                                  "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n");
  ExpectTinyMap(LoadRosMap(dir / "abs.yaml"));
}

TEST(RosMap, ScaleAndRawModes) {
  const fs::path dir = TempDir("ros_modes");
  // Scale: like trinary for our three states.
  const std::vector<uint8_t> px = {255, 0, 128, 210};
  WriteText(dir / "s.pgm", P5(4, 1, px));
  WriteText(dir / "s.yaml", RosYaml("s.pgm", 0, "mode: scale\n"));
  const OccupancyGrid s = LoadRosMap(dir / "s.yaml");
  EXPECT_EQ(s.at(0, 0), Cell::kFree);
  EXPECT_EQ(s.at(1, 0), Cell::kOccupied);
  EXPECT_EQ(s.at(2, 0), Cell::kUnknown);
  EXPECT_EQ(s.at(3, 0), Cell::kFree);  // p = (255 - 210) / 255 = 0.176 < free_thresh
  // Raw: the value is the occupancy in percent; above 100 unknown.
  const std::vector<uint8_t> raw = {0, 100, 50, 255, 10, 101};
  WriteText(dir / "r.pgm", P5(6, 1, raw));
  WriteText(dir / "r.yaml", RosYaml("r.pgm", 0, "mode: raw\n"));
  const OccupancyGrid r = LoadRosMap(dir / "r.yaml");
  EXPECT_EQ(r.at(0, 0), Cell::kFree);
  EXPECT_EQ(r.at(1, 0), Cell::kOccupied);
  EXPECT_EQ(r.at(2, 0), Cell::kUnknown);
  EXPECT_EQ(r.at(3, 0), Cell::kUnknown);
  EXPECT_EQ(r.at(4, 0), Cell::kFree);
  EXPECT_EQ(r.at(5, 0), Cell::kUnknown);
}

TEST(RosMap, BadInputsNameTheFileAndTheProblem) {
  const fs::path dir = TempDir("ros_bad");
  WriteText(dir / "m.pgm", P5(2, 1, {255, 0}));
  auto error_of_yaml = [&](const std::string& name, const std::string& text) {
    WriteText(dir / name, text);
    return InputErrorOf([&] { LoadRosMap(dir / name); });
  };
  std::string e = InputErrorOf([&] { LoadRosMap(dir / "none.yaml"); });
  EXPECT_CONTAINS(e, "none.yaml");
  EXPECT_CONTAINS(e, "no such file");
  for (const char* field :
       {"image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"}) {
    std::string text = RosYaml("m.pgm", 0);
    const size_t at = text.find(std::string(field) + ":");
    text.erase(at, text.find('\n', at) - at + 1);
    e = error_of_yaml("missing.yaml", text);
    EXPECT_CONTAINS(e, "missing.yaml");
    EXPECT_CONTAINS(e, std::string("missing field '") + field + "'");
  }
  e = error_of_yaml("syntax.yaml", "image: [m.pgm\nresolution: 0.1\n");
  EXPECT_CONTAINS(e, "syntax.yaml");
  EXPECT_CONTAINS(e, "invalid YAML");
  e = error_of_yaml("type.yaml", RosYaml("m.pgm", 0) + "mode: fancy\n");
  EXPECT_CONTAINS(e, "mode");
  e = error_of_yaml("res.yaml",
                    "image: m.pgm\nresolution: fine\norigin: [0, 0, 0]\nnegate: 0\n"
                    "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  EXPECT_CONTAINS(e, "field 'resolution': expected a number, got 'fine'");
  e = error_of_yaml("origin.yaml",
                    "image: m.pgm\nresolution: 0.1\norigin: [0, 0]\nnegate: 0\n"
                    "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  EXPECT_CONTAINS(e, "origin");
  e = error_of_yaml("top.yaml", "- just\n- a list\n");
  EXPECT_CONTAINS(e, "top.yaml");
  // The image: missing, not an image, truncated, no free cell.
  e = error_of_yaml("noimg.yaml", RosYaml("gone.pgm", 0));
  EXPECT_CONTAINS(e, "gone.pgm");
  EXPECT_CONTAINS(e, "no such file");
  WriteText(dir / "junk.pgm", "this is not an image at all");
  e = error_of_yaml("junk.yaml", RosYaml("junk.pgm", 0));
  EXPECT_CONTAINS(e, "junk.pgm");
  WriteText(dir / "short.pgm", "P5\n10 10\n255\nabc");
  e = error_of_yaml("short.yaml", RosYaml("short.pgm", 0));
  EXPECT_CONTAINS(e, "truncated");
  WriteText(dir / "black.pgm", P5(3, 3, std::vector<uint8_t>(9, 0)));
  e = error_of_yaml("black.yaml", RosYaml("black.pgm", 0));
  EXPECT_CONTAINS(e, "black.yaml");
  EXPECT_CONTAINS(e, "no free cell");
}

TEST(IgibsonMap, FrameIsCentredWithoutFlip) {
  const fs::path dir = TempDir("igibson_frame");
  std::vector<uint8_t> px(16, 0);
  px[0 * 4 + 3] = 255;  // row 0, col 3
  px[2 * 4 + 1] = 128;  // row 2, col 1: > 127 is free
  px[3 * 4 + 0] = 127;  // not free
  WritePng(dir / "Tiny.png", GreyImage(4, 4, px));
  const OccupancyGrid g = LoadIgibsonPng(dir / "Tiny.png");
  EXPECT_EQ(g.width(), 4);
  EXPECT_DOUBLE_EQ(g.resolution(), 0.1);
  EXPECT_DOUBLE_EQ(g.origin().x, -0.2);
  EXPECT_DOUBLE_EQ(g.origin().y, -0.2);
  EXPECT_EQ(g.at(3, 0), Cell::kFree);
  EXPECT_EQ(g.at(1, 2), Cell::kFree);
  EXPECT_EQ(g.at(0, 3), Cell::kOccupied);
  EXPECT_EQ(g.Count(Cell::kFree), 2);
  // Pixel (r, c) centre at x = (c + 0.5 - W/2) * 0.1, y = (r + 0.5 - H/2) * 0.1.
  EXPECT_NEAR(g.CellCenterX(3), 0.15, 1e-12);
  EXPECT_NEAR(g.CellCenterY(0), -0.15, 1e-12);
  EXPECT_TRUE(g.IsFreeAt(0.15, -0.15));
  // Looked up by scene name in a maps folder.
  const OccupancyGrid by_name = LoadMap("Tiny", dir);
  EXPECT_EQ(by_name.name, "Tiny");
  EXPECT_EQ(by_name.cells(), g.cells());
}

TEST(IgibsonMap, BadInputs) {
  const fs::path dir = TempDir("igibson_bad");
  std::string e = InputErrorOf([&] { LoadMap("Nowhere_0", dir); });
  EXPECT_CONTAINS(e, "Nowhere_0");
  EXPECT_CONTAINS(e, (dir / "Nowhere_0.png").string());
  EXPECT_CONTAINS(e, "SOCNAV_MAPS");
  e = InputErrorOf([&] { LoadMap((dir / "gone.png").string(), dir); });
  EXPECT_CONTAINS(e, "gone.png: no such file");
  WritePng(dir / "wide.png", GreyImage(12, 10, std::vector<uint8_t>(120, 255)));
  e = InputErrorOf([&] { LoadIgibsonPng(dir / "wide.png"); });
  EXPECT_CONTAINS(e, "wide.png");
  EXPECT_CONTAINS(e, "square");
  WritePng(dir / "huge.png", GreyImage(4097, 4097, std::vector<uint8_t>(4097 * 4097, 255)));
  e = InputErrorOf([&] { LoadIgibsonPng(dir / "huge.png"); });
  EXPECT_CONTAINS(e, "huge.png");
  EXPECT_CONTAINS(e, "4096");
  WritePng(dir / "black.png", GreyImage(8, 8, std::vector<uint8_t>(64, 0)));
  e = InputErrorOf([&] { LoadMap((dir / "black.png").string(), dir); });
  EXPECT_CONTAINS(e, "black.png: the map has no free cell");
  WriteText(dir / "junk.png", "\x89PNG but not really");
  e = InputErrorOf([&] { LoadIgibsonPng(dir / "junk.png"); });
  EXPECT_CONTAINS(e, "junk.png");
  // A valid PNG cut in half.
  WritePng(dir / "full.png", GreyImage(64, 64, std::vector<uint8_t>(64 * 64, 200)));
  const std::string full = ReadFile(dir / "full.png");
  WriteText(dir / "cut.png", full.substr(0, full.size() / 2));
  e = InputErrorOf([&] { LoadIgibsonPng(dir / "cut.png"); });
  EXPECT_CONTAINS(e, "cut.png");
  EXPECT_CONTAINS(e, "corrupt PNG");
  e = InputErrorOf([&] { LoadMap("", dir); });
  EXPECT_CONTAINS(e, "empty map argument");
}

TEST(IgibsonMap, DamagedFilesGiveInputErrorsOnly) {
  // Truncations and flipped bytes of a valid PNG and PGM: a map or an InputError, nothing else.
  const fs::path dir = TempDir("igibson_damaged");
  std::vector<uint8_t> px(32 * 32);
  for (size_t i = 0; i < px.size(); ++i) px[i] = uint8_t(i * 37);
  WritePng(dir / "ok.png", GreyImage(32, 32, px));
  const std::string png = ReadFile(dir / "ok.png");
  Rng rng(3);
  for (const std::string& base : {png, P5(32, 32, px), std::string("P2\n2 2\n255\n1 2 3")}) {
    for (int trial = 0; trial < 30; ++trial) {
      std::string data = base;
      if (trial % 2 == 0) {
        data.resize(rng.Below(data.size()));
      } else {
        for (int k = 0; k < 3; ++k) data[rng.Below(data.size())] = char(rng.Below(256));
      }
      WriteText(dir / "bad.png", data);
      try {
        LoadIgibsonPng(dir / "bad.png");
      } catch (const InputError&) {
      }
    }
  }
  for (const char* header : {"P5\n99999 99999\n255\n", "P5\n0 4\n255\n", "P2\n2 2\n0\n1 1 1 1",
                             "P2\n2 2\n255\n1 2 3 999", "P5\n4 4\n99999999999\n"}) {
    WriteText(dir / "bad.pgm", header);
    EXPECT_FALSE(InputErrorOf([&] { LoadIgibsonPng(dir / "bad.pgm"); }).empty()) << header;
  }
}

TEST(ProcMap, SpecIsValidated) {
  const OccupancyGrid g = LoadMap("proc:3:12", "");
  EXPECT_EQ(g.name, "proc:3:12");
  EXPECT_EQ(g.width(), 120);
  EXPECT_EQ(LoadMap("proc:3", "").width(), 240);
  for (const char* bad : {"proc:", "proc:abc", "proc:-1", "proc:1:7", "proc:1:201", "proc:1:x",
                          "proc:1:12:3", "proc:1:", "proc:99999999999999999999"}) {
    const std::string e = InputErrorOf([&] { LoadMap(bad, ""); });
    EXPECT_CONTAINS(e, bad);
  }
}

TEST(MapsDir, EnvironmentThenConfigThenSourceTree) {
  const char* saved = std::getenv("SOCNAV_MAPS");
  const std::string saved_value = saved ? saved : "";
  ::setenv("SOCNAV_MAPS", "/env/maps", 1);
  EXPECT_EQ(ResolveMapsDir("/configured"), fs::path("/env/maps"));
  ::unsetenv("SOCNAV_MAPS");
  EXPECT_EQ(ResolveMapsDir("/configured"), fs::path("/configured"));
  const fs::path fallback = ResolveMapsDir("");
  EXPECT_EQ(fallback.filename(), "igibson");
  EXPECT_EQ(fallback.parent_path().filename(), "maps");
  if (saved) ::setenv("SOCNAV_MAPS", saved_value.c_str(), 1);
}

// The table of shared/maps/README.md: free cells after 0.25 m inflation, largest 4-component.
TEST(IgibsonMap, AllFifteenScenesMatchTheReadmeTable) {
  const fs::path dir = IgibsonMapsDir();
  if (dir.empty()) GTEST_SKIP() << "iGibson maps not found (set SOCNAV_MAPS or add ../shared/maps)";
  const std::map<std::string, std::pair<int, int>> table = {{"Beechwood_0", {6489, 6239}},
                                                            {"Beechwood_1", {5089, 5014}},
                                                            {"Benevolence_0", {990, 990}},
                                                            {"Benevolence_1", {3409, 3282}},
                                                            {"Benevolence_2", {4158, 4158}},
                                                            {"Ihlen_0", {6233, 6216}},
                                                            {"Ihlen_1", {4075, 4075}},
                                                            {"Merom_0", {4216, 4209}},
                                                            {"Merom_1", {4471, 4466}},
                                                            {"Pomaria_0", {2680, 2517}},
                                                            {"Pomaria_1", {3675, 3675}},
                                                            {"Pomaria_2", {5938, 5922}},
                                                            {"Rs", {892, 876}},
                                                            {"Wainscott_0", {3901, 3679}},
                                                            {"Wainscott_1", {7142, 6557}}};
  for (const auto& [scene, expected] : table) {
    const OccupancyGrid g = LoadMap(scene, dir);
    EXPECT_EQ(g.width(), g.height()) << scene;
    EXPECT_EQ(g.Count(Cell::kUnknown), 0) << scene;
    const std::vector<uint8_t> m = InflatedFreeMask(g, 0.25);
    int free_inflated = 0;
    for (uint8_t v : m) free_inflated += v;
    const Components c = ConnectedComponents(g.width(), g.height(), m);
    // Exact agreement (the issue allows 1 %).
    EXPECT_EQ(free_inflated, expected.first) << scene;
    EXPECT_EQ(c.largest_size(), expected.second) << scene;
  }
}

}  // namespace
}  // namespace socnav
