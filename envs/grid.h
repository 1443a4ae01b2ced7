#pragma once
// The occupancy grid: the immutable world model every other part reads.
//
// Cells are indexed (cx, cy) with cx along world +x and cy along world +y, stored row-major
// (index = cy * width + cx). Cell (cx, cy) covers [origin.x + cx*res, origin.x + (cx+1)*res) in x,
// likewise in y; its centre is half a cell in. Loaders do any flipping needed to get there
// (iGibson: image rows follow +y, no flip; ROS map_server: image row 0 is the top, flipped).
#include <cstdint>
#include <string>
#include <vector>

namespace socnav {

enum class Cell : uint8_t { kFree = 0, kOccupied = 1, kUnknown = 2 };

struct MapOrigin {
  double x = 0, y = 0, yaw = 0;  // world pose of the lower-left corner of cell (0, 0); yaw unused
};

class OccupancyGrid {
 public:
  OccupancyGrid() = default;
  OccupancyGrid(int width, int height, double resolution_m, MapOrigin origin,
                Cell fill = Cell::kOccupied);

  int width() const { return width_; }
  int height() const { return height_; }
  int size() const { return width_ * height_; }
  double resolution() const { return resolution_m_; }
  const MapOrigin& origin() const { return origin_; }

  bool InBounds(int cx, int cy) const { return cx >= 0 && cy >= 0 && cx < width_ && cy < height_; }
  int Index(int cx, int cy) const { return cy * width_ + cx; }
  Cell at(int cx, int cy) const { return cells_[Index(cx, cy)]; }
  Cell at(int index) const { return cells_[index]; }
  void set(int cx, int cy, Cell c) { cells_[Index(cx, cy)] = c; }
  bool IsFree(int cx, int cy) const { return InBounds(cx, cy) && at(cx, cy) == Cell::kFree; }

  // World coordinates of a cell's centre.
  double CellCenterX(int cx) const { return origin_.x + (cx + 0.5) * resolution_m_; }
  double CellCenterY(int cy) const { return origin_.y + (cy + 0.5) * resolution_m_; }
  // The cell containing a world point (floor); false when outside the grid.
  bool WorldToCell(double x, double y, int* cx, int* cy) const;
  // True when the point lies in a free cell (outside the grid counts as not free).
  bool IsFreeAt(double x, double y) const;

  const std::vector<Cell>& cells() const { return cells_; }
  std::vector<Cell>& mutable_cells() { return cells_; }

  int Count(Cell c) const;

  // Where the map came from (a path, a scene name, "proc:7:30"), for messages and records.
  std::string name;

 private:
  int width_ = 0, height_ = 0;
  double resolution_m_ = 0.1;
  MapOrigin origin_;
  std::vector<Cell> cells_;
};

}  // namespace socnav
