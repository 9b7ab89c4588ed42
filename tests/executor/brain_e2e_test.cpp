// End to end in the simulator (issue: the BDI brain): from seeded start
// poses in the lab and the atrium, Find Floor then Find World Frame succeed
// within a bounded number of cycles, and the adopted world frame lies on the
// concave room corner it claims (the corners come from the world file).
#include <gtest/gtest.h>

#include <cmath>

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
