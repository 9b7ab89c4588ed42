// The floor of a frame (WpSet::floor_scan, thesis §5.3.2): floor cells and
// the boundary, against hand-built clouds and the simulator's own labels.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <set>
#include <utility>

#include "wpca/perception/perception.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"

namespace wpca::perception {
namespace {

using robot::sim::Pose2;
using robot::sim::World;
using Edge = wp::FloorScan::Edge;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

const World& world(const std::string& name) {
  static std::map<std::string, World> worlds;
  auto it = worlds.find(name);
  if (it == worlds.end()) {
    auto loaded = World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/" + name + ".wp");
    if (!loaded) throw std::runtime_error(loaded.error().message);
    it = worlds.emplace(name, std::move(*loaded)).first;
  }
  return it->second;
}

// A set whose floor is z = 0, as find_floor gives it for a mounted camera.
WpSet floor_only() {
  WpSet set;
  set.planes.emplace_back();
  set.floor = 0;
  return set;
}

// An organized cloud of `width` columns; column c's points bottom row first.
Cloud columns(int width, int height, const std::vector<std::vector<Eigen::Vector3f>>& bottom_up) {
  Cloud c;
  c.width = width;
  c.height = height;
  c.points.assign(static_cast<std::size_t>(width * height), Eigen::Vector3f::Constant(kNaN));
  for (int col = 0; col < width; ++col) {
    const auto& pts = bottom_up[static_cast<std::size_t>(col)];
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const int row = height - 1 - static_cast<int>(k);
      c.points[static_cast<std::size_t>(row * width + col)] = pts[k];
    }
  }
  return c;
}

// n floor points straight ahead at x, from y0 every 0.1 m.
std::vector<Eigen::Vector3f> floor_run(float x, float y0, int n) {
  std::vector<Eigen::Vector3f> out;
  for (int k = 0; k < n; ++k) out.emplace_back(x, y0 + 0.1f * static_cast<float>(k), 0.01f);
  return out;
}

TEST(FloorScan, EachRunEndsAtAWallADropOrMissingDepth) {
  // Band 0 (columns 0-1): floor to 1.42 m, then a wall at 1.47 m rising.
  // Band 1 (2-3): floor to 2.02 m, then nothing (out of range).
  // Band 2 (4-5): the same, then a point 20 cm below the floor (a drop).
  // Band 3 (6-7): the same, then something tall 1 m farther (seen across a gap).
  // Points sit mid-cell (x, y = 0.02 + 0.1 k) so each is in a cell of its own.
  std::vector<std::vector<Eigen::Vector3f>> cols(8);
  for (int c = 0; c < 8; ++c) {
    const float x = 0.02f + 0.1f * static_cast<float>(c);
    const int band = c / 2;
    auto& col = cols[static_cast<std::size_t>(c)];
    col = floor_run(x, 0.52f, band == 0 ? 10 : 16);
    if (band == 0)
      for (int k = 1; k <= 5; ++k) col.emplace_back(x, 1.47f, 0.1f * static_cast<float>(k));
    if (band == 2) col.emplace_back(x, 2.3f, -0.2f);
    if (band == 3) col.emplace_back(x, 3.1f, 0.5f);
  }
  PerceptionConfig config;
  config.floor_band_px = 2;
  WpSet set = floor_only();
  measure_floor(set, columns(8, 40, cols), config);
  const auto& b = set.floor_scan.boundary;
  ASSERT_EQ(b.size(), 4u);
  EXPECT_TRUE(b[0].obstacle);
  EXPECT_FALSE(b[1].obstacle);
  EXPECT_FALSE(b[2].obstacle);
  EXPECT_FALSE(b[3].obstacle);
  // Each band's median column of two: the farther one.
  EXPECT_NEAR(b[0].xy.x(), 0.12, 1e-4);
  EXPECT_NEAR(b[0].xy.y(), 1.42, 1e-4);
  EXPECT_NEAR(b[1].xy.y(), 2.02, 1e-4);
  EXPECT_NEAR(b[1].range_m, std::hypot(0.32, 2.02), 1e-4);
  // The first edge starts the boundary; 1.43 -> 2.05 m is a jump (0.15 m,
  // §5.3.2.4); 2.05 -> 2.09 -> 2.14 m are not.
  EXPECT_TRUE(b[0].jump_before);
  EXPECT_TRUE(b[1].jump_before);
  EXPECT_FALSE(b[2].jump_before);
  EXPECT_FALSE(b[3].jump_before);
  // Floor cells: one per floor point here (each in its own 5 cm cell), each
  // once; none at the wall's, the drop's or the far thing's points.
  const auto& cells = set.floor_scan.floor_xy;
  std::set<std::pair<long, long>> unique;
  for (const auto& xy : cells) {
    unique.emplace(std::lround(xy.x() / 0.05 - 0.5), std::lround(xy.y() / 0.05 - 0.5));
    EXPECT_LT(xy.y(), 2.05f);
  }
  EXPECT_EQ(unique.size(), cells.size());
  EXPECT_EQ(cells.size(), 2u * (10 + 16 + 16 + 16));
}

TEST(FloorScan, SmallGapsDoNotEndTheRunButAnObstacleAtTheBottomGivesNoEdge) {
  std::vector<std::vector<Eigen::Vector3f>> cols(2);
  cols[0] = floor_run(0.02f, 0.52f, 6);
  cols[0].insert(cols[0].end(), 3, Eigen::Vector3f::Constant(kNaN));  // dropout
  auto more = floor_run(0.02f, 1.12f, 5);
  cols[0].insert(cols[0].end(), more.begin(), more.end());
  cols[1] = {{0.1f, 0.5f, 0.3f}, {0.1f, 0.5f, 0.4f}};  // a box right in front
  PerceptionConfig config;
  config.floor_band_px = 1;
  WpSet set = floor_only();
  measure_floor(set, columns(2, 30, cols), config);
  ASSERT_EQ(set.floor_scan.boundary.size(), 1u);
  EXPECT_NEAR(set.floor_scan.boundary[0].xy.y(), 1.52, 1e-4);
}

TEST(FloorScan, NoFloorOrNoDepthGivesAnEmptyScan) {
  Cloud nan;
  nan.width = 16;
  nan.height = 12;
  nan.points.assign(16 * 12, Eigen::Vector3f::Constant(kNaN));
  WpSet set = floor_only();
  measure_floor(set, nan, {});
  EXPECT_TRUE(set.floor_scan.empty());
  // Not organized (points do not match width x height): no crash, no scan.
  nan.points.resize(10, Eigen::Vector3f::Zero());
  measure_floor(set, nan, {});
  EXPECT_TRUE(set.floor_scan.empty());
  WpSet no_floor;
  measure_floor(no_floor, columns(1, 4, {floor_run(0.02f, 0.52f, 3)}), {});
  EXPECT_TRUE(no_floor.floor_scan.empty());

  // A whole frame without depth through perceive.
  robot::DepthFrame frame;
  frame.camera = robot::CameraIntrinsics::kinect_v2();
  frame.robot_T_camera = robot::kinect_mount();
  frame.depth_m.assign(frame.pixels(), kNaN);
  const WpSet seen = perceive(frame);
  EXPECT_TRUE(seen.floor_scan.empty());
}

// The lab's west wall (x = 0) 2 m straight ahead: the robot at x = 2 facing -X.
TEST(FloorScan, AWallAheadIsTheBoundaryAndTheFloorStopsThere) {
  const World& lab = world("lab");
  const Pose2 pose{2.0, 2.8, M_PI / 2};
  std::vector<int> labels;
  const auto frame = robot::sim::KinectSimulator(lab).render(pose.isometry(), 21, 0.0, &labels);
  const WpSet set = perceive(frame);
  ASSERT_GE(set.floor, 0) << set.message;
  const auto& scan = set.floor_scan;
  ASSERT_FALSE(scan.boundary.empty());

  // The middle of the image (within 20° of straight ahead) looks at the wall
  // 2 m away (robot frame: +Y forward).
  int middle = 0;
  for (const Edge& e : scan.boundary) {
    if (std::abs(std::atan2(e.xy.x(), e.xy.y())) > 20.0 * M_PI / 180.0) continue;
    ++middle;
    EXPECT_TRUE(e.obstacle) << e.xy.transpose();
    EXPECT_NEAR(e.xy.y(), 2.0, 0.05) << e.xy.transpose();
  }
  EXPECT_GT(middle, 30);

  // The oracle: every pixel the simulator says is the floor, in its cell.
  int floor_id = -1;
  for (std::size_t i = 0; i < lab.polygons().size(); ++i)
    if (lab.polygons()[i].name.find(".floor") != std::string::npos) floor_id = static_cast<int>(i);
  ASSERT_GE(floor_id, 0);
  const Cloud cloud = back_project(frame, true);
  const auto cell = [&](double x, double y) {
    return std::make_pair(static_cast<long>(std::floor(x / scan.cell_m)), static_cast<long>(std::floor(y / scan.cell_m)));
  };
  std::set<std::pair<long, long>> truth;
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (labels[i] == floor_id && cloud.valid(i)) truth.insert(cell(cloud.points[i].x(), cloud.points[i].y()));
  std::set<std::pair<long, long>> seen;
  for (const auto& xy : scan.floor_xy) {
    seen.insert(cell(xy.x(), xy.y()));
    EXPECT_LT(xy.y(), 2.0 + scan.cell_m) << "a floor cell beyond the wall: " << xy.transpose();
  }
  EXPECT_EQ(seen.size(), scan.floor_xy.size());
  // Precision short of the wall: the wall's foot (its points within the
  // margin over the floor are floor points too, §5.3.2.2) projects onto the
  // wall's line, into cells no floor pixel reaches.
  std::size_t found = 0, true_positive = 0, short_of_wall = 0;
  for (const auto& c : truth) found += seen.count(c);
  for (const auto& c : seen)
    if ((static_cast<double>(c.second) + 1) * scan.cell_m < 1.99) {
      ++short_of_wall;
      true_positive += truth.count(c);
    }
  EXPECT_GT(truth.size(), 500u);
  EXPECT_GE(static_cast<double>(found) / static_cast<double>(truth.size()), 0.99);
  EXPECT_GE(static_cast<double>(true_positive) / static_cast<double>(short_of_wall), 0.99);
}

// The atrium's 12 m length ahead: the floor goes out of range (Kinect v2:
// 4.5 m depth; grazing returns beyond 80° incidence), no obstacle there.
TEST(FloorScan, FloorOutOfRangeIsNoObstacle) {
  const Pose2 pose{1.0, 2.5, -M_PI / 2};  // facing +X (east)
  const auto frame = robot::sim::KinectSimulator(world("atrium")).render(pose.isometry(), 22);
  const WpSet set = perceive(frame);
  ASSERT_GE(set.floor, 0) << set.message;
  int middle = 0;
  for (const Edge& e : set.floor_scan.boundary) {
    if (std::abs(std::atan2(e.xy.x(), e.xy.y())) > 10.0 * M_PI / 180.0) continue;
    ++middle;
    EXPECT_FALSE(e.obstacle) << e.xy.transpose();
    EXPECT_GT(e.range_m, 4.0f) << e.xy.transpose();
  }
  EXPECT_GT(middle, 10);
}

}  // namespace
}  // namespace wpca::perception
