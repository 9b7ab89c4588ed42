// The localization benchmark's arithmetic (bench/map_metrics.hpp, issue 23
// §3) on trajectories whose errors are worked out by hand; the 2-sigma
// ellipse the bird's-eye PNG draws and the true world frame the truth is
// measured in (report.hpp).
#include <cmath>

#include <gtest/gtest.h>

#include "map_metrics.hpp"
#include "report.hpp"
#include "wpca/robot/sim/world.hpp"

namespace wpca::bench {
namespace {

Eigen::Isometry3d at(double x, double y, double yaw_deg = 0, double z = 0) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.translation() = Eigen::Vector3d(x, y, z);
  return p;
}

TEST(MapMetrics, StatisticsAsEvoComputesThem) {
  const Stats s = statistics({3, 1, 2, 4});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.min, 1);
  EXPECT_DOUBLE_EQ(s.max, 4);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);  // even count: the two middle values' mean
  EXPECT_DOUBLE_EQ(s.sse, 30);      // 1 + 4 + 9 + 16
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));  // population: (2.25 + 0.25 + 0.25 + 2.25) / 4
  EXPECT_DOUBLE_EQ(statistics({2, 9, 4}).median, 4);
  const Stats none = statistics({});
  EXPECT_EQ(none.count, 0u);
  EXPECT_DOUBLE_EQ(none.rmse, 0);
}

TEST(MapMetrics, AteIsThePositionErrorWithNoAlignment) {
  const Trajectory ref{at(0, 0), at(1, 0), at(2, 0), at(3, 0)};
  const Trajectory est{at(0, 0.1), at(1, -0.1), at(2.3, 0.4, 25), at(3, 0)};
  const auto e = ape_translation(est, ref);
  ASSERT_EQ(e.size(), 4u);
  EXPECT_NEAR(e[0], 0.1, 1e-12);
  EXPECT_NEAR(e[1], 0.1, 1e-12);
  EXPECT_NEAR(e[2], 0.5, 1e-12);  // a 3-4-5 triangle; the yaw does not count
  EXPECT_NEAR(e[3], 0.0, 1e-12);
  EXPECT_NEAR(statistics(e).rmse, std::sqrt(0.27 / 4), 1e-12);
  // A constant offset stays in the ATE: nothing is aligned away.
  Trajectory shifted;
  for (const auto& p : ref) shifted.push_back(Eigen::Translation3d(0.2, 0, 0) * p);
  EXPECT_NEAR(statistics(ape_translation(shifted, ref)).rmse, 0.2, 1e-12);
  EXPECT_THROW((void)ape_translation(est, {at(0, 0)}), std::invalid_argument);
}

TEST(MapMetrics, LocationErrorIsOnTheFloorAndAngularErrorIsTheYawDifference) {
  EXPECT_NEAR(location_errors({at(1, 1, 0, 0.5)}, {at(1, 1)})[0], 0.0, 1e-12);
  EXPECT_NEAR(ape_translation({at(1, 1, 0, 0.5)}, {at(1, 1)})[0], 0.5, 1e-12);
  EXPECT_NEAR(location_errors({at(4, 5)}, {at(1, 1)})[0], 5.0, 1e-12);
  EXPECT_NEAR(angular_errors_deg({at(0, 0, 30)}, {at(0, 0, -20)})[0], 50.0, 1e-9);
  EXPECT_NEAR(angular_errors_deg({at(0, 0, 170)}, {at(0, 0, -170)})[0], 20.0, 1e-9);  // wrapped
}

TEST(MapMetrics, PairsOneMetreOfTravelApartAsEvoChoosesThem) {
  // Positions every 0.5 m along x: the path reaches 1 m at index 2, then again at 4 and 6.
  const Trajectory ref{at(0, 0), at(0.5, 0), at(1, 0), at(1.5, 0), at(2, 0), at(2.5, 0), at(3, 0)};
  const auto pairs = pairs_by_path(ref, 1.0);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0], (std::pair<std::size_t, std::size_t>{2, 4}));
  EXPECT_EQ(pairs[1], (std::pair<std::size_t, std::size_t>{4, 6}));
  // Turning on the spot is no travel.
  EXPECT_TRUE(pairs_by_path({at(0, 0), at(0, 0, 90), at(0, 0, 180)}, 1.0).empty());
}

TEST(MapMetrics, RpeComparesTheMotionBetweenThePairs) {
  const Trajectory ref{at(0, 0), at(0.5, 0), at(1, 0), at(1.5, 0), at(2, 0), at(2.5, 0), at(3, 0)};
  Trajectory est = ref;
  // The estimate is 0.2 m off to the side at index 4 only: the 2->4 motion
  // is (1, 0.2) instead of (1, 0), the 4->6 one (1, -0.2).
  est[4] = at(2, 0.2);
  auto r = rpe(est, ref, 1.0);
  ASSERT_EQ(r.translation_m.size(), 2u);
  EXPECT_NEAR(r.translation_m[0], 0.2, 1e-12);
  EXPECT_NEAR(r.translation_m[1], 0.2, 1e-12);
  EXPECT_NEAR(r.rotation_deg[0], 0.0, 1e-6);
  EXPECT_NEAR(r.rotation_deg[1], 0.0, 1e-6);
  // And turned 10 degrees at index 6: that pair's rotation error is 10
  // degrees, its translation error unchanged (the rotation is at its end).
  est[6] = at(3, 0, 10);
  r = rpe(est, ref, 1.0);
  EXPECT_NEAR(r.translation_m[1], 0.2, 1e-12);
  EXPECT_NEAR(r.rotation_deg[1], 10.0, 1e-9);
  // A constant offset of the whole estimate leaves every relative motion right.
  Trajectory shifted;
  for (const auto& p : ref) shifted.push_back(Eigen::Translation3d(0.3, -0.1, 0) * p);
  r = rpe(shifted, ref, 1.0);
  EXPECT_NEAR(statistics(r.translation_m).max, 0.0, 1e-12);
}

TEST(MapMetrics, EvoBlockPrintsEveryStatistic) {
  const std::string text = evo_block("APE w.r.t. translation part (m)", "(not aligned)", statistics({1, 3}));
  EXPECT_EQ(text,
            "APE w.r.t. translation part (m)\n(not aligned)\n\n"
            "       max\t3.000000\n      mean\t2.000000\n    median\t2.000000\n       min\t1.000000\n"
            "      rmse\t2.236068\n       sse\t10.000000\n       std\t1.000000\n");
}

TEST(SigmaEllipse, TwoSigmaAxesAlongTheEigenvectors) {
  auto e = report::sigma_ellipse((Eigen::Matrix2d() << 4e-4, 0, 0, 1e-4).finished());
  ASSERT_TRUE(e);
  EXPECT_NEAR(e->major_m, 0.04, 1e-12);  // 2 * 2 cm
  EXPECT_NEAR(e->minor_m, 0.02, 1e-12);
  EXPECT_NEAR(std::abs(e->angle_rad), 0.0, 1e-9);
  e = report::sigma_ellipse((Eigen::Matrix2d() << 1e-4, 0, 0, 4e-4).finished());
  ASSERT_TRUE(e);
  EXPECT_NEAR(e->angle_rad, M_PI / 2, 1e-9);
  // 45 degrees: variance 5 along (1, 1), 1 across it.
  e = report::sigma_ellipse((Eigen::Matrix2d() << 3, 2, 2, 3).finished(), 1.0);
  ASSERT_TRUE(e);
  EXPECT_NEAR(e->major_m, std::sqrt(5.0), 1e-12);
  EXPECT_NEAR(e->minor_m, 1.0, 1e-12);
  EXPECT_NEAR(e->angle_rad, M_PI / 4, 1e-9);
  EXPECT_FALSE(report::sigma_ellipse((Eigen::Matrix2d() << 1, 0, 0, -1).finished()));  // not a covariance
  EXPECT_FALSE(report::sigma_ellipse((Eigen::Matrix2d() << 1, 0.5, 0, 1).finished()));  // not symmetric
}

// The truth's world frame: the true room corner the adopted frame lies at,
// with the adopted frame's axes (x, y the walls' inward normals, x × y = +z).
TEST(TrueWorldFrame, TheTrueCornerNearestTheAdoptedFrame) {
  auto world = robot::sim::World::load(WPCA_SOURCE_DIR "/examples/worlds/lab.wp", "");
  ASSERT_TRUE(world) << world.error().message;
  const auto corners = world->room_corners();
  ASSERT_FALSE(corners.empty());
  for (const auto& c : corners) {
    Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
    truth.linear().col(0) = c.x_axis;
    truth.linear().col(1) = c.y_axis;
    truth.linear().col(2) = Eigen::Vector3d::UnitZ();
    truth.translation() = c.position;
    // An adopted frame 3 mm and 1 degree off the corner.
    Eigen::Isometry3d adopted = truth * Eigen::AngleAxisd(1.0 * M_PI / 180, Eigen::Vector3d::UnitZ());
    adopted.translation() += Eigen::Vector3d(0.003, 0, 0);
    const auto f = report::true_world_frame(*world, adopted);
    EXPECT_TRUE(f.at_true_corner) << f.source;
    EXPECT_TRUE(f.sim_T_true.isApprox(truth, 1e-9)) << f.sim_T_true.matrix();
    EXPECT_NEAR(f.offset_m, 0.003, 1e-9);
    EXPECT_NEAR(f.angle_deg, 1.0, 1e-6);
    // The robot at the corner's frame origin, facing along x, is there in the true frame.
    const Eigen::Isometry3d sim_T_robot = truth * Eigen::Translation3d(1.0, 0.5, 0.0);
    EXPECT_TRUE((f.sim_T_true.inverse() * sim_T_robot).translation().isApprox(Eigen::Vector3d(1.0, 0.5, 0.0), 1e-9));
    // Axes a quarter turn off are not that corner's frame: the adopted one stands in.
    const Eigen::Isometry3d turned = truth * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ());
    const auto g = report::true_world_frame(*world, turned);
    EXPECT_FALSE(g.at_true_corner);
    EXPECT_TRUE(g.sim_T_true.isApprox(turned, 1e-12));
  }
  // Far from every corner: the adopted frame stands in, and says so.
  Eigen::Isometry3d middle = Eigen::Isometry3d::Identity();
  middle.translation() = Eigen::Vector3d(2.5, 2.0, 0);
  const auto f = report::true_world_frame(*world, middle);
  EXPECT_FALSE(f.at_true_corner);
  EXPECT_NE(f.source.find("sim_T_world"), std::string::npos);
}

}  // namespace
}  // namespace wpca::bench
