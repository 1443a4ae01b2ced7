#include "envs/generators.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "core/error.h"
#include "core/rng.h"
#include "envs/floorplan.h"
#include "envs/grid_ops.h"

namespace socnav {
namespace {

constexpr double kRes = 0.1;
constexpr double kCheckInflationM = 0.25;  // maps.inflation_radius_m's default

const char kUsage[] =
    "expected gen:<kind>:<seed>[:<size_m>] with kind corridors, caves, offices, "
    "halls or warehouse, e.g. gen:caves:7 or gen:halls:3:30";

bool ParseU64(const std::string& text, uint64_t* out) {
  if (text.empty() || text.size() > 20 ||
      !std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); }))
    return false;
  errno = 0;
  *out = std::strtoull(text.c_str(), nullptr, 10);
  return errno != ERANGE;
}

std::vector<std::string> SplitColons(const std::string& s) {
  std::vector<std::string> parts;
  size_t at = 0;
  for (;;) {
    const size_t c = s.find(':', at);
    parts.push_back(s.substr(at, c == std::string::npos ? std::string::npos : c - at));
    if (c == std::string::npos) return parts;
    at = c + 1;
  }
}

// A square grid of `size_m`, all occupied, origin at the centre.
OccupancyGrid Blank(double size_m) {
  const int n = int(std::lround(size_m / kRes));
  const double half = n * kRes / 2;
  return OccupancyGrid(n, n, kRes, MapOrigin{-half, -half, 0}, Cell::kOccupied);
}

int Cells(double m) { return int(std::lround(m / kRes)); }

// Sets the cells of [x0, x1) x [y0, y1), clipped to the grid's interior (its border stays wall).
void FillRect(OccupancyGrid& g, int x0, int y0, int x1, int y1, Cell c) {
  x0 = std::max(x0, 1), y0 = std::max(y0, 1);
  x1 = std::min(x1, g.width() - 1), y1 = std::min(y1, g.height() - 1);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) g.set(x, y, c);
}

// Arena-Rosnav's indoor tree: corridors of half-width r from the L1-nearest node to each sample.
OccupancyGrid Corridors(Rng& rng, double size_m) {
  OccupancyGrid g = Blank(size_m);
  const int n = g.width();
  const int iterations = rng.Int(6, 6 + int(size_m * 0.6));
  struct Node {
    int x, y;
  };
  std::vector<Node> nodes = {{n / 2, n / 2}};
  const int margin = Cells(1.0);
  for (int it = 0; it < iterations; ++it) {
    const Node s{rng.Int(margin, n - 1 - margin), rng.Int(margin, n - 1 - margin)};
    const Node* near = &nodes[0];
    for (const Node& q : nodes)
      if (std::abs(q.x - s.x) + std::abs(q.y - s.y) <
          std::abs(near->x - s.x) + std::abs(near->y - s.y))
        near = &q;
    const Node a = *near;
    const int r = Cells(rng.Uniform(0.4, 0.8));  // corridors 0.9-1.7 m wide
    // The bend: along x first, or along y first.
    const Node bend = rng.Below(2) ? Node{s.x, a.y} : Node{a.x, s.y};
    auto leg = [&](Node p, Node q) {
      FillRect(g, std::min(p.x, q.x) - r, std::min(p.y, q.y) - r, std::max(p.x, q.x) + r + 1,
               std::max(p.y, q.y) + r + 1, Cell::kFree);
    };
    leg(a, bend);
    leg(bend, s);
    // Now and then a room at the end of a corridor.
    if (rng.Below(4) == 0) {
      const int w = Cells(rng.Uniform(1.5, 3.0)), h = Cells(rng.Uniform(1.5, 3.0));
      FillRect(g, s.x - w, s.y - h, s.x + w, s.y + h, Cell::kFree);
    }
    nodes.push_back(s);
  }
  return g;
}

// BARN-style cellular automaton on coarse cells, upsampled.
OccupancyGrid Caves(Rng& rng, double size_m) {
  OccupancyGrid g = Blank(size_m);
  const int cell = Cells(0.5);
  const int m = g.width() / cell;
  const double fill = rng.Uniform(0.40, 0.47);
  const int passes = rng.Int(3, 5);
  std::vector<uint8_t> wall(size_t(m * m));
  for (int y = 0; y < m; ++y)
    for (int x = 0; x < m; ++x)
      wall[size_t(y * m + x)] =
          x == 0 || y == 0 || x == m - 1 || y == m - 1 || rng.Uniform() < fill;
  for (int p = 0; p < passes; ++p) {
    std::vector<uint8_t> next = wall;
    for (int y = 1; y < m - 1; ++y)
      for (int x = 1; x < m - 1; ++x) {
        int walls = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            walls += (dx || dy) && wall[size_t((y + dy) * m + x + dx)];
        // The classic 4-5 rule: a wall with 4 or more wall neighbours stays, a free cell with 5
        // or more becomes one.
        next[size_t(y * m + x)] = wall[size_t(y * m + x)] ? walls >= 4 : walls >= 5;
      }
    wall.swap(next);
  }
  for (int y = 0; y < m; ++y)
    for (int x = 0; x < m; ++x)
      if (!wall[size_t(y * m + x)])
        FillRect(g, x * cell, y * cell, (x + 1) * cell, (y + 1) * cell, Cell::kFree);
  return g;
}

OccupancyGrid Offices(uint64_t seed, double size_m) {
  FloorPlanParams p;
  p.seed = seed;
  p.size_m = size_m;
  return GenerateFloorPlan(p);
}

// Rectangles of furniture placed where they keep `gap` cells from each other and the walls.
void Furnish(OccupancyGrid& g, Rng& rng, int x0, int y0, int x1, int y1, int count) {
  const int gap = Cells(2 * kCheckInflationM + 0.4);
  std::vector<std::array<int, 4>> placed;
  for (int tries = 0; tries < 20 * count && int(placed.size()) < count; ++tries) {
    const int kind = int(rng.Below(3));  // table, pillar, bench
    const int w = kind == 0   ? Cells(rng.Uniform(0.8, 2.0))
                  : kind == 1 ? Cells(rng.Uniform(0.3, 0.7))
                              : Cells(rng.Uniform(1.5, 3.0));
    const int h = kind == 0   ? Cells(rng.Uniform(0.6, 1.4))
                  : kind == 1 ? w
                              : Cells(rng.Uniform(0.4, 0.6));
    const bool turn = rng.Below(2);
    const int fw = turn ? h : w, fh = turn ? w : h;
    if (x1 - x0 - 2 * gap <= fw || y1 - y0 - 2 * gap <= fh) continue;
    const int fx = rng.Int(x0 + gap, x1 - gap - fw), fy = rng.Int(y0 + gap, y1 - gap - fh);
    bool clear = true;
    for (const auto& q : placed)
      clear = clear && (fx + fw + gap <= q[0] || q[2] + gap <= fx || fy + fh + gap <= q[1] ||
                        q[3] + gap <= fy);
    if (!clear) continue;
    placed.push_back({fx, fy, fx + fw, fy + fh});
    FillRect(g, fx, fy, fx + fw, fy + fh, Cell::kOccupied);
  }
}

// Open halls: the interior, split by up to two partitions with wide openings, then furnished.
OccupancyGrid Halls(Rng& rng, double size_m) {
  OccupancyGrid g = Blank(size_m);
  const int n = g.width(), wall = Cells(0.2);
  FillRect(g, wall, wall, n - wall, n - wall, Cell::kFree);
  const int partitions = int(rng.Below(3));
  for (int p = 0; p < partitions; ++p) {
    const bool vertical = rng.Below(2);
    const int at = rng.Int(n / 3, 2 * n / 3);
    // The partition, with one or two openings of 1.5-4 m.
    std::vector<std::pair<int, int>> gaps;
    const int openings = rng.Int(1, 2);
    for (int o = 0; o < openings; ++o) {
      const int w = Cells(rng.Uniform(1.5, 4.0));
      const int c = rng.Int(wall + w, n - wall - w);
      gaps.emplace_back(c - w / 2, c + w / 2);
    }
    for (int i = wall; i < n - wall; ++i) {
      bool open = false;
      for (auto [a, b] : gaps) open = open || (i >= a && i < b);
      if (open) continue;
      for (int t = at; t < at + wall; ++t)
        vertical ? g.set(t, i, Cell::kOccupied) : g.set(i, t, Cell::kOccupied);
    }
  }
  const double area = (size_m - 0.4) * (size_m - 0.4);
  Furnish(g, rng, wall, wall, n - wall, n - wall, int(area / rng.Uniform(6.0, 14.0)));
  return g;
}

// Shelving racks in rows along x (or y), aisles between them, cross-aisles cut through.
OccupancyGrid Warehouse(Rng& rng, double size_m) {
  OccupancyGrid g = Blank(size_m);
  const int n = g.width(), wall = Cells(0.2);
  FillRect(g, wall, wall, n - wall, n - wall, Cell::kFree);
  const bool along_x = rng.Below(2);
  const int rack = Cells(rng.Uniform(0.6, 1.2)), aisle = Cells(rng.Uniform(1.2, 2.5));
  const int end_gap = Cells(rng.Uniform(1.5, 3.0));  // the main aisle around the racks
  const int cross = Cells(rng.Uniform(1.2, 2.0));
  const int segment = Cells(rng.Uniform(4.0, 9.0));
  for (int r0 = end_gap; r0 + rack <= n - end_gap; r0 += rack + aisle) {
    for (int s0 = end_gap; s0 < n - end_gap; s0 += segment + cross) {
      const int s1 = std::min(s0 + segment, n - end_gap);
      if (along_x)
        FillRect(g, s0, r0, s1, r0 + rack, Cell::kOccupied);
      else
        FillRect(g, r0, s0, r0 + rack, s1, Cell::kOccupied);
    }
  }
  // Pallets in the aisles, now and then (never more than half an aisle wide).
  const int pallets = rng.Int(0, int(size_m / 2));
  for (int p = 0; p < pallets; ++p) {
    const int w = Cells(rng.Uniform(0.6, 1.0)), h = std::min(w, aisle / 2);
    const int x = rng.Int(wall, n - wall - w), y = rng.Int(wall, n - wall - h);
    FillRect(g, x, y, x + (along_x ? w : h), y + (along_x ? h : w), Cell::kOccupied);
  }
  return g;
}

}  // namespace

const std::vector<std::string>& GeneratorKinds() {
  static const std::vector<std::string> kinds = {"corridors", "caves", "offices", "halls",
                                                 "warehouse"};
  return kinds;
}

GeneratorSpec ParseGeneratorSpec(const std::string& spec) {
  const std::vector<std::string> parts = SplitColons(spec);
  if (parts.size() < 3 || parts.size() > 4 || parts[0] != "gen") throw InputError(spec, kUsage);
  GeneratorSpec g;
  g.kind = parts[1];
  const auto& kinds = GeneratorKinds();
  if (std::find(kinds.begin(), kinds.end(), g.kind) == kinds.end())
    throw InputError(spec, "unknown generator '" + g.kind + "'; " + kUsage);
  if (!ParseU64(parts[2], &g.seed))
    throw InputError(spec, "the seed '" + parts[2] + "' is not an integer in [0, 2^64); " + kUsage);
  if (parts.size() == 4) {
    char* end = nullptr;
    const double size = std::strtod(parts[3].c_str(), &end);
    if (parts[3].empty() || end != parts[3].c_str() + parts[3].size() || !std::isfinite(size))
      throw InputError(spec, "the size '" + parts[3] + "' is not a number; " + kUsage);
    if (size < kGeneratorMinSizeM || size > kGeneratorMaxSizeM)
      throw InputError(spec, "the size " + parts[3] + " m is outside [8, 100] m");
    g.size_m = size;
  }
  return g;
}

OccupancyGrid GenerateLayout(const GeneratorSpec& spec) {
  // One stream per kind and seed: gen:caves:3 and gen:halls:3 share nothing.
  uint64_t kind_key = 0;
  for (unsigned char c : spec.kind) kind_key = kind_key * 131 + c;
  Rng rng(spec.seed, 0x67656e /* "gen" */, kind_key);
  OccupancyGrid g;
  if (spec.kind == "corridors")
    g = Corridors(rng, spec.size_m);
  else if (spec.kind == "caves")
    g = Caves(rng, spec.size_m);
  else if (spec.kind == "offices")
    g = Offices(spec.seed, spec.size_m);
  else if (spec.kind == "halls")
    g = Halls(rng, spec.size_m);
  else if (spec.kind == "warehouse")
    g = Warehouse(rng, spec.size_m);
  else
    throw InputError("gen:" + spec.kind, std::string("unknown generator; ") + kUsage);
  KeepLargestInflatedComponent(&g, kCheckInflationM);
  g.name = GeneratorSpecName(spec);
  return g;
}

bool IsUnlimitedGeneratorSpec(const std::string& spec) {
  if (spec.rfind("gen:", 0) != 0) return false;
  const std::vector<std::string> parts = SplitColons(spec);
  return parts.size() >= 3 && parts[2] == "*";
}

std::string UnlimitedLayoutSpec(const std::string& unlimited, uint64_t seed, uint64_t index) {
  std::vector<std::string> parts = SplitColons(unlimited);
  Rng rng(seed, index, 0x1a7 /* layout */);
  parts[2] = std::to_string(kUnlimitedFirstSeed + rng.Below(uint64_t(1) << 40));
  std::string spec = parts[0];
  for (size_t i = 1; i < parts.size(); ++i) spec += ":" + parts[i];
  return spec;
}

std::string GeneratorSpecName(const GeneratorSpec& spec) {
  std::string name = "gen:" + spec.kind + ":" + std::to_string(spec.seed);
  if (spec.size_m != 20.0) {
    char b[32];
    std::snprintf(b, sizeof b, ":%g", spec.size_m);
    name += b;
  }
  return name;
}

std::vector<std::string> ExpandGeneratorRange(const std::string& entry) {
  if (IsUnlimitedGeneratorSpec(entry)) {
    ParseGeneratorSpec(UnlimitedLayoutSpec(entry, 0, 0));  // the kind and the size
    return {entry};
  }
  if (entry.rfind("gen:", 0) != 0 || entry.find("..") == std::string::npos) return {entry};
  const std::vector<std::string> parts = SplitColons(entry);
  const std::string usage = "expected gen:<kind>:<first>..<last>[:<size_m>], e.g. gen:caves:0..99";
  if (parts.size() < 3 || parts.size() > 4) throw InputError(entry, usage);
  const size_t dots = parts[2].find("..");
  uint64_t first = 0, last = 0;
  if (dots == std::string::npos || !ParseU64(parts[2].substr(0, dots), &first) ||
      !ParseU64(parts[2].substr(dots + 2), &last) || last < first)
    throw InputError(entry, usage);
  if (last - first >= 100000) throw InputError(entry, "a range holds at most 100000 seeds");
  const std::string suffix = parts.size() == 4 ? ":" + parts[3] : "";
  std::vector<std::string> out;
  for (uint64_t s = first; s <= last; ++s)
    out.push_back("gen:" + parts[1] + ":" + std::to_string(s) + suffix);
  ParseGeneratorSpec(out.front());  // the kind and the size, once for the range
  return out;
}

int KeepLargestInflatedComponent(OccupancyGrid* grid, double inflation_m) {
  const int w = grid->width(), h = grid->height();
  const Components comps = ConnectedComponents(w, h, InflatedFreeMask(*grid, inflation_m));
  const int largest = comps.largest();
  std::vector<uint8_t> in_largest(size_t(w * h), 0);
  for (int i = 0; i < w * h; ++i)
    in_largest[size_t(i)] = largest >= 0 && comps.labels[i] == largest;
  // A free cell stays when the robot's centre, inside the largest component, can be that close:
  // within the inflation (and a cell) of it.
  // The test was float(distance) <= keep; the largest whole squared distance passing it gives
  // the same cells.
  const float keep = float(inflation_m / grid->resolution() + 1.0);
  int keep_sq = int(double(keep) * keep) + 2;
  while (keep_sq > 0 && !(float(std::sqrt(double(keep_sq))) <= keep)) --keep_sq;
  const std::vector<uint8_t> near = NearSource(w, h, in_largest, double(keep_sq));
  int closed = 0;
  for (int i = 0; i < w * h; ++i) {
    if (grid->at(i) != Cell::kFree || near[size_t(i)]) continue;
    grid->mutable_cells()[size_t(i)] = Cell::kOccupied;
    ++closed;
  }
  return closed;
}

}  // namespace socnav
