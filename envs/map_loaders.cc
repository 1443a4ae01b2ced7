#include "envs/map_loaders.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <vector>

#include "core/error.h"
#include "core/files.h"
#include "core/image.h"
#include "envs/floorplan.h"
#include "envs/generators.h"

namespace socnav {
namespace {

void RequireSomeFree(const OccupancyGrid& grid, const std::string& path) {
  if (grid.Count(Cell::kFree) == 0) throw InputError(path, "the map has no free cell");
}

std::string Lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// A required or optional map.yaml field, with errors naming the file and the field.
class YamlFields {
 public:
  YamlFields(const YAML::Node& root, std::string path) : root_(root), path_(std::move(path)) {}

  YAML::Node Required(const char* key) const {
    const YAML::Node n = root_[key];
    if (!n.IsDefined() || n.IsNull())
      throw InputError(path_, std::string("missing field '") + key + "'");
    return n;
  }
  template <class T>
  T As(const YAML::Node& n, const std::string& key, const char* what) const {
    try {
      if (n.IsScalar()) return n.as<T>();
    } catch (const YAML::Exception&) {
    }
    const std::string got = n.IsScalar()     ? "'" + n.Scalar() + "'"
                            : n.IsSequence() ? "a list"
                                             : "a map";
    throw InputError(path_, "field '" + key + "': expected " + what + ", got " + got);
  }
  double Number(const char* key) const {
    const double v = As<double>(Required(key), key, "a number");
    if (!std::isfinite(v))
      throw InputError(path_, std::string("field '") + key + "' is not finite");
    return v;
  }
  const std::string& path() const { return path_; }

 private:
  const YAML::Node& root_;
  std::string path_;
};

enum class RosMode { kTrinary, kScale, kRaw };

}  // namespace

std::filesystem::path ResolveMapsDir(const std::string& configured) {
  if (const char* env = std::getenv("SOCNAV_MAPS"); env && *env) return env;
  if (!configured.empty()) return configured;
  return std::filesystem::path(SOCNAV_SOURCE_DIR "/../shared/maps/igibson").lexically_normal();
}

OccupancyGrid LoadIgibsonPng(const std::filesystem::path& png) {
  constexpr int kMaxSide = 4096;
  constexpr double kResolution = 0.1;
  const std::string path = png.string();
  auto refuse_size = [&](long w, long h) {
    throw InputError(path, "image is " + std::to_string(w) + "x" + std::to_string(h) +
                               ", more than the " + std::to_string(kMaxSide) +
                               " px a side an iGibson map may have");
  };
  // Peek at a PNG's header so a huge image is refused before it is decoded.
  if (std::ifstream in(png, std::ios::binary); in) {
    unsigned char head[24] = {};
    if (in.read(reinterpret_cast<char*>(head), sizeof head) && head[0] == 0x89 && head[1] == 'P') {
      auto be32 = [&](int at) {
        return long(head[at]) << 24 | long(head[at + 1]) << 16 | long(head[at + 2]) << 8 |
               head[at + 3];
      };
      if (be32(16) > kMaxSide || be32(20) > kMaxSide) refuse_size(be32(16), be32(20));
    }
  }
  const Image img = ReadGreyImage(png);
  if (img.width != img.height)
    throw InputError(path, "an iGibson map must be square, this image is " +
                               std::to_string(img.width) + "x" + std::to_string(img.height));
  if (img.width > kMaxSide) refuse_size(img.width, img.height);
  const int w = img.width, h = img.height;
  // Image rows follow +y and columns +x, the image centre at the world origin: no flip.
  OccupancyGrid grid(w, h, kResolution,
                     MapOrigin{-w / 2.0 * kResolution, -h / 2.0 * kResolution, 0});
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) grid.set(c, r, img.at(r, c) > 127 ? Cell::kFree : Cell::kOccupied);
  RequireSomeFree(grid, path);
  grid.name = path;
  return grid;
}

// map_server semantics (ROS 1 image_loader):
//   p = (255 - v) / 255 (negate 0) or v / 255 (negate 1), v the 8-bit grey value.
//   trinary (default): p > occupied_thresh occupied, p < free_thresh free, otherwise unknown.
//   scale: the same thresholds; map_server would give the pixels in between a graded occupancy,
//     we have three states, so they are unknown; pixels with alpha < 255 are unknown.
//   raw: the value is the occupancy itself (after negate, as in map_server): 0 free, 1..100 a
//     probability v/100 classified by the thresholds as above (100 is occupied), 101..255
//     unknown (map_server's -1 is 255). PGMs with a maxval other than 255 are rescaled to 8 bits
//     first, so raw maps should use maxval 255.
// Colour images are converted to grey with libpng's weights (map_server averages the channels).
// The origin is the pose of the lower-left pixel: the image's last row is cy = 0. A non-zero yaw
// is kept in the origin and reported but, as in most of the ROS stack, not applied.
OccupancyGrid LoadRosMap(const std::filesystem::path& yaml) {
  const std::string path = yaml.string();
  const std::string text = ReadFile(yaml);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(path,
                     "invalid YAML: " + e.msg + " at line " + std::to_string(e.mark.line + 1));
  }
  if (!root.IsMap())
    throw InputError(path, "expected a map_server YAML map (image, resolution, ...)");
  const YamlFields f(root, path);

  const std::string image = f.As<std::string>(f.Required("image"), "image", "a file name");
  const double resolution = f.Number("resolution");
  if (resolution <= 0) throw InputError(path, "field 'resolution' must be positive");
  const YAML::Node origin_node = f.Required("origin");
  if (!origin_node.IsSequence() || origin_node.size() != 3)
    throw InputError(path, "field 'origin': expected [x, y, yaw]");
  double origin[3];
  for (int i = 0; i < 3; ++i) {
    origin[i] = f.As<double>(origin_node[i], "origin", "[x, y, yaw] numbers");
    if (!std::isfinite(origin[i])) throw InputError(path, "field 'origin' is not finite");
  }
  const YAML::Node negate_node = f.Required("negate");
  bool negate;
  try {
    negate = negate_node.as<int>() != 0;  // map_server writes 0 / 1
  } catch (const YAML::Exception&) {
    negate = f.As<bool>(negate_node, "negate", "0, 1, true or false");
  }
  const double occupied_thresh = f.Number("occupied_thresh");
  const double free_thresh = f.Number("free_thresh");
  if (occupied_thresh < 0 || occupied_thresh > 1 || free_thresh < 0 || free_thresh > 1)
    throw InputError(path, "occupied_thresh and free_thresh must lie in [0, 1]");
  if (free_thresh > occupied_thresh) throw InputError(path, "free_thresh is above occupied_thresh");
  RosMode mode = RosMode::kTrinary;
  if (const YAML::Node m = root["mode"]; m.IsDefined() && !m.IsNull()) {
    const std::string s = Lower(f.As<std::string>(m, "mode", "trinary, scale or raw"));
    if (s == "trinary")
      mode = RosMode::kTrinary;
    else if (s == "scale")
      mode = RosMode::kScale;
    else if (s == "raw")
      mode = RosMode::kRaw;
    else
      throw InputError(path, "field 'mode': '" + s + "' is not one of trinary, scale, raw");
  }

  std::filesystem::path image_path = image;
  if (image_path.is_relative()) image_path = yaml.parent_path() / image_path;
  std::vector<uint8_t> alpha;
  const Image img = ReadGreyImage(image_path, mode == RosMode::kScale ? &alpha : nullptr);

  const int w = img.width, h = img.height;
  OccupancyGrid grid(w, h, resolution, MapOrigin{origin[0], origin[1], origin[2]}, Cell::kUnknown);
  auto classify = [&](double p) {
    if (p > occupied_thresh) return Cell::kOccupied;
    if (p < free_thresh) return Cell::kFree;
    return Cell::kUnknown;
  };
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const int v = negate ? 255 - img.at(r, c) : img.at(r, c);
      Cell cell;
      if (mode == RosMode::kRaw) {
        cell = v == 0 ? Cell::kFree : v <= 100 ? classify(v / 100.0) : Cell::kUnknown;
      } else if (mode == RosMode::kScale && !alpha.empty() && alpha[size_t(r) * w + c] < 255) {
        cell = Cell::kUnknown;
      } else {
        cell = classify((255 - v) / 255.0);
      }
      grid.set(c, h - 1 - r, cell);  // image row 0 is the top of the map
    }
  }
  RequireSomeFree(grid, path);
  grid.name = path;
  return grid;
}

std::filesystem::path FromCwdOrSource(const std::string& path) {
  const std::filesystem::path p(path);
  std::error_code ec;
  if (p.is_absolute() || std::filesystem::exists(p, ec)) return p;
  const std::filesystem::path in_source = std::filesystem::path(SOCNAV_SOURCE_DIR) / p;
  return std::filesystem::exists(in_source, ec) ? in_source : p;
}

OccupancyGrid LoadMap(const std::string& spec, const std::filesystem::path& maps_dir) {
  if (spec.empty())
    throw InputError("", "empty map argument (a scene name, a .png, a .yaml or proc:<seed>)");
  if (spec.rfind("proc:", 0) == 0) {
    OccupancyGrid grid = GenerateFloorPlan(ParseProcSpec(spec));
    grid.name = spec;
    return grid;
  }
  if (IsUnlimitedGeneratorSpec(spec))
    throw InputError(spec,
                     "stands for a new layout every episode (a scene set's entry, built by the "
                     "env); name a seed to load one layout, e.g. gen:offices:7");
  if (spec.rfind("gen:", 0) == 0) {
    OccupancyGrid grid = GenerateLayout(ParseGeneratorSpec(spec));
    grid.name = spec;
    return grid;
  }
  const std::filesystem::path p = spec;
  const std::string ext = Lower(p.extension().string());
  if (ext == ".yaml" || ext == ".yml") {
    OccupancyGrid grid = LoadRosMap(FromCwdOrSource(spec));
    grid.name = spec;
    return grid;
  }
  if (spec.find('/') != std::string::npos || !ext.empty()) {
    OccupancyGrid grid = LoadIgibsonPng(FromCwdOrSource(spec));
    grid.name = spec;
    return grid;
  }
  // A bare scene name.
  const std::filesystem::path file = maps_dir / (spec + ".png");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw MissingFileError(spec,
                           "no such map: looked for " + file.string() +
                               " (the maps folder comes from $SOCNAV_MAPS, else config maps.dir; "
                               "proc:<seed> needs no files)");
  OccupancyGrid grid = LoadIgibsonPng(file);
  grid.name = spec;
  return grid;
}

}  // namespace socnav
