// Episode frames (engine/episode_render.h) on a hand-made episode: who is drawn how, and where.
#include "engine/episode_render.h"

#include <gtest/gtest.h>

namespace socnav {
namespace {

// A 6 m square room (0.1 m cells) walled all round, with unknown cells outside it.
OccupancyGrid Room() {
  OccupancyGrid g(80, 80, 0.1, MapOrigin{-1, -1, 0}, Cell::kUnknown);
  for (int y = 10; y < 70; ++y)
    for (int x = 10; x < 70; ++x)
      g.set(x, y, (x == 10 || y == 10 || x == 69 || y == 69) ? Cell::kOccupied : Cell::kFree);
  return g;
}

EpisodeView OneStep() {
  EpisodeView v;
  v.scene = "room";
  v.mode = "coop";
  v.outcome = "collision";
  v.grid = Room();
  v.rows = 1;
  v.num_peds = 2;
  v.robot = {1.0f, 1.0f, 0.0f, 0.0f, 0.0f};  // facing +x
  v.peds_xy = {2.5f, 1.0f, 1.0f, 3.0f};      // one ahead (seen), one to the left (not)
  v.peds_active = {1, 1};
  v.peds_visible = {1, 0};
  v.goal_x = 4, v.goal_y = 1;
  v.inflation_radius_m = 0.1;
  return v;
}

Rgb PixelAt(const Image& im, int px, int py) {
  return {im.at(py, px, 0), im.at(py, px, 1), im.at(py, px, 2)};
}
bool Same(Rgb a, Rgb b) { return a.r == b.r && a.g == b.g && a.b == b.b; }

TEST(KnownWindow, CropsToTheFreeCellsAndAMargin) {
  const CellWindow w = KnownWindow(Room(), 5);
  EXPECT_EQ(w.x0, 6);  // free cells 11..68, minus 5
  EXPECT_EQ(w.y0, 6);
  EXPECT_EQ(w.width, 58 + 10);
  EXPECT_EQ(w.height, 58 + 10);
}

TEST(EpisodePainter, SeenAndUnseenPedestriansAndTheRobotStandOut) {
  const EpisodeView v = OneStep();
  EpisodePainter painter(v, 4);
  const Image im = painter.Frame(0);
  // The window: the free cells 11..68 and 10 cells all round, 4 px a cell.
  EXPECT_EQ(im.width, (58 + 20) * 4);
  // World (x, y) -> pixel: window origin at cell 1 (x = -0.9 m), y flipped.
  auto px = [&](double x) { return int((x + 0.9) / 0.1 * 4); };
  auto py = [&](double y) { return int((78 - (y + 0.9) / 0.1) * 4); };
  EXPECT_TRUE(Same(PixelAt(im, px(2.5), py(1.0)), colors::kPedestrian));
  const Rgb hidden = PixelAt(im, px(1.0), py(3.0));
  EXPECT_FALSE(Same(hidden, colors::kPedestrian));
  EXPECT_GT(hidden.g, 200);  // a faint grey, no body fill
  EXPECT_TRUE(Same(PixelAt(im, px(0.92), py(1.0)), colors::kRobot));
  // A ray from the robot stops on the seen pedestrian's disc (0.5 m): a hit dot at x = 2.0.
  EXPECT_TRUE(Same(PixelAt(im, px(2.0) - 1, py(1.0)), colors::kRayHit));
  // Behind the robot, outside the field of view, the floor stays the free colour.
  EXPECT_TRUE(Same(PixelAt(im, px(0.3), py(1.0)), colors::kFree));
}

TEST(EpisodePainter, SocialForcePedestriansCarryAWhiteDot) {
  EpisodeView v = OneStep();
  auto px = [&](double x) { return int((x + 0.9) / 0.1 * 4); };
  auto py = [&](double y) { return int((78 - (y + 0.9) / 0.1) * 4); };
  EXPECT_TRUE(Same(PixelAt(EpisodePainter(v, 4).Frame(0), px(2.5), py(1.0)), colors::kPedestrian));
  v.peds_model = {1, 0};
  EXPECT_TRUE(Same(PixelAt(EpisodePainter(v, 4).Frame(0), px(2.5), py(1.0)), colors::kFree));
}

TEST(EpisodePainter, AGroupsMembersAreJoinedByALine) {
  EpisodeView v = OneStep();
  auto px = [&](double x) { return int((x + 0.9) / 0.1 * 4); };
  auto py = [&](double y) { return int((78 - (y + 0.9) / 0.1) * 4); };
  // Half-way between the two pedestrians, clear of both discs.
  EXPECT_FALSE(Same(PixelAt(EpisodePainter(v, 4).Frame(0), px(1.75), py(2.0)), colors::kGroup));
  v.peds_group = {1, 1};  // the first leads, the second follows it
  EXPECT_TRUE(Same(PixelAt(EpisodePainter(v, 4).Frame(0), px(1.75), py(2.0)), colors::kGroup));
}

// global.map_knowledge observed: the robot's belief under the true map, replayed from its poses.
TEST(EpisodePainter, ObservedRunsGreyOutWhatTheRobotHasNotSeen) {
  EpisodeView v = OneStep();
  v.num_peds = 0;
  v.peds_xy.clear(), v.peds_active.clear(), v.peds_visible.clear();
  v.observed = true;
  // Two rows: facing +x, then turned to face -x (the wall at x = 0).
  v.rows = 2;
  v.robot = {1.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 1.0f, 3.14159f, 0.0f, 0.0f};
  EpisodePainter painter(v, 4);
  auto px = [&](double x) { return int((x + 0.9) / 0.1 * 4) + 2; };
  auto py = [&](double y) { return int((78 - (y + 0.9) / 0.1) * 4) - 2; };
  // Walls: cells 10 and 69, world x 0.0 and 5.9 (4.9 m ahead of the robot: in range).
  const Image first = painter.Frame(0);
  // Behind the robot, outside its view: the floor and the wall tinted as not seen.
  const Rgb behind = PixelAt(first, px(0.3), py(1.0)), wall = PixelAt(first, px(0.0), py(1.0));
  EXPECT_LT(behind.r, 200);
  EXPECT_FALSE(Same(wall, colors::kBeliefWall));
  // Turned round: what it saw first, now behind it, shows as seen: the far wall blue, the
  // floor before it free; the wall now ahead is seen as well (blue under the view's tint).
  const Image second = painter.Frame(1);
  EXPECT_TRUE(Same(PixelAt(second, px(5.9), py(1.0)), colors::kBeliefWall));
  EXPECT_TRUE(Same(PixelAt(second, px(3.0), py(1.3)), colors::kFree));
  const Rgb near_wall = PixelAt(second, px(0.0), py(1.3));
  EXPECT_GT(near_wall.b, near_wall.r + 40);
  // Going back replays the belief from the start: the near wall is unseen again.
  EXPECT_TRUE(Same(PixelAt(painter.Frame(0), px(0.0), py(1.0)), wall));
}

TEST(EpisodePainter, LastFrameMarksTheCollision) {
  const EpisodeView v = OneStep();
  const Image im = EpisodePainter(v, 4).Frame(0);
  // The red ring 0.4 m out from the robot's body.
  auto px = [&](double x) { return int((x + 0.9) / 0.1 * 4); };
  auto py = [&](double y) { return int((78 - (y + 0.9) / 0.1) * 4); };
  EXPECT_TRUE(Same(PixelAt(im, px(1.0), py(1.0 - 0.55)), colors::kCollision));
  EpisodeView ok = v;
  ok.outcome = "success";
  const Image im2 = EpisodePainter(ok, 4).Frame(0);
  EXPECT_FALSE(Same(PixelAt(im2, px(1.0), py(1.0 - 0.55)), colors::kCollision));
}

}  // namespace
}  // namespace socnav
