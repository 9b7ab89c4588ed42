// The real pipeline: the simulated lab rendered by the Kinect model,
// perception (§3.6.3), then the store (§3.6.4, §3.2.3, §3.2.5) with
// ground-truth odometry, turning in place in front of the (0,0) corner.
#include <gtest/gtest.h>

#include <iostream>

#include "wpca/beliefs/store.hpp"
#include "wpca/perception/perception.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"
#include "scenes.hpp"

namespace wpca::beliefs {
namespace {

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

TEST(Pipeline, LabTourEndsWithOneBeliefPerWallAndFindsCornersAndPairs) {
  auto lab = robot::sim::World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/lab.wp");
  ASSERT_TRUE(lab) << lab.error().message;
  const robot::sim::KinectSimulator kinect(*lab);
  BeliefStore store = test::symmbot_store("symmbot");

  // Facing the (0,0) corner first (the world frame), then a full turn in 45° steps.
  for (int i = 0; i < 8; ++i) {
    const robot::sim::Pose2 pose{1.2, 1.2, (135.0 + 45.0 * i) * M_PI / 180.0};
    const auto depth = kinect.render(pose.isometry(), 40 + static_cast<std::uint64_t>(i));
    Observation o;
    o.robot_id = "symmbot";
    o.seq = static_cast<std::uint64_t>(i + 1);
    o.wps = perception::perceive(depth);
    o.has_odometry = true;
    o.odom_T_robot = depth.world_T_robot;
    auto r = store.revise(o);
    ASSERT_TRUE(r) << r.error().message;
    if (i == 0) {
      ASSERT_TRUE(r->world_frame_known) << perception::describe(o.wps);
    }
  }

  // The adopted world frame is the lab's (0,0) corner, so the lab's own
  // planes are the truth. Each wall: exactly one plane belief.
  ASSERT_EQ(store.ids_of(BeliefType::WorldFrame).size(), 1u);
  int walls = 0;
  for (const auto* truth : lab->structural_planes()) {
    if (truth->name.find("wall") == std::string::npos || std::abs(truth->normal.z()) > 0.5) continue;  // the room is named walls: skip its floor
    ++walls;
    int matches = 0;
    for (BeliefId id : store.ids_of(BeliefType::Plane)) {
      const Belief& b = *store.find(id);
      if (angle_deg(b.as<PlaneValue>().normal, truth->normal) < 5.0 && std::abs(b.as<PlaneValue>().offset_m - truth->offset_m) < 0.1) ++matches;
    }
    EXPECT_EQ(matches, 1) << truth->name;
  }
  EXPECT_EQ(walls, 4);

  // The room's corners (concave, on the floor at the outline's vertices).
  auto corners = store.query("e wr [R x R] wr Z3 where kind == concave");
  ASSERT_TRUE(corners);
  int room_corners = 0;
  for (const auto& v : lab->outline())
    for (const auto& c : corners->matches)
      if (c.type == BeliefType::Corner && (c.as<CornerValue>().position - Eigen::Vector3d(v.x(), v.y(), 0)).norm() < 0.1) {
        ++room_corners;
        break;
      }
  EXPECT_GE(room_corners, 3);  // (0,0) (the world frame), (0,4), (5,4); furniture hides (5,0)
  // Opposite walls: 5 m (west-east) and 4 m (south-north) apart.
  auto opposite = store.query("opposite_walls");
  ASSERT_TRUE(opposite);
  bool five = false, four = false;
  for (const auto& p : opposite->matches) {
    five = five || std::abs(p.as<PlanePairValue>().separation_m - 5.0) < 0.1;
    four = four || std::abs(p.as<PlanePairValue>().separation_m - 4.0) < 0.1;
  }
  EXPECT_TRUE(five);
  EXPECT_TRUE(four);
  if (HasFailure()) std::cout << store.describe();
}

}  // namespace
}  // namespace wpca::beliefs
