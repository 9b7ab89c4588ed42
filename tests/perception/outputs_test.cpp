// Issue 9: gravity per frame, the floor without a known height, plane labels,
// RANSAC planes with every inlier pixel, lines as segments.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "wpca/perception/gravity.hpp"
#include "wpca/perception/labels.hpp"
#include "wpca/perception/perception.hpp"
#include "wpca/robot/recording.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"

namespace wpca::perception {
namespace {

using robot::sim::Pose2;
using robot::sim::World;

constexpr double kDeg = M_PI / 180.0;

const World& lab() {
  static const World w = [] {
    auto loaded = World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/lab.wp");
    if (!loaded) throw std::runtime_error(loaded.error().message);
    return std::move(*loaded);
  }();
  return w;
}

std::string data(const std::string& relative) {
  const char* env = std::getenv("WPCA_SHARED_DATA");
  const std::string path = std::string(env && *env ? env : WPCA_SHARED_DATA) + "/" + relative;
  if (!std::filesystem::exists(path)) ADD_FAILURE() << "missing test data " << path << " (../shared/data)";
  return path;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) / kDeg;
}

// The lab's (0,0) corner, facing it (as perception_test's CornerScene).
const Pose2 kCornerPose{1.2, 1.2, 135.0 * kDeg};

robot::DepthFrame corner_frame() { return robot::sim::KinectSimulator(lab()).render(kCornerPose.isometry(), 11); }

// A TUM-like frame: the robot is the camera (robot_T_camera = identity) and
// the pose is the camera's, so the floor is not at the robot's z = 0.
robot::DepthFrame camera_is_robot(robot::DepthFrame f) {
  f.world_T_robot = f.world_T_robot * f.robot_T_camera;
  f.robot_T_camera = Eigen::Isometry3d::Identity();
  return f;
}

// ---- resolve_gravity ----------------------------------------------------

// A camera (OpenCV axes) pitched down by 30° about the world's x: its
// z = (0, cos 30°, -sin 30°), y = z × x = (0, -sin 30°, -cos 30°); world down
// (0, 0, -1) in its axes is (0, cos 30°, sin 30°).
Eigen::Isometry3d pitched_camera(double pitch_rad) {
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d::UnitX();
  r.col(2) = Eigen::Vector3d(0, std::cos(pitch_rad), -std::sin(pitch_rad));
  r.col(1) = r.col(2).cross(r.col(0));
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = Eigen::Vector3d(0.3, -0.2, 1.4);
  return t;
}

TEST(ResolveGravity, PicksEachSourceInPriority) {
  const double pitch = 30.0 * kDeg;
  const Eigen::Vector3d down_camera(0, std::cos(pitch), std::sin(pitch));
  robot::DepthFrame f;
  f.has_true_pose = true;
  f.world_T_robot = pitched_camera(pitch);
  // The accelerometer says another down, so each choice is visible.
  const Eigen::Vector3d tilted_down = Eigen::AngleAxisd(5 * kDeg, Eigen::Vector3d::UnitX()) * down_camera;
  f.accelerometer_camera_mps2 = -9.81 * tilted_down;

  Gravity g = resolve_gravity(f);
  EXPECT_EQ(g.source, GravitySource::Poses);
  EXPECT_LT((g.down_robot - down_camera).norm(), 1e-12);
  EXPECT_FALSE(g.floor_height_known);  // robot = camera: the floor's height is not known
  EXPECT_EQ(g.describe(), "gravity from the ground-truth poses");

  GravityChoice no_poses;
  no_poses.use_poses = false;
  g = resolve_gravity(f, no_poses);
  EXPECT_EQ(g.source, GravitySource::Accelerometer);
  EXPECT_LT((g.down_robot - tilted_down).norm(), 1e-12);

  // The accelerometer is in the camera frame: a mount rotates it into the robot's.
  robot::DepthFrame mounted = f;
  mounted.has_true_pose = false;
  mounted.robot_T_camera = robot::kinect_mount();
  mounted.accelerometer_camera_mps2 = 9.81 * (mounted.robot_T_camera.linear().transpose() * Eigen::Vector3d::UnitZ());  // still, level
  g = resolve_gravity(mounted);
  EXPECT_EQ(g.source, GravitySource::Accelerometer);
  EXPECT_LT((g.down_robot - Eigen::Vector3d(0, 0, -1)).norm(), 1e-9);
  EXPECT_TRUE(g.floor_height_known);

  GravityChoice neither = no_poses;
  neither.use_accelerometer = false;
  g = resolve_gravity(mounted, neither);
  EXPECT_EQ(g.source, GravitySource::Mount);
  EXPECT_EQ(g.down_robot, Eigen::Vector3d(0, 0, -1));
  EXPECT_TRUE(g.floor_height_known);

  GravityChoice given = neither;
  given.mount_gravity_robot = Eigen::Vector3d(0, 0.1, -2.0);
  g = resolve_gravity(f, given);
  EXPECT_EQ(g.source, GravitySource::Mount);
  EXPECT_LT((g.down_robot - Eigen::Vector3d(0, 0.1, -2.0).normalized()).norm(), 1e-12);

  // Identity mount, no poses, no accelerometer: the largest plane if asked, else the default.
  GravityChoice largest = neither;
  largest.largest_plane_is_floor = true;
  g = resolve_gravity(f, largest);
  EXPECT_EQ(g.source, GravitySource::LargestPlane);
  EXPECT_FALSE(g.floor_height_known);
  g = resolve_gravity(f, neither);
  EXPECT_EQ(g.source, GravitySource::Default);
  EXPECT_EQ(g.down_robot, Eigen::Vector3d(0, 0, -1));
  EXPECT_FALSE(g.floor_height_known);
  EXPECT_NE(g.describe().find("assumed"), std::string::npos) << g.describe();

  for (auto s : {GravitySource::Poses, GravitySource::Accelerometer, GravitySource::Mount, GravitySource::LargestPlane, GravitySource::Default})
    EXPECT_STRNE(gravity_source_name(s), "?");
}

TEST(ResolveGravity, LargestPlaneSetsDownAfterSegmentation) {
  robot::DepthFrame f = camera_is_robot(corner_frame());
  f.has_true_pose = false;
  GravityChoice choice;
  choice.largest_plane_is_floor = true;
  Gravity g = resolve_gravity(f, choice);
  ASSERT_EQ(g.source, GravitySource::LargestPlane);
  const WpSet set = perceive(f, PerceptionConfig{}, g);
  ASSERT_FALSE(set.planes.empty()) << describe(set);
  // Down is the largest plane's -normal (refit a little after the floor's cleaning).
  const Plane* largest = &set.planes.front();
  for (const auto& p : set.planes)
    if (p.support > largest->support) largest = &p;
  EXPECT_LT(angle_deg(g.down_robot, -largest->normal), 2.0) << describe(set);
  // Here that is the floor: world down seen from the camera.
  const Eigen::Vector3d true_down = f.world_T_robot.linear().transpose() * Eigen::Vector3d(0, 0, -1);
  EXPECT_LT(angle_deg(g.down_robot, true_down), 2.0) << describe(set);
  EXPECT_GE(set.floor, 0) << describe(set);
}

// ---- find_floor without a known floor height ----------------------------

Plane horizontal(double height_m, double area_m2, std::size_t support) {
  Plane p;
  p.normal = Eigen::Vector3d::UnitZ();
  p.offset_m = height_m;
  p.area_m2 = area_m2;
  p.support = support;
  return p;
}

TEST(FindFloor, WithoutAKnownHeightTheLowestLargeHorizontalPlane) {
  PerceptionConfig config;
  config.floor_height_known = false;
  const Eigen::Vector3d camera(0, 0, 0);  // robot = camera: heights are negative
  Plane wall;
  wall.normal = Eigen::Vector3d::UnitX();
  wall.offset_m = -2.0;
  wall.area_m2 = 5;
  wall.support = 90000;
  // A desk (larger, more support) 0.6 m below the camera, the floor 1.35 m below, a small step lower still.
  std::vector<Plane> planes{wall, horizontal(-0.6, 1.5, 50000), horizontal(-1.35, 0.9, 20000), horizontal(-1.6, 0.2, 3000)};
  EXPECT_EQ(find_floor(planes, config, camera), 2);
  // The step is large enough: it is lower, so it is the floor.
  planes[3].area_m2 = 0.6;
  EXPECT_EQ(find_floor(planes, config, camera), 3);
  // Nothing far enough below: no floor.
  const std::vector<Plane> high{horizontal(-0.2, 3.0, 9000)};
  EXPECT_EQ(find_floor(high, config, camera), -1);
  // A known floor height keeps the old rule: near z = 0, most support.
  config.floor_height_known = true;
  std::vector<Plane> mounted{horizontal(0.74, 1.5, 50000), horizontal(0.02, 0.9, 20000)};
  EXPECT_EQ(find_floor(mounted, config, camera), 1);
}

TEST(FindFloor, TumLikeSimulatedFrameFindsTheFloorNotTheTable) {
  // Towards the table and boxes, with the robot = the camera (0.82 m up).
  const Pose2 pose{3.8, 2.4, -135.0 * kDeg};
  const robot::DepthFrame f = camera_is_robot(robot::sim::KinectSimulator(lab()).render(pose.isometry(), 12));
  for (const std::string s : {"organized", "ransac"}) {
    Gravity g = resolve_gravity(f);
    ASSERT_EQ(g.source, GravitySource::Poses);
    PerceptionConfig config;
    config.segmenter = s;
    const WpSet set = perceive(f, config, g);
    ASSERT_GE(set.floor, 0) << describe(set);
    // The floor in the world is z = 0.
    const geom::Plane floor_world = set.planes[static_cast<std::size_t>(set.floor)].transformed(f.world_T_robot);
    EXPECT_LT(angle_deg(floor_world.normal, Eigen::Vector3d::UnitZ()), 2.0) << describe(set);
    EXPECT_NEAR(floor_world.offset_m, 0.0, 0.03) << describe(set);
    // The old rule (floor at the robot's z = 0) finds none here.
    PerceptionConfig old = config;
    old.gravity = g.down_robot;
    // (a table top 7 cm below the camera passes it: the reason for the new rule).
    const WpSet by_old_rule = perceive(f, old);
    if (by_old_rule.floor >= 0) {
      EXPECT_GT(std::abs(by_old_rule.planes[static_cast<std::size_t>(by_old_rule.floor)].transformed(f.world_T_robot).offset_m), 0.3);
    }
  }
}

// ---- labels ---------------------------------------------------------------

TEST(Labels, SimulatedRoomCornerFloorAndWalls) {
  const robot::DepthFrame f = corner_frame();
  Gravity g = resolve_gravity(f);
  ASSERT_TRUE(g.floor_height_known);
  const WpSet set = perceive(f, PerceptionConfig{}, g);
  ASSERT_GE(set.floor, 0) << describe(set);
  const auto labels = label_planes(set, g.down_robot, robot::kinect_mount().translation());
  ASSERT_EQ(labels.size(), set.planes.size());
  EXPECT_EQ(labels[static_cast<std::size_t>(set.floor)].label, SurfaceLabel::Floor);
  EXPECT_EQ(labels[static_cast<std::size_t>(set.floor)].orientation, Orientation::Horizontal);
  int walls = 0;
  for (std::size_t i = 0; i < set.planes.size(); ++i) {
    if (labels[i].label != SurfaceLabel::Wall) continue;
    ++walls;
    EXPECT_EQ(labels[i].orientation, Orientation::Vertical);
    EXPECT_LT(std::abs(set.planes[i].normal.z()), std::sin(10 * kDeg));
  }
  EXPECT_EQ(walls, 2) << describe(set);
  for (auto o : {Orientation::Horizontal, Orientation::Vertical, Orientation::Slanted}) EXPECT_STRNE(orientation_name(o), "?");
  for (auto l : {SurfaceLabel::Floor, SurfaceLabel::Wall, SurfaceLabel::Ceiling, SurfaceLabel::Other}) EXPECT_STRNE(surface_label_name(l), "?");
}

TEST(Labels, OrientationAndCeilingRules) {
  const Eigen::Vector3d down(0, 0, -1), camera(0, 0, 1.0);
  Plane ceiling = horizontal(2.5, 4.0, 1000);
  ceiling.normal = -Eigen::Vector3d::UnitZ();  // faces the camera below it
  ceiling.offset_m = -2.5;
  Plane low_shelf = ceiling;  // seen from below but only 0.2 m above the camera
  low_shelf.offset_m = -1.2;
  Plane slanted;
  slanted.normal = Eigen::Vector3d(0, std::sin(30 * kDeg), std::cos(30 * kDeg));
  Plane short_wall;  // vertical but 0.3 m tall: a step's riser
  short_wall.normal = Eigen::Vector3d::UnitY();
  short_wall.extent_axis = Eigen::Vector3d::UnitX();
  short_wall.extent_m = Eigen::Vector2d(3.0, 0.3);
  short_wall.area_m2 = 0.9;
  Plane wall = short_wall;
  wall.extent_m = Eigen::Vector2d(3.0, 1.0);
  wall.area_m2 = 3.0;
  WpSet set;
  set.planes = {ceiling, low_shelf, slanted, short_wall, wall};
  const auto labels = label_planes(set, down, camera);
  ASSERT_EQ(labels.size(), 5u);
  EXPECT_EQ(labels[0].label, SurfaceLabel::Ceiling);
  EXPECT_EQ(labels[1].label, SurfaceLabel::Other);
  EXPECT_EQ(labels[1].orientation, Orientation::Horizontal);
  EXPECT_EQ(labels[2].orientation, Orientation::Slanted);
  EXPECT_EQ(labels[3].orientation, Orientation::Vertical);
  EXPECT_EQ(labels[3].label, SurfaceLabel::Other);
  EXPECT_EQ(labels[4].label, SurfaceLabel::Wall);
  EXPECT_NEAR(vertical_extent_m(wall, down), 1.0, 1e-12);
}

TEST(Labels, TumDeskTopIsHorizontal) {
  auto frames = robot::read_recording(data("tum_fr1_xyz_first37"));
  ASSERT_TRUE(frames) << frames.error().message;
  const robot::DepthFrame& f = frames->front();
  ASSERT_TRUE(f.has_true_pose);
  Gravity g = resolve_gravity(f);
  ASSERT_EQ(g.source, GravitySource::Poses);
  EXPECT_FALSE(g.floor_height_known);
  const WpSet set = perceive(f, PerceptionConfig{}, g);
  ASSERT_FALSE(set.planes.empty()) << describe(set);
  std::size_t largest = 0;
  for (std::size_t i = 1; i < set.planes.size(); ++i)
    if (set.planes[i].support > set.planes[largest].support) largest = i;
  const auto labels = label_planes(set, g.down_robot, Eigen::Vector3d::Zero());
  EXPECT_EQ(labels[largest].orientation, Orientation::Horizontal) << describe(set);
  // The desk is below the camera: its normal faces up.
  EXPECT_GT(set.planes[largest].normal.dot(-g.down_robot), 0.9);
}

// ---- RANSAC with every inlier pixel -----------------------------------------

TEST(Ransac, PlanesHoldEveryInlierPixel) {
  const robot::DepthFrame f = corner_frame();
  const Cloud cloud = back_project(f, true);
  RansacConfig config;  // grid, every 3rd pixel in u and v
  ASSERT_EQ(config.subsample, 3);
  ASSERT_EQ(config.subsample_mode, Subsample::Grid);
  const auto planes = ransac_planes(cloud, config);
  ASSERT_GE(planes.size(), 3u);
  std::vector<int> owner(cloud.points.size(), -1);
  for (std::size_t k = 0; k < planes.size(); ++k) {
    const Plane& p = planes[k];
    // The old support: at most the plane's pixels on the subsample grid.
    std::size_t on_grid = 0;
    for (int px : p.pixels) {
      on_grid += (px % cloud.width) % 3 == 0 && (px / cloud.width) % 3 == 0;
      ASSERT_TRUE(cloud.valid(static_cast<std::size_t>(px)));
      EXPECT_EQ(owner[static_cast<std::size_t>(px)], -1) << "pixel " << px << " in two planes";
      owner[static_cast<std::size_t>(px)] = static_cast<int>(k);
      // Within the threshold of the plane it was given to (the final refit moves it by far less than 10%).
      ASSERT_LT(std::abs(p.distance(cloud.points[static_cast<std::size_t>(px)].cast<double>())), 1.1 * config.distance_threshold_m) << k;
    }
    EXPECT_EQ(p.support, p.pixels.size());
    EXPECT_GE(p.support, 5 * on_grid) << "plane " << k;
  }
  // The three big planes cover most of the image's valid pixels.
  std::size_t assigned = 0;
  for (int o : owner) assigned += o >= 0;
  EXPECT_GT(static_cast<double>(assigned), 0.8 * static_cast<double>(cloud.valid_count()));
}

// ---- lines as segments ---------------------------------------------------------

TEST(Lines, FloorWallLineIsASegmentInView) {
  const robot::DepthFrame f = corner_frame();
  for (const std::string s : {"organized", "ransac"}) {
    PerceptionConfig config;
    config.segmenter = s;
    const WpSet set = perceive(f, config);
    ASSERT_GE(set.floor, 0) << describe(set);
    // The view's bounds in normalised image coordinates.
    const auto rays = f.camera.pixel_rays();
    Eigen::AlignedBox2d view;
    for (const auto& r : rays) view.extend(r.cast<double>());
    const Eigen::Isometry3d camera_T_robot = f.robot_T_camera.inverse();
    int floor_wall = 0;
    for (const auto& l : set.lines) {
      if (l.plane_a != set.floor && l.plane_b != set.floor) continue;
      const int other = l.plane_a == set.floor ? l.plane_b : l.plane_a;
      if (std::abs(set.planes[static_cast<std::size_t>(other)].normal.z()) > 0.1) continue;  // walls only
      ++floor_wall;
      ASSERT_TRUE(l.bounded) << describe(set);
      const double length = l.t_max - l.t_min;
      EXPECT_GT(length, 0.3) << describe(set);
      EXPECT_LT(length, 10.0) << describe(set);
      for (const Eigen::Vector3d& end : {l.start(), l.end()}) {
        const Eigen::Vector3d c = camera_T_robot * end;
        ASSERT_GT(c.z(), 0.0);
        const Eigen::Vector2d xn(c.x() / c.z(), c.y() / c.z());
        EXPECT_TRUE(view.exteriorDistance(xn) < 0.03) << "endpoint " << end.transpose() << " out of view";
        // On the floor (z = 0) within the noise.
        EXPECT_NEAR(end.z(), 0.0, 0.03);
      }
    }
    EXPECT_EQ(floor_wall, 2) << describe(set);
  }
}

}  // namespace
}  // namespace wpca::perception
