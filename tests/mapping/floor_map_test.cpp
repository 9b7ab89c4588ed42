// The floor map (thesis §5.3): synthetic scans at known poses, the ROS map
// files read back byte for byte, the blob refusing damage, coverage.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "wpca/mapping/floor_map.hpp"
#include "wpca/perception/perception.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"

namespace wpca::mapping {
namespace {

// Floor cells of `cell` filling [x0, x1) x [y0, y1) of the robot frame (cell multiples).
wp::FloorScan square(double x0, double y0, double x1, double y1, double cell) {
  wp::FloorScan s;
  s.cell_m = cell;
  for (double x = x0 + cell / 2; x < x1; x += cell)
    for (double y = y0 + cell / 2; y < y1; y += cell) s.floor_xy.emplace_back(static_cast<float>(x), static_cast<float>(y));
  return s;
}

wp::FloorScan wall_at(const Eigen::Vector2f& xy) {
  wp::FloorScan s;
  wp::FloorScan::Edge e;
  e.xy = xy;
  e.range_m = xy.norm();
  e.obstacle = true;
  s.boundary.push_back(e);
  return s;
}

Eigen::Isometry3d pose(double x, double y, double yaw_rad) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(x, y, 0);
  return t;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(FloorMap, AnEmptyMapKnowsNothing) {
  const FloorMap map;
  EXPECT_EQ(map.at({0, 0}), Occupancy::Unknown);
  EXPECT_TRUE(map.bounds().isEmpty());
  EXPECT_EQ(map.free_area_m2(), 0.0);
  EXPECT_EQ(map.boundary_length_m(), 0.0);
  EXPECT_THROW(FloorMap(0.0), std::invalid_argument);
  EXPECT_THROW(FloorMap(std::nan("")), std::invalid_argument);
}

// A 2 x 2 m square of floor seen 1.5 m ahead, the robot at (3, 4) turned by
// 30°: a map cell is free exactly when its centre lies in the turned square
// (no holes between the turned scan cells, nothing outside them).
TEST(FloorMap, AScanAtAPoseLandsWhereThePoseSays) {
  FloorMap map(0.05);
  const double yaw = 30.0 * M_PI / 180.0;
  const auto world_T_robot = pose(3, 4, yaw);
  EXPECT_TRUE(map.integrate(world_T_robot, square(-1, 0.5, 1, 2.5, 0.05)));
  const Eigen::Isometry3d robot_T_world = world_T_robot.inverse();
  int inside = 0;
  for (double x = 0.0; x < 6.0; x += 0.05)
    for (double y = 2.0; y < 8.0; y += 0.05) {
      const Eigen::Vector2d c(std::floor(x / 0.05 + 1e-6) * 0.05 + 0.025, std::floor(y / 0.05 + 1e-6) * 0.05 + 0.025);
      const Eigen::Vector3d r = robot_T_world * Eigen::Vector3d(c.x(), c.y(), 0);
      const double margin = std::min({r.x() + 1, 1 - r.x(), r.y() - 0.5, 2.5 - r.y()});
      if (std::abs(margin) < 1e-6) continue;  // on the square's side
      if (margin > 0) ++inside;
      EXPECT_EQ(map.at(c), margin > 0 ? Occupancy::Free : Occupancy::Unknown) << c.transpose();
    }
  EXPECT_NEAR(map.free_area_m2(), 4.0, 0.05);
  EXPECT_NEAR(inside * 0.05 * 0.05, 4.0, 0.05);
  const auto box = map.bounds();
  // The turned square's corners: its extent along world x and y.
  EXPECT_NEAR(box.sizes().x(), 2 * std::cos(yaw) + 2 * std::sin(yaw), 0.1);
  EXPECT_NEAR(box.sizes().y(), 2 * std::cos(yaw) + 2 * std::sin(yaw), 0.1);
}

TEST(FloorMap, EvidenceAccumulatesInLogOdds) {
  FloorMap map(0.1);
  const Eigen::Vector2d a(0.55, 0.55), b(1.55, 0.55), c(2.55, 0.55);
  const auto floor = square(0, 0, 3, 1, 0.1);
  // a: seen free ten times, then an edge once: still free.
  for (int i = 0; i < 10; ++i) map.integrate(pose(0, 0, 0), floor);
  map.integrate(pose(0, 0, 0), wall_at(a.cast<float>()));
  EXPECT_EQ(map.at(a), Occupancy::Free);
  EXPECT_FLOAT_EQ(map.log_odds(a), -FloorMap::kClamp + FloorMap::kOccupiedHit);
  // b: free once (from a fresh map), then occupied once: undecided; twice more: occupied.
  FloorMap fresh(0.1);
  fresh.integrate(pose(0, 0, 0), floor);
  fresh.integrate(pose(0, 0, 0), wall_at(b.cast<float>()));
  EXPECT_EQ(fresh.at(b), Occupancy::Unknown);
  fresh.integrate(pose(0, 0, 0), wall_at(b.cast<float>()));
  EXPECT_EQ(fresh.at(b), Occupancy::Occupied);
  // c: the edge and its floor cell in one scan (the edge is the last floor
  // point): the edge wins; two edges in one cell are one sighting.
  auto both = floor;
  for (int i = 0; i < 2; ++i) both.boundary.push_back(wall_at(c.cast<float>()).boundary[0]);
  FloorMap one(0.1);
  one.integrate(pose(0, 0, 0), both);
  EXPECT_FLOAT_EQ(one.log_odds(c), FloorMap::kOccupiedHit);
  EXPECT_EQ(one.at(c), Occupancy::Occupied);
  EXPECT_NEAR(one.boundary_length_m(), 0.1, 1e-9);
  EXPECT_NEAR(one.free_area_m2(), 3.0 - 0.01, 1e-9);
  // An edge where the floor goes out of view is no evidence.
  auto open = wall_at({5.0f, 5.0f});
  open.boundary[0].obstacle = false;
  one.integrate(pose(0, 0, 0), open);
  EXPECT_EQ(one.at({5.0, 5.0}), Occupancy::Unknown);
}

TEST(FloorMap, TheGridGrowsAndKeepsWhatItHad) {
  FloorMap map(0.05);
  map.integrate(pose(0, 0, 0), square(0, 0, 1, 1, 0.05));
  map.integrate(pose(-20, 15, M_PI), square(0, 0, 1, 1, 0.05));  // 25 m away
  EXPECT_EQ(map.at({0.5, 0.5}), Occupancy::Free);
  EXPECT_EQ(map.at({-20.5, 14.5}), Occupancy::Free);
  EXPECT_EQ(map.at({-10, 7}), Occupancy::Unknown);
  EXPECT_NEAR(map.free_area_m2(), 2.0, 1e-9);
  const auto box = map.bounds();
  EXPECT_NEAR(box.min().x(), -21, 1e-9);
  EXPECT_NEAR(box.max().y(), 15, 1e-9);
  // A pose 200 km away is refused, not a 10^11-cell grid, and 1000 km is beyond the map's reach.
  EXPECT_FALSE(map.integrate(pose(2e5, 0, 0), square(0, 0, 1, 1, 0.05)));
  EXPECT_FALSE(map.integrate(pose(1e6, 0, 0), square(0, 0, 1, 1, 0.05)));
  EXPECT_FALSE(map.integrate(pose(std::nan(""), 0, 0), square(0, 0, 1, 1, 0.05)));
  EXPECT_NEAR(map.free_area_m2(), 2.0, 1e-9);
}

// A 3 x 2 block of free 10 cm cells at (-1, -2) and a wall cell above its
// right end: the ROS map image and its description, read back as bytes.
TEST(FloorMap, RosMapFilesAreMapServersFormat) {
  FloorMap map(0.1);
  map.integrate(pose(-1, -2, 0), square(0, 0, 0.3, 0.2, 0.1));
  map.integrate(pose(-1, -2, 0), wall_at({0.25f, 0.25f}));
  const std::string stem = ::testing::TempDir() + "/wpca_floor_map";
  ASSERT_TRUE(map.write_ros_map(stem));
  const std::string expected_pgm = std::string("P5\n3 3\n255\n") +  // top row first: y = -1.8 .. -1.7
                                   std::string{'\xcd', '\xcd', '\x00'} + std::string(3, '\xfe') + std::string(3, '\xfe');
  EXPECT_EQ(slurp(stem + ".pgm"), expected_pgm);
  std::istringstream yaml(slurp(stem + ".yaml"));
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(yaml, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 7u) << slurp(stem + ".yaml");
  EXPECT_EQ(lines[0], "image: wpca_floor_map.pgm");
  EXPECT_EQ(lines[1], "mode: trinary");
  EXPECT_EQ(lines[2], "resolution: 0.1");
  double ox = 0, oy = 0, oz = 1;
  ASSERT_EQ(std::sscanf(lines[3].c_str(), "origin: [%lf, %lf, %lf]", &ox, &oy, &oz), 3) << lines[3];
  EXPECT_NEAR(ox, -1.0, 1e-12);
  EXPECT_NEAR(oy, -2.0, 1e-12);
  EXPECT_EQ(oz, 0.0);
  EXPECT_EQ(lines[4], "negate: 0");
  EXPECT_EQ(lines[5], "occupied_thresh: 0.65");
  EXPECT_EQ(lines[6], "free_thresh: 0.196");
  // map_server's reading of those values (negate 0: p = (255 - v) / 255) gives back the map's classes.
  for (const auto& [v, want] : {std::pair{0, Occupancy::Occupied}, std::pair{254, Occupancy::Free}, std::pair{205, Occupancy::Unknown}}) {
    const double p = (255.0 - v) / 255.0;
    EXPECT_EQ(p > 0.65 ? Occupancy::Occupied : p < 0.196 ? Occupancy::Free : Occupancy::Unknown, want) << v;
  }
  EXPECT_FALSE(FloorMap().write_ros_map(stem + "_empty"));
  EXPECT_FALSE(map.write_ros_map("/nonexistent-dir/x"));
}

TEST(FloorMap, PngShowsTheMapNorthUp) {
  FloorMap map(0.1);
  map.integrate(pose(0, 0, 0), square(0, 0, 0.3, 0.2, 0.1));
  map.integrate(pose(0, 0, 0), wall_at({0.25f, 0.25f}));
  const std::string path = ::testing::TempDir() + "/wpca_floor_map.png";
  PngOverlay overlay;
  overlay.px_per_cell = 10;
  overlay.marks_xy = {{0.05, 0.05}};
  ASSERT_TRUE(map.write_png(path, overlay));
  const cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_EQ(image.cols, 30);
  ASSERT_EQ(image.rows, 30);
  EXPECT_EQ(image.at<cv::Vec3b>(5, 25), cv::Vec3b(0, 0, 0));        // the wall cell, top right
  EXPECT_EQ(image.at<cv::Vec3b>(15, 15), cv::Vec3b(255, 255, 255));  // free
  EXPECT_EQ(image.at<cv::Vec3b>(5, 5), cv::Vec3b(160, 160, 160));    // unknown
  EXPECT_GT(image.at<cv::Vec3b>(29, 1)[2], 200);                     // the red mark, bottom left
  EXPECT_FALSE(FloorMap().write_png(path));
  EXPECT_FALSE(map.write_png(::testing::TempDir() + "/x.not-an-image-type"));
}

TEST(FloorMap, BytesRoundTrip) {
  FloorMap map(0.05);
  map.integrate(pose(1, 2, 0.3), square(-1, 0.5, 1, 2.5, 0.05));
  map.integrate(pose(1, 2, 0.3), wall_at({0.2f, 2.6f}));
  const auto bytes = map.serialise();
  auto back = FloorMap::deserialise(bytes);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_TRUE(*back == map);
  EXPECT_EQ(back->serialise(), bytes);
  auto empty = FloorMap::deserialise(FloorMap(0.1).serialise());
  ASSERT_TRUE(empty) << empty.error().message;
  EXPECT_EQ(empty->cell_m(), 0.1);
}

TEST(FloorMap, DamagedBytesAreRefusedWithAReason) {
  FloorMap map(0.1);
  map.integrate(pose(0, 0, 0), square(0, 0, 0.5, 0.5, 0.1));
  const auto good = map.serialise();
  const auto refused = [](const std::vector<std::uint8_t>& bytes, const std::string& words) {
    const auto r = FloorMap::deserialise(bytes);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find(words), std::string::npos) << r.error().message;
  };
  refused({}, "fewer than");
  auto truncated = good;
  truncated.pop_back();
  refused(truncated, "truncated");
  auto magic = good;
  magic[0] = 'X';
  refused(magic, "WPFM");
  auto version = good;
  version[4] = 9;
  refused(version, "version 9");
  auto height = good;
  height[28] ^= 0x01;  // the grid's height: the size no longer matches
  refused(height, "bytes where");
  auto huge = good;
  huge[31] = 0x7f;  // a grid of billions of cells
  refused(huge, "a grid of");
  auto flipped = good;
  flipped[good.size() / 2] ^= 0x01;
  refused(flipped, "checksum");
  // Every single flipped byte is refused, none crashes.
  for (std::size_t i = 0; i < good.size(); ++i) {
    auto b = good;
    b[i] ^= 0xa5;
    const auto r = FloorMap::deserialise(b);
    EXPECT_FALSE(r) << "byte " << i;
    if (!r) {
      EXPECT_FALSE(r.error().message.empty());
    }
  }
}

TEST(Coverage, IsTheShareOfTheReferenceMappedFree) {
  FloorMap map(0.05);
  map.integrate(pose(0, 0, 0), square(0, 0, 0.5, 1, 0.05));
  const GridMask reference = [] {
    GridMask m = GridMask::zeros({0, 0}, 0.05, 20, 20);  // 1 x 1 m at the origin
    std::fill(m.cells.begin(), m.cells.end(), 1);
    return m;
  }();
  EXPECT_NEAR(coverage(map, reference), 0.5, 1e-9);
  // The map's frame 1 m west of the reference's: the same free half is off the reference but 0.5 m of it.
  Eigen::Isometry2d reference_T_map = Eigen::Isometry2d::Identity();
  reference_T_map.translation() = Eigen::Vector2d(0.5, 0);
  EXPECT_NEAR(coverage(map, reference, reference_T_map), 0.5, 1e-9);
  reference_T_map.translation() = Eigen::Vector2d(0.75, 0);
  EXPECT_NEAR(coverage(map, reference, reference_T_map), 0.25, 1e-9);
  // Turned by 90° about the map's origin: the free half lies at negative x in the reference.
  reference_T_map = Eigen::Isometry2d(Eigen::Rotation2Dd(M_PI / 2));
  EXPECT_NEAR(coverage(map, reference, reference_T_map), 0.0, 1e-9);
  EXPECT_EQ(coverage(map, GridMask{}), 0.0);
  GridMask broken = reference;
  broken.cells.resize(3);
  EXPECT_EQ(coverage(map, broken), 0.0);
}

// End to end: one simulated frame's floor scan laid in at the true pose.
TEST(FloorMap, ASimulatedFrameMapsTheFloorBeforeTheWall) {
  auto lab = robot::sim::World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/lab.wp");
  ASSERT_TRUE(lab) << lab.error().message;
  const robot::sim::Pose2 at{2.0, 2.8, M_PI / 2};  // facing the west wall (x = 0), 2 m away
  const auto frame = robot::sim::KinectSimulator(*lab).render(at.isometry(), 5);
  const auto set = perception::perceive(frame);
  ASSERT_FALSE(set.floor_scan.empty());
  FloorMap map(0.05);
  map.integrate(at.isometry(), set.floor_scan);
  EXPECT_EQ(map.at({1.0, 2.8}), Occupancy::Free);
  // The wall's foot (x = 0, noisy) is the boundary: the cell on one side of its line or the other.
  EXPECT_TRUE(map.at({0.025, 2.8}) == Occupancy::Occupied || map.at({-0.025, 2.8}) == Occupancy::Occupied);
  EXPECT_EQ(map.at({3.0, 2.8}), Occupancy::Unknown);  // behind the robot
  const GridMask occupied = map.mask(Occupancy::Occupied);
  int wall = 0;
  for (int iy = 0; iy < occupied.height; ++iy)
    for (int ix = 0; ix < occupied.width; ++ix)
      if (occupied.at(ix, iy)) {
        const Eigen::Vector2d c = occupied.center(ix, iy);
        if (std::abs(c.y() - 2.8) < 0.6) {
          ++wall;
          EXPECT_LT(std::abs(c.x()), 0.05) << c.transpose();  // the cells either side of the wall's line
        }
      }
  EXPECT_GT(wall, 15);
  EXPECT_GT(map.free_area_m2(), 2.0);
}

}  // namespace
}  // namespace wpca::mapping
