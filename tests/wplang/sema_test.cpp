// Semantic analysis: Table 2.2 orders, annotations, names, FSMs, skills.
#include <fstream>
#include <sstream>

#include "test_util.hpp"
#include "wpca/wplang/loader.hpp"

namespace wpca::lang {
namespace {

using test::check;

bool has(const test::Checked& c, const std::string& text) { return c.rendered().find(text) != std::string::npos; }

TEST(Sema, CyclicOrderFollowsTheAttributeGrammar) {
  // Table 2.2: v(N) := 10 N + D; N has no leading zero.
  EXPECT_EQ(cyclic_order("4"), 4u);
  EXPECT_EQ(cyclic_order("12"), 12u);
  EXPECT_EQ(cyclic_order("1000000"), 1000000u);
  EXPECT_FALSE(cyclic_order("0"));
  EXPECT_FALSE(cyclic_order("01"));
  EXPECT_FALSE(cyclic_order("1000001"));
  EXPECT_TRUE(has(check("shape s = e wr Z0;"), "must be at least 1"));
  EXPECT_TRUE(has(check("shape s = e wr Z01;"), "without leading zeros"));
  EXPECT_TRUE(has(check("shape s = e wr Z99999999999;"), "at most 1000000"));
}

TEST(Sema, AnnotationTypesAndUnitsAreChecked) {
  EXPECT_FALSE(check("shape s = O{radius: 0.5 m, center: (0, 0) m};").sink.has_errors());
  EXPECT_TRUE(has(check("shape s = O{radius: 90 deg};"), "annotation 'radius' of O must be a length"));
  EXPECT_TRUE(has(check("shape s = e{at: 5};"), "must be a point"));
  EXPECT_TRUE(has(check("shape s = R{colour: 1};"), "unknown annotation 'colour' for R"));
  EXPECT_TRUE(has(check("shape s = R{dir: (1,0), dir: (0,1)};"), "given twice"));
  EXPECT_TRUE(has(check("shape s = R{dir: (0,0)};"), "zero vector"));
  EXPECT_TRUE(has(check("shape s = e wr Z3:Ref;"), "needs Z2"));
}

TEST(Sema, NamesAreUniqueAcrossDeclarationKinds) {
  auto c = check("shape x = e;\nbelief x : FACT = false;\n");
  EXPECT_TRUE(has(c, "test.wp:2:8: error: duplicate name 'x'"));
  EXPECT_TRUE(has(c, "test.wp:1:7: note: 'x' was first declared here"));
}

TEST(Sema, FsmChecks) {
  EXPECT_TRUE(has(check("plan p { s1: take_data -> done; }"), "plan 'p' has no 'start' state"));
  EXPECT_TRUE(has(check("plan p { start: take_data -> s9; }"), "transition to undefined state 's9'"));
  auto unreachable = check("plan p { start: take_data -> done; lonely: take_data -> start; }");
  EXPECT_FALSE(unreachable.sink.has_errors());
  EXPECT_TRUE(has(unreachable, "warning: state 'lonely' of plan 'p' is unreachable"));
  EXPECT_TRUE(has(check("plan p { start: -> done; start: -> done; }"), "already has a state 'start'"));
}

TEST(Sema, SkillCallsAreCheckedAgainstTheManifest) {
  EXPECT_FALSE(check("plan p { start: rotate(45 deg), translate(1 m) -> done; }").sink.has_errors());
  EXPECT_TRUE(has(check("plan p { start: take_dat -> done; }"), "unknown skill 'take_dat'; did you mean 'take_data'?"));
  EXPECT_TRUE(has(check("plan p { start: rotate() -> done; }"), "takes 1 argument, 0 given"));
  EXPECT_TRUE(has(check("plan p { start: rotate(1 m) -> done; }"), "must be an angle, got length"));
  EXPECT_TRUE(has(check("plan p { start: if largest_plane() -> done else -> done; }"), "returns plane, but a condition needs a bool"));
  EXPECT_TRUE(has(check("plan p { start: corner_visible() -> done; }"), "returns bool, so it cannot be an action"));
}

TEST(Sema, GoalsMustNamePlans) {
  EXPECT_TRUE(has(check("shape s = e;\ngoal g priority 1 achieve s;"), "which is a shape, not a plan"));
  EXPECT_TRUE(has(check("goal g priority 1 achieve nowhere;"), "no plan has that name"));
}

TEST(Sema, BeliefValuesMatchTheirTypes) {
  EXPECT_FALSE(check("belief g : VECTOR = (0, 0, -1) uncertainty (inf, inf, inf);").sink.has_errors());
  EXPECT_TRUE(has(check("belief g : POSE = 3;"), "must be a pose"));
  EXPECT_TRUE(has(check("belief g : COLOUR = 3;"), "unknown belief type 'COLOUR'"));
  EXPECT_TRUE(has(check("belief c : POSE = bot.kinect.mount;"), "robot 'bot', which is not declared"));
}

TEST(Sema, RobotAndWorldSchemas) {
  EXPECT_TRUE(has(check("robot r { wheel w : differential { } }"), "unknown component kind 'wheel'"));
  EXPECT_TRUE(has(check("robot r { base b : tracked { } }"), "unknown base type 'tracked'"));
  EXPECT_TRUE(has(check("world w { box b { at: (1, 1) m; } }"), "box 'b' needs the property 'size'"));
  EXPECT_TRUE(has(check("world w { cylinder c { at: (1,1) m; radius: 2; height: 2 m; } }"), "must be a length"));
}

TEST(Sema, WpcsStrings) {
  DiagnosticSink sink;
  SourceRange at;
  const auto items = parse_wpcs("R;R;R;Z2R;", at, sink);
  EXPECT_FALSE(sink.has_errors());
  ASSERT_EQ(items.size(), 4u);
  // "Z2R" is Z2 acting on R: R wr Z2.
  ASSERT_EQ(items[3].groups.size(), 2u);
  EXPECT_EQ(items[3].groups[0].kind, GroupKind::Translation);
  EXPECT_EQ(items[3].groups[1].digits, "2");
  EXPECT_TRUE(parse_wpcs("R;Q;", at, sink).size() == 1u);  // the bad item is dropped
  EXPECT_TRUE(sink.has_errors());
}

TEST(Sema, TheShippedExamplesHaveNoDiagnostics) {
  for (const char* path : {"shapes/table_2_1", "shapes/pan_tilt_and_arm", "plans/find_world_frame", "plans/drive_square",
                           "plans/straight_line", "robots/symmbot", "worlds/lab", "worlds/atrium"}) {
    const std::string file = std::string(WPCA_SOURCE_DIR) + "/examples/" + path + ".wp";
    auto text = read_source(file);
    ASSERT_TRUE(text) << text.error().message;
    const SourceFile source{file, *text};
    SourceSet sources(source);
    DiagnosticSink sink;
    auto program = parse_with_imports(source, sources, sink);  // symmbot imports its plan
    ASSERT_TRUE(program) << sources.render(sink);
    check_program(*program, test::skills(), sink);
    EXPECT_TRUE(sink.diagnostics().empty()) << path << "\n" << sources.render(sink);
  }
}

TEST(Sema, RepeatedPriorityDoesNotHideOtherErrors) {
  auto c = check("plan p {\n  priority 1;\n  priority -3;\n  when a();\n  when b();\n  start: -> nowhere;\n}\ngoal g priority 1 achieve q;\n");
  const std::string r = c.rendered();
  EXPECT_TRUE(has(c, "test.wp:3:12: error: plan 'p' has one 'priority'; this one repeats it")) << r;
  EXPECT_TRUE(has(c, "test.wp:3:12: error: a plan's priority must be a whole number >= 0 (0, 1, 2, ...), got the plain number '-3'")) << r;
  EXPECT_TRUE(has(c, "test.wp:5:8: error: plan 'p' has one 'when' condition; combine them with 'and'")) << r;
  EXPECT_TRUE(has(c, "transition to undefined state 'nowhere'")) << r;
  EXPECT_TRUE(has(c, "goal 'g' achieves 'q', but no plan has that name")) << r;
}

TEST(Sema, WholeNumberMessagesStateTheRule) {
  EXPECT_TRUE(has(check("plan p { priority -3; start: -> done; }"), "must be a whole number >= 0 (0, 1, 2, ...), got the plain number '-3'"));
  EXPECT_TRUE(has(check("plan p { start: -> done; }\ngoal g priority 1.5 achieve p;"), "a goal's priority must be a whole number >= 0"));
  EXPECT_TRUE(has(check("shape s = e wr T{count: 0};"), "must be a whole number >= 1 (1, 2, 3, ...)"));
}

}  // namespace
}  // namespace wpca::lang
