#include "envs/astar.h"

#include <cmath>
#include <cstdlib>

namespace socnav {
namespace {

constexpr float kSqrt2 = 1.41421356237f;

// Neighbour order: the four straight moves first, then the diagonals (k >= 4).
constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
constexpr float kLen[8] = {1, 1, 1, 1, kSqrt2, kSqrt2, kSqrt2, kSqrt2};

}  // namespace

CostGrid CostGrid::FromMask(int width, int height, const std::vector<uint8_t>& free_mask) {
  CostGrid grid;
  grid.width = width;
  grid.height = height;
  grid.cost.resize(size_t(width) * height);
  for (size_t i = 0; i < grid.cost.size(); ++i) grid.cost[i] = free_mask[i] ? 1.0f : kBlocked;
  return grid;
}

Connectivity ParseConnectivity(const std::string& text) {
  return text == "4" ? Connectivity::kFour : Connectivity::kEight;
}

void AStarPlanner::Reserve(int32_t cells) {
  if (int32_t(nodes_.size()) < cells) {
    // Fresh nodes carry gen 0, which no live generation uses.
    nodes_.assign(size_t(cells), Node{0.0f, -1, 0, -1});
    heap_.resize(size_t(cells));
  }
}

void AStarPlanner::Plan(const CostGrid& grid, int32_t start, int32_t goal, GridPath* out) {
  out->found = false;
  out->cost = 0;
  out->length_cells = 0;
  out->cells.clear();
  out->expansions = 0;
  if (!grid.Passable(start) || !grid.Passable(goal)) return;

  const int w = grid.width, h = grid.height;
  Reserve(w * h);
  if (++generation_ == 0) {
    // Wrapped: old stamps could alias the new generation, so clear them once.
    for (Node& n : nodes_) n.gen = 0;
    generation_ = 1;
  }
  const uint32_t gen = generation_;
  const bool eight = connectivity_ == Connectivity::kEight;
  const int num_moves = eight ? 8 : 4;
  int32_t offset[8];
  for (int k = 0; k < 8; ++k) offset[k] = kDy[k] * w + kDx[k];
  const float* cost = grid.cost.data();
  Node* nodes = nodes_.data();
  HeapEntry* heap = heap_.data();
  const int gx = goal % w, gy = goal / w;

  // Octile (8-connected) or Manhattan (4-connected) distance to the goal: admissible and
  // consistent because every cell cost is >= 1.
  auto heuristic = [&](int cx, int cy) -> float {
    const int dx = std::abs(cx - gx), dy = std::abs(cy - gy);
    if (!eight) return float(dx + dy);
    const int lo = dx < dy ? dx : dy, hi = dx < dy ? dy : dx;
    return float(hi) + (kSqrt2 - 1.0f) * float(lo);
  };
  // Heap order: smaller f first; among equal f, smaller h (closer to the goal) first.
  auto less = [](const HeapEntry& a, const HeapEntry& b) {
    return a.f < b.f || (a.f == b.f && a.h < b.h);
  };
  auto sift_up = [&](int32_t i) {
    const HeapEntry e = heap[i];
    while (i > 0) {
      const int32_t p = (i - 1) >> 1;
      if (!less(e, heap[p])) break;
      heap[i] = heap[p];
      nodes[heap[i].cell].heap_pos = i;
      i = p;
    }
    heap[i] = e;
    nodes[e.cell].heap_pos = i;
  };
  auto sift_down = [&](int32_t i) {
    const HeapEntry e = heap[i];
    const int32_t n = heap_size_;
    for (;;) {
      int32_t c = 2 * i + 1;
      if (c >= n) break;
      if (c + 1 < n && less(heap[c + 1], heap[c])) ++c;
      if (!less(heap[c], e)) break;
      heap[i] = heap[c];
      nodes[heap[i].cell].heap_pos = i;
      i = c;
    }
    heap[i] = e;
    nodes[e.cell].heap_pos = i;
  };

  // Seed the open list with the start.
  heap_size_ = 0;
  {
    const float h0 = heuristic(start % w, start / w);
    nodes[start] = Node{0.0f, -1, gen, 0};
    heap[heap_size_++] = HeapEntry{h0, h0, start};
  }

  int64_t expansions = 0;
  bool found = false;
  while (heap_size_ > 0) {
    // Pop the best open cell and close it.
    const int32_t cell = heap[0].cell;
    if (--heap_size_ > 0) {
      heap[0] = heap[heap_size_];
      sift_down(0);
    }
    nodes[cell].heap_pos = -1;
    ++expansions;
    if (cell == goal) {
      found = true;
      break;
    }
    const int cx = cell % w, cy = cell / w;
    // Only border cells need bounds checks on their neighbours.
    const bool border = cx == 0 || cy == 0 || cx == w - 1 || cy == h - 1;
    const float g = nodes[cell].g;
    const float c0 = cost[cell];
    for (int k = 0; k < num_moves; ++k) {
      const int nx = cx + kDx[k], ny = cy + kDy[k];
      if (border && (nx < 0 || ny < 0 || nx >= w || ny >= h)) continue;
      const int32_t nb = cell + offset[k];
      const float cn = cost[nb];
      if (!(cn < CostGrid::kBlocked)) continue;
      // Corner rule: no diagonal between two blocked cells touching at the corner.
      if (k >= 4 && !(cost[cell + kDx[k]] < CostGrid::kBlocked) &&
          !(cost[cell + offset[2 + (kDy[k] < 0)]] < CostGrid::kBlocked))
        continue;
      const float ng = g + kLen[k] * 0.5f * (c0 + cn);
      Node& node = nodes[nb];
      if (node.gen != gen) {
        const float hn = heuristic(nx, ny);
        node = Node{ng, cell, gen, heap_size_};
        heap[heap_size_] = HeapEntry{ng + hn, hn, nb};
        sift_up(heap_size_++);
      } else if (node.heap_pos >= 0 && ng < node.g) {
        // Still open and improved: decrease its key in place.
        node.g = ng;
        node.parent = cell;
        HeapEntry& e = heap[node.heap_pos];
        e.f = ng + e.h;
        sift_up(node.heap_pos);
      }
      // A closed cell is final: the heuristic is consistent.
    }
  }
  out->expansions = expansions;
  if (!found) return;

  // Walk the parents back from the goal, filling the path in place from its end.
  int32_t count = 0;
  for (int32_t c = goal; c >= 0; c = nodes[c].parent) ++count;
  out->cells.resize(size_t(count));
  double total_cost = 0, length = 0;
  int32_t i = count - 1;
  for (int32_t c = goal; c >= 0; c = nodes[c].parent) {
    out->cells[size_t(i--)] = c;
    const int32_t p = nodes[c].parent;
    if (p < 0) break;
    // Recompute the move cost in double so `cost` matches the returned path exactly.
    const bool diagonal = (p % w != c % w) && (p / w != c / w);
    const double step = diagonal ? 1.4142135623730951 : 1.0;
    length += step;
    total_cost += step * 0.5 * (double(cost[p]) + double(cost[c]));
  }
  out->found = true;
  out->cost = total_cost;
  out->length_cells = length;
}

void PathWaypoints(const OccupancyGrid& grid, const GridPath& path, double spacing_m, Waypoint goal,
                   std::vector<Waypoint>* out) {
  out->clear();
  if (!path.found || path.cells.empty()) return;
  const int w = grid.width();
  const size_t n = path.cells.size();
  auto vertex = [&](size_t i) -> Waypoint {
    if (i + 1 == n) return goal;
    const int32_t c = path.cells[i];
    return Waypoint{grid.CellCenterX(c % w), grid.CellCenterY(c / w)};
  };
  // Walk the polyline; emit a point each time the arc length passes k * spacing. The tolerance
  // keeps a point that lands on the goal (up to rounding) from duplicating it.
  constexpr double kEps = 1e-9;
  Waypoint prev = vertex(0);
  double s = 0;
  int k = 1;
  for (size_t i = 1; i < n; ++i) {
    const Waypoint cur = vertex(i);
    const double seg = std::hypot(cur.x - prev.x, cur.y - prev.y);
    while (k * spacing_m < s + seg - kEps) {
      const double t = (k * spacing_m - s) / seg;
      out->push_back(Waypoint{prev.x + t * (cur.x - prev.x), prev.y + t * (cur.y - prev.y)});
      ++k;
    }
    s += seg;
    prev = cur;
  }
  out->push_back(goal);
}

std::vector<Waypoint> PathWaypoints(const OccupancyGrid& grid, const GridPath& path,
                                    double spacing_m, Waypoint goal) {
  std::vector<Waypoint> out;
  PathWaypoints(grid, path, spacing_m, goal, &out);
  return out;
}

}  // namespace socnav
