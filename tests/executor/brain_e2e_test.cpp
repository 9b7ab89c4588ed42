// End to end in the simulator (issue: the BDI brain): from seeded start
// poses in the lab and the atrium, Find Floor then Find World Frame succeed
// within a bounded number of cycles, and the adopted world frame lies on the
// concave room corner it claims (the corners come from the world file).
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "wpca/embedded/sim_rig.hpp"
#include "wpca/executor/executor.hpp"
#include "wpca/sensor/source.hpp"

namespace {
using namespace wpca;

const std::string kSource = WPCA_SOURCE_DIR;
constexpr std::uint64_t kMaxCycles = 200;

struct Case {
  std::string world;
  std::size_t index;  // which of the seeded start poses
};

std::string name_of(const testing::TestParamInfo<Case>& info) { return fmt::format("{}_{}", info.param.world, info.param.index); }

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

class FindWorldFrame : public testing::TestWithParam<Case> {};

TEST_P(FindWorldFrame, AdoptsAConcaveRoomCornerWithin5cmAnd2Degrees) {
  const Case c = GetParam();
  auto program = executor::load_program(kSource + "/examples/plans/find_world_frame.wp");
  ASSERT_TRUE(program) << program.error().message;
  const std::string world_path = kSource + "/examples/worlds/" + c.world + ".wp";
  auto world = robot::sim::World::load(world_path);
  ASSERT_TRUE(world) << world.error().message;
  const auto starts = sensor::random_poses(*world, 10, 2026);
  ASSERT_GT(starts.size(), c.index);

  embedded::RigOptions options;
  options.world_path = world_path;
  options.start = starts[c.index];
  options.seed = 100 + c.index;
  auto rig = embedded::SimRig::create(program->program, options);
  ASSERT_TRUE(rig) << rig.error().message;
  executor::ExecutorOptions eo;
  eo.max_cycles = kMaxCycles;
  auto brain = executor::Executor::create(program->plans, **rig, eo);
  ASSERT_TRUE(brain) << brain.error().message;
  std::string log;
  const auto finish = (*brain)->run([&](const executor::CycleReport& r) {
    log += fmt::format("{} {}/{}/{} {}{}\n", r.seq, r.goal, r.plan, r.state, r.action, r.result.bumped ? " BUMP" : "");
  });
  SCOPED_TRACE(log);
  ASSERT_EQ(finish, executor::Finish::Terminated) << (*brain)->why();
  const auto& done = (*brain)->plans_done();
  ASSERT_GE(done.size(), 2u);
  EXPECT_EQ(done[0], "find_floor_plane");
  EXPECT_EQ(done[done.size() - 2], "find_world_frame");

  Eigen::Isometry3d sim_T_world;
  ASSERT_TRUE((*rig)->world_frame_in_sim(sim_T_world));
  const auto corners = world->room_corners();
  ASSERT_FALSE(corners.empty());
  const Eigen::Vector3d origin = sim_T_world.translation();
  const auto* nearest = &corners.front();
  for (const auto& k : corners)
    if ((k.position - origin).norm() < (nearest->position - origin).norm()) nearest = &k;
  const double offset_m = (nearest->position - origin).norm();
  EXPECT_LT(offset_m, 0.05) << fmt::format("origin ({:.3f}, {:.3f}, {:.3f}) is {:.3f} m from the corner ({:.2f}, {:.2f})", origin.x(), origin.y(),
                                           origin.z(), offset_m, nearest->position.x(), nearest->position.y());
  EXPECT_LT(angle_deg(sim_T_world.linear().col(0), nearest->x_axis), 2.0);
  EXPECT_LT(angle_deg(sim_T_world.linear().col(1), nearest->y_axis), 2.0);
  EXPECT_LT(angle_deg(sim_T_world.linear().col(2), Eigen::Vector3d::UnitZ()), 2.0);
  // The store agrees: the world frame is known, the floor and gravity are known.
  EXPECT_TRUE((*rig)->store().world_frame_known());
  EXPECT_LE(beliefs::BeliefStore::uncertainty_level(*(*rig)->store().find("floor")), 0.1);
  // State 14 also kept the registered RGB of the corner's frame: belief 11 (IMAGE2).
  const auto* image = (*rig)->store().find("world_frame_image");
  ASSERT_NE(image, nullptr);
  // [w, h, fx, fy, cx, cy, camera_T_world (16)]: the camera that took it, for matching (§5.5.1).
  ASSERT_EQ(image->value.size(), 22u);
  EXPECT_EQ(image->value[0], 512);
  EXPECT_EQ(image->value[1], 424);
  EXPECT_EQ(image->value[2], robot::CameraIntrinsics::kinect_v2().fx);
  EXPECT_EQ(image->image.size(), 512u * 424u * 3u);
  RecordProperty("cycles", static_cast<int>((*brain)->cycles()));
  std::printf("%s start (%.2f, %.2f, %.0f deg): %llu cycles, corner (%.2f, %.2f) off by %.3f m\n", name_of({c, 0}).c_str(), options.start.x_m,
              options.start.y_m, options.start.yaw_rad * 180 / M_PI, static_cast<unsigned long long>((*brain)->cycles()), nearest->position.x(),
              nearest->position.y(), offset_m);
}

std::vector<Case> cases() {
  std::vector<Case> out;
  for (std::size_t i = 0; i < 10; ++i) out.push_back({"lab", i});
  for (std::size_t i = 0; i < 5; ++i) out.push_back({"atrium", i});
  return out;
}
INSTANTIATE_TEST_SUITE_P(Sim, FindWorldFrame, testing::ValuesIn(cases()), name_of);

}  // namespace

// The WP motion programs (thesis §3.5): the straight line and the square end
// within the motion model's expected error of their targets (3 sigma of the
// odometry covariance Algorithm 9 predicts, plus 2 cm for the bias left after
// compensation).
namespace {

struct MotionCase {
  std::string file, plan;
  Eigen::Vector2d target_in_robot_m;  // where the plan ends, in the start's robot frame (x right, y forward)
  double turn_deg;                    // the net heading change
  std::uint64_t seed;
};

std::string motion_name(const testing::TestParamInfo<MotionCase>& info) { return fmt::format("{}_seed{}", info.param.plan, info.param.seed); }

class MotionPrograms : public testing::TestWithParam<MotionCase> {};

TEST_P(MotionPrograms, EndWithinTheExpectedErrorOfTheTarget) {
  const MotionCase c = GetParam();
  auto program = executor::load_program(kSource + "/examples/plans/" + c.file);
  ASSERT_TRUE(program) << program.error().message;
  embedded::RigOptions options;
  options.world_path = kSource + "/examples/worlds/atrium.wp";  // open floor around (6, 2)
  options.start = {6.0, 2.0, 0.0};
  options.seed = c.seed;
  auto rig = embedded::SimRig::create(program->program, options);
  ASSERT_TRUE(rig) << rig.error().message;
  executor::ExecutorOptions eo;
  eo.plan = c.plan;
  auto brain = executor::Executor::create(program->plans, **rig, eo);
  ASSERT_TRUE(brain) << brain.error().message;
  std::string log;
  const auto finish = (*brain)->run([&](const executor::CycleReport& r) { log += fmt::format("{} {}{}\n", r.seq, r.action, r.result.bumped ? " BUMP" : ""); });
  SCOPED_TRACE(log);
  ASSERT_EQ(finish, executor::Finish::PlanDone) << (*brain)->why();

  const auto& start = options.start;
  const Eigen::Vector2d right(std::cos(start.yaw_rad), std::sin(start.yaw_rad)), forward(-std::sin(start.yaw_rad), std::cos(start.yaw_rad));
  const Eigen::Vector2d target = Eigen::Vector2d(start.x_m, start.y_m) + c.target_in_robot_m.x() * right + c.target_in_robot_m.y() * forward;
  const auto& end = (*rig)->drive().pose();
  const Eigen::Matrix3d cov = (*rig)->motion().odometry().covariance;
  const double sigma_xy = std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov.topLeftCorner<2, 2>()).eigenvalues().maxCoeff());
  const double sigma_yaw = std::sqrt(cov(2, 2));
  const double miss_m = (Eigen::Vector2d(end.x_m, end.y_m) - target).norm();
  const double turn_rad = c.turn_deg * M_PI / 180.0;
  const double yaw_miss = std::abs(std::remainder(end.yaw_rad - start.yaw_rad - turn_rad, 2 * M_PI));
  EXPECT_LT(miss_m, 3 * sigma_xy + 0.02) << fmt::format("ended at ({:.3f}, {:.3f}), target ({:.3f}, {:.3f}); sigma {:.3f} m", end.x_m, end.y_m,
                                                          target.x(), target.y(), sigma_xy);
  EXPECT_LT(yaw_miss, 3 * sigma_yaw + 0.5 * M_PI / 180) << fmt::format("heading off by {:.2f} deg; sigma {:.2f} deg", yaw_miss * 180 / M_PI,
                                                                       sigma_yaw * 180 / M_PI);
  // The odometry's own estimate is the target (compensation makes the mean motion the commanded one).
  const auto& odom = (*rig)->motion().odometry();
  const Eigen::Vector2d odom_end = Eigen::Vector2d(start.x_m, start.y_m) + odom.x_m * right + odom.y_m * forward;
  EXPECT_LT((odom_end - target).norm(), 1e-6);
  std::printf("%s seed %llu: missed the target by %.3f m (3 sigma %.3f m), heading by %.2f deg\n", c.plan.c_str(),
              static_cast<unsigned long long>(c.seed), miss_m, 3 * sigma_xy, yaw_miss * 180 / M_PI);
}

std::vector<MotionCase> motion_cases() {
  std::vector<MotionCase> out;
  for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
    out.push_back({"straight_line.wp", "go_straight", {std::sqrt(2.0), std::sqrt(2.0)}, -45.0, seed});  // dir (1,1), 2 m: 45 deg right
    out.push_back({"straight_line.wp", "go_to_b", {2.0, 1.0}, -std::atan2(2.0, 1.0) * 180 / M_PI, seed});
    out.push_back({"drive_square.wp", "drive_square_by_hand", {0.0, 0.0}, 360.0, seed});
    out.push_back({"drive_square.wp", "drive_square_ccw", {0.0, 0.0}, 270.0, seed});  // the trace ends on the fourth side: three turns
  }
  return out;
}
INSTANTIATE_TEST_SUITE_P(Sim, MotionPrograms, testing::ValuesIn(motion_cases()), motion_name);

}  // namespace
