// Lowering WP motion programs to actuator commands (§3.5, §3.6.8, §4.5).
#include <cmath>

#include "test_util.hpp"
#include "wpca/wplang/plan_ir.hpp"

namespace wpca::lang {
namespace {

using test::parse_wp;

GeneratedPoints points_of(const char* text, double step = 0.1) {
  auto gen = generate_points(parse_wp(text), {.step_m = step});
  EXPECT_TRUE(gen);
  return gen ? *gen : GeneratedPoints{};
}

TEST(PlanIr, DriveASquareIsTranslateAndTurnNinetyDegrees) {
  const auto commands = lower_to_base(points_of("e{at:(0,0) m} wr Z2{range:[0, 1 m]} wr R{dir:(0,1)} wr Z4"));
  ASSERT_EQ(commands.size(), 7u);  // side, turn, side, turn, side, turn, side
  for (std::size_t i = 0; i < commands.size(); ++i) {
    if (i % 2 == 0) {
      EXPECT_EQ(commands[i].op, BaseCommand::Op::Translate);
      EXPECT_NEAR(commands[i].value, 1.0, 1e-9);
    } else {
      EXPECT_EQ(commands[i].op, BaseCommand::Op::Rotate);
      EXPECT_NEAR(commands[i].value, 90.0, 1e-9);
    }
  }
}

TEST(PlanIr, StraightLineFromAToBIsRotateThenTranslate) {
  // The base starts at A heading +Y (the robot's forward axis, §3.4).
  const auto commands = lower_to_base(points_of("e{at:(0,0) m} wr Z2 wr R{to:(3, 3) m}"));
  ASSERT_EQ(commands.size(), 2u);
  EXPECT_EQ(commands[0].op, BaseCommand::Op::Rotate);
  EXPECT_NEAR(commands[0].value, -45.0, 1e-9);  // clockwise towards (1, 1)
  EXPECT_EQ(commands[1].op, BaseCommand::Op::Translate);
  EXPECT_NEAR(commands[1].value, std::sqrt(18.0), 1e-9);
}

TEST(PlanIr, CameraAimsAtEveryPoint) {
  const CameraParams camera{{0, 0, 0}, 2.0};
  const auto gen = points_of("e{at:(1, 2) m}");
  const auto angles = lower_to_camera(gen, camera);
  ASSERT_EQ(angles.size(), 1u);
  // §4.5.1: x = d tan(pan), y = d tan(tilt).
  EXPECT_NEAR(2.0 * std::tan(angles[0][0]), 1.0, 1e-12);
  EXPECT_NEAR(2.0 * std::tan(angles[0][1]), 2.0, 1e-12);
}

TEST(PlanIr, ArmJointAnglesReachEveryPoint) {
  const ArmParams arm{0.5, {0, 0, 0}};
  const auto gen = points_of("e{at:(-0.25, -0.1443) m} wr Z2{range:[0, 0.5 m]} wr R wr Z3", 0.05);
  std::size_t unreachable = 99;
  const auto joints = lower_to_arm(gen, arm, &unreachable);
  EXPECT_EQ(unreachable, 0u);
  const auto pts = gen.points();
  ASSERT_EQ(joints.size(), pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    // Forward kinematics of the RR hand must give the point back.
    const double t1 = joints[i][0], t2 = joints[i][1];
    EXPECT_NEAR(arm.link_m * (std::cos(t1) + std::cos(t1 + t2)), pts[i][0], 1e-9);
    EXPECT_NEAR(arm.link_m * (std::sin(t1) + std::sin(t1 + t2)), pts[i][1], 1e-9);
  }
  // A point beyond 2a is out of reach.
  EXPECT_TRUE(lower_to_arm(points_of("e{at:(2, 0) m}"), arm, &unreachable).empty());
  EXPECT_EQ(unreachable, 1u);
}

TEST(PlanIr, FsmAndPrimitiveActionTuples) {
  auto c = test::check("plan p { priority 2; start: take_data -> s1; s1: if corner_visible() -> done else rotate(45 deg), translate(50 cm) -> start; }");
  ASSERT_FALSE(c.sink.has_errors()) << c.rendered();
  auto ir = plan_ir(*c.program);
  ASSERT_TRUE(ir);
  const auto& plan = (*ir)["plans"][0];
  EXPECT_EQ(plan["priority"], 2);
  EXPECT_EQ(plan["states"][0]["transitions"][0]["actions"][0]["action"], nlohmann::json::array({1, 0, 0}));
  const auto& s1 = plan["states"][1]["transitions"];
  ASSERT_EQ(s1.size(), 2u);
  EXPECT_EQ(s1[0]["guard"], "corner_visible()");
  EXPECT_EQ(s1[0]["next"], "done");
  EXPECT_EQ(s1[1]["actions"][0]["action"], nlohmann::json::array({0, 45.0, 0}));
  EXPECT_EQ(s1[1]["actions"][1]["action"], nlohmann::json::array({0, 0, 0.5}));
}

TEST(PlanIr, QueriesKeepTheirConstraints) {
  auto c = test::check("belief gravity : VECTOR = (0, 0, -1);\nquery walls = [R x R] wr Z2 where normal perp gravity and distance < 3 m;");
  ASSERT_FALSE(c.sink.has_errors()) << c.rendered();
  const auto ir = query_ir(*c.program);
  const auto& q = ir["queries"][0];
  EXPECT_EQ(q["pattern"], "R2 wr Z2");
  ASSERT_EQ(q["constraints"].size(), 2u);
  EXPECT_EQ(q["constraints"][0]["op"], "perp");
  EXPECT_EQ(q["constraints"][0]["target"]["belief"], "gravity");
  EXPECT_EQ(q["constraints"][1]["target"]["si"], 3.0);
}

}  // namespace
}  // namespace wpca::lang
