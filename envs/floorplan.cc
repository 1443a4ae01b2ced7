#include "envs/floorplan.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "core/error.h"
#include "core/rng.h"
#include "envs/grid_ops.h"

namespace socnav {
namespace {

// A wall placed by a split: cells [pos, pos + thickness) across, [lo, hi) along. `vertical`
// walls split x (they run along y).
struct Wall {
  bool vertical = false;
  int pos = 0, lo = 0, hi = 0;
  bool beside_corridor = false;
};

class Builder {
 public:
  explicit Builder(const FloorPlanParams& p) : p_(p), rng_(p.seed, 0x466c6f6f72ULL /* "Floor" */) {
    const double res = p.resolution_m;
    n_ = int(std::lround(p.size_m / res));
    wall_ = std::max(1, int(std::lround(p.wall_thickness_m / res)));
    min_room_ = Cells(3.0);
    door_min_ = std::max(1, int(std::ceil(p.door_min_m / res - 1e-6)));
    door_max_ = std::max(door_min_, int(std::floor(p.door_max_m / res + 1e-6)));
    // Furniture keeps this much from other furniture and from walls it does not stand against:
    // both inflations plus a lane, so no gap it leaves is ever closed by the inflation.
    const double gap_m = p.furniture_gap_m >= 0 ? p.furniture_gap_m : 2 * p.check_inflation_m + 0.3;
    furniture_gap_ = int(std::ceil(gap_m / res - 1e-6));
    door_keepout_ = Cells(1.0);
    const double half = n_ * res / 2;
    plan_.grid = OccupancyGrid(n_, n_, res, MapOrigin{-half, -half, 0}, Cell::kOccupied);
  }

  FloorPlan Build() {
    Split(CellRect{wall_, wall_, n_ - wall_, n_ - wall_}, 0);
    for (const CellRect& r : plan_.rooms) Fill(r, Cell::kFree);
    for (const Wall& w : walls_) CutDoors(w);
    for (size_t i = 0; i < plan_.rooms.size(); ++i)
      if (!plan_.is_corridor[i]) Furnish(plan_.rooms[i]);
    Repair();
    return std::move(plan_);
  }

 private:
  int Cells(double m) const { return int(std::lround(m / p_.resolution_m)); }

  void Fill(const CellRect& r, Cell c) {
    for (int y = r.y0; y < r.y1; ++y)
      for (int x = r.x0; x < r.x1; ++x) plan_.grid.set(x, y, c);
  }

  void AddRoom(const CellRect& r, bool corridor) {
    plan_.rooms.push_back(r);
    plan_.is_corridor.push_back(corridor);
  }

  // Recursive split of a free rectangle into rooms; the first large splits become corridors.
  void Split(const CellRect& r, int depth) {
    const int w = r.width(), h = r.height();
    const bool split_x = w > h || (w == h && rng_.Uniform() < 0.5);
    const int along = split_x ? w : h, across = split_x ? h : w;
    const int base = split_x ? r.x0 : r.y0;

    // A corridor: wall | corridor | wall, across the whole region; always first on plans of
    // 12 m and more, often in the halves.
    const int corridor = rng_.Int(Cells(1.2), Cells(2.0));
    if (depth <= 1 && along >= Cells(12.0) && across >= Cells(6.0) &&
        along >= 2 * min_room_ + 2 * wall_ + corridor &&
        rng_.Uniform() < (depth == 0 ? 1.0 : 0.6)) {
      const int lo = base + min_room_, hi = base + along - min_room_ - 2 * wall_ - corridor;
      const int s = std::clamp(base + int(along * rng_.Uniform(0.3, 0.6)), lo, hi);
      const int c0 = s + wall_, c1 = c0 + corridor;
      AddRoom(Sub(r, split_x, c0, c1), true);
      walls_.push_back(MakeWall(r, split_x, s, true));
      walls_.push_back(MakeWall(r, split_x, c1, true));
      Split(Sub(r, split_x, split_x ? r.x0 : r.y0, s), depth + 1);
      Split(Sub(r, split_x, c1 + wall_, split_x ? r.x1 : r.y1), depth + 1);
      return;
    }

    // A room: small enough, sometimes a larger hall, or too small to split.
    const double max_side = Cells(rng_.Uniform(4.5, 8.0));
    const double area_m2 = w * h * p_.resolution_m * p_.resolution_m;
    const bool hall = depth >= 2 && std::max(w, h) <= Cells(10.0) && rng_.Uniform() < 0.15;
    const bool small = area_m2 < 30.0 && rng_.Uniform() < 0.3;
    if ((w <= max_side && h <= max_side) || hall || small || along < 2 * min_room_ + wall_) {
      AddRoom(r, false);
      return;
    }
    const int lo = base + min_room_, hi = base + along - min_room_ - wall_;
    const int s = std::clamp(base + int(along * rng_.Uniform(0.3, 0.7)), lo, hi);
    walls_.push_back(MakeWall(r, split_x, s, false));
    Split(Sub(r, split_x, split_x ? r.x0 : r.y0, s), depth + 1);
    Split(Sub(r, split_x, s + wall_, split_x ? r.x1 : r.y1), depth + 1);
  }

  // The part of r between a and b along the split axis.
  static CellRect Sub(const CellRect& r, bool split_x, int a, int b) {
    return split_x ? CellRect{a, r.y0, b, r.y1} : CellRect{r.x0, a, r.x1, b};
  }
  static Wall MakeWall(const CellRect& r, bool split_x, int pos, bool corridor) {
    return split_x ? Wall{true, pos, r.y0, r.y1, corridor} : Wall{false, pos, r.x0, r.x1, corridor};
  }

  // Both sides of the wall are free at position q along it.
  bool OpenBothSides(const Wall& w, int q) const {
    const OccupancyGrid& g = plan_.grid;
    return w.vertical ? g.IsFree(w.pos - 1, q) && g.IsFree(w.pos + wall_, q)
                      : g.IsFree(q, w.pos - 1) && g.IsFree(q, w.pos + wall_);
  }

  // Runs [first, last] of door starts p for which [p - margin, p + width + margin) is open on
  // both sides. Each run is a stretch where the same two rooms face each other.
  std::vector<std::pair<int, int>> DoorRuns(const Wall& w, int width, int margin) const {
    std::vector<std::pair<int, int>> runs;
    int open = 0;  // consecutive open positions ending at q
    for (int q = w.lo; q < w.hi; ++q) {
      open = OpenBothSides(w, q) ? open + 1 : 0;
      if (open < width + 2 * margin) continue;
      const int p = q - width - margin + 1;
      if (!runs.empty() && runs.back().second == p - 1) {
        runs.back().second = p;
      } else {
        runs.push_back({p, p});
      }
    }
    return runs;
  }

  void CutDoor(const Wall& w, int p, int width) {
    Door d;
    d.along_x = !w.vertical;
    d.cells = w.vertical ? CellRect{w.pos, p, w.pos + wall_, p + width}
                         : CellRect{p, w.pos, p + width, w.pos + wall_};
    d.width_m = width * p_.resolution_m;
    Fill(d.cells, Cell::kFree);
    plan_.doors.push_back(d);
  }

  // One doorway per wall (the split tree stays connected), more with some chance.
  void CutDoors(const Wall& w) {
    int width = rng_.Int(door_min_, door_max_);
    std::vector<std::pair<int, int>> runs;
    // Prefer a margin from the wall ends; shrink the door and then the margin when cramped.
    for (int margin : {3, 1, 0}) {
      for (int wd = width; wd >= door_min_ && runs.empty(); --wd) {
        runs = DoorRuns(w, wd, margin);
        if (!runs.empty()) width = wd;
      }
      if (!runs.empty()) break;
    }
    if (runs.empty()) return;  // cannot happen with rooms >= 3 m; Repair() would still catch it
    const size_t main = rng_.Below(runs.size());
    for (size_t i = 0; i < runs.size(); ++i) {
      const double extra = w.beside_corridor ? 0.6 : 0.2;
      if (i != main && rng_.Uniform() >= extra) continue;
      const int wd = i == main ? width : rng_.Int(door_min_, width);
      const int p = rng_.Int(runs[i].first, runs[i].second + (width - wd));
      CutDoor(w, p, wd);
    }
  }

  bool Blocked(const std::vector<uint8_t>& mask, const CellRect& r) const {
    for (int y = r.y0; y < r.y1; ++y)
      for (int x = r.x0; x < r.x1; ++x)
        if (mask[plan_.grid.Index(x, y)]) return true;
    return false;
  }
  void Mark(std::vector<uint8_t>& mask, CellRect r, int grow) const {
    r = CellRect{std::max(0, r.x0 - grow), std::max(0, r.y0 - grow), std::min(n_, r.x1 + grow),
                 std::min(n_, r.y1 + grow)};
    for (int y = r.y0; y < r.y1; ++y)
      for (int x = r.x0; x < r.x1; ++x) mask[plan_.grid.Index(x, y)] = 1;
  }

  // A start for a block of `len` cells in [lo, hi): flush at either end (when allowed, half the
  // time) or at least the gap from both ends; -1 when it does not fit.
  int Place(int lo, int hi, int len, bool flush_ok) {
    if (flush_ok && rng_.Uniform() < 0.5) return End(lo, hi, len);
    const int a = lo + furniture_gap_, b = hi - furniture_gap_ - len;
    return a <= b ? rng_.Int(a, b) : -1;
  }
  int End(int lo, int hi, int len) { return rng_.Uniform() < 0.5 ? lo : hi - len; }

  void Furnish(const CellRect& room) {
    if (keepout_.empty()) {
      // Doorways (both sides) are kept clear of furniture.
      keepout_.assign(plan_.grid.size(), 0);
      for (const Door& d : plan_.doors) Mark(keepout_, d.cells, door_keepout_);
    }
    const double area_m2 = room.width() * room.height() * p_.resolution_m * p_.resolution_m;
    const int count = rng_.Int(0, std::min(4, 1 + int(area_m2 / 12.0)));
    for (int k = 0; k < count; ++k) {
      for (int attempt = 0; attempt < 30; ++attempt) {
        const int bw =
            rng_.Int(Cells(0.4), std::max(Cells(0.4), std::min(Cells(1.5), room.width() / 3)));
        const int bh =
            rng_.Int(Cells(0.4), std::max(Cells(0.4), std::min(Cells(1.5), room.height() / 3)));
        // Against a wall (60 %): flush on one axis, free or in a corner on the other.
        const bool against = rng_.Uniform() < 0.6;
        const bool flush_x = rng_.Uniform() < 0.5;
        const int x =
            against && flush_x ? End(room.x0, room.x1, bw) : Place(room.x0, room.x1, bw, against);
        const int y =
            against && !flush_x ? End(room.y0, room.y1, bh) : Place(room.y0, room.y1, bh, against);
        if (x < 0 || y < 0) continue;
        const CellRect block{x, y, x + bw, y + bh};
        if (Blocked(keepout_, block)) continue;
        Fill(block, Cell::kOccupied);
        Mark(keepout_, block, furniture_gap_);
        plan_.furniture.push_back(block);
        break;
      }
    }
  }

  // Verify the inflated free space is one 4-connected component; remove the latest furniture
  // until it is. As a last resort (never seen) free cells off the main component are walled.
  void Repair() {
    OccupancyGrid& g = plan_.grid;
    while (true) {
      const std::vector<uint8_t> inflated = InflatedFreeMask(g, p_.check_inflation_m);
      if (ConnectedComponents(n_, n_, inflated).count() <= 1 || plan_.furniture.empty()) break;
      Fill(plan_.furniture.back(), Cell::kFree);
      plan_.furniture.pop_back();
      ++plan_.furniture_removed;
    }
    std::vector<uint8_t> free(g.size());
    for (int i = 0; i < g.size(); ++i) free[i] = g.at(i) == Cell::kFree;
    const Components c = ConnectedComponents(n_, n_, free);
    if (c.count() <= 1) return;
    const int keep = c.largest();
    for (int i = 0; i < g.size(); ++i)
      if (c.labels[i] >= 0 && c.labels[i] != keep) g.mutable_cells()[i] = Cell::kOccupied;
  }

  FloorPlanParams p_;
  Rng rng_;
  int n_ = 0, wall_ = 2, min_room_ = 30, door_min_ = 8, door_max_ = 15;
  int furniture_gap_ = 8, door_keepout_ = 10;
  std::vector<Wall> walls_;
  std::vector<uint8_t> keepout_;
  FloorPlan plan_;
};

}  // namespace

FloorPlan GenerateFloorPlanDetailed(const FloorPlanParams& params) {
  return Builder(params).Build();
}

OccupancyGrid GenerateFloorPlan(const FloorPlanParams& params) {
  return GenerateFloorPlanDetailed(params).grid;
}

FloorPlanParams ParseProcSpec(const std::string& spec) {
  const std::string usage = "expected proc:<seed>[:<size_m>], e.g. proc:7 or proc:7:30";
  if (spec.rfind("proc:", 0) != 0) throw InputError(spec, "not a generated map; " + usage);
  const std::string rest = spec.substr(5);
  const size_t colon = rest.find(':');
  const std::string seed_text = rest.substr(0, colon);
  const bool digits = !seed_text.empty() && seed_text.size() <= 20 &&
                      std::all_of(seed_text.begin(), seed_text.end(),
                                  [](unsigned char c) { return std::isdigit(c); });
  errno = 0;
  const unsigned long long seed = digits ? std::strtoull(seed_text.c_str(), nullptr, 10) : 0;
  if (!digits || errno == ERANGE)
    throw InputError(spec, "the seed '" + seed_text + "' is not an integer in [0, 2^64); " + usage);
  FloorPlanParams p;
  p.seed = seed;
  if (colon != std::string::npos) {
    const std::string size_text = rest.substr(colon + 1);
    char* end = nullptr;
    const double size = std::strtod(size_text.c_str(), &end);
    if (size_text.empty() || end != size_text.c_str() + size_text.size() || !std::isfinite(size))
      throw InputError(spec, "the size '" + size_text + "' is not a number; " + usage);
    if (size < kFloorPlanMinSizeM || size > kFloorPlanMaxSizeM)
      throw InputError(spec, "the size " + size_text + " m is outside [8, 200] m");
    p.size_m = size;
  }
  return p;
}

}  // namespace socnav
