// make_robot (services/robot): the composition root starts what a RobotConfig
// asks for and nothing else, in its order, and a refusal leaves no service
// running (DDS domain 193).
#include <gtest/gtest.h>

#include "wpca/robot/robot.hpp"
#include "wpca/wplang/compiler.hpp"

namespace wpca {
namespace {

constexpr int kDomain = 193;
const std::string kSource = WPCA_SOURCE_DIR;

Expected<robot::StoreParts> symmbot_store() {
  auto program = lang::load_program(kSource + "/examples/robots/symmbot.wp");
  if (!program) return program.error();
  auto store = beliefs::BeliefStore::from_program("symmbot", *program);
  if (!store) return store.error();
  return robot::StoreParts{std::make_unique<beliefs::BeliefStore>(std::move(*store)), nullptr};
}

TEST(MakeRobot, AnEmptyConfigRunsNoService) {
  auto r = robot::make_robot({});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ((*r)->frames(), nullptr);
  EXPECT_EQ((*r)->perception(), nullptr);
  EXPECT_EQ((*r)->sim_sensor(), nullptr);
  EXPECT_EQ((*r)->motion(), nullptr);
  EXPECT_EQ((*r)->executor(), nullptr);
  EXPECT_EQ((*r)->beliefs(), nullptr);
  EXPECT_EQ((*r)->fleet(), nullptr);
}

// What `wpca replay` assembles: simulated frames -> perception -> the store, in lockstep.
TEST(MakeRobot, AReplayRobotPutsEveryFrameIntoItsStore) {
  sensor::SimSpec spec;
  spec.world_path = kSource + "/examples/worlds/lab.wp";
  spec.poses = {{1.0, 1.0, -0.785}, {1.0, 1.0, -0.35}};
  auto source = sensor::open_source(spec);
  ASSERT_TRUE(source) << source.error().message;
  robot::RobotConfig config;
  config.node = {kDomain, "symmbot"};
  config.perception = perception::PerceptionConfig{};
  config.open_store = symmbot_store;
  config.frames = std::move(*source);
  auto r = robot::make_robot(std::move(config));
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_NE((*r)->frames(), nullptr);
  ASSERT_NE((*r)->beliefs(), nullptr);
  EXPECT_EQ((*r)->executor(), nullptr);
  auto sent = (*r)->frames()->wait_done();
  ASSERT_TRUE(sent) << sent.error().message;
  EXPECT_EQ(*sent, 2u);
  EXPECT_EQ((*r)->beliefs()->last_seq(), 2u);
  (*r)->stop_inputs();
  EXPECT_EQ((*r)->perception(), nullptr);
  EXPECT_GT((*r)->beliefs()->snapshot().size(), 12u);  // the 12 innate beliefs and what the frames showed
}

// A store that cannot open is the error, and what started before it is stopped.
TEST(MakeRobot, AStoreThatCannotOpenIsTheErrorAndNothingRuns) {
  robot::RobotConfig config;
  config.node = {kDomain, "symmbot"};
  config.perception = perception::PerceptionConfig{};
  config.open_store = []() -> Expected<robot::StoreParts> { return Error{ErrorCode::Io, "cannot open the store"}; };
  config.fleet = true;
  auto r = robot::make_robot(std::move(config));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "cannot open the store");
}

// What the end-to-end tests and the bench use: the whole robot in this process, no DDS.
TEST(MakeRobot, AnEmbeddedRobotIsThePortsTheExecutorDrives) {
  auto program = lang::load_program(kSource + "/examples/robots/symmbot.wp");
  ASSERT_TRUE(program) << program.error().message;
  robot::RobotConfig config;
  config.embedded = robot::EmbeddedConfig{&*program, {}};
  config.embedded->rig.world_path = kSource + "/examples/worlds/lab.wp";
  config.embedded->rig.start = {1.0, 1.0, -0.785};
  auto r = robot::make_robot(std::move(config));
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_NE((*r)->embedded(), nullptr);
  ASSERT_EQ((*r)->ports(), (*r)->embedded());
  EXPECT_EQ((*r)->ports()->beliefs().size(), 12u);  // Appendix A's innate beliefs
  EXPECT_EQ((*r)->perception(), nullptr);

  robot::RobotConfig both;
  both.embedded = robot::EmbeddedConfig{&*program, {}};
  both.perception = perception::PerceptionConfig{};
  EXPECT_FALSE(robot::make_robot(std::move(both)));
}

}  // namespace
}  // namespace wpca
