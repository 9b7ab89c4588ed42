// The reference floor for coverage (robot/sim's reachable_floor), against a
// hand computation of the atrium's floor.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "wpca/robot/sim/free_floor.hpp"

namespace wpca::robot::sim {
namespace {

const World& atrium() {
  static const World w = [] {
    auto loaded = World::load(std::string(WPCA_SOURCE_DIR) + "/examples/worlds/atrium.wp");
    if (!loaded) throw std::runtime_error(loaded.error().message);
    return std::move(*loaded);
  }();
  return w;
}

constexpr double kRadius = 0.17;  // the Create (MotionModel::robot_radius_m)
constexpr double kCell = 0.05;
const Eigen::Vector2d kStart(6.0, 2.5);  // the middle of the hall
// The corridor mouths on the hall's north wall (y = 5), fenced as in the thesis's Figure 5.10(b).
const std::vector<VirtualWall> kMouths{{{2.0, 5.0}, {3.5, 5.0}}, {{8.5, 5.0}, {10.0, 5.0}}};

// By hand: the 12 x 5 m hall less four pillars (r 0.3 m) and two benches
// (1.8 x 0.45 m), less what a disc of radius r cannot reach in each 90°
// inside corner, r² (1 - π/4). Each 1.5 x 3 m corridor adds 4.5 m² and two
// more inside corners at its end.
double corner_loss() { return kRadius * kRadius * (1 - M_PI / 4); }
double hall_m2() { return 12.0 * 5.0 - 4 * M_PI * 0.3 * 0.3 - 2 * 1.8 * 0.45 - 4 * corner_loss(); }

TEST(ReachableFloor, VirtualWallsKeepTheCorridorsOut) {
  const GridMask m = reachable_floor(atrium(), kStart, kRadius, kCell, kMouths);
  RecordProperty("area_m2", std::to_string(m.area_m2()));
  EXPECT_NEAR(m.area_m2(), hall_m2(), 0.3) << "hand computation " << hall_m2() << " m2";
  EXPECT_FALSE(m.contains({2.75, 6.5}));
  EXPECT_FALSE(m.contains({9.25, 6.5}));
  for (int iy = 0; iy < m.height; ++iy)
    for (int ix = 0; ix < m.width; ++ix)
      if (m.at(ix, iy)) {
        EXPECT_LT(m.center(ix, iy).y(), 5.0) << m.center(ix, iy).transpose();
      }
  // The floor up to the fence is covered (the disc sweeps to the mouth), and around the furniture.
  EXPECT_TRUE(m.contains({2.75, 4.95}));
  EXPECT_TRUE(m.contains({1.5, 0.05}));   // between pillar 1 and the south wall
  EXPECT_TRUE(m.contains({3.0, 3.7}));   // just north of the west bench
  EXPECT_FALSE(m.contains({1.5, 1.0}));   // inside a pillar
  EXPECT_FALSE(m.contains({3.0, 3.4}));   // under a bench
  EXPECT_FALSE(m.contains({0.01, 0.01}));  // the corner the disc cannot reach
}

TEST(ReachableFloor, WithoutVirtualWallsTheCorridorsAreReached) {
  const GridMask m = reachable_floor(atrium(), kStart, kRadius, kCell, {});
  RecordProperty("area_m2", std::to_string(m.area_m2()));
  const double expected = hall_m2() + 2 * (1.5 * 3.0 - 2 * corner_loss());
  EXPECT_NEAR(m.area_m2(), expected, 0.35) << "hand computation " << expected << " m2";
  EXPECT_TRUE(m.contains({2.75, 6.5}));
  EXPECT_TRUE(m.contains({9.25, 7.9}));
}

TEST(ReachableFloor, AThinRobotDoesNotSlipThroughAVirtualWall) {
  const GridMask m = reachable_floor(atrium(), kStart, 0.01, kCell, kMouths);
  EXPECT_FALSE(m.contains({2.75, 6.5}));
  EXPECT_TRUE(m.contains({2.75, 4.97}));
}

TEST(ReachableFloor, AStartWhereTheDiscDoesNotFitReachesNothing) {
  EXPECT_EQ(reachable_floor(atrium(), {1.5, 1.0}, kRadius, kCell).count(), 0u);   // in a pillar
  EXPECT_EQ(reachable_floor(atrium(), {0.1, 2.5}, kRadius, kCell).count(), 0u);   // touching the west wall
  EXPECT_EQ(reachable_floor(atrium(), {50, 50}, kRadius, kCell).count(), 0u);     // outside
  EXPECT_EQ(reachable_floor(atrium(), kStart, kRadius, 0.0).count(), 0u);         // no grid
}

}  // namespace
}  // namespace wpca::robot::sim
