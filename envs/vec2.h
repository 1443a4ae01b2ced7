#pragma once
// A plain 2D vector in metres (or m/s), for the pedestrian models' per-agent arithmetic.
namespace socnav {

struct Vec2 {
  double x = 0, y = 0;
};

}  // namespace socnav
