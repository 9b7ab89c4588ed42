// Lowering WP motion programs to actuator commands (§3.5, §3.6.8, §4.5).
#include <cmath>

#include <fmt/format.h>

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

PlanProgram lowered(const test::Checked& c, DiagnosticSink& sink) {
  return lower_plans(*c.program, test::skills(), {}, sink);
}

TEST(PlanIr, StatesAndTransitionsAreIndexed) {
  auto c = test::check("plan p { priority 2; start: take_data -> s1; s1: if corner_visible() -> done else rotate(45 deg), translate(50 cm) -> start; }");
  ASSERT_FALSE(c.sink.has_errors()) << c.rendered();
  DiagnosticSink sink;
  const PlanProgram ir = lowered(c, sink);
  ASSERT_FALSE(sink.has_errors()) << sink.render(c.text);
  ASSERT_EQ(ir.plans.size(), 1u);
  const Plan& plan = ir.plans[0];
  EXPECT_EQ(plan.priority, 2);
  EXPECT_EQ(plan.start, 0);
  ASSERT_EQ(plan.states.size(), 2u);
  ASSERT_EQ(plan.states[0].transitions.size(), 1u);
  EXPECT_EQ(plan.states[0].transitions[0].target, 1);
  EXPECT_EQ(plan.states[0].transitions[0].steps[0].skill.skill, "take_data");
  const auto& s1 = plan.states[1].transitions;
  ASSERT_EQ(s1.size(), 2u);
  ASSERT_TRUE(s1[0].guard);
  EXPECT_EQ(s1[0].guard->kind, Condition::Kind::Call);
  EXPECT_EQ(s1[0].guard->call[0].skill, "corner_visible");
  EXPECT_EQ(s1[0].guard->call[0].returns, ValueType::Bool);
  EXPECT_EQ(s1[0].target, kDone);
  EXPECT_FALSE(s1[1].guard);
  EXPECT_EQ(s1[1].target, 0);
  // Arguments in SI units, typed by the manifest.
  const SkillCall& rotate = s1[1].steps[0].skill;
  ASSERT_EQ(rotate.args.size(), 1u);
  EXPECT_EQ(rotate.args[0].param, "angle");
  EXPECT_EQ(rotate.args[0].param_type, ValueType::Angle);
  EXPECT_EQ(rotate.args[0].value.type, ValueType::Angle);
  EXPECT_NEAR(rotate.args[0].value.si, M_PI / 4, 1e-12);
  const SkillCall& translate = s1[1].steps[1].skill;
  EXPECT_EQ(translate.args[0].value.type, ValueType::Length);
  EXPECT_DOUBLE_EQ(translate.args[0].value.si, 0.5);
}

TEST(PlanIr, NestedCallsAreTyped) {
  auto c = test::check("plan p { start: rotate_to(largest_plane()), translate(distance_to(largest_plane())) -> done; }");
  ASSERT_FALSE(c.sink.has_errors()) << c.rendered();
  DiagnosticSink sink;
  const PlanProgram ir = lowered(c, sink);
  const auto& steps = ir.plans.at(0).states.at(0).transitions.at(0).steps;
  ASSERT_EQ(steps.size(), 2u);
  const Argument& target = steps[0].skill.args.at(0);
  EXPECT_EQ(target.param_type, ValueType::Target);  // issue 21 §2: a plane in view is one kind of target
  ASSERT_EQ(target.value.kind, Operand::Kind::Call);
  EXPECT_EQ(target.value.type, ValueType::Plane);
  EXPECT_EQ(target.value.call.at(0).skill, "largest_plane");
  const Argument& distance = steps[1].skill.args.at(0);
  EXPECT_EQ(distance.param_type, ValueType::Length);
  EXPECT_EQ(distance.value.type, ValueType::Length);
  const SkillCall& inner = distance.value.call.at(0);
  EXPECT_EQ(inner.skill, "distance_to");
  EXPECT_EQ(inner.args.at(0).value.call.at(0).skill, "largest_plane");
}

TEST(PlanIr, ConditionsAreTreesWithFlatAndOr) {
  auto c = test::check(
      "belief floor : FACT = 0;\n"
      "plan p { when not localized() and (corner_visible() or floor_found() or uncertain(floor)) and distance_to_wall() < 2 m;"
      " start: -> done; }");
  ASSERT_FALSE(c.sink.has_errors()) << c.rendered();
  DiagnosticSink sink;
  const PlanProgram ir = lowered(c, sink);
  const Condition& when = *ir.plans.at(0).when;
  ASSERT_EQ(when.kind, Condition::Kind::And);
  ASSERT_EQ(when.operands.size(), 3u);
  EXPECT_EQ(when.operands[0].kind, Condition::Kind::Not);
  EXPECT_EQ(when.operands[0].operands.at(0).call.at(0).skill, "localized");
  ASSERT_EQ(when.operands[1].kind, Condition::Kind::Or);
  EXPECT_EQ(when.operands[1].operands.size(), 3u);
  const Argument& belief = when.operands[1].operands[2].call.at(0).args.at(0);
  EXPECT_EQ(belief.value.kind, Operand::Kind::Belief);
  EXPECT_EQ(belief.value.text, "floor");
  const Condition& cmp = when.operands[2];
  ASSERT_EQ(cmp.kind, Condition::Kind::Compare);
  EXPECT_EQ(cmp.op, Condition::Op::Less);
  EXPECT_EQ(cmp.sides.at(0).kind, Operand::Kind::Call);
  EXPECT_DOUBLE_EQ(cmp.sides.at(1).si, 2.0);
}

TEST(PlanIr, GoalsPointAtTheirPlan) {
  auto c = test::check("plan a { start: -> done; }\nplan b { start: -> done; }\ngoal g priority 3 achieve b when localized();");
  ASSERT_FALSE(c.sink.has_errors()) << c.rendered();
  DiagnosticSink sink;
  const PlanProgram ir = lowered(c, sink);
  ASSERT_EQ(ir.goals.size(), 1u);
  EXPECT_EQ(ir.goals[0].priority, 3);
  EXPECT_EQ(ir.goals[0].plan_index, 1);
  ASSERT_TRUE(ir.goals[0].when);
  EXPECT_EQ(ir.goals[0].when->call.at(0).skill, "localized");
}

TEST(PlanIr, NamedShapesAreTracedAsCommandStreams) {
  auto c = test::check("shape square = e{at:(0,0) m} wr Z2{range:[0, 1 m]} wr R{dir:(0,1)} wr Z4;\n"
                       "plan p { start: trace square with base -> done; }");
  ASSERT_FALSE(c.sink.has_errors()) << c.rendered();
  DiagnosticSink sink;
  const PlanProgram ir = lowered(c, sink);
  ASSERT_FALSE(sink.has_errors()) << sink.render(c.text);
  const TraceProgram& t = ir.plans.at(0).states.at(0).transitions.at(0).steps.at(0).trace;
  EXPECT_EQ(t.shape, "square");
  EXPECT_EQ(t.actuator, Actuator::Base);
  ASSERT_EQ(t.commands.size(), 7u);
  EXPECT_EQ(t.commands[0].op, MotionCommand::Op::Translate);
  EXPECT_NEAR(t.commands[0].a, 1.0, 1e-9);
  EXPECT_EQ(t.commands[1].op, MotionCommand::Op::Rotate);
  EXPECT_NEAR(t.commands[1].a, M_PI / 2, 1e-9);  // radians in the IR
}

std::string lowering_errors(const std::string& text) {
  auto c = test::check(text);
  EXPECT_FALSE(c.sink.has_errors()) << c.rendered();
  if (c.sink.has_errors()) return c.rendered();
  DiagnosticSink sink;
  (void)lower_plans(*c.program, test::skills(), {}, sink);
  return sink.render(c.text);
}

TEST(PlanIr, ArmPointsOutOfReachAreAnError) {
  const std::string out = lowering_errors("robot r { arm a : rr { link: 0.5 m; } }\n"
                                          "plan p { start: trace e{at:(0,0) m} wr Z2{range:[0, 3 m]} wr R{dir:(1,0)} with arm -> done; }");
  EXPECT_NE(out.find("error: trace with arm:"), std::string::npos) << out;
  EXPECT_NE(out.find("out of reach"), std::string::npos) << out;
}

TEST(PlanIr, ThreeDimensionalShapeWithTheBaseIsAnError) {
  for (const char* wp : {"e wr Z2 wr R2 wr Z2 wr Z3", "O{radius: 1 m, axis: x}"}) {
    const std::string out = lowering_errors(fmt::format("plan p {{ start: trace {} with base -> done; }}", wp));
    EXPECT_NE(out.find("error: trace with base:"), std::string::npos) << out;
    EXPECT_NE(out.find("not in the floor plane"), std::string::npos) << out;
  }
}

TEST(PlanIr, TraceWithoutCommandsIsAnError) {
  const std::string out = lowering_errors("plan p { start: trace e{at:(1, 2) m} with base -> done; }");
  EXPECT_NE(out.find("error: trace with base:"), std::string::npos) << out;
}

TEST(PlanIr, ReachableArmTraceHasNoDiagnostics) {
  EXPECT_EQ(lowering_errors("robot r { arm a : rr { link: 0.5 m; } }\n"
                            "plan p { start: trace e{at:(0.2,0.1) m} wr Z2{range:[0, 0.3 m]} wr R{dir:(1,0)} with arm -> done; }"),
            "");
}

TEST(PlanIr, JsonHasAFormatVersion) {
  auto c = test::check("plan p { start: rotate(90 deg) -> done; }");
  DiagnosticSink sink;
  const nlohmann::json j = to_json(lowered(c, sink));
  EXPECT_EQ(j["format"], "wpca-plan-ir");
  EXPECT_EQ(j["version"], 1);
  const auto& step = j["plans"][0]["states"][0]["transitions"][0]["steps"][0];
  EXPECT_EQ(step["kind"], "skill");
  EXPECT_EQ(step["skill"], "rotate");
  EXPECT_EQ(step["args"][0]["type"], "angle");
  EXPECT_NEAR(step["args"][0]["value"]["si"].get<double>(), M_PI / 2, 1e-9);
  EXPECT_EQ(j["plans"][0]["states"][0]["transitions"][0]["next"], kDone);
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
