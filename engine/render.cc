#include "engine/render.h"

#include <algorithm>
#include <cmath>

#include "engine/font.h"

namespace socnav {

Rgb Mix(Rgb a, Rgb b, double t) {
  t = std::clamp(t, 0.0, 1.0);
  auto mix = [t](uint8_t u, uint8_t v) { return uint8_t(std::lround(u + (v - u) * t)); };
  return {mix(a.r, b.r), mix(a.g, b.g), mix(a.b, b.b)};
}

Canvas::Canvas(const OccupancyGrid& grid, int px_per_cell, Rgb background)
    : origin_x_(grid.origin().x),
      origin_y_(grid.origin().y),
      resolution_(grid.resolution()),
      grid_width_(grid.width()),
      grid_height_(grid.height()) {
  const int side = std::max({1, grid.width(), grid.height()});
  scale_ = px_per_cell > 0 ? px_per_cell : std::clamp(2000 / side, 1, 4);
  image_.width = grid.width() * scale_;
  image_.height = grid.height() * scale_;
  image_.channels = 3;
  image_.pixels.resize(size_t(image_.width) * image_.height * 3);
  for (size_t i = 0; i < image_.pixels.size(); i += 3) {
    image_.pixels[i] = background.r;
    image_.pixels[i + 1] = background.g;
    image_.pixels[i + 2] = background.b;
  }
}

Canvas::Canvas(const OccupancyGrid& grid, CellWindow window, int px_per_cell, Rgb background)
    : Canvas(grid, 1, background) {
  const int x0 = std::clamp(window.x0, 0, grid.width());
  const int y0 = std::clamp(window.y0, 0, grid.height());
  const int x1 = std::clamp(window.x0 + window.width, x0, grid.width());
  const int y1 = std::clamp(window.y0 + window.height, y0, grid.height());
  cell_x0_ = x0;
  cell_y0_ = y0;
  grid_width_ = x1 - x0;
  grid_height_ = y1 - y0;
  origin_x_ = grid.origin().x + x0 * resolution_;
  origin_y_ = grid.origin().y + y0 * resolution_;
  const int side = std::max({1, grid_width_, grid_height_});
  scale_ = px_per_cell > 0 ? px_per_cell : std::clamp(1000 / side, 1, 16);
  image_.width = grid_width_ * scale_;
  image_.height = grid_height_ * scale_;
  image_.pixels.assign(size_t(image_.width) * image_.height * 3, 0);
  for (size_t i = 0; i < image_.pixels.size(); i += 3) {
    image_.pixels[i] = background.r;
    image_.pixels[i + 1] = background.g;
    image_.pixels[i + 2] = background.b;
  }
}

double Canvas::PixelX(double x) const { return (x - origin_x_) / resolution_ * scale_; }
double Canvas::PixelY(double y) const {
  return (grid_height_ - (y - origin_y_) / resolution_) * scale_;
}

void Canvas::Blend(int px, int py, Rgb color, double alpha) {
  if (px < 0 || py < 0 || px >= image_.width || py >= image_.height) return;
  uint8_t* p = &image_.at(py, px, 0);
  if (alpha >= 1.0) {
    p[0] = color.r;
    p[1] = color.g;
    p[2] = color.b;
    return;
  }
  // In 1/256 steps with integers: rounding a double per channel cost most of a frame.
  const int a = int(std::max(0.0, alpha) * 256 + 0.5), b = 256 - a;
  p[0] = uint8_t((p[0] * b + color.r * a + 128) >> 8);
  p[1] = uint8_t((p[1] * b + color.g * a + 128) >> 8);
  p[2] = uint8_t((p[2] * b + color.b * a + 128) >> 8);
}

template <class Inside>
void Canvas::Shade(double px0, double py0, double px1, double py1, Rgb color, double alpha,
                   Inside inside) {
  const int x0 = std::max(0, int(std::floor(px0))),
            x1 = std::min(image_.width - 1, int(std::ceil(px1)));
  const int y0 = std::max(0, int(std::floor(py0))),
            y1 = std::min(image_.height - 1, int(std::ceil(py1)));
  for (int py = y0; py <= y1; ++py)
    for (int px = x0; px <= x1; ++px)
      if (inside(px + 0.5, py + 0.5)) Blend(px, py, color, alpha);
}

void Canvas::FillCell(int cx, int cy, Rgb color, double alpha) {
  cx -= cell_x0_;
  cy -= cell_y0_;
  if (cx < 0 || cy < 0 || cx >= grid_width_ || cy >= grid_height_) return;
  const int row0 = (grid_height_ - 1 - cy) * scale_, col0 = cx * scale_;
  for (int r = 0; r < scale_; ++r)
    for (int c = 0; c < scale_; ++c) Blend(col0 + c, row0 + r, color, alpha);
}

void Canvas::CopyCell(const Canvas& from, int cx, int cy) {
  cx -= cell_x0_;
  cy -= cell_y0_;
  if (cx < 0 || cy < 0 || cx >= grid_width_ || cy >= grid_height_) return;
  const int row0 = (grid_height_ - 1 - cy) * scale_, col0 = cx * scale_;
  for (int r = row0; r < std::min(row0 + scale_, image_.height); ++r)
    for (int c = col0; c < std::min(col0 + scale_, image_.width); ++c)
      for (int k = 0; k < 3; ++k) image_.at(r, c, k) = from.image_.at(r, c, k);
}

void Canvas::DrawMap(const OccupancyGrid& grid, const std::vector<uint8_t>* inflated_free) {
  for (int cy = 0; cy < grid.height(); ++cy) {
    for (int cx = 0; cx < grid.width(); ++cx) {
      const int i = grid.Index(cx, cy);
      Rgb color = colors::kFree;
      switch (grid.at(i)) {
        case Cell::kFree:
          if (inflated_free && !(*inflated_free)[i]) color = colors::kInflated;
          break;
        case Cell::kOccupied:
          color = colors::kOccupied;
          break;
        case Cell::kUnknown:
          color = colors::kUnknown;
          break;
      }
      FillCell(cx, cy, color);
    }
  }
}

void Canvas::Disc(double x, double y, double radius_m, Rgb color, double alpha) {
  const double cx = PixelX(x), cy = PixelY(y);
  // At least one pixel across, so a tiny disc still shows.
  const double r = std::max(0.75, radius_m / resolution_ * scale_);
  Shade(cx - r, cy - r, cx + r, cy + r, color, alpha, [&](double px, double py) {
    return (px - cx) * (px - cx) + (py - cy) * (py - cy) <= r * r;
  });
}

void Canvas::Ring(double x, double y, double radius_m, Rgb color, double width_px) {
  const double cx = PixelX(x), cy = PixelY(y);
  const double r = radius_m / resolution_ * scale_, half = std::max(0.5, width_px / 2);
  // |d - r| <= half as squares, without a square root per pixel.
  const double lo = std::max(0.0, r - half), hi = r + half;
  Shade(cx - hi, cy - hi, cx + hi, cy + hi, color, 1.0, [&](double px, double py) {
    const double d2 = (px - cx) * (px - cx) + (py - cy) * (py - cy);
    return d2 >= lo * lo && d2 <= hi * hi;
  });
}

void Canvas::Wedge(double x, double y, double yaw, double angle_rad, double radius_m, Rgb color,
                   double alpha) {
  const double cx = PixelX(x), cy = PixelY(y);
  const double r = radius_m / resolution_ * scale_;
  // Pixel rows grow downward, so the heading's pixel direction flips its y.
  const double ux = std::cos(yaw), uy = -std::sin(yaw), min_cos = std::cos(angle_rad / 2);
  const bool full = angle_rad >= 2 * M_PI;
  Shade(cx - r, cy - r, cx + r, cy + r, color, alpha, [&](double px, double py) {
    const double dx = px - cx, dy = py - cy, d2 = dx * dx + dy * dy;
    if (d2 > r * r) return false;
    if (full || d2 == 0) return true;
    const double along = dx * ux + dy * uy;  // along >= min_cos * d, compared as squares
    return min_cos >= 0 ? along >= 0 && along * along >= min_cos * min_cos * d2
                        : along >= 0 || along * along <= min_cos * min_cos * d2;
  });
}

void Canvas::Segment(double ax, double ay, double bx, double by, Rgb color, double width_px) {
  const double half = std::max(0.5, width_px / 2);
  const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
  Shade(std::min(ax, bx) - half, std::min(ay, by) - half, std::max(ax, bx) + half,
        std::max(ay, by) + half, color, 1.0, [&](double px, double py) {
          // Distance from the pixel centre to the segment.
          double t = len2 > 0 ? ((px - ax) * dx + (py - ay) * dy) / len2 : 0;
          t = std::clamp(t, 0.0, 1.0);
          const double ex = ax + t * dx - px, ey = ay + t * dy - py;
          return ex * ex + ey * ey <= half * half;
        });
}

void Canvas::Line(double x0, double y0, double x1, double y1, Rgb color, double width_px) {
  Segment(PixelX(x0), PixelY(y0), PixelX(x1), PixelY(y1), color, width_px);
}

void Canvas::Polyline(const std::vector<WorldPoint>& points, Rgb color, double width_px) {
  for (size_t i = 1; i < points.size(); ++i)
    Line(points[i - 1].x, points[i - 1].y, points[i].x, points[i].y, color, width_px);
}

void Canvas::Arrow(double x, double y, double yaw, double length_m, Rgb color, double width_px) {
  const double ex = x + length_m * std::cos(yaw), ey = y + length_m * std::sin(yaw);
  Line(x, y, ex, ey, color, width_px);
  // Two barbs of a third of the length, 150 degrees off the shaft.
  const double barb = length_m / 3;
  for (double side : {-1.0, 1.0}) {
    const double a = yaw + side * 2.6179938779914944;
    Line(ex, ey, ex + barb * std::cos(a), ey + barb * std::sin(a), color, width_px);
  }
}

void Canvas::Marker(double x, double y, MarkerShape shape, double size_px, Rgb color) {
  const double cx = PixelX(x), cy = PixelY(y), h = size_px / 2;
  switch (shape) {
    case MarkerShape::kCross: {
      const double w = std::max(1.5, size_px / 4);
      Segment(cx - h, cy - h, cx + h, cy + h, color, w);
      Segment(cx - h, cy + h, cx + h, cy - h, color, w);
      break;
    }
    case MarkerShape::kSquare:
      Shade(cx - h, cy - h, cx + h, cy + h, color, 1.0,
            [&](double px, double py) { return std::abs(px - cx) <= h && std::abs(py - cy) <= h; });
      break;
    case MarkerShape::kDiamond:
      Shade(cx - h, cy - h, cx + h, cy + h, color, 1.0,
            [&](double px, double py) { return std::abs(px - cx) + std::abs(py - cy) <= h; });
      break;
  }
}

void Canvas::Text(int px, int py, const std::string& text, Rgb color, int scale, const Rgb* box) {
  const int advance = (kGlyphWidth + 1) * scale;
  if (box) {
    for (int y = py - scale; y < py + (kGlyphHeight + 1) * scale; ++y)
      for (int x = px - scale; x < px + int(text.size()) * advance; ++x) Blend(x, y, *box, 1.0);
  }
  for (size_t i = 0; i < text.size(); ++i) {
    for (int r = 0; r < kGlyphHeight; ++r) {
      const uint8_t bits = GlyphRow(text[i], r);
      for (int c = 0; c < kGlyphWidth; ++c) {
        if (!(bits & (0x10 >> c))) continue;
        for (int dy = 0; dy < scale; ++dy)
          for (int dx = 0; dx < scale; ++dx)
            Blend(px + int(i) * advance + c * scale + dx, py + r * scale + dy, color, 1.0);
      }
    }
  }
}

void Canvas::Save(const std::filesystem::path& path) const { WritePng(path, image_); }

}  // namespace socnav
