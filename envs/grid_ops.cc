#include "envs/grid_ops.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace socnav {
namespace {

// One dimension of the Felzenszwalb-Huttenlocher squared distance transform: d[q] = min over p of
// (q - p)^2 + f[p], the lower envelope of parabolas rooted at the finite f[p]. Infinite f[p] (no
// source yet) are left out of the envelope rather than carried as a huge finite value, so the
// result is exact and stays infinite where no source exists. `v` and `z` are scratch (n, n + 1).
void SquaredDistance1D(const double* f, int n, double* d, int* v, double* z) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[q] == kInf) continue;
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -kInf;
      z[1] = kInf;
      continue;
    }
    // Drop parabolas hidden by the new one; z[0] = -inf stops the loop at the first.
    double s;
    while (true) {
      const int p = v[k];
      s = ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * (q - p));
      if (s > z[k]) break;
      --k;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kInf;
  }
  if (k < 0) {
    std::fill(d, d + n, kInf);
    return;
  }
  int j = 0;
  for (int q = 0; q < n; ++q) {
    while (z[j + 1] < q) ++j;
    const double dq = q - v[j];
    d[q] = dq * dq + f[v[j]];
  }
}

// Per cell, the distance in cells to the nearest source in its own column, found by a sweep
// each way; `cap` where there is none within cap - 1.
std::vector<int> ColumnSourceDistances(int width, int height, const std::vector<uint8_t>& is_source,
                                       int cap) {
  std::vector<int> col(size_t(width) * height, cap), last(size_t(width), -1);
  for (int cy = 0; cy < height; ++cy)
    for (int cx = 0; cx < width; ++cx) {
      const size_t i = size_t(cy) * width + cx;
      if (is_source[i]) last[size_t(cx)] = cy;
      if (last[size_t(cx)] >= 0) col[i] = std::min(cap, cy - last[size_t(cx)]);
    }
  std::fill(last.begin(), last.end(), -1);
  for (int cy = height - 1; cy >= 0; --cy)
    for (int cx = 0; cx < width; ++cx) {
      const size_t i = size_t(cy) * width + cx;
      if (is_source[i]) last[size_t(cx)] = cy;
      if (last[size_t(cx)] >= 0) col[i] = std::min(col[i], last[size_t(cx)] - cy);
    }
  return col;
}

}  // namespace

std::vector<double> SquaredDistanceTransformCells(int width, int height,
                                                  const std::vector<uint8_t>& is_source) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const size_t n = size_t(width) * height;
  std::vector<double> out(n, kInf);
  if (n == 0) return out;
  const int longest = std::max(width, height);
  std::vector<double> f(longest), z(longest + 1);
  std::vector<int> v(longest);
  // Columns first (along y): over a 0/inf column the lower envelope is the squared distance
  // to the nearest source in the column (exact, as the general pass would give).
  const std::vector<int> col = ColumnSourceDistances(width, height, is_source, height);
  for (size_t i = 0; i < n; ++i)
    if (col[i] < height) out[i] = double(col[i]) * col[i];
  // Then rows (along x) over the column result.
  for (int cy = 0; cy < height; ++cy) {
    double* row = out.data() + size_t(cy) * width;
    std::copy(row, row + width, f.begin());
    SquaredDistance1D(f.data(), width, row, v.data(), z.data());
  }
  return out;
}

std::vector<uint8_t> NearSource(int width, int height, const std::vector<uint8_t>& is_source,
                                double limit_sq) {
  const size_t n = size_t(width) * height;
  std::vector<uint8_t> near(n, 0);
  if (n == 0 || !(limit_sq >= 0)) return near;
  // reach: the largest whole dy with dy^2 <= limit_sq; half[dy]: the widest |dx| with
  // dx^2 + dy^2 <= limit_sq (both exactly, whatever sqrt rounds to).
  auto widest = [&](double room) {
    int k = int(std::floor(std::sqrt(room)));
    while (k > 0 && double(k) * k > room) --k;
    while (double(k + 1) * (k + 1) <= room) ++k;
    return k;
  };
  const int reach = widest(limit_sq);
  std::vector<int> half(size_t(reach) + 1);
  for (int dy = 0; dy <= reach; ++dy) half[size_t(dy)] = widest(limit_sq - double(dy) * dy);
  const std::vector<int> col = ColumnSourceDistances(width, height, is_source, reach + 1);
  // Along each row, a column point dy <= reach away covers the span of x within half[dy] of it.
  std::vector<int> cover(size_t(width) + 1);
  for (int cy = 0; cy < height; ++cy) {
    std::fill(cover.begin(), cover.end(), 0);
    const int* c = col.data() + size_t(cy) * width;
    for (int cx = 0; cx < width; ++cx) {
      if (c[cx] > reach) continue;
      const int h = half[size_t(c[cx])];
      ++cover[size_t(std::max(0, cx - h))];
      --cover[size_t(std::min(width, cx + h + 1))];
    }
    uint8_t* out = near.data() + size_t(cy) * width;
    int open = 0;
    for (int cx = 0; cx < width; ++cx) {
      open += cover[size_t(cx)];
      out[cx] = open > 0;
    }
  }
  return near;
}

std::vector<float> DistanceTransformCells(int width, int height,
                                          const std::vector<uint8_t>& is_source) {
  const std::vector<double> d2 = SquaredDistanceTransformCells(width, height, is_source);
  std::vector<float> out(d2.size());
  for (size_t i = 0; i < d2.size(); ++i) out[i] = float(std::sqrt(d2[i]));
  return out;
}

namespace {

std::vector<uint8_t> NonFreeMask(const OccupancyGrid& grid) {
  std::vector<uint8_t> mask(grid.size());
  for (int i = 0; i < grid.size(); ++i) mask[i] = grid.at(i) != Cell::kFree;
  return mask;
}

}  // namespace

std::vector<float> ObstacleDistanceM(const OccupancyGrid& grid) {
  std::vector<float> d = DistanceTransformCells(grid.width(), grid.height(), NonFreeMask(grid));
  for (float& x : d) x *= float(grid.resolution());
  return d;
}

double InflationRadiusSquaredCells(double radius_m, double resolution_m) {
  // 0.25 / 0.1 is 2.4999999999999996 in floating point: the epsilon keeps a radius that is a
  // whole number of cells (or half cells) inclusive, as the benchmark's 21-cell disc needs.
  const double r = radius_m / resolution_m + 1e-6;
  return r * r;
}

std::vector<uint8_t> InflatedFreeMask(const OccupancyGrid& grid, double radius_m) {
  std::vector<uint8_t> free(grid.size());
  for (int i = 0; i < grid.size(); ++i) free[i] = grid.at(i) == Cell::kFree;
  if (radius_m <= 0) return free;
  const std::vector<uint8_t> near =
      NearSource(grid.width(), grid.height(), NonFreeMask(grid),
                 InflationRadiusSquaredCells(radius_m, grid.resolution()));
  for (int i = 0; i < grid.size(); ++i) free[i] = free[i] && !near[i];
  return free;
}

int Components::largest() const {
  if (sizes.empty()) return -1;
  return int(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
}

int Components::largest_size() const {
  const int id = largest();
  return id < 0 ? 0 : sizes[id];
}

namespace {

// Breadth-first flood fill from `seed` over mask != 0 with labels[] == -1, writing `label`.
// Returns the number of cells filled. `queue` is scratch of at least width * height entries.
int32_t Flood(int width, int height, const std::vector<uint8_t>& mask, bool eight_connected,
              int32_t seed, int32_t label, std::vector<int32_t>& labels,
              std::vector<int32_t>& queue) {
  size_t head = 0, tail = 0;
  queue[tail++] = seed;
  labels[seed] = label;
  auto visit = [&](int32_t j) {
    if (!mask[size_t(j)] || labels[size_t(j)] != -1) return;
    labels[size_t(j)] = label;
    queue[tail++] = j;
  };
  if (!eight_connected) {
    // The common case (free space for planning), without the 3x3 loop.
    while (head < tail) {
      const int32_t i = queue[head++];
      const int cy = i / width, cx = i - cy * width;
      if (cx > 0) visit(i - 1);
      if (cx + 1 < width) visit(i + 1);
      if (cy > 0) visit(i - width);
      if (cy + 1 < height) visit(i + width);
    }
    return int32_t(tail);
  }
  while (head < tail) {
    const int32_t i = queue[head++];
    const int cx = i % width, cy = i / width;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if ((dx == 0 && dy == 0) || (!eight_connected && dx != 0 && dy != 0)) continue;
        const int nx = cx + dx, ny = cy + dy;
        if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
        const int32_t j = ny * width + nx;
        if (!mask[j] || labels[j] != -1) continue;
        labels[j] = label;
        queue[tail++] = j;
      }
    }
  }
  return int32_t(tail);
}

}  // namespace

Components ConnectedComponents(int width, int height, const std::vector<uint8_t>& mask,
                               bool eight_connected) {
  Components out;
  const int32_t n = width * height;
  out.labels.assign(n, -1);
  std::vector<int32_t> queue(n);
  // Ids follow the row-major order of each component's first cell, so they are deterministic.
  for (int32_t i = 0; i < n; ++i) {
    if (!mask[i] || out.labels[i] != -1) continue;
    out.sizes.push_back(
        Flood(width, height, mask, eight_connected, i, out.count(), out.labels, queue));
  }
  return out;
}

std::vector<uint8_t> Reachable(int width, int height, const std::vector<uint8_t>& mask, int cx,
                               int cy) {
  std::vector<uint8_t> out(size_t(width) * height, 0);
  if (cx < 0 || cy < 0 || cx >= width || cy >= height || !mask[size_t(cy) * width + cx]) return out;
  std::vector<int32_t> labels(out.size(), -1), queue(out.size());
  Flood(width, height, mask, false, cy * width + cx, 0, labels, queue);
  for (size_t i = 0; i < out.size(); ++i) out[i] = labels[i] == 0;
  return out;
}

}  // namespace socnav
