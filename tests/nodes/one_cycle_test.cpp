// One robot, one cycle (issue 20 §2): the embedded run (embedded::SimRig)
// and the run over DDS (the sensor, perception, beliefs, motion and executor
// nodes in this process) call the same stages, so the same commands with
// the same seed report the same cycle results, in the same units: what the
// base did as executed_rad for a rotation and executed_m for a translation.
// Both robots come from make_robot (services/robot), as `wpca run` makes
// them. DDS domain 145 (rule 6: each test its own).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "wpca/beliefs/store.hpp"
#include "wpca/embedded/sim_rig.hpp"
#include "wpca/executor/executor.hpp"
#include "wpca/nodes/executor_node.hpp"
#include "wpca/nodes/sim_robot_spec.hpp"
#include "wpca/robot/robot.hpp"

namespace {

namespace executor = wpca::executor;
namespace nodes = wpca::nodes;
using namespace std::chrono_literals;

constexpr int kDomain = 145;
constexpr double kDeg = M_PI / 180.0;
const std::string kSource = WPCA_SOURCE_DIR;
const std::string kWorld = kSource + "/examples/worlds/lab.wp";
const wpca::robot::sim::Pose2 kStart{1.59, 2.62, -6 * kDeg};  // tests/run/brain_processes_test.sh's start
constexpr std::uint64_t kSeed = 100;

// A short plan: look, turn both ways, drive forward and back, look again.
std::vector<executor::Command> commands() {
  return {executor::take_data(),       executor::rotate(30 * kDeg), executor::translate(0.4), executor::take_data(),
          executor::rotate(-45 * kDeg), executor::translate(-0.3),  executor::rotate(90 * kDeg), executor::take_data()};
}

wpca::beliefs::RevisionConfig revision() {
  wpca::beliefs::RevisionConfig c;
  c.adopt_world_frame_on_sight = false;  // as SimRig and wpca run: state 14 adopts it
  return c;
}

std::vector<executor::CycleResult> run_embedded(const executor::LoadedProgram& program) {
  wpca::embedded::RigOptions options;
  options.world_path = kWorld;
  options.start = kStart;
  options.seed = kSeed;
  wpca::robot::RobotConfig config;
  config.embedded = wpca::robot::EmbeddedConfig{&program.program, options};
  auto robot = wpca::robot::make_robot(std::move(config));
  EXPECT_TRUE(robot) << robot.error().message;
  std::vector<executor::CycleResult> out;
  if (!robot) return out;
  executor::Ports& ports = *(*robot)->ports();
  std::uint64_t seq = 0;
  for (const auto& c : commands()) {
    auto r = ports.run(++seq, c);
    EXPECT_TRUE(r) << executor::describe(c) << ": " << r.error().message;
    if (!r) return out;
    out.push_back(std::move(*r));
  }
  return out;
}

std::vector<executor::CycleResult> run_over_dds(const executor::LoadedProgram& program) {
  std::vector<executor::CycleResult> out;
  auto store = wpca::beliefs::BeliefStore::from_program("symmbot", program.program, revision());
  EXPECT_TRUE(store) << store.error().message;
  if (!store) return out;
  nodes::SimRobotSpec spec;
  spec.world_path = kWorld;
  spec.start = kStart;
  spec.seed = kSeed;
  spec.robot_T_camera = wpca::beliefs::pose(*store->find("camera_pose"));
  wpca::robot::RobotConfig config;  // what `wpca run` starts: every service of the simulated Symmbot
  config.node = {kDomain, "symmbot"};
  config.perception = wpca::perception::PerceptionConfig{};
  config.sim_sensor = spec;
  config.motion = spec;
  config.executor = nodes::ExecutorNodeOptions{};
  config.executor->start_truth = kStart.isometry();
  config.open_store = [&store]() -> wpca::Expected<wpca::robot::StoreParts> {
    return wpca::robot::StoreParts{std::make_unique<wpca::beliefs::BeliefStore>(std::move(*store)), nullptr};
  };
  auto robot = wpca::robot::make_robot(std::move(config));
  EXPECT_TRUE(robot) << robot.error().message;
  if (!robot) return out;
  nodes::ExecutorNode* brain = (*robot)->executor();
  auto last = brain->wait_for_store();
  EXPECT_TRUE(last) << last.error().message;
  if (!last) return out;
  std::uint64_t seq = *last;
  for (const auto& c : commands()) {
    auto r = (*robot)->ports()->run(++seq, c);
    EXPECT_TRUE(r) << executor::describe(c) << ": " << r.error().message;
    if (!r) return out;
    out.push_back(std::move(*r));
  }
  return out;
}

TEST(OneCycle, EmbeddedAndDdsRunsReportTheSameExecutedMotionsInTheSameUnits) {
  auto program = executor::load_program(kSource + "/examples/plans/find_world_frame.wp");
  ASSERT_TRUE(program) << program.error().message;
  const std::vector<executor::CycleResult> embedded = run_embedded(*program);
  const std::vector<executor::CycleResult> dds = run_over_dds(*program);
  const std::vector<executor::Command> plan = commands();
  ASSERT_EQ(embedded.size(), plan.size());
  ASSERT_EQ(dds.size(), plan.size());
  for (std::size_t i = 0; i < plan.size(); ++i) {
    SCOPED_TRACE(testing::Message() << "cycle " << i + 1 << ": " << executor::describe(plan[i]));
    const auto& e = embedded[i];
    const auto& d = dds[i];
    // The same stage on both paths: the same numbers, bit for bit.
    EXPECT_EQ(e.executed_rad, d.executed_rad);
    EXPECT_EQ(e.executed_m, d.executed_m);
    EXPECT_EQ(e.bumped, d.bumped);
    EXPECT_EQ(e.belief_count, d.belief_count);
    EXPECT_EQ(e.world_frame_known, d.world_frame_known);
    EXPECT_EQ(e.percept.has_value(), d.percept.has_value());
    if (e.percept && d.percept) {
      EXPECT_EQ(e.percept->planes.size(), d.percept->planes.size());
    }
    // ... in the units of the command: radians, metres, within the drive's noise.
    switch (plan[i].kind) {
      case executor::Command::Kind::Rotate: {
        // Table 3.1, compensated: unbiased, within 4 sigma of the commanded angle.
        const double sigma_deg = std::sqrt(wpca::motion::MotionModel{}.rotation_error(plan[i].value / kDeg).variance_deg2);
        EXPECT_NEAR(e.executed_rad, plan[i].value, 4 * sigma_deg * kDeg);
        EXPECT_GT(e.executed_rad * plan[i].value, 0.0);  // the same sign: not degrees, not swapped
        EXPECT_EQ(e.executed_m, 0.0);
        break;
      }
      case executor::Command::Kind::Translate:
        ASSERT_FALSE(e.bumped);
        EXPECT_NEAR(e.executed_m, plan[i].value, 0.03);  // Eq. 3.3, compensated
        EXPECT_EQ(e.executed_rad, 0.0);
        break;
      default:
        EXPECT_EQ(e.executed_rad, 0.0);
        EXPECT_EQ(e.executed_m, 0.0);
        break;
    }
  }
}

}  // namespace
