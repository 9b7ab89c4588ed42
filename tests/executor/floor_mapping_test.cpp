// Floor mapping's next point (thesis §5.3.2.4-5): left-wall following over a
// frame's floor boundary, and where to stand to face the next point.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "floor_mapping.hpp"

namespace wpca::executor {
namespace {

// Edges every 5 cm from a to b (robot frame), all against a wall.
void add_edges(wp::FloorScan& scan, Eigen::Vector2f a, Eigen::Vector2f b, bool obstacle = true) {
  const int steps = static_cast<int>(std::ceil((b - a).norm() / 0.05f));
  for (int i = 0; i <= steps; ++i) {
    wp::FloorScan::Edge e;
    e.xy = a + (b - a) * (static_cast<float>(i) / static_cast<float>(steps));
    e.range_m = e.xy.norm();
    e.obstacle = obstacle;
    if (!scan.boundary.empty()) e.jump_before = std::abs(e.range_m - scan.boundary.back().range_m) > 0.15f;
    scan.boundary.push_back(e);
  }
}

// Floor cells over the rectangle [x0, x1] x [y0, y1] (robot frame).
void add_floor(wp::FloorScan& scan, float x0, float x1, float y0, float y1) {
  for (float x = x0; x <= x1; x += 0.05f)
    for (float y = y0; y <= y1; y += 0.05f) scan.floor_xy.emplace_back(x, y);
}

TEST(NextPoint, FollowsAWallToTheRightAndStandsOffSquareToIt) {
  // A wall 2 m ahead, seen from x = -1 to 1 m; the robot at the world origin facing +Y.
  wp::FloorScan scan;
  add_edges(scan, {-1.0f, 2.0f}, {1.0f, 2.0f});
  add_floor(scan, -1.0f, 1.0f, 0.8f, 1.95f);
  auto next = find_next_point(scan, Eigen::Isometry3d::Identity(), Eigen::Vector2d(-1.0, 2.0), {});
  ASSERT_TRUE(next) << next.error().message;
  EXPECT_NEAR(next->point.x(), 1.0, 0.03) << "the right-most point of the traced boundary";
  EXPECT_NEAR(next->point.y(), 2.0, 1e-6);
  // p2 = p + 1.5 m n̂1, n̂1 square to the wall, on the robot's side (Eq. 5.2).
  EXPECT_NEAR(next->stand.x(), 1.0, 0.03);
  EXPECT_NEAR(next->stand.y(), 0.5, 0.03);
  EXPECT_NEAR(next->face_yaw_rad, 0.0, 0.02) << "at p2 it faces the wall";
}

TEST(NextPoint, AJumpEdgeEndsTheTrace) {
  // The wall, then a cabinet 0.6 m nearer from x = 0.2 m on.
  wp::FloorScan scan;
  add_edges(scan, {-1.0f, 2.0f}, {0.15f, 2.0f});
  add_edges(scan, {0.2f, 1.4f}, {1.0f, 1.4f});
  auto next = find_next_point(scan, Eigen::Isometry3d::Identity(), Eigen::Vector2d(-1.0, 2.0), {});
  ASSERT_TRUE(next) << next.error().message;
  EXPECT_NEAR(next->point.x(), 0.15, 0.03);
  EXPECT_NEAR(next->point.y(), 2.0, 1e-6);
}

TEST(NextPoint, NeverStandsAgainstTheNextWallOfACorner) {
  // A corner ahead right: the wall at y = 2 meets one at x = 1 coming back towards the robot.
  wp::FloorScan scan;
  add_edges(scan, {-1.0f, 2.0f}, {1.0f, 2.0f});
  add_edges(scan, {1.0f, 1.95f}, {1.0f, 0.9f});
  add_floor(scan, -1.0f, 0.95f, 0.8f, 1.95f);
  // The trace is cut at the corner (the second wall seen as a jump).
  scan.boundary[41].jump_before = true;
  auto next = find_next_point(scan, Eigen::Isometry3d::Identity(), Eigen::Vector2d(-1.0, 2.0), {});
  ASSERT_TRUE(next) << next.error().message;
  for (const auto& e : scan.boundary) EXPECT_GE((e.xy.cast<double>() - next->stand).norm(), 0.5 - 1e-9) << "p2 clear of every edge";
}

TEST(NextPoint, DoesNotFollowTheFloorPastAVirtualWall) {
  // The wall ahead; a virtual wall across the line of sight to its right half.
  wp::FloorScan scan;
  add_edges(scan, {-1.0f, 2.0f}, {1.0f, 2.0f});
  FloorMappingConfig config;
  config.virtual_walls.push_back({Eigen::Vector2d(0.3, 1.0), Eigen::Vector2d(3.0, 1.0)});
  auto next = find_next_point(scan, Eigen::Isometry3d::Identity(), Eigen::Vector2d(-1.0, 2.0), config);
  ASSERT_TRUE(next) << next.error().message;
  EXPECT_LT(next->point.x(), 0.65) << "the edges behind the virtual wall are not the robot's";
  // All of it behind one: no next point, and the error says why.
  config.virtual_walls = {{Eigen::Vector2d(-3.0, 1.0), Eigen::Vector2d(3.0, 1.0)}};
  auto none = find_next_point(scan, Eigen::Isometry3d::Identity(), Eigen::Vector2d(-1.0, 2.0), config);
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("virtual wall"), std::string::npos) << none.error().message;
}

TEST(NextPoint, OnlyFloorRunningOutOfViewIsNoBoundary) {
  wp::FloorScan scan;
  add_edges(scan, {-1.0f, 4.4f}, {1.0f, 4.4f}, false);
  auto none = find_next_point(scan, Eigen::Isometry3d::Identity(), Eigen::Vector2d::Zero(), {});
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("no floor boundary"), std::string::npos) << none.error().message;
}

TEST(NextPoint, WorksInTheWorldFrameOfAnyPose) {
  // The first case seen by a robot at (3, 1) turned 90° (facing -X).
  wp::FloorScan scan;
  add_edges(scan, {-1.0f, 2.0f}, {1.0f, 2.0f});
  add_floor(scan, -1.0f, 1.0f, 0.8f, 1.95f);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(3, 1, 0);
  auto next = find_next_point(scan, pose, Eigen::Vector2d(3, 0), {});
  ASSERT_TRUE(next) << next.error().message;
  // Robot (1, 2) -> world (3 - 2, 1 + 1); stand (1, 0.5) -> (2.5, 2).
  EXPECT_NEAR(next->point.x(), 1.0, 0.03);
  EXPECT_NEAR(next->point.y(), 2.0, 0.03);
  EXPECT_NEAR(next->stand.x(), 2.5, 0.03);
  EXPECT_NEAR(next->stand.y(), 2.0, 0.03);
  EXPECT_NEAR(std::remainder(next->face_yaw_rad - M_PI / 2, 2 * M_PI), 0.0, 0.02);
}

// ---- Views after the lap (beyond §5.3): the floor the lap did not see ----

// A 6 x 4 m room seen whole (floor on every 5 cm map cell, walls on the
// border cells), except the cells `hidden` says were never in view.
template <class Hidden>
mapping::FloorMap room_map(Hidden&& hidden) {
  wp::FloorScan scan;
  for (int ix = 0; ix < 120; ++ix)
    for (int iy = 0; iy < 80; ++iy) {
      const Eigen::Vector2f c(0.05f * (static_cast<float>(ix) + 0.5f), 0.05f * (static_cast<float>(iy) + 0.5f));
      if (ix == 0 || iy == 0 || ix == 119 || iy == 79) {
        wp::FloorScan::Edge e;
        e.xy = c;
        e.obstacle = true;
        scan.boundary.push_back(e);
      } else if (!hidden(c)) {
        scan.floor_xy.push_back(c);
      }
    }
  mapping::FloorMap map;
  EXPECT_TRUE(map.integrate(Eigen::Isometry3d::Identity(), scan));
  return map;
}

Eigen::Isometry3d at_xy(double x, double y) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, 0);
  return t;
}

// Whether a view from `v` shows xy: in range and in the field of view.
bool shows(const NextPoint& v, const Eigen::Vector2d& xy, const FloorMappingConfig& c) {
  const Eigen::Vector2d to = xy - v.stand;
  const Eigen::Vector2d forward(-std::sin(v.face_yaw_rad), std::cos(v.face_yaw_rad));
  return to.norm() >= c.view_min_m && to.norm() <= c.view_max_m && std::acos(std::clamp(to.normalized().dot(forward), -1.0, 1.0)) <= c.view_half_fov_rad;
}

bool in_patch(const Eigen::Vector2f& c) { return c.x() > 4.5f && c.x() < 5.5f && c.y() > 2.5f && c.y() < 3.5f; }

TEST(NextView, LooksAtTheFloorNoFrameShowedFromFloorItCanReach) {
  const FloorMappingConfig config;
  const mapping::FloorMap map = room_map(in_patch);
  auto view = find_next_view(map, at_xy(1, 1), {}, config);
  ASSERT_TRUE(view) << view.error().message;
  EXPECT_TRUE(shows(*view, {5.0, 3.0}, config)) << "stand (" << view->stand.transpose() << ") yaw " << view->face_yaw_rad;
  EXPECT_EQ(map.at(view->stand), mapping::Occupancy::Free);
  EXPECT_GE(view->stand.x(), config.view_stand_clear_m);
  EXPECT_LE(view->stand.x(), 6 - config.view_stand_clear_m);
  EXPECT_GE(view->stand.y(), config.view_stand_clear_m);
  EXPECT_LE(view->stand.y(), 4 - config.view_stand_clear_m);
  // The patch is 1 m² (400 cells); the view counts most of it and nothing behind the walls.
  EXPECT_GT(view->traced, 250u);
  EXPECT_LE(view->traced, 400u);
  // Looked at and still unknown (under a table, say): not chosen again.
  TriedCells tried;
  for (auto k : view_cells(map, *view, config)) tried.insert(k);
  auto again = find_next_view(map, at_xy(1, 1), tried, config);
  ASSERT_FALSE(again);
  EXPECT_NE(again.error().message.find("no view in reach"), std::string::npos) << again.error().message;
}

TEST(NextView, AMappedRoomNeedsNoView) {
  auto view = find_next_view(room_map([](const Eigen::Vector2f&) { return false; }), at_xy(1, 1), {}, {});
  EXPECT_FALSE(view);
  auto empty = find_next_view(mapping::FloorMap{}, at_xy(1, 1), {}, {});
  ASSERT_FALSE(empty);
  EXPECT_NE(empty.error().message.find("no free floor"), std::string::npos) << empty.error().message;
}

TEST(NextView, StandsOnlyWhereAStraightDriveOverFreeFloorReaches) {
  // A band of unknown floor across the room at x = 3 cuts the robot's half
  // from the rest; the patch lies beyond it. No stand point across the band
  // is in straight reach, so the view is from the robot's side.
  const FloorMappingConfig config;
  const mapping::FloorMap map = room_map([](const Eigen::Vector2f& c) { return in_patch(c) || (c.x() > 2.9f && c.x() < 3.1f); });
  auto view = find_next_view(map, at_xy(1, 1), {}, config);
  ASSERT_TRUE(view) << view.error().message;
  EXPECT_LT(view->stand.x(), 3.0) << "stand (" << view->stand.transpose() << ")";
}

TEST(NextView, FloorBeyondAVirtualWallIsNotLookedFor) {
  FloorMappingConfig config;
  config.virtual_walls.emplace_back(Eigen::Vector2d(4.0, 0.0), Eigen::Vector2d(4.0, 4.0));
  auto view = find_next_view(room_map(in_patch), at_xy(1, 1), {}, config);
  EXPECT_FALSE(view) << "stand (" << view->stand.transpose() << ") yaw " << view->face_yaw_rad;
}

}  // namespace
}  // namespace wpca::executor
