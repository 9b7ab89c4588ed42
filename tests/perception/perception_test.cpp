// Perception on simulated frames with known geometry (thesis §3.6.3, §3.7.1).
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <map>
#include <random>

#include "wpca/perception/perception.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"
#include "../support/plane_truth.hpp"

namespace wpca::perception {
namespace {

using robot::sim::Pose2;
using robot::sim::World;

const World& world(const std::string& name) {
  static std::map<std::string, World> worlds;
  auto it = worlds.find(name);
  if (it == worlds.end()) {
    auto w = World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/" + name + ".wp");
    if (!w) throw std::runtime_error(w.error().message);
    it = worlds.emplace(name, std::move(*w)).first;
  }
  return it->second;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

// A world plane n·x = d seen from the robot: (Rᵀn)·x = d - n·t.
std::pair<Eigen::Vector3d, double> in_robot(const robot::sim::Polygon& p, const Eigen::Isometry3d& world_T_robot) {
  const Eigen::Vector3d n = world_T_robot.linear().transpose() * p.normal;
  return {n, p.offset_m - p.normal.dot(world_T_robot.translation())};
}

const Plane* matching(const WpSet& set, const Eigen::Vector3d& n, double d, double max_angle_deg, double max_offset_m) {
  for (const auto& p : set.planes)
    if (angle_deg(p.normal, n) < max_angle_deg && std::abs(p.offset_m - d) < max_offset_m) return &p;
  return nullptr;
}

// The segmenters are a table (segmenters.cpp): both named choices are in it,
// and a name that is not is reported by perceive, never replaced by another.
TEST(Segmenters, TheTableHoldsEveryNamedSegmenter) {
  EXPECT_EQ(segmenter_names(), "organized, ransac");
  for (const auto& s : segmenters()) {
    EXPECT_EQ(find_segmenter(s.name), &s);
    EXPECT_FALSE(s.summary.empty()) << s.name;
  }
  EXPECT_EQ(find_segmenter("cape"), nullptr);
  EXPECT_EQ(find_segmenter(""), nullptr);
}

TEST(Segmenters, AnUnknownNameIsAnErrorNotTheDefault) {
  const robot::sim::KinectSimulator kinect(world("lab"));
  const auto frame = kinect.render(Pose2{1.2, 1.2, 135.0 * M_PI / 180.0}.isometry(), 11);
  PerceptionConfig config;
  config.segmenter = "cape";
  const WpSet set = perceive(frame, config);
  EXPECT_EQ(set.status, Status::NoPlanes);
  EXPECT_TRUE(set.planes.empty());
  EXPECT_NE(set.message.find("no segmenter is called 'cape' (known: organized, ransac)"), std::string::npos) << set.message;
}

class CornerScene : public ::testing::TestWithParam<std::string> {};

// The lab's (0,0) corner from (1.2, 1.2), facing it: floor and two walls
// within 1° and 1 cm, the corner within 3 cm and its axes within 2°.
TEST_P(CornerScene, FloorWallsAndWorldFrameMatchTheTruth) {
  const World& lab = world("lab");
  const Pose2 pose{1.2, 1.2, 135.0 * M_PI / 180.0};
  const robot::sim::KinectSimulator kinect(lab);
  const auto frame = kinect.render(pose.isometry(), 11);
  PerceptionConfig config;
  config.segmenter = GetParam();
  const WpSet set = perceive(frame, config);
  ASSERT_EQ(set.status, Status::Ok) << describe(set);
  ASSERT_GE(set.floor, 0);
  int walls = 0;
  for (const auto* truth : lab.structural_planes()) {
    const bool is_floor = truth->name.find("floor") != std::string::npos;
    const bool is_corner_wall = truth->name == "walls.wall1" || truth->name == "walls.wall4";  // y = 0 and x = 0
    if (!is_floor && !is_corner_wall) continue;
    const auto [n, d] = in_robot(*truth, pose.isometry());
    const Plane* found = matching(set, n, d, 1.0, 0.01);
    EXPECT_NE(found, nullptr) << truth->name << " not found within 1° / 1 cm\n" << describe(set);
    walls += !is_floor && found;
  }
  EXPECT_EQ(walls, 2);
  ASSERT_TRUE(set.world_frame) << describe(set);
  const Eigen::Isometry3d robot_T_world_truth = pose.isometry().inverse();  // the world frame is the (0,0) corner
  EXPECT_LT((set.world_frame->robot_T_world.translation() - robot_T_world_truth.translation()).norm(), 0.03);
  for (int axis = 0; axis < 3; ++axis)
    EXPECT_LT(angle_deg(set.world_frame->robot_T_world.linear().col(axis), robot_T_world_truth.linear().col(axis)), 2.0) << axis;
  // Right-handed and orthonormal (Eq. 3.2).
  EXPECT_NEAR(set.world_frame->robot_T_world.linear().determinant(), 1.0, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Segmenters, CornerScene, ::testing::Values("organized", "ransac"));

TEST(Perception, ClutteredSceneStillFindsFloorAndWalls) {
  const World& lab = world("lab");
  const Pose2 pose{3.8, 2.4, -135.0 * M_PI / 180.0};  // towards the (5,0) corner: table, boxes
  ASSERT_FALSE(lab.collides({pose.x_m, pose.y_m}, 0.17));
  const auto frame = robot::sim::KinectSimulator(lab).render(pose.isometry(), 12);
  for (const std::string s : {"organized", "ransac"}) {
    PerceptionConfig config;
    config.segmenter = s;
    const WpSet set = perceive(frame, config);
    ASSERT_GE(set.floor, 0) << describe(set);
    int walls = 0;
    for (const auto* truth : lab.structural_planes()) {
      if (truth->name.find("wall") == std::string::npos) continue;
      const auto [n, d] = in_robot(*truth, pose.isometry());
      walls += matching(set, n, d, 2.0, 0.03) != nullptr;
    }
    EXPECT_GE(walls, 1) << describe(set);
  }
}

// Seeded random poses in both worlds: recall and precision of the planes
// larger than 0.5 m² in view, checked against the simulator's labels.
TEST(Perception, RandomPosesRecallAndPrecision) {
  for (const char* name : {"lab", "atrium"}) {
    const World& w = world(name);
    const robot::sim::KinectSimulator kinect(w);
    std::mt19937_64 rng(2016);
    Eigen::AlignedBox2d box;
    for (const auto& p : w.outline()) box.extend(p);
    std::uniform_real_distribution<double> ux(box.min().x(), box.max().x()), uy(box.min().y(), box.max().y()), yaw(-M_PI, M_PI);
    truth::Score total;
    double recall_sum = 0, precision_sum = 0;
    int frames = 0;
    while (frames < 20) {
      const Pose2 pose{ux(rng), uy(rng), yaw(rng)};
      if (w.collides({pose.x_m, pose.y_m}, 0.4)) continue;
      std::vector<int> labels;
      const auto frame = kinect.render(pose.isometry(), 100 + static_cast<std::uint64_t>(frames), 0.0, &labels);
      const truth::Score s = truth::score(perceive(frame).planes, truth::true_planes(w, frame, labels));
      recall_sum += s.recall();
      precision_sum += s.precision();
      total.add(s);
      ++frames;
    }
    const double recall = recall_sum / frames, precision = precision_sum / frames;
    std::cout << name << ": " << total.truths << " planes > 0.5 m² in 20 frames; recall " << recall << ", precision " << precision
              << ", normal error " << total.mean_angle_deg() << " deg, offset error " << total.mean_offset_m() * 100 << " cm\n";
    EXPECT_GE(recall, 0.8) << name;
    EXPECT_GE(precision, 0.8) << name;
  }
}

// A synthetic frame of one plane n·x = d in the camera frame.
robot::DepthFrame plane_frame(const Eigen::Vector3d& n, double d, const Eigen::Isometry3d& mount) {
  robot::DepthFrame f;
  f.robot_T_camera = mount;
  const auto rays = f.camera.pixel_rays();
  f.depth_m.assign(f.pixels(), NAN);
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const Eigen::Vector3d r(rays[i].x(), rays[i].y(), 1.0);
    const double t = d / n.dot(r);
    if (t > 0.5 && t < 4.5) f.depth_m[i] = static_cast<float>(t);
  }
  return f;
}

TEST(Perception, DegenerateFramesGiveAStatusNotACrash) {
  robot::DepthFrame all_nan;
  all_nan.depth_m.assign(all_nan.pixels(), NAN);
  EXPECT_EQ(perceive(all_nan).status, Status::EmptyFrame);

  robot::DepthFrame empty;
  empty.depth_m.clear();
  EXPECT_EQ(perceive(empty).status, Status::EmptyFrame);

  // The floor alone, seen through the Kinect mount: one plane, the floor, no lines.
  // Floor z = 0 in the robot frame is (Rᵀ z)·x = -t_z in the camera frame.
  const Eigen::Isometry3d mount = robot::kinect_mount();
  const Eigen::Vector3d floor_n_c = mount.linear().transpose() * Eigen::Vector3d::UnitZ();
  const WpSet one = perceive(plane_frame(floor_n_c, -mount.translation().z(), mount));
  ASSERT_EQ(one.planes.size(), 1u) << describe(one);
  EXPECT_EQ(one.floor, 0);
  EXPECT_TRUE(one.lines.empty());
  EXPECT_FALSE(one.world_frame);

  // A wall straight ahead with no floor in view.
  const WpSet wall = perceive(plane_frame(Eigen::Vector3d(0, 0, 1), 2.0, Eigen::Isometry3d::Identity()));
  EXPECT_EQ(wall.status, Status::NoFloor);
  EXPECT_EQ(wall.planes.size(), 1u);
  EXPECT_FALSE(wall.world_frame);
}

TEST(Perception, BackProjectionIsEquation31WithoutDistortion) {
  robot::DepthFrame f;
  f.camera.k1 = f.camera.k2 = f.camera.p1 = f.camera.p2 = f.camera.k3 = 0;
  f.depth_m.assign(f.pixels(), 2.0f);
  const Cloud c = back_project(f, false);
  const int u = 100, v = 300;
  const auto& p = c.points[static_cast<std::size_t>(v * f.camera.width + u)];
  EXPECT_NEAR(p.x(), (u - f.camera.cx) * 2.0 / f.camera.fx, 1e-5);
  EXPECT_NEAR(p.y(), (v - f.camera.cy) * 2.0 / f.camera.fy, 1e-5);
  EXPECT_FLOAT_EQ(p.z(), 2.0f);
}

}  // namespace
}  // namespace wpca::perception
