#pragma once
// Pictures of maps, paths and episodes as RGB images (PNG through core/image.h).
//
// A Canvas covers a grid's world frame at a whole number of pixels per cell, world +y up in the
// picture (image row 0 is the top of the map). Drawing takes world coordinates in metres; sizes
// are in metres (Disc radius) or pixels (line widths, markers) as named.
//
//   Canvas canvas(grid);                         // 4 px per cell, or fewer for big maps
//   canvas.DrawMap(grid, &inflated_free);        // free / inflated band / occupied / unknown
//   canvas.Polyline(path, colors::kPath, 2);
//   canvas.Arrow(x, y, yaw, 0.6, colors::kStart, 2);
//   canvas.Save("episode.png");
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"
#include "envs/grid.h"

namespace socnav {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};

namespace colors {
inline constexpr Rgb kFree{255, 255, 255};
inline constexpr Rgb kInflated{250, 214, 165};  // free, but within the inflation radius
inline constexpr Rgb kOccupied{45, 45, 50};
inline constexpr Rgb kUnknown{150, 160, 175};
inline constexpr Rgb kBeliefUnknown{95, 100, 115};  // a cell the robot has not seen (a tint)
inline constexpr Rgb kBeliefWall{40, 90, 200};      // a wall the robot has seen
inline constexpr Rgb kPath{40, 100, 220};
inline constexpr Rgb kWaypoint{10, 50, 150};
inline constexpr Rgb kStart{20, 160, 60};
inline constexpr Rgb kGoal{215, 30, 40};
// Pedestrians in magenta: nothing else in a picture (the inflation band is pale orange) is near it.
inline constexpr Rgb kPedestrian{205, 20, 150};
// The planner picture (`maps render --planner`).
inline constexpr Rgb kRobot{30, 90, 220};
inline constexpr Rgb kRobotHeading{10, 30, 110};
inline constexpr Rgb kFieldOfView{90, 150, 255};
inline constexpr Rgb kHiddenPedestrian{165, 165, 170};
inline constexpr Rgb kGroup{240, 150, 40};  // the line joining a group's members
inline constexpr Rgb kOutline{40, 30, 20};
inline constexpr Rgb kOldPath{110, 110, 120};
inline constexpr Rgb kNewPath{0, 150, 70};
inline constexpr Rgb kCostLow{235, 205, 250};  // heat ramp of soft costs, low to high
inline constexpr Rgb kCostHigh{125, 35, 185};
inline constexpr Rgb kLethal{55, 0, 75};  // cells a planner may not enter
// Animated episodes (engine/episode_render.h).
inline constexpr Rgb kRayHit{0, 170, 200};
inline constexpr Rgb kCollision{230, 0, 0};
inline constexpr Rgb kText{20, 20, 30};
}  // namespace colors

// The colour a fraction t in [0, 1] of the way from a to b.
Rgb Mix(Rgb a, Rgb b, double t);

struct WorldPoint {
  double x = 0, y = 0;
};

enum class MarkerShape { kCross, kSquare, kDiamond };

// A rectangle of grid cells: x0 <= cx < x0 + width, y0 <= cy < y0 + height.
struct CellWindow {
  int x0 = 0, y0 = 0, width = 0, height = 0;
};

class Canvas {
 public:
  // px_per_cell 0: 4, reduced for large maps so the picture stays under about 2000 px a side.
  explicit Canvas(const OccupancyGrid& grid, int px_per_cell = 0, Rgb background = colors::kFree);
  // Only `window` of the grid (clipped to it; a close-up), same frame and drawing calls.
  // px_per_cell 0: up to 16, so the picture is about 1000 px a side.
  Canvas(const OccupancyGrid& grid, CellWindow window, int px_per_cell = 0,
         Rgb background = colors::kFree);

  int px_per_cell() const { return scale_; }
  const Image& image() const { return image_; }

  // Continuous pixel coordinates of a world point (x to the right, y down the rows).
  double PixelX(double x) const;
  double PixelY(double y) const;

  // The map: free, occupied, unknown; with `inflated_free` (1 = free after inflation, as from
  // InflatedFreeMask) free cells outside it are drawn in the inflated-band colour.
  void DrawMap(const OccupancyGrid& grid, const std::vector<uint8_t>* inflated_free = nullptr);
  // Blends a cell with `color` (alpha 1: replaces it), e.g. for costmaps.
  void FillCell(int cx, int cy, Rgb color, double alpha = 1.0);
  // Copies a cell's pixels from `from`, a canvas of the same grid, window and scale.
  void CopyCell(const Canvas& from, int cx, int cy);

  void Disc(double x, double y, double radius_m, Rgb color, double alpha = 1.0);
  void Ring(double x, double y, double radius_m, Rgb color, double width_px = 1.5);
  // A filled circular sector with apex (x, y), centred on `yaw`, `angle_rad` wide (a sensor's
  // field of view; 2 pi or more: the full disc).
  void Wedge(double x, double y, double yaw, double angle_rad, double radius_m, Rgb color,
             double alpha = 1.0);
  void Line(double x0, double y0, double x1, double y1, Rgb color, double width_px = 1.5);
  void Polyline(const std::vector<WorldPoint>& points, Rgb color, double width_px = 1.5);
  // An arrow from (x, y) along `yaw` (from +x toward +y), `length_m` long.
  void Arrow(double x, double y, double yaw, double length_m, Rgb color, double width_px = 2.0);
  void Marker(double x, double y, MarkerShape shape, double size_px, Rgb color);
  // Text in the 5 x 7 font of engine/font.h at pixel (px, py) (its top-left corner), each font
  // pixel `scale` pixels wide, on a box of `box` colour when given.
  void Text(int px, int py, const std::string& text, Rgb color, int scale = 2,
            const Rgb* box = nullptr);

  void Save(const std::filesystem::path& path) const;

 private:
  // Blends every pixel whose centre (px + 0.5, py + 0.5) passes `inside` in the box.
  template <class Inside>
  void Shade(double px0, double py0, double px1, double py1, Rgb color, double alpha,
             Inside inside);
  void Blend(int px, int py, Rgb color, double alpha);
  void Segment(double ax, double ay, double bx, double by, Rgb color, double width_px);

  double origin_x_, origin_y_, resolution_;  // origin: the window's lower-left corner
  int cell_x0_ = 0, cell_y0_ = 0;            // the window's first cell in the grid
  int grid_width_, grid_height_;             // the window's size in cells
  int scale_;
  Image image_;
};

}  // namespace socnav
